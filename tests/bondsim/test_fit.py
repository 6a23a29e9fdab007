"""bondsim.fit on synthetic measurements from the model itself (known parameters):
noise-free data give the truth back within 1 %, seeded noise within 2 standard errors.

Runtime: two fits of a short drop test (0.15 s simulated, ideal gas), about 20 model
evaluations each on one compiled model.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from bondsim.models import drop_test, load_strut

from bondsim.errors import ParameterError
from bondsim.fit import fit

TRUTH = {"orifice.discharge_coefficient": 0.8, "primary.pressure": 2.5e6}  # the shipped file's values
FREE = {"orifice.discharge_coefficient": (0.5, 0.95), "primary.pressure": (1.5e6, 3.5e6)}
FIXED = {"eos": "ideal", "rig.duration": 0.15, "rig.output": 151}


@pytest.fixture(scope="module")
def measured():
    res = drop_test(load_strut("naval_two_stage", eos="ideal", overrides=TRUTH), duration=0.15, output=151)
    every = slice(0, None, 3)
    return pd.DataFrame({"t": res.t[every], "stroke": res["stroke"][every], "force": res["force"][every]})


def test_noise_free_data_give_the_truth_back_within_one_percent(measured, tmp_path):
    result = fit("naval_two_stage", "drop", measured, FREE, fixed=FIXED)
    for key, truth in TRUTH.items():
        assert result.values[key] == pytest.approx(truth, rel=0.01), key
    assert result.rms < 1e-3  # normalised residuals (two channels)
    assert result.rms_by_channel["force"] < 1e-3 * measured["force"].max()
    result.plot(tmp_path / "fit.png")
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_seeded_noise_gives_the_truth_back_within_two_standard_errors(measured, tmp_path):
    rng = np.random.default_rng(1)
    noisy = measured.copy()
    noisy["force"] += rng.normal(0.0, 0.01 * measured["force"].max(), len(noisy))
    noisy["stroke"] += rng.normal(0.0, 1e-3, len(noisy))
    csv = tmp_path / "measured.csv"
    noisy.rename(columns={"t": "t [s]", "stroke": "stroke [m]", "force": "force [N]"}).to_csv(csv, index=False)
    result = fit("naval_two_stage", "drop", csv, FREE, fixed=FIXED)
    for key, truth in TRUTH.items():
        assert 0 < result.stderr[key] < 0.05 * truth, key
        assert abs(result.values[key] - truth) < 2 * result.stderr[key], key
    # the residuals are the noise: their RMS is close to the noise level
    assert result.rms_by_channel["force"] == pytest.approx(0.01 * measured["force"].max(), rel=0.3)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"free": {}}, "at least one free key"),
        ({"free": {"primary.pressure": (3e6, 2e6)}}, "lo < hi"),
        ({"free": {"primary.pressur": (2e6, 3e6)}}, "unknown key 'primary.pressur'"),
        ({"data": pd.DataFrame({"t": [0.0, 0.1]})}, "needs columns 't' and stroke and/or force"),
        ({"data": pd.DataFrame({"t": [0.0, 0.1], "force": [0.0, np.nan]})}, "non-finite"),
        ({"rig": "quasi_static", "data": pd.DataFrame({"t": [0.0], "force": [1.0]})}, "columns 'stroke' and force"),
    ],
)
def test_bad_fits_are_refused_by_name(measured, kwargs, message):
    args = {"strut": "naval_two_stage", "rig": "drop", "data": measured, "free": FREE, **kwargs}
    with pytest.raises(ParameterError, match=message):
        fit(**args, fixed=FIXED)


def test_a_strut_object_is_rebuilt_with_the_free_values_like_a_parameter_file():
    from bondsim.fit import build_strut

    strut = load_strut("naval_two_stage", eos="ideal")
    rebuilt = build_strut(strut, strut.primary.eos, TRUTH | {"primary.pressure": 2.2e6})
    from_file = load_strut("naval_two_stage", eos="ideal", overrides=TRUTH | {"primary.pressure": 2.2e6})
    assert rebuilt.params == from_file.params and rebuilt is not strut
    assert rebuilt.primary.variables["m"].start == from_file.primary.variables["m"].start  # (the gas mass is a state)
    assert strut.params["primary"]["pressure"] == 2.5e6  # the given strut is left as it was
    with pytest.raises(ParameterError, match="primary.pressure"):
        build_strut(strut, strut.primary.eos, {"primary.pressure": -1.0})
