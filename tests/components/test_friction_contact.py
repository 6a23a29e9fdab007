"""Karnopp stick–slip friction (seed eq. 38) and elastic end-stops (eq. 42–43) against
closed forms: break-away time, the slip-force law, friction power, free fall and the
energy balance of an undamped contact."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components import EndStop, Fixed, Force, KarnoppFriction, Mass

import bondsim as bs

M = 10.0
F_S, F_C, F_V, V_S = 500.0, 300.0, 50.0, 0.05


def _block(force):
    """Mass on ground through KarnoppFriction, pushed by Force(F(t))."""
    sys = bs.System("block")
    body = sys.add(Mass("body", m=M))
    fric = sys.add(KarnoppFriction("fric", F_S=F_S, F_C=F_C, F_V=F_V, V_S=V_S))
    ground = sys.add(Fixed("ground"))
    push = sys.add(Force("push", F=force))
    sys.connect(ground.flange, fric.flange_a)
    sys.connect(fric.flange_b, body.flange, push.flange)
    return sys.compile()


def _component_events(res):
    """The friction component's own events (break away, velocity reversal); event-generating
    relations (e.g. from an |v| in the slip law) are an implementation detail."""
    return [e for e in res.events if e.kind == "event" and e.origin == "fric"]


def _slip_force(v):
    """Eq. 38, slipping branch, written independently of the component."""
    return (F_C + (F_S - F_C) * np.exp(-3 * np.abs(v) / V_S)) * np.sign(v) + F_V * v


def test_karnopp_ramp_break_away_and_slip_law():
    k = 1000.0  # F = k t
    res = _block(k * bs.t).simulate(1.0, rtol=1e-10, atol=1e-12, output=1001)
    events = _component_events(res)
    assert [e.name for e in events] == ["break away (+)"]
    t_b = events[0].time
    assert abs(t_b - F_S / k) <= 1e-8, t_b
    stuck = res.t < t_b
    # while stuck the block does not move and friction balances the applied force
    assert np.all(res["fric.stuck"][stuck] == 1)
    assert np.max(np.abs(res["body.v"][stuck])) <= 1e-15  # measured 1.9e-21 (see report)
    assert np.max(np.abs(res["body.s"][stuck])) <= 1e-15
    assert np.allclose(res["fric.f"][stuck], res["push.F"][stuck], rtol=1e-12, atol=1e-10)
    # slipping: m a = F(t) − F_slip(v), F_slip from the output velocity
    slip = res.t > t_b
    v = res["body.v"][slip]
    assert np.all(v > 0)
    lhs = M * res["der(fric.v)"][slip]
    rhs = k * res.t[slip] - _slip_force(v)
    assert np.max(np.abs(lhs - rhs)) <= 1e-9 * F_S
    assert np.allclose(res["fric.f"][slip], _slip_force(v), rtol=1e-12, atol=1e-9)
    # the velocity is the integral of that acceleration (trapezoid on the 1 ms grid)
    a = res["der(fric.v)"]
    i0 = np.flatnonzero(res.t == t_b)[-1]
    v_int = np.concatenate([[0.0], np.cumsum(0.5 * (a[i0 + 1 :] + a[i0:-1]) * np.diff(res.t[i0:]))])
    assert np.max(np.abs(v_int - res["body.v"][i0:])) <= 1e-4 * np.max(res["body.v"])
    # friction never adds energy (while stuck v is 0 to round-off, ~1e-21 m/s: see report)
    assert np.min(res["fric.f"] * res["body.v"]) >= -1e-15 * F_S
    assert np.all(res["fric.f"][slip] * v > 0)


def test_karnopp_sinusoid_stick_slip():
    F0, w = 800.0, 2 * np.pi * 2.0
    res = _block(F0 * sympy.sin(w * bs.t)).simulate(2.0, rtol=1e-10, atol=1e-12, output=2001)
    F = lambda tt: F0 * np.sin(w * tt)  # noqa: E731
    events = _component_events(res)
    names = [e.name for e in events]
    assert names[0] == "break away (+)" and len(names) >= 12
    # first break-away when F reaches F_S
    assert abs(events[0].time - np.arcsin(F_S / F0) / w) <= 1e-8
    for e in events:
        i = np.flatnonzero(res.t == e.time)  # left and right limits
        assert len(i) == 2
        if e.name.startswith("break away"):
            assert abs(abs(F(e.time)) - F_S) <= 1e-6
            assert res["fric.stuck"][i[1]] == 0
            assert res["fric.direction"][i[1]] == np.sign(F(e.time))
        else:  # velocity back at 0
            assert e.name == "velocity reversal"
            assert abs(res["body.v"][i[0]]) <= 1e-9
            # |F| < F_S at that instant, so the block sticks again
            assert abs(F(e.time)) < F_S
            assert res["fric.stuck"][i[1]] == 1
    stuck = res["fric.stuck"] == 1
    assert np.max(np.abs(res["body.v"][stuck])) <= 1e-9  # measured 2e-12 (located zero)
    assert np.allclose(res["fric.f"][stuck], F(res.t[stuck]), rtol=0, atol=1e-8)
    # friction power f·v ≥ 0 (up to the located velocity zero, |v| ≤ 2e-12 m/s while stuck)
    power = res["fric.f"] * res["body.v"]
    assert np.min(power) >= -1e-9 * F_S, np.min(power)
    # slipping (away from the located zeros, where sign(v) is round-off): the Stribeck law
    slip = ~stuck & (np.abs(res["body.v"]) > 1e-9)
    assert np.all(power[slip] > 0)
    assert np.allclose(res["fric.f"][slip], _slip_force(res["body.v"][slip]), rtol=1e-12, atol=1e-9)


# -- end-stops ------------------------------------------------------------------------------------
M_DROP, G, H, KB = 2.0, 9.81, 0.5, 1e6


def _drop(Db, Pd=1e-3):
    sys = bs.System("drop")
    body = sys.add(Mass("body", m=M_DROP, g=G, s_start=H))
    stop = sys.add(EndStop("stop", x_min=0.0, x_max=10.0, Kb=KB, Db=Db, Pd=Pd))
    ground = sys.add(Fixed("ground"))
    sys.connect(ground.flange, stop.flange_a)
    sys.connect(stop.flange_b, body.flange)
    return sys.compile()


def test_end_stop_undamped_drop_energy_balance():
    model = _drop(Db=0.0)
    t_fall = np.sqrt(2 * H / G)
    v0 = np.sqrt(2 * G * H)
    w = np.sqrt(KB / M_DROP)
    x_eq = M_DROP * G / KB
    # contact phase: pen = x_eq (1 − cos wτ) + (v0/w) sin wτ, deepest at τ* below
    tau_star = (np.pi - np.arctan2(v0, x_eq * w)) / w
    t_deep = t_fall + tau_star
    times = np.sort(np.concatenate([np.linspace(0, 0.4, 401), t_deep + np.linspace(-2e-4, 2e-4, 401)]))
    res = model.simulate(0.4, rtol=1e-11, atol=1e-13, output=times)
    touch = res.events[0]
    assert touch.origin == "stop" and "rises" in touch.name
    assert abs(touch.time - t_fall) <= 1e-8, touch.time - t_fall
    # ½ m v0² + m g δ = ½ Kb δ²
    delta = (M_DROP * G + np.sqrt((M_DROP * G) ** 2 + KB * M_DROP * v0**2)) / KB
    pen = -np.min(res["body.s"])
    assert abs(pen / delta - 1) <= 1e-6, pen / delta - 1
    # the stop lets go again after the symmetric contact time and the energy is all back
    release = res.events[1]
    assert "falls" in release.name
    assert release.time - touch.time == pytest.approx(2 * tau_star, abs=1e-8)
    s, v = res["body.s"], res["body.v"]
    E = 0.5 * M_DROP * v**2 + M_DROP * G * s + np.where(s < 0, 0.5 * KB * s**2, 0.0)
    assert np.max(np.abs(E - E[0])) / E[0] <= 1e-7


def test_end_stop_damping_ramp_makes_force_continuous():
    Db, Pd = 200.0, 1e-3
    res = _drop(Db=Db, Pd=Pd).simulate(0.4, rtol=1e-11, atol=1e-13, output=4001)
    touch = res.events[0]
    i = np.flatnonzero(res.t == touch.time)
    v_touch = res["body.v"][i[1]]
    assert abs(v_touch + np.sqrt(2 * G * H)) <= 1e-6
    # without the ramp the force would jump by Db·|v| ≈ 626 N at contact
    assert Db * abs(v_touch) > 600
    assert np.max(np.abs(res["stop.f"][i])) <= 1e-6
    # inside the contact the force follows eq. 42 with the ramp (computed independently)
    inside = (res.t > touch.time) & (res.t < res.events[1].time)
    pen = -res["body.s"][inside]
    f_ref = KB * pen - Db * (1 - np.exp(-pen / Pd)) * res["body.v"][inside]
    assert np.allclose(res["stop.f"][inside], f_ref, rtol=1e-12, atol=1e-9)
    # the damped bounce loses energy: the body does not return to the drop height
    assert np.max(res["body.s"][res.t > res.events[1].time]) < H - 1e-3


def _lift_off():
    """A 2 kg piston pressed onto its stiff seat (1e9 N/m) by 5 kN, and a lifting force
    growing at 500 N/s; the seal's friction acts only off the seat (free_range)."""
    sys = bs.System("lift_off")
    seat = sys.add(Fixed("seat"))
    piston = sys.add(Mass("piston", m=2.0, s_start=-5e3 / 1e9))  # resting, the seat compressed
    stops = sys.add(EndStop("stops", 0.0, 0.2, 1e9, 1e3))
    fric = sys.add(KarnoppFriction("fric", F_S=2000.0, F_C=1500.0, V_S=0.01, free_range=(0.0, 0.2), stuck=False))
    load = sys.add(Force("load", F=-5e3 + 500.0 * bs.t))
    sys.connect(seat.flange, stops.flange_a, fric.flange_a)
    sys.connect(piston.flange, stops.flange_b, fric.flange_b, load.flange)
    return sys.compile()


def test_lift_off_the_seat_engages_the_seal_once_and_breaks_away_at_stiction():
    # the piston leaves the seat at t = 10 s creeping at 5e-7 m/s, the seal stops it within
    # femtometres and holds it until the net force reaches F_S: t = (5e3 + 2e3)/500 = 14 s.
    # Without the free range's 1 nm hysteresis x - x_lo flipped sign on rounding and the
    # seal engaged and let go until the 20000-event limit stopped the run (at the strut rig's tolerances).
    res = _lift_off().simulate(14.5, rtol=1e-6, atol=1e-9)
    names = [e.name for e in res.events if e.origin == "fric"]
    assert names.count("enter free range (lower)") == 1
    assert "leave free range (lower)" not in names
    away = [e.time for e in res.events if e.name == "break away (+)"]
    assert away and away[0] == pytest.approx(14.0, abs=1e-6)
