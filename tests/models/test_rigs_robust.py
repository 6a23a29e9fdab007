"""Every rig with stiff oil (bulk modulus 1e12 Pa) and every rig with all friction set to zero,
each checked against an independent number: the isothermal equilibrium force (quasi-static),
the applied force's impulse (dynamic) and the energy balance (drop).  Shortened runs, and the full default
quasi-static ramp with all friction zero."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test
from bondsim.models.rigs import loading_curve
from strut_hand_calc import isothermal_force, ramp_speed

from bondsim import ParameterError

#: stiff oil needs a matching expansion: c_v = c_p − T·α²·β_T/ρ > 0 (see require_stable_oil)
STIFF = {"oil.bulk_modulus": 1e12, "oil.expansion": 1e-9}
PARTS, KINDS = ("seals", "floating_piston"), ("stiction", "coulomb", "viscous")
FRICTIONLESS = {f"friction.{part}.{kind}": 0.0 for part in PARTS for kind in KINDS}
CONDUCTANCES = ("primary.heat_conductance", "secondary.heat_conductance", "thermal.oil_conductance")
ISOTHERMAL = dict.fromkeys(CONDUCTANCES, 1e3)  # W/K: thermal time constants of 0.1 s
CASES = {"stiff oil": STIFF, "frictionless": FRICTIONLESS}


def test_stiff_oil_with_the_shipped_expansion_is_refused_by_name():
    """β_T = 1e12 Pa with α_P = 7e-4 1/K has c_v = −1.7e5 J/(kg K): no formulation is well posed."""
    with pytest.raises(ParameterError, match=r"c_v = .* <= 0.*expansion below 7.4\de-05"):
        load_strut("naval_two_stage", eos="ideal", overrides={"oil.bulk_modulus": 1e12})


@pytest.mark.parametrize("case", CASES)
def test_quasi_static(case):
    """300 s ramp to 0.30 m (the floating piston stays seated), isothermal walls: the force at
    0.25 m is the isothermal equilibrium's."""
    strut = load_strut("naval_two_stage", eos="pr", overrides={**CASES[case], **ISOTHERMAL})
    res = quasi_static_test(strut, stroke=0.30, duration=300.0, output=200)
    x, F = loading_curve(res["stroke"], res["force"])
    expected = isothermal_force(strut.params, "pr", 0.25, 0.0, ramp_speed(0.25, 0.30, 300.0))
    assert np.interp(0.25, x, F) == pytest.approx(expected, rel=1.5e-3)


#: each strut's friction parts (the seed's orifice support seal F_mu3 is its "support")
FRICTION_PARTS = {"naval_two_stage": ("seals", "floating_piston"), "seed_two_stage": ("seals", "support")}


def frictionless(name: str) -> dict:
    return {f"friction.{part}.{kind}": 0.0 for part in FRICTION_PARTS[name] for kind in KINDS}


@pytest.mark.parametrize("name", FRICTION_PARTS)
def test_quasi_static_full_ramp_frictionless(name):
    """The default 6000 s ramp to 0.44 m with all friction zero (once CVODE max_num_steps at t = 4300-5600 s:
    the frictionless floating piston's 280 Hz mode held BDF3-5's steps by stability, see quasi_static_test).
    The stroke follows the closed-form ramp to 1e-6 of 0.44 m (measured 3e-8 m); on the naval strut
    (isothermal walls) the force from 0.25 m to 0.44 m, the floating piston seated and then floating, is
    the isothermal equilibrium's (measured within 1.1e-4)."""
    overrides = {**frictionless(name), **(ISOTHERMAL if name == "naval_two_stage" else {})}
    strut = load_strut(name, eos="pr", overrides=overrides)
    res = quasi_static_test(strut)
    assert res.t[-1] == pytest.approx(6000.0)
    tau = np.minimum(res.t / 6000.0, 1.0)
    np.testing.assert_allclose(res["stroke"], 0.44 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), rtol=0, atol=4.4e-7)
    energy = res.energy()
    assert energy.loc["drive", "supplied"] > 1e4  # J: the ramp did its work ...
    assert energy.attrs["relative_closure"] <= 1e-4  # ... and it is all stored or dissipated
    if name == "naval_two_stage":
        x, F = loading_curve(res["stroke"], res["force"])
        assert res["strut.floating_piston.s"][-1] > 0.05  # m: the piston floats
        for x_check in (0.25, 0.30, 0.35, 0.40, 0.44):
            expected = isothermal_force(strut.params, "pr", x_check, 0.0, ramp_speed(x_check, 0.44, 6000.0))
            assert np.interp(x_check, x, F) == pytest.approx(expected, rel=1.5e-3), x_check


@pytest.mark.parametrize("case", CASES)
def test_dynamic(case):
    """0.1 s of the default force history: the rod's momentum is the impulse of the applied
    force minus the strut's reaction, integrated independently on the output grid."""
    strut = load_strut("naval_two_stage", eos="pr", overrides=CASES[case])
    res = dynamic_test(strut, duration=0.1, output=2000)
    assert res.t[-1] == pytest.approx(0.1)
    net = res["actuator.F"] - res["strut.flange_b.f"]  # forces on the 50 kg rod (the strut port takes +f)
    impulse = np.trapezoid(net, res.t)
    assert 50.0 * (res["rod.v"][-1] - res["rod.v"][0]) == pytest.approx(impulse, rel=2e-3, abs=1.0)
    assert np.max(res["stroke"]) > 0.01


@pytest.mark.parametrize("case", CASES)
def test_drop(case):
    strut = load_strut("naval_two_stage", eos="pr", overrides=CASES[case])
    res = drop_test(strut, duration=0.2)
    assert 0.3 < res.info["max_stroke"] < 0.45
    assert res.info["energy_balance_error"] < 5e-3
