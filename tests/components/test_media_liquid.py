"""HydraulicOil: the density law must reproduce its own definitions (seed paper eq. 4, 5)."""

import numpy as np
import pytest
import sympy as sp
from bondsim.components.media import HydraulicOil

from bondsim.errors import MediumRangeError, ParameterError

STATES = [(101325.0, 293.15), (5e6, 320.0), (40e6, 350.0), (150e6, 280.0)]


@pytest.fixture(params=[0.0, 8.0], ids=["constant-beta", "beta-slope-8"])
def oil(request):
    return HydraulicOil(bulk_modulus_slope=request.param)


@pytest.mark.parametrize("p, T", STATES)
def test_bulk_modulus_and_expansion_from_finite_differences(oil, p, T):
    hp, hT = 1e4, 1e-2
    rho = oil.density(p, T)
    drho_dp = (oil.density(p + hp, T) - oil.density(p - hp, T)) / (2 * hp)
    drho_dT = (oil.density(p, T + hT) - oil.density(p, T - hT)) / (2 * hT)
    expected_beta = 1.5e9 + oil.bulk_modulus_slope * (p - 101325.0)
    assert rho / drho_dp == pytest.approx(expected_beta, rel=1e-7)  # eq. 4
    assert -drho_dT / rho == pytest.approx(7e-4, rel=1e-7)  # eq. 5
    assert oil.bulk_modulus(p, T) == pytest.approx(expected_beta, rel=1e-14)
    assert oil.expansion(p, T) == 7e-4
    assert oil.cp(p, T) == 1900.0


def test_reference_state_and_limits(oil):
    assert oil.density(101325.0, 293.15) == pytest.approx(850.0, rel=1e-13)
    # a small slope tends to the constant-modulus law
    assert HydraulicOil(bulk_modulus_slope=1e-9).density(50e6, 300.0) == pytest.approx(
        HydraulicOil().density(50e6, 300.0), rel=1e-9
    )
    # 1 % compression at about 15 MPa for beta = 1.5 GPa
    assert HydraulicOil().density(101325.0 + 15e6, 293.15) / 850.0 == pytest.approx(np.exp(0.01), rel=1e-14)


def test_vectorised(oil):
    p = np.linspace(1e5, 1e8, 7)[:, None]
    T = np.array([280.0, 300.0, 360.0])[None, :]
    assert oil.density(p, T).shape == (7, 3)
    assert oil.expansion(p, T).shape == (7, 3)


def test_symbolic_is_consistent_with_definitions(oil):
    p, T = sp.symbols("p T", positive=True)
    expr = oil.symbolic(p, T)
    assert set(expr) == {"rho", "beta", "alpha", "cp"}
    beta_from_rho = expr["rho"] / sp.diff(expr["rho"], p)
    alpha_from_rho = -sp.diff(expr["rho"], T) / expr["rho"]
    point = {p: 3e7, T: 310.0}
    assert float(beta_from_rho.subs(point)) == pytest.approx(float(expr["beta"].subs(point)), rel=1e-12)
    assert float(alpha_from_rho.subs(point)) == pytest.approx(float(expr["alpha"]), rel=1e-12)


@pytest.mark.parametrize("name", ["rho0", "T0", "p0", "bulk_modulus", "expansion", "cp"])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "x"])
def test_bad_parameters(name, bad):
    with pytest.raises(ParameterError, match=name):
        HydraulicOil(**{name: bad})


def test_bad_slope_and_states():
    with pytest.raises(ParameterError, match="bulk_modulus_slope"):
        HydraulicOil(bulk_modulus_slope=-1.0)
    with pytest.raises(ParameterError, match="bulk_modulus_slope"):
        HydraulicOil(bulk_modulus_slope=float("nan"))
    with pytest.raises(MediumRangeError, match="bulk modulus"):
        HydraulicOil(bulk_modulus_slope=8.0).density(-1e9, 300.0)
    with pytest.raises(MediumRangeError, match="temperature"):
        HydraulicOil().density(1e6, 0.0)
    with pytest.raises(MediumRangeError, match="pressure"):
        HydraulicOil().density(np.nan, 300.0)


# -- entrained free air: v = (1 - x)/rho_oil + x r_air T/p -------------------------------

R_AIR = 8.314462618 / 0.0289586  # J/(kg K), ideal-gas air


def _air_mass_fraction(a, p0=101325.0, T0=293.15, rho0=850.0):
    rho_air0 = p0 / (R_AIR * T0)
    return a * rho_air0 / (a * rho_air0 + (1 - a) * rho0)


@pytest.mark.parametrize("p", [2e3, 5e6])
def test_air_mixture_density_against_hand_calculation(p):
    a, T = 0.01, 310.0
    x = _air_mass_fraction(a)
    rho_oil = 850.0 * np.exp((p - 101325.0) / 1.5e9 - 7e-4 * (T - 293.15))
    v = (1 - x) / rho_oil + x * R_AIR * T / p
    assert HydraulicOil(air_fraction=a).density(p, T) == pytest.approx(1 / v, rel=1e-13)
    # at the reference state the mixture is the two volumes side by side
    rho_ref = (1 - a) * 850.0 + a * 101325.0 / (R_AIR * 293.15)
    assert HydraulicOil(air_fraction=a).density(101325.0, 293.15) == pytest.approx(rho_ref, rel=1e-13)


def test_air_mixture_bulk_modulus_and_expansion_closed_form():
    """beta = v / ((1-x)/(rho_oil beta_oil) + x r T/p^2), alpha = ((1-x) alpha_oil/rho_oil + x r/p)/v:
    at low pressure the air dominates (beta -> p, the isothermal gas)."""
    a, T = 1e-3, 300.0
    oil = HydraulicOil(air_fraction=a)
    x = _air_mass_fraction(a)
    for p in (1e3, 1e5, 2e7):
        rho_oil = 850.0 * np.exp((p - 101325.0) / 1.5e9 - 7e-4 * (T - 293.15))
        v = (1 - x) / rho_oil + x * R_AIR * T / p
        beta = v / ((1 - x) / (rho_oil * 1.5e9) + x * R_AIR * T / p**2)
        alpha = ((1 - x) * 7e-4 / rho_oil + x * R_AIR / p) / v
        assert oil.bulk_modulus(p, T) == pytest.approx(beta, rel=1e-12)
        assert oil.expansion(p, T) == pytest.approx(alpha, rel=1e-12)
    # at 1 kPa the air fills phi of the volume and the mixture is as stiff as the air alone, p/phi
    p = 1e3
    phi = x * R_AIR * T / p * oil.density(p, T)
    assert 0.05 < phi < 0.2 and oil.bulk_modulus(p, T) == pytest.approx(p / phi, rel=1e-5)
    # the cp is the mass-weighted mean with the ideal-gas air's 7/2 r
    assert oil.cp(1e6, T) == pytest.approx((1 - x) * 1900.0 + x * 3.5 * R_AIR, rel=1e-14)


def test_air_fraction_zero_is_the_pure_oil_law_exactly():
    p, T = sp.symbols("p T", positive=True)
    hand = 850.0 * sp.exp((p - 101325.0) / 1.5e9 - 7e-4 * (T - 293.15))
    for oil in (HydraulicOil(), HydraulicOil(air_fraction=0.0)):
        expr = oil.symbolic(p, T)
        assert sp.srepr(expr["rho"]) == sp.srepr(hand)
        assert expr["beta"] == sp.Float(1.5e9) and expr["alpha"] == sp.Float(7e-4) and expr["cp"] == 1900.0
    assert HydraulicOil(air_fraction=0.0).density(-5e6, 300.0) == HydraulicOil().density(-5e6, 300.0)


def test_air_mixture_symbolic_matches_its_own_derivatives():
    p, T = sp.symbols("p T", positive=True)
    expr = HydraulicOil(air_fraction=0.02, bulk_modulus_slope=8.0).symbolic(p, T)
    point = {p: 3e5, T: 310.0}
    beta_from_rho = expr["rho"] / sp.diff(expr["rho"], p)
    alpha_from_rho = -sp.diff(expr["rho"], T) / expr["rho"]
    assert float(beta_from_rho.subs(point)) == pytest.approx(float(expr["beta"].subs(point)), rel=1e-12)
    assert float(alpha_from_rho.subs(point)) == pytest.approx(float(expr["alpha"].subs(point)), rel=1e-12)


def test_air_mixture_range_and_bad_air_fraction():
    with pytest.raises(MediumRangeError, match="air_fraction"):
        HydraulicOil(air_fraction=1e-3).density(0.0, 300.0)
    for bad in (-1e-3, 1.0, float("nan"), "x", True):
        with pytest.raises(ParameterError, match="air_fraction"):
            HydraulicOil(air_fraction=bad)
    with pytest.raises(ParameterError, match="vapour_pressure"):
        HydraulicOil(vapour_pressure=-1.0)
