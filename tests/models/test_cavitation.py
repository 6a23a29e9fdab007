"""Oil that cannot pull: with free air in the oil no oil volume's pressure reaches zero (the air
fills the space the oil leaves); pure oil's negative pressures are reported and warned (the shipped struts' recoil
chamber no longer pulls any oil: their former flapper design does, tests/models/flapper.py)."""

import warnings

import numpy as np
import pytest
from bondsim.models.params import load_parameters, load_strut
from bondsim.models.rigs import CavitationWarning, drop_test
from flapper import flapper_design

from bondsim.errors import ParameterError

#: 0.1 % free air at 1 atm (the shipped files' pure oil, 0, pulls: see their comment)
AIR = {"oil.air_fraction": 1e-3}


def _drop(strut, eos, **overrides):
    component = load_strut(strut, eos=eos, overrides=overrides)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = drop_test(component)
    res.info["oil_pressure_names"] = component.oil_pressures(component.name)
    return res, [w for w in caught if issubclass(w.category, CavitationWarning)]


@pytest.fixture(scope="module")
def seed_drops():
    """The seed strut's drop (PR) with 0.1 % free air and with the shipped pure oil."""
    return _drop("seed_two_stage", "pr", **AIR), _drop("seed_two_stage", "pr")


def _oil_pressures(res):
    return [res[name] for name in res.info["oil_pressure_names"]]


def test_seed_drop_with_free_air_keeps_every_oil_volume_above_zero(seed_drops):
    (res, _), _ = seed_drops
    # every output and event instant (event instants are in res.t, twice)
    assert np.all(res["p_lower"] > 0) and np.all(res["p_support_oil"] > 0)
    assert res.info["min_oil_pressure"] == min(float(np.min(p)) for p in _oil_pressures(res)) > 0
    assert res.info["energy_balance_error"] <= 1e-4


def test_free_air_leaves_the_compression_unchanged(seed_drops):
    """0.1 % of air at 1 atm is 4e-5 of the volume at 2.5 MPa: the drop's peak values within 0.1 %."""
    (air, _), (pure, _) = seed_drops
    for key in ("max_force", "max_stroke"):
        assert air.info[key] == pytest.approx(pure.info[key], rel=1e-3)


@pytest.fixture(scope="module")
def flapper_drop(tmp_path_factory):
    """The seed strut's drop (PR) in its former flapper design, pure oil."""
    return _drop(flapper_design("seed_two_stage", tmp_path_factory.mktemp("flapper")), "pr")


def test_pure_oil_pulls_and_is_warned(flapper_drop):
    res, caught = flapper_drop
    assert load_parameters("seed_two_stage")["oil"]["air_fraction"] == 0.0  # the shipped oil
    p_min = float(np.min(res["p_lower"]))
    assert p_min < -1e6  # a liquid that cannot cavitate pulls the piston back on the rebound
    assert res.info["min_oil_pressure"] == p_min
    assert caught and "pure oil" in str(caught[0].message) and f"{p_min:.4g}" in str(caught[0].message)


def test_naval_drop_with_free_air_keeps_the_lower_chamber_above_zero():
    res, _ = _drop("naval_two_stage", "ideal", **AIR)
    assert np.all(res["p_lower"] > 0) and res.info["min_oil_pressure"] > 0


@pytest.mark.parametrize("bad", [-1e-3, 1.0, 2.0])
def test_air_fraction_key_is_checked(bad):
    with pytest.raises(ParameterError, match="oil.air_fraction"):
        load_parameters("seed_two_stage", {"oil.air_fraction": bad})
