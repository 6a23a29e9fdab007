"""The seed strut's second stage slides steadily in the quasi-static test (no friction chatter).

Steady sliding of the support seal, driven through the primary stops, is stable when the
stops' damping at their static penetration exceeds the Stribeck law's negative slope
3·(F_S − F_C)/V_S.  With the stops' full damping reached only at 1 mm, the 6000 s ramp made
83,000 stick–slip cycles of about 1 N each (166,000 events); the shipped file meets the
criterion and the run is a handful of events.
"""

from __future__ import annotations

import math

from bondsim.models import load_strut, quasi_static_test
from bondsim.models.study import DEFAULT_STRUT


def test_shipped_stops_out_damp_the_support_seals_stribeck_slope():
    p = load_strut("seed_two_stage", eos="ideal").params
    st, fr = p["end_stops"], p["friction"]["support"]
    penetration = p["secondary"]["pressure"] * p["support"]["area"] / st["stiffness"]  # at engagement
    damping = (1 - math.exp(-penetration / st["penetration"])) * st["damping"]
    assert damping > 3 * (fr["stiction"] - fr["coulomb"]) / fr["stribeck_velocity"]


def test_seed_quasi_static_second_stage_without_chatter():
    assert DEFAULT_STRUT == "seed_two_stage"  # the EOS study's default, because this run is cheap
    res = quasi_static_test(load_strut("seed_two_stage", eos="pr"))
    support = [e for e in res.events if e.origin.endswith("support_friction")]
    assert res.t[-1] == 6000.0
    assert res["support"].max() > 0.03  # the second stage is well engaged at 0.44 m
    assert len(support) <= 6  # engage, break away, stick: no stick–slip train
