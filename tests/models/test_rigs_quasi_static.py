"""The naval strut's quasi-static rig with all its friction, against an isothermal hand
calculation.

Regression: every EOS failed with "corrector convergence failures at the minimum step" in the
floating piston's stick–slip (t ≈ 3500–5200 s of the 6000 s ramp).  The seal's re-stick
v := 0 was a no-op because index reduction kept the piston mass's velocity as the state, so
the stuck piston crept at the root finder's residual (−4.6e-8 m/s), and at the next break-away
that negative velocity met the Stribeck law's negative slope against the slip direction and
ran away until e^(−3v/V_S) overflowed.  Each stick–slip cycle is two events, about 900 of
them here, so the shortened 600 s ramp meets the same regime as the default one.
"""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import load_strut, quasi_static_test
from bondsim.models.rigs import loading_curve
from strut_hand_calc import isothermal_force, ramp_speed

G = 1e3  # W/K on every gas and oil volume: thermal time constants of 0.1 s, so isothermal
ISOTHERMAL = {"primary.heat_conductance": G, "secondary.heat_conductance": G, "thermal.oil_conductance": G}
DURATION = 600.0


@pytest.mark.parametrize("eos", ["ideal", "pr"])
def test_naval_quasi_static_with_friction_completes_and_matches_isothermal_equilibrium(eos):
    strut = load_strut("naval_two_stage", eos=eos, overrides=ISOTHERMAL)
    p = strut.params
    res = quasi_static_test(strut, stroke=0.42, duration=DURATION)
    assert res.t[-1] == DURATION
    slips = [e for e in res.events if e.origin.endswith("piston_friction") and e.name == "break away (+)"]
    assert len(slips) > 300  # the regime that failed: the floating piston's stick–slip
    x, F = loading_curve(res["stroke"], res["force"])
    fp = p["friction"]["floating_piston"]
    held = (2 * fp["coulomb"] - fp["stiction"], fp["stiction"])
    # floating, the piston's seal holds between 2·F_C − F_S (after a slip's overshoot) and F_S
    # (at break-away): the force is bracketed by the two equilibria
    for x_check in (0.36, 0.40):
        speed = ramp_speed(x_check, 0.42, DURATION)
        lo, hi = (isothermal_force(p, eos, x_check, f, speed) for f in held)
        measured = np.interp(x_check, x, F)
        assert lo * (1 - 1.5e-3) <= measured <= hi * (1 + 1.5e-3), (x_check, lo, measured, hi)
    # before the floating piston lifts off (seated, no piston friction): within 0.15 %
    x_check = 0.2
    expected = isothermal_force(p, eos, x_check, 0.0, ramp_speed(x_check, 0.42, DURATION))
    assert np.interp(x_check, x, F) == pytest.approx(expected, rel=1.5e-3)
