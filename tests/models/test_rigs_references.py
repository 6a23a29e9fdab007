"""The naval strut against independent references (issue 15, item 9): the isothermal
quasi-static force with compressible oil against a hand calculation with the same EOS, and the
oil's temperature rise in the drop against the orifice's dissipated energy / (m·c_p)."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import drop_test, load_strut, quasi_static_test
from bondsim.models.rigs import loading_curve
from strut_hand_calc import isothermal_force

FRICTIONLESS = {
    f"friction.{part}.{kind}": 0.0
    for part in ("seals", "floating_piston")
    for kind in ("stiction", "coulomb", "viscous")
}
CONDUCTANCES = ("primary.heat_conductance", "secondary.heat_conductance", "thermal.oil_conductance")


@pytest.mark.parametrize("eos", ["ideal", "pr"])
def test_isothermal_quasi_static_force_with_compressible_oil(eos):
    """Friction off, 1e3 W/K on every volume (time constants of 0.1 s against a 300 s ramp), the
    shipped 1.5 GPa oil: the force at 0.30 m (floating piston seated), 0.40 and 0.44 m (floating,
    p1 = p2) is the hand calculation's within 0.5 %."""
    overrides = {**FRICTIONLESS, **dict.fromkeys(CONDUCTANCES, 1e3)}
    strut = load_strut("naval_two_stage", eos=eos, overrides=overrides)
    res = quasi_static_test(strut, duration=300.0, output=300)
    x, F = loading_curve(res["stroke"], res["force"])
    for x_check in (0.30, 0.40, 0.4399):
        expected = isothermal_force(strut.params, eos, x_check, 0.0, 0.0)
        assert np.interp(x_check, x, F) == pytest.approx(expected, rel=5e-3), x_check


def test_drop_oil_temperature_rise_is_the_orifice_dissipation():
    """No oil heat exchange (gas–oil and wall conductances 0): the oil's mean temperature rise is
    ∫ ṁ·Δp/ρ_up dt / (m·c_p) (the main orifice's and the recoil valve's), after removing the
    reversible compression heating V·α_P·T·(p − p0) of each volume (eq. 15's pressure term),
    which vanishes as p returns."""
    overrides = {"primary.gas_oil_conductance": 0.0, "thermal.oil_conductance": 0.0}
    strut = load_strut("naval_two_stage", eos="pr", overrides=overrides)
    res = drop_test(strut, output=1200)
    oil, T0, p0 = strut.params["oil"], strut.params["primary"]["temperature"], strut.params["primary"]["pressure"]
    cp, alpha = oil["specific_heat"], oil["expansion"]
    power = sum(
        res[f"strut.{o}.m_flow"] * res[f"strut.{o}.dp"] / res[f"strut.{o}.rho_up"] for o in ("orifice", "recoil_valve")
    )
    dissipated = np.concatenate([[0.0], np.cumsum(np.diff(res.t) * 0.5 * (power[1:] + power[:-1]))])
    volumes = (
        ("lower.m", "lower.T", "lower.p", "lower.rho"),
        ("primary.m_liquid", "primary.T_liquid", "primary.p", "primary.rho_liquid"),
        ("recoil.m", "recoil.T", "recoil.p", "recoil.rho"),
    )
    m_total = sum(res[f"strut.{m}"][0] for m, *_ in volumes)
    heat = sum(res[f"strut.{m}"] * cp * (res[f"strut.{T}"] - T0) for m, T, _, _ in volumes)
    reversible = sum(
        res[f"strut.{m}"] / res[f"strut.{r}"] * alpha * T0 * (res[f"strut.{p}"] - p0) for m, _, p, r in volumes
    )
    late = res.t > 0.25  # after the stroke, at the static load: the reversible part is 2-5 % of the heat
    assert dissipated[-1] > 0.9 * 0.5 * 6000.0 * 6.0**2  # most of the drop energy went through the orifice
    mean_rise = (heat - reversible)[late] / (m_total * cp)
    assert np.allclose(mean_rise, dissipated[late] / (m_total * cp), rtol=5e-3)
