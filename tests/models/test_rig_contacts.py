"""One-sided contacts in the rigs: the stops and the tyre never pull, the recoil path keeps
the dynamic test's top-out below the applied force, the tyre lifts off, bottoming is
reported, and one strut object serves several rigs."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from bondsim.components import EndStop, Fixed, Mass
from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test
from bondsim.models.rigs import BottomingWarning

import bondsim as bs
from bondsim import ParameterError

#: [N] how far a contact force may cross zero at an event row: the root of a release is
#: located to rounding in position, 1e-15 m, which a 1e9 N/m stop turns into 1e-6 N (measured 1.1e-6 N)
ROOT_TOLERANCE = 1e-4


def _assert_stops_never_pull(res, prefix="strut"):
    for stop in ("stops", "piston_stops"):
        x, f = res[f"{prefix}.{stop}.x"], res[f"{prefix}.{stop}.f"]
        x_min = res.info["params"][f"{prefix}.{stop}.x_min"]
        x_max = res.info["params"][f"{prefix}.{stop}.x_max"]
        assert np.all(f[x < x_min] >= -ROOT_TOLERANCE), (stop, np.min(f[x < x_min]))
        assert np.all(f[x > x_max] <= ROOT_TOLERANCE), (stop, np.max(f[x > x_max]))
        # out of both stops the force is zero (to the root tolerance at the event rows)
        free = (x > x_min) & (x < x_max)
        assert np.all(np.abs(f[free]) <= ROOT_TOLERANCE), stop


@pytest.fixture(scope="module")
def strut():
    return load_strut("naval_two_stage", eos="ideal")


def test_stops_never_pull_in_any_rig_and_one_strut_serves_them_all(strut):
    """Every output and event row of the drop (twice: the same strut object), the dynamic and a
    short quasi-static test: x < x_min ⇒ f ≥ 0, x > x_max ⇒ f ≤ 0.  Before, the damping pulled
    −123 kN at touchdown."""
    first = drop_test(strut)
    again = drop_test(strut)  # used to fail: "component 'strut' already belongs to 'drop'"
    assert again.info["max_stroke"] == pytest.approx(first.info["max_stroke"], rel=1e-9)
    dynamic = dynamic_test(strut)
    quasi = quasi_static_test(strut, duration=60.0, output=200)
    for res in (first, dynamic, quasi):
        assert len(res.events) > 0
        _assert_stops_never_pull(res)


def test_recoil_keeps_the_top_out_below_the_applied_force():
    """250 kN applied, then released: the gas extends the strut back onto its extension stop.
    The recoil path of a flapper design (orifice.recoil_area, which the shipped files no longer use:
    their recoil chamber, tests/models/test_recoil.py) throttles the return; the stop's force stays below
    the peak applied force (it was 533–573 kN with the bilateral, undamped-return stop)."""
    res = dynamic_test(load_strut("naval_two_stage", eos="ideal", overrides={"orifice.recoil_area": 5.0e-5}))
    released = res.t > 0.36
    assert np.max(res["force"]) == pytest.approx(250e3)
    assert np.max(res["strut.stops.f"]) < 250e3
    # the return flow passes the recoil area only: the open area on extension is the recoil area
    back = released & (res["strut.orifice.dp"] < -2e6)  # the check valve is closed (valve_dp = 0.1 MPa)
    assert back.any()
    assert np.allclose(res["strut.orifice.A_flow"][back], 5.0e-5, rtol=1e-2)


def test_tyre_is_one_sided_lifts_off_and_closes_the_energy_balance(strut):
    tyre = {"stiffness": 2e6, "damping": 2e3, "unsprung_mass": 100.0}
    res = drop_test(strut, tyre=tyre)
    f, x = res["tyre.f"], res["tyre.x"]
    assert np.all(f >= -ROOT_TOLERANCE)
    assert np.all(np.abs(f[x > 0]) <= ROOT_TOLERANCE)  # no deflection, no force
    # the axle lifts off on the rebound (x > 0: above the touch position) ...
    lifted = np.flatnonzero(x > 1e-4)
    assert lifted.size and res.t[lifted[0]] > res.info["t_max_stroke"]
    # ... and its free flight is a parabola under gravity and the strut force
    names = [e.name for e in res.events if e.origin == "tyre"]
    assert "tyre: contact force falls to 0" in names or "tyre: penetration falls to 0" in names
    # kinetic + potential energy in = strut work + tyre work (trapezoids on the 1 ms grid)
    assert res.info["energy_balance_error"] < 5e-3
    assert res.info["tyre_work"] > 0  # the tyre absorbs energy (was −36.5 kJ: a sign error)
    with pytest.raises(ParameterError, match="unknown tyre key"):
        drop_test(strut, tyre={"stifness": 1e6})


def test_bottoming_is_reported_and_warned(strut):
    with warnings.catch_warnings():
        warnings.simplefilter("error", BottomingWarning)
        assert drop_test(strut).info["bottomed"] is False
    with pytest.warns(BottomingWarning, match="bottomed"):
        res = drop_test(strut, mass=12000.0, sink_speed=8.0)
    assert res.info["bottomed"] is True
    assert res.info["max_stroke"] >= res.info["stroke_limit"] == 0.45


def test_damped_stop_lets_go_before_the_surfaces_separate():
    """A heavily damped stop (Db·v ≫ Kb·pen on the rebound) clips its force at zero and
    releases while still penetrated (the law would pull); the force is never negative."""
    sys_ = bs.System("bounce")
    body = sys_.add(Mass("body", m=1.0, s_start=1e-3, v_start=-1.0))  # 1 ms before contact
    stop = sys_.add(EndStop("stop", x_min=0.0, x_max=1.0, Kb=1e4, Db=500.0, Pd=1e-4))
    ground = sys_.add(Fixed("ground"))
    sys_.connect(ground.flange, stop.flange_a)
    sys_.connect(stop.flange_b, body.flange)
    res = sys_.compile().simulate(0.1, rtol=1e-10, atol=1e-12, output=2001)
    let_go = [e for e in res.events if e.name == "lower stop: contact force falls to 0"]
    assert let_go
    i = np.flatnonzero(res.t == let_go[0].time)[0]
    assert res["body.s"][i] < -1e-6  # still inside the stop when it lets go
    assert np.all(res["stop.f"] >= -ROOT_TOLERANCE)
    # inside and pressed the force is eq. 42
    pressed = res["stop.lower_pressed"] == 1.0
    pen, v = -res["body.s"][pressed], res["body.v"][pressed]
    assert np.allclose(res["stop.f"][pressed], 1e4 * pen - 500.0 * (1 - np.exp(-pen / 1e-4)) * v, atol=1e-9)
    with pytest.raises(ParameterError, match="x_min"):
        EndStop("bad", x_min=1.0, x_max=0.0)
