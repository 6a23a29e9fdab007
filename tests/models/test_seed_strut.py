"""The seed paper's two-stage strut: the primary piston reaches its end-stops on the orifice
support, and only then does the secondary chamber engage — Fig. 4's vertical line."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import SeedTwoStageStrut, load_strut, quasi_static_test
from bondsim.models.params import load_parameters
from bondsim.models.rigs import loading_curve


@pytest.fixture(scope="module")
def curve():
    # walls conduct well, so the ramp is close to isothermal; just past the engagement
    ov = {"primary.heat_conductance": 1e3, "secondary.heat_conductance": 1e3}
    strut = load_strut("seed_two_stage", eos="pr", overrides=ov)
    assert isinstance(strut, SeedTwoStageStrut)
    return quasi_static_test(strut, stroke=0.405, duration=300.0, output=2000)


def test_force_stroke_curve_has_the_vertical_line_at_engagement(curve):
    x, F = loading_curve(curve["stroke"], curve["force"])
    stroke1 = load_parameters("seed_two_stage")["geometry"]["stroke"]
    before, after = np.interp(stroke1 - 5e-4, x, F), np.interp(stroke1 + 5e-4, x, F)
    assert after > 1.2 * before, (before, after)  # >= 20 % force rise over < 1 mm of stroke
    # the support stays on its seat until then
    assert np.all(curve["support"][curve["stroke"] < stroke1 - 1e-3] <= 0.0)


def test_engagement_force_is_secondary_preload_plus_stiction(curve):
    """The support lifts off its seat when the piston's push reaches P_HP·A_HP plus its seal's
    stiction F_S3; the measured force adds the main seals' friction F_mu2 (in parallel)."""
    p = load_parameters("seed_two_stage")
    A_HP, F_S3 = p["support"]["area"], p["friction"]["support"]["stiction"]
    moving = np.flatnonzero(curve["support"] > 1e-6)
    assert moving.size
    i = moving[0] - 1  # the last sample on the seat
    p_HP = curve["p_secondary"][i]
    assert p_HP == pytest.approx(p["secondary"]["pressure"], rel=0.01)
    expected = p_HP * A_HP + F_S3 + curve["strut.seals.f"][i]
    assert curve["force"][i] == pytest.approx(expected, rel=5e-3)
