"""Sticking friction in assemblies: a slip that starts at its break-away cannot run away
against its direction, a slow stick–slip has the period of the Coulomb oscillator, and the
acausal KarnoppFriction + EndStop + damper assembly between two masses gives the stuck
constraint force of the seed's eq. 39–41."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.components import Damper, EndStop, Fixed, Force, KarnoppFriction, Mass, Spring

import bondsim as bs

F_S, F_C, V_S = 2000.0, 1500.0, 0.01


def _piston_on_gas_spring(force):
    """A 2 kg separator piston on a stiff spring to ground, its seal a KarnoppFriction, pushed
    by ``force``: the naval strut's floating piston in miniature."""
    sys = bs.System("piston")
    ground = sys.add(Fixed("ground"))
    piston = sys.add(Mass("piston", m=2.0))
    seal = sys.add(KarnoppFriction("seal", F_S=F_S, F_C=F_C, V_S=V_S))
    gas = sys.add(Spring("gas", k=2.4e6))
    push = sys.add(Force("push", F=force))
    sys.connect(ground.flange, seal.flange_a, gas.flange_a)
    sys.connect(piston.flange, seal.flange_b, gas.flange_b, push.flange)
    return sys.compile()


def test_slip_law_against_the_slip_direction_turns_back():
    """Slipping in +direction with v slightly negative (a stuck velocity left at the root
    finder's residual, −4.6e-8 m/s in the naval strut, when the seal breaks away): the force
    must be below F_S, so the unbalanced force (≈ F_S at break-away) turns v positive.  The law
    e^(−3·direction·v/V_S) gave F_S + 0.007 N there and a negative slope that ran away until
    the exponential overflowed (the naval strut's quasi-static failure)."""
    seal = KarnoppFriction("seal", F_S=F_S, F_C=F_C, V_S=V_S)
    law = seal.slip_force().subs({seal.direction: 1, seal.F_S: F_S, seal.F_C: F_C, seal.F_V: 0, seal.V_S: V_S})
    for v in (-4.6e-8, -1e-3, -1.0):
        assert float(law.subs(seal.v, v)) < F_S
    assert float(law.subs(seal.v, 0.0)) == pytest.approx(F_S, abs=1e-4)  # continuous at break-away
    assert float(law.subs(seal.v, 0.0)) < F_S
    # the slip branch of eq. 38 for v > 0, unchanged
    for v in (1e-4, 1e-2, 1.0):
        assert float(law.subs(seal.v, v)) == pytest.approx(F_C + (F_S - F_C) * np.exp(-3 * v / V_S), abs=1e-9)


def test_slow_stick_slip_period_is_the_coulomb_oscillators():
    """A slowly rising push (500 N/s, the strut's quasi-static rate) against a seal and a gas
    spring: every slip starts at F_S and sticks again, and the stuck piston does not creep."""
    model = _piston_on_gas_spring(500.0 * bs.t)
    assert "seal.v" in model.states
    res = model.simulate(40.0, rtol=1e-6, atol=1e-9, output=400, max_events=2000)
    breaks = np.array([e.time for e in res.events if e.name == "break away (+)"])
    # independent: the first slip starts when the push reaches F_S; each slip of this undamped
    # oscillator swings the spring force from F_S to about 2·F_C − F_S (Coulomb level ± the
    # excess), so the push climbs 2(F_S − F_C) between slips (measured 1001.3 N: the Stribeck
    # decay at the ends of a slip adds 0.13 %)
    assert abs(breaks[0] - F_S / 500.0) < 1e-6
    assert np.allclose(np.diff(breaks) * 500.0, 2 * (F_S - F_C), rtol=1e-2)
    assert len(breaks) == 18
    stuck = res["seal.stuck"] == 1
    assert np.all(res["seal.v"][stuck] == 0.0)  # exactly: no creep while stuck
    after_first = stuck & (res.t > breaks[0] + 0.1)
    # stuck after each slip, the spring holds push − friction: x = (push − f)/k
    x = res["gas.x"][after_first]
    assert np.allclose(x, (500.0 * res.t[after_first] - res["seal.f"][after_first]) / 2.4e6, rtol=1e-9)


def test_two_masses_stuck_friction_is_seed_eq_39():
    """Cylinder (m1) and piston (m2) joined by a seal (KarnoppFriction), an elastic end-stop
    in contact and a viscous damper, each pushed by its own rising force, gravity on both.
    Stuck, the two move as one, and the seal carries F_μ2 = (m1·f2 − m2·f1)/(m1 + m2)
    (seed eq. 39), f1 and f2 the other forces on each body (eq. 40–41); it breaks away when
    that force reaches F_S."""
    m1, m2, g = 30.0, 5.0, 9.81
    Kb, pen0 = 1e6, 2e-3  # the piston starts 2 mm into the lower stop: 2 kN of contact force
    sys = bs.System("cylinder")
    cyl = sys.add(Mass("cylinder", m=m1, g=g))
    pis = sys.add(Mass("piston", m=m2, g=g, s_start=-pen0))
    seal = sys.add(KarnoppFriction("seal", F_S=F_S, F_C=F_C, F_V=0.0, V_S=V_S))
    stop = sys.add(EndStop("stop", x_min=0.0, x_max=1.0, Kb=Kb, Db=1e4, Pd=1e-3))
    visc = sys.add(Damper("visc", d=3e3))
    F1 = sys.add(Force("F1", F=1000.0 + 200.0 * bs.t))
    F2 = sys.add(Force("F2", F=-400.0 * bs.t))
    sys.connect(cyl.flange, seal.flange_a, stop.flange_a, visc.flange_a, F1.flange)
    sys.connect(pis.flange, seal.flange_b, stop.flange_b, visc.flange_b, F2.flange)
    model = sys.compile()
    res = model.simulate(12.0, rtol=1e-8, atol=1e-10, output=241)
    t = res.t
    # eq. 40–41 with this assembly's forces: the stop pushes the piston (+f) and the cylinder
    # (−f), the damper −d·V_rel on the piston, +d·V_rel on the cylinder (V_rel = 0 while stuck)
    f_stop = res["stop.f"]
    v_rel = res["piston.v"] - res["cylinder.v"]
    f1 = 1000.0 + 200.0 * t - f_stop - m1 * g + 3e3 * v_rel
    f2 = -400.0 * t + f_stop - m2 * g - 3e3 * v_rel
    F_mu2 = (m1 * f2 - m2 * f1) / (m1 + m2)
    # the seal's force on the cylinder is +seal.f (on the piston −seal.f)
    t_break = [e.time for e in res.events if e.name.startswith("break away")]
    # F_μ2 is linear in t here, a + b·t: it breaks away where it reaches −F_S (b < 0)
    a = (m1 * (Kb * pen0 - m2 * g) - m2 * (1000.0 - Kb * pen0 - m1 * g)) / (m1 + m2)
    b = (m1 * -400.0 - m2 * 200.0) / (m1 + m2)
    predicted = (-F_S - a) / b
    assert abs(t_break[0] - float(predicted)) < 1e-6
    stuck = t < t_break[0]
    assert np.all(res["seal.stuck"][stuck] == 1)
    assert np.allclose(res["seal.f"][stuck], F_mu2[stuck], rtol=1e-9, atol=1e-6)
    # stuck, the stop keeps its initial compression (the relative velocity, a state, is held
    # at 0 up to the rounding of its derivative: 3e-11 m of drift in 10 s, measured)
    assert np.allclose(f_stop[stuck], Kb * pen0, rtol=1e-7)
