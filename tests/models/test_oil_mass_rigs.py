"""The strut's oil tracked by mass in every volume (hydraulic.OIL_STATE = LIQUID_STATE = "mass": OilChamber.m,
GasChamber.m_liquid): where the walls move by their dynamics its sum is conserved by construction, at the rigs'
own tolerance, pure or with free air (the (p, T) states keep it only to the tolerance: measured 6e-7 in the
seed drop, 2.5e-5 with air, 1.9e-4 in the naval quasi-static run)."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.components import hydraulic
from bondsim.models import drop_test, load_strut, quasi_static_test

OIL_MASSES = ("lower.m", "primary.m_liquid", "support_oil.m", "recoil.m")  # those the strut has


@pytest.fixture(autouse=True)
def oil_by_mass(monkeypatch):
    """Every oil volume built in these tests is tracked by its mass (hydraulic.OIL_STATE, LIQUID_STATE)."""
    monkeypatch.setattr(hydraulic, "OIL_STATE", "mass")
    monkeypatch.setattr(hydraulic, "LIQUID_STATE", "mass")


def oil_mass_drift(res) -> float:
    """The largest relative change of the oil mass summed over the strut's oil volumes."""
    total = sum(res[f"strut.{name}"] for name in OIL_MASSES if f"strut.{name}" in res)
    return float(np.max(np.abs(total / total[0] - 1)))


@pytest.mark.parametrize("air", [0.0, 1e-3], ids=["pure", "air"])
def test_seed_drop_conserves_the_oil_mass_and_closes_its_energy_balance(air):
    res = drop_test(load_strut("seed_two_stage", overrides={"oil.air_fraction": air}))  # rtol 1e-6
    assert oil_mass_drift(res) <= 1e-9
    moved = res["strut.support_oil.m"] - res["strut.support_oil.m"][0]
    assert np.max(moved) > 0.5  # kg into the support's volume: the flows are real
    assert res.info["energy_balance_error"] <= 1e-4
    assert res.energy().attrs["relative_closure"] <= 1e-4


def test_naval_fast_ramp_with_air_runs_to_its_end_after_a_dynamic_run():
    """The 60 s quasi-static ramp with 0.1 % free air (once stopped by CVODE at t = 31 s), on a strut object
    that served a dynamic run before.  In the dynamic run the walls' positions are states, so each volume's
    mass V_ref·q + ρ_ref·V(s) is an affine function of the states and the total is conserved like the drop's.
    The quasi-static rig drives the stroke by a Velocity source whose position is a state, so the same holds
    there (with a Position source, s(t) algebraic, each excess q integrated −ρ_ref·dV/dt as a source: the
    total drifted 4.7e-5 at rtol 1e-6, 1.1e-6 at rtol 1e-8; the (p, T) states drift 5.9e-5 here).  The
    stroke is integrated too: it reaches 0.44 m to the solver's tolerance."""
    from bondsim.models import dynamic_test

    strut = load_strut("naval_two_stage", overrides={"oil.air_fraction": 1e-3})
    assert oil_mass_drift(dynamic_test(strut)) <= 1e-9
    res = quasi_static_test(strut, duration=60.0)
    assert res.t[-1] == pytest.approx(60.0)
    assert res["stroke"][-1] == pytest.approx(0.44, rel=1e-6)
    assert oil_mass_drift(res) <= 1e-9
    assert np.max(res["force"]) > 3e5  # N: the fast ramp compresses the hot gas hard


@pytest.mark.parametrize("name", ["seed_two_stage", "naval_two_stage"])
def test_default_quasi_static_ramp_conserves_the_oil_mass(name):
    """The default 6000 s ramp to 0.44 m (rtol 1e-6): the oil mass is kept to round-off (with the stroke
    prescribed as a Position it drifted 6.2e-7 on the seed strut and 1.6e-5 on the naval strut)."""
    res = quasi_static_test(load_strut(name, eos="pr"))
    assert res["stroke"][-1] == pytest.approx(0.44, rel=1e-6)
    assert oil_mass_drift(res) <= 1e-9
    assert np.max(res["force"]) > 2e5  # N: the oil was pushed through the orifice into the compressed gas


def test_naval_drop_with_stiff_oil_by_mass_holds_its_peak_force_at_the_default_tolerance():
    """Stiff oil (β_T = 1e12 Pa) by mass, the default tolerance against the same drop at rtol 1e-9: with the
    mass excess referred to the present volume the peak force holds to 1e-4 (measured 2e-5; with the excess
    over a constant reference the walls' weights rtol·|s| were pressure errors of β_T·rtol·|s|·A/V: 518.1 kN
    against 512.9 kN, 1 % off, and 691 kN in the full 0.6 s drop)."""
    stiff = {"oil.bulk_modulus": 1e12, "oil.expansion": 1e-9}
    strut = load_strut("naval_two_stage", eos="pr", overrides=stiff)
    res = drop_test(strut, duration=0.2)
    reference = drop_test(strut, duration=0.2, rtol=1e-9, atol=1e-12)
    assert res.info["max_force"] == pytest.approx(reference.info["max_force"], rel=1e-4)
    assert res.info["max_stroke"] == pytest.approx(reference.info["max_stroke"], rel=1e-4)
    assert oil_mass_drift(res) <= 1e-9
