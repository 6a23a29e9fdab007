"""The EOS study's quasi-static checkpoints come from the strut and avoid its engagement, where the seed strut's
force jumps (Fig. 4's vertical line): a reading there would interpolate across the jump."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import load_strut, quasi_static_test
from bondsim.models.params import load_parameters
from bondsim.models.rigs import loading_curve
from bondsim.models.study import RAMP_END, checkpoint_column, checkpoints, engagement_stroke


def test_checkpoints_by_hand():
    # seed: the piston lands on its stops at the primary stroke, 0.40 m
    assert engagement_stroke(load_parameters("seed_two_stage")) == 0.40
    assert checkpoints(load_parameters("seed_two_stage")) == (
        ("primary", 0.30),
        ("second stage", 0.42),
        ("ramp end", 0.44),
    )
    # naval: isothermal ideal primary gas (3.5 L at 2.5 MPa, 0.01 m^2) reaches the 15 MPa secondary precharge
    # at 3.5e-3*(1 - 2.5/15)/0.01 = 0.2917 m
    naval = load_parameters("naval_two_stage")
    assert engagement_stroke(naval) == pytest.approx(0.291667, rel=1e-5)
    assert checkpoints(naval) == (("primary", 0.22), ("second stage", 0.37), ("ramp end", 0.44))
    assert checkpoint_column("second stage", 0.42) == "F_qs second stage @0.42m [kN]"


def test_seed_checkpoints_are_off_the_vertical_line():
    """Within +-1 mm of each checkpoint the force changes by less than 3 %; across the engagement (0.40 m) by
    more than 20 % (the column the study had there read a point of the jump)."""
    res = quasi_static_test(load_strut("seed_two_stage", eos="pr"), stroke=RAMP_END)
    x, F = loading_curve(res["stroke"], res["force"])
    x_e = engagement_stroke(load_parameters("seed_two_stage"))
    assert np.interp(x_e + 1e-3, x, F) > 1.2 * np.interp(x_e - 1e-3, x, F)
    for _, stroke in checkpoints(load_parameters("seed_two_stage"))[:-1]:
        below, above = np.interp(stroke - 1e-3, x, F), np.interp(stroke + 1e-3, x, F)
        assert abs(above / below - 1) < 0.03, stroke
