"""The seed strut's eq. 1 keys (metering-pin area, orifice-support oil volume) take effect through a study's
``params=`` exactly as through a fresh build, and inconsistent values are refused naming the key."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from bondsim.models import drop_test, load_strut
from bondsim.models.keys import PARAMETER, build_system, model_values, route
from bondsim.models.params import DATA, SUPPORT_OIL, load_parameters

from bondsim.errors import ParameterError
from bondsim.sweep import BoundModel

STRUT, EOS = "seed_two_stage", "ideal"
DROP = {"duration": 0.05, "output": 50}
KEYS = ("geometry.pin_area", *SUPPORT_OIL)


def test_eq1_keys_reach_a_compiled_model_as_parameters():
    assert all(route(STRUT, "drop", EOS, key) == PARAMETER for key in KEYS)
    overrides = {
        "geometry.pin_area": 6e-4,
        "support.oil_area": 3e-3,
        "support.oil_volume": 2e-4,
        "support.hole_area": 2e-4,
    }
    base_model = build_system(STRUT, "drop", EOS, {}, DROP).compile()
    new = model_values(build_system(STRUT, "drop", EOS, overrides, DROP))
    reused = drop_test(
        load_strut(STRUT, eos=EOS, overrides=overrides),
        **DROP,
        compiler=lambda system: BoundModel(base_model, new.parameters, new.starts),
    )
    fresh = drop_test(load_strut(STRUT, eos=EOS, overrides=overrides), **DROP)
    assert reused.model.model is base_model  # not recompiled
    for name in ("force", "strut.support_oil.p", "strut.lower.p", "strut.primary.p"):
        np.testing.assert_allclose(reused[name], fresh[name], rtol=1e-12, atol=0.0, err_msg=name)
    plain = drop_test(load_strut(STRUT, eos=EOS), **DROP)
    assert abs(fresh.info["max_force"] / plain.info["max_force"] - 1) > 1e-3  # the changes matter


def test_a_pin_as_large_as_the_piston_is_refused():
    with pytest.raises(ParameterError, match="geometry.pin_area"):
        load_parameters(STRUT, {"geometry.pin_area": load_parameters(STRUT)["geometry"]["hydraulic_area"]})


def test_the_support_oil_keys_come_together(tmp_path):
    text = (DATA / f"{STRUT}.toml").read_text()
    # (only the [support] table's keys: the [recoil] table has a hole_area too)
    start = text.index("[support]")
    end = text.index("\n[", start + 1)
    head, support, tail = text[:start], text[start:end], text[end:]

    def without(*keys: str) -> str:
        return head + "\n".join(line for line in support.splitlines() if not line.startswith(keys)) + tail

    partial = without("hole_area")
    path = tmp_path / "partial.toml"
    path.write_text(partial)
    assert "hole_area" not in tomllib.loads(partial)["support"]
    with pytest.raises(ParameterError, match="support.hole_area"):
        load_parameters(path)
    # none of them: the strut has no orifice-support volume (and its force balance no A_ph term)
    none = without("hole_area", "oil_area", "oil_volume")
    path.write_text(none)
    strut = load_strut(path, eos=EOS)
    assert not strut.has_support_oil and "ring" not in strut.primary.walls
