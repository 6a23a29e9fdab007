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
