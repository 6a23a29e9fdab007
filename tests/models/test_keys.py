"""Study keys reach the compiled model: a value passed through ``simulate(params=...,
initial=...)`` of a model compiled once gives the same drop test as a strut built
with ``load_strut(overrides=...)`` and compiled afresh (to 1e-12 relative), for every
numeric key of the parameter file whose route is "parameter"; a key routed
"structural" really changes the flattened equations.

Runtime: every key is probed (two flattenings each, ideal gas), plus three short drops.
"""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import drop_test, load_parameters, load_strut
from bondsim.models.keys import (
    PARAMETER,
    STRUCTURAL,
    build_system,
    check_key,
    model_values,
    nudged,
    route,
)
from bondsim.models.params import SCHEMA

from bondsim.errors import ParameterError
from bondsim.flatten import flatten
from bondsim.sweep import BoundModel

STRUT, EOS = "naval_two_stage", "ideal"
DROP = {"duration": 0.15, "output": 150}
CHANNELS = ("stroke", "force", "p_primary", "p_secondary", "T_primary", "T_secondary")


def _in_file(key):
    node = load_parameters(STRUT)
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


# the numeric keys this parameter file has (the schema also lists other strut kinds' keys, e.g. support.*)
NUMERIC = [k for k, (_, rule, _) in SCHEMA.items() if rule != "str" and _in_file(k)]


def file_value(key):
    node = load_parameters(STRUT)
    for part in key.split("."):
        node = node[part]
    return float(node)


@pytest.fixture(scope="module")
def routes():
    return {key: route(STRUT, "drop", EOS, key) for key in NUMERIC}


def changed(key):
    """A valid new value, well away from the file's (the friction pairs keep coulomb <= stiction)."""
    value = file_value(key)
    if value == 0.0:
        return 50.0  # a viscous coefficient [N s/m]
    if SCHEMA[key][1] == "0..1":
        return 0.9 * value
    return (1.04 if "coulomb" in key else 1.07) * value


def compare(res, ref):
    for name in CHANNELS:
        np.testing.assert_allclose(res[name], ref[name], rtol=1e-12, atol=0.0, err_msg=name)
    for name in ("max_stroke", "max_force", "efficiency", "strut_work"):
        assert res.info[name] == pytest.approx(ref.info[name], rel=1e-12, abs=0.0), name


def test_every_numeric_key_has_a_route_and_parameter_keys_exist(routes):
    assert set(routes) == set(NUMERIC)
    assert set(routes.values()) <= {PARAMETER, STRUCTURAL}
    # the precharge and the orifice reach the model as parameter values (no recompile)
    assert routes["primary.pressure"] == PARAMETER
    assert routes["orifice.area_compressed"] == PARAMETER


@pytest.mark.parametrize("half", [0, 1], ids=["first-half", "second-half"])
def test_parameter_keys_through_params_equal_a_fresh_build(routes, half):
    """All parameter-routed keys changed at once (two groups): the base structure's compiled model,
    fed the values read off the changed system, reproduces the freshly compiled changed strut."""
    keys = [k for k in NUMERIC if routes[k] == PARAMETER][half::2]
    overrides = {k: changed(k) for k in keys}
    base_system = build_system(STRUT, "drop", EOS, {}, DROP)
    base_model = base_system.compile()
    fresh = drop_test(load_strut(STRUT, eos=EOS, overrides=overrides), **DROP)
    new = model_values(build_system(STRUT, "drop", EOS, overrides, DROP))
    assert new.structure == model_values(base_system).structure
    reused = drop_test(
        load_strut(STRUT, eos=EOS, overrides=overrides),
        **DROP,
        compiler=lambda system: BoundModel(base_model, new.parameters, new.starts),
    )
    assert reused.model.model is base_model  # not recompiled
    compare(reused, fresh)
    plain = drop_test(load_strut(STRUT, eos=EOS), **DROP)
    assert abs(fresh.info["max_force"] / plain.info["max_force"] - 1) > 1e-4  # the changes matter


def test_structural_keys_change_the_flattened_equations(routes):
    structural = [k for k in NUMERIC if routes[k] == STRUCTURAL]
    base = flatten(build_system(STRUT, "drop", EOS, {}, DROP))
    base_text = sorted(str(e) for e in base.equations)
    for key in structural:
        probe = flatten(build_system(STRUT, "drop", EOS, {key: nudged(key, file_value(key))}, DROP))
        assert sorted(str(e) for e in probe.equations) != base_text, key


def test_a_rig_argument_is_a_parameter_route_and_solver_options_too():
    assert route(STRUT, "drop", EOS, "rig.sink_speed") == PARAMETER
    assert route(STRUT, "drop", EOS, "rig.mass") == PARAMETER
    assert route(STRUT, "drop", EOS, "eos") == STRUCTURAL


@pytest.mark.parametrize(
    "key,message",
    [
        ("geometry.strok", "unknown key 'geometry.strok'"),
        ("rig.sink_sped", "the drop rig has no argument 'sink_sped'"),
        ("name", "name is text"),
    ],
)
def test_bad_keys_are_refused_by_name(key, message):
    with pytest.raises(ParameterError, match=message):
        check_key(key, "drop")
