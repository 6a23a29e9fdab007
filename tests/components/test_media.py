"""Gas media: cubic EOS against their closed forms, thermodynamic consistency,
density inversion, errors, registry and the symbolic interface."""

import math

import numpy as np
import pytest
import sympy as sp
from bondsim.components.media import (
    AIR,
    EOS_BY_NAME,
    NITROGEN,
    Fluid,
    HelmholtzEOS,
    IdealGas,
    PengRobinson,
    R,
    RedlichKwongSoave,
    SpanNitrogen,
    VanDerWaals,
    make_eos,
)
from bondsim.components.media.base import SYMBOLIC_KEYS
from hypothesis import given, settings
from hypothesis import strategies as st

from bondsim.errors import MediumRangeError, ParameterError

CUBICS = [VanDerWaals, RedlichKwongSoave, PengRobinson]
STATES = [(150.0, 50.0), (250.0, 10.0), (293.15, 115.0), (293.15, 450.0), (400.0, 600.0), (800.0, 300.0)]


# -- independent closed forms (written from the seed paper, eq. 26-37) ---------------


def closed_form_pressure(cls, fluid, T, v):
    r, Tc, pc, w = R / fluid.molar_mass, fluid.Tc, fluid.pc, fluid.omega
    if cls is VanDerWaals:  # eq. 27-29
        a, b = 27 * r**2 * Tc**2 / (64 * pc), r * Tc / (8 * pc)
        return r * T / (v - b) - a / v**2
    if cls is RedlichKwongSoave:  # eq. 30-34
        a, b = 0.42748024 * r**2 * Tc**2 / pc, 0.08664035 * r * Tc / pc
        m = 0.48 + 1.574 * w - 0.176 * w**2
        alpha = (1 + m * (1 - np.sqrt(T / Tc))) ** 2
        return r * T / (v - b) - a * alpha / (v * (v + b))
    if cls is PengRobinson:  # eq. 36-37
        a, b = 0.45723553 * r**2 * Tc**2 / pc, 0.07779607 * r * Tc / pc
        m = 0.37464 + 1.54226 * w - 0.26992 * w**2
        alpha = (1 + m * (1 - np.sqrt(T / Tc))) ** 2
        return r * T / (v - b) - a * alpha / (v**2 + 2 * b * v - b**2)
    raise AssertionError(cls)


@pytest.fixture(scope="module", params=CUBICS, ids=lambda c: c.__name__)
def cubic(request):
    return request.param()


@pytest.fixture(scope="module", params=[IdealGas, *CUBICS], ids=lambda c: c.__name__)
def gas(request):
    return request.param()


@pytest.mark.parametrize("fluid", [NITROGEN, AIR], ids=["N2", "air"])
@pytest.mark.parametrize("cls", CUBICS, ids=lambda c: c.__name__)
def test_cubic_pressure_matches_closed_form(cls, fluid):
    eos = cls(fluid)
    T, rho = np.array(STATES).T
    expected = closed_form_pressure(cls, fluid, T, 1 / rho)
    np.testing.assert_allclose(eos.pressure(T, rho), expected, rtol=1e-10)


def test_cubic_residual_helmholtz_gives_residual_pressure(cubic):
    """-d(a_r)/dv must equal p - r T / v of the closed form."""
    T, v = sp.symbols("T v", positive=True)
    p_res = sp.lambdify((T, v), -sp.diff(cubic.residual_helmholtz(T, v), v))
    r = NITROGEN.r
    for Tn, rho in STATES:
        expected = closed_form_pressure(type(cubic), NITROGEN, Tn, 1 / rho) - r * Tn * rho
        assert p_res(Tn, 1 / rho) == pytest.approx(expected, rel=1e-10)


def _central(f, x, h):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.mark.parametrize("T, rho", STATES)
def test_thermodynamic_consistency_by_finite_differences(gas, T, rho):
    v, hv, hT = 1 / rho, 1e-5 / rho, 1e-3 * T

    def at_v(f):
        return lambda vv: f(T, 1 / vv)

    def at_T(f):
        return lambda TT: f(TT, rho)

    p = gas.pressure(T, rho)
    # energy equation (du/dv)_T = T (dp/dT)_v - p
    dudv = _central(at_v(gas.internal_energy), v, hv)
    assert dudv == pytest.approx(T * gas.dpdT_v(T, rho) - p, rel=1e-6, abs=1e-6 * p)
    # p = -(da/dv)_T, s = -(da/dT)_v, cv = (du/dT)_v
    assert -_central(at_v(gas.helmholtz_energy), v, hv) == pytest.approx(p, rel=1e-6)
    assert -_central(at_T(gas.helmholtz_energy), T, hT) == pytest.approx(gas.entropy(T, rho), rel=1e-6, abs=1e-6)
    assert _central(at_T(gas.internal_energy), T, hT) == pytest.approx(gas.cv(T, rho), rel=1e-6)
    assert _central(at_T(gas.pressure), T, hT) == pytest.approx(gas.dpdT_v(T, rho), rel=1e-6)
    assert _central(at_v(gas.pressure), v, hv) == pytest.approx(gas.dpdv_T(T, rho), rel=1e-6)

    # cp = (dh/dT)_p, along the isobar through (T, rho)
    def h_at_p(TT):
        return gas.enthalpy(TT, gas.density(p, TT))

    assert _central(h_at_p, T, hT) == pytest.approx(gas.cp(T, rho), rel=1e-6)
    assert gas.enthalpy(T, rho) == pytest.approx(gas.internal_energy(T, rho) + p / rho, rel=1e-12)


def test_speed_of_sound_is_isentropic_derivative(cubic):
    """w^2 = (dp/drho)_s, with the isentrope found independently by root finding."""
    from scipy.optimize import brentq

    T, rho = 293.15, 115.0
    s0, h = cubic.entropy(T, rho), 1e-5 * rho

    def p_on_isentrope(rr):
        T_s = brentq(lambda TT: cubic.entropy(TT, rr) - s0, 0.5 * T, 2 * T, xtol=1e-14, rtol=1e-15)
        return cubic.pressure(T_s, rr)

    dpdrho_s = _central(p_on_isentrope, rho, h)
    assert math.sqrt(dpdrho_s) == pytest.approx(cubic.speed_of_sound(T, rho), rel=1e-6)


def test_ideal_gas_laws():
    gas = IdealGas()
    T = np.array([100.0, 293.15, 1000.0])
    rho = np.array([0.5, 115.0, 2000.0])
    r = R / NITROGEN.molar_mass
    np.testing.assert_allclose(gas.pressure(T, rho) / rho, r * T, rtol=1e-15)
    np.testing.assert_allclose(gas.cp(T, rho) - gas.cv(T, rho), r, rtol=1e-13)
    np.testing.assert_allclose(gas.cv(T, rho), 2.5 * r, rtol=1e-15)
    np.testing.assert_allclose(gas.internal_energy(T, rho), 2.5 * r * (T - 298.15), rtol=1e-13)
    np.testing.assert_allclose(gas.compressibility(T, rho), 1.0, rtol=1e-15)
    np.testing.assert_allclose(gas.speed_of_sound(T, rho), np.sqrt(1.4 * r * T), rtol=1e-13)
    assert gas.entropy(298.15, 101325.0 / (r * 298.15)) == pytest.approx(0.0, abs=1e-12)
    assert IdealGas(cv0=1000.0).cv(300.0, 1.0) == 1000.0


def test_cv0_override_changes_only_the_caloric_part():
    base, hot = PengRobinson(), PengRobinson(cv0=800.0)
    assert hot.pressure(300.0, 100.0) == base.pressure(300.0, 100.0)
    assert hot.cv(300.0, 100.0) - base.cv(300.0, 100.0) == pytest.approx(800.0 - NITROGEN.cv0, rel=1e-12)


# -- density(p, T) --------------------------------------------------------------------


def test_density_inverts_pressure(gas):
    p = np.array([1e4, 1e5, 1e6, 1e7, 5e7, 1e8, 1.5e8, 3e8])[:, None]
    T = np.array([200.0, 293.15, 400.0, 800.0])[None, :]
    rho = gas.density(p, T)
    assert rho.shape == (8, 4)
    np.testing.assert_allclose(gas.pressure(T, rho), np.broadcast_to(p, rho.shape), rtol=1e-12)
    assert np.ndim(gas.density(1e7, 293.15)) == 0


@settings(max_examples=40, deadline=None)
@given(T=st.floats(130.0, 1200.0), log_p=st.floats(3.0, 8.7))
def test_density_inverts_pressure_property(T, log_p):
    eos = _PR
    p = 10.0**log_p
    assert eos.pressure(T, eos.density(p, T)) == pytest.approx(p, rel=1e-12)


_PR = PengRobinson()


def test_pr_picks_vapour_root_below_critical_temperature():
    """150 K, 1 MPa: the PR cubic in Z has the gas root near Z = 0.9."""
    eos, T, p = PengRobinson(), 150.0, 1e6
    r, Tc, pc, w = NITROGEN.r, NITROGEN.Tc, NITROGEN.pc, NITROGEN.omega
    a, b = 0.45723553 * r**2 * Tc**2 / pc, 0.07779607 * r * Tc / pc
    alpha = (1 + (0.37464 + 1.54226 * w - 0.26992 * w**2) * (1 - math.sqrt(T / Tc))) ** 2
    A, B = a * alpha * p / (r * T) ** 2, b * p / (r * T)
    roots = np.roots([1, -(1 - B), A - 3 * B**2 - 2 * B, -(A * B - B**2 - B**3)])
    Z_gas = max(z.real for z in roots if abs(z.imag) < 1e-12 and z.real > B)
    rho = eos.density(p, T)
    assert p / (rho * r * T) == pytest.approx(Z_gas, rel=1e-12)
    assert 0.85 < Z_gas < 0.95


def test_subcritical_vapour_root_at_100K():
    """Below Tc, at 0.5 MPa (under the 0.78 MPa vapour pressure) every EOS gives the vapour."""
    for eos in (VanDerWaals(), RedlichKwongSoave(), PengRobinson()):
        rho = eos.density(5e5, 100.0)
        assert 15.0 < rho < 20.0  # vapour, Z ~ 0.9 (liquid would be ~ 700 kg/m^3)


def test_out_of_range_states_raise():
    eos = PengRobinson()
    with pytest.raises(MediumRangeError, match="co-volume"):
        eos.pressure(300.0, 1.0 / eos.b)
    with pytest.raises(MediumRangeError, match="Peng-Robinson"):
        eos.pressure(300.0, 1.01 / eos.b)
    with pytest.raises(MediumRangeError, match="temperature"):
        eos.pressure(-5.0, 10.0)
    with pytest.raises(MediumRangeError, match="temperature"):
        eos.density(1e6, -5.0)
    with pytest.raises(MediumRangeError, match="pressure"):
        eos.density(-1e6, 300.0)
    with pytest.raises(MediumRangeError, match="density"):
        IdealGas().internal_energy(300.0, np.array([1.0, np.nan]))
    with pytest.raises(ValueError):  # both error classes are ValueErrors
        eos.cv(np.inf, 10.0)


# -- fluid constants ------------------------------------------------------------------


def test_fluid_constants_and_validation():
    assert NITROGEN.r == pytest.approx(296.8030, rel=1e-6)
    assert NITROGEN.cv0 == pytest.approx(2.5 * R / 0.0280134)
    assert AIR.cv0 == pytest.approx(2.5 * R / 0.0289586)
    with pytest.raises(ParameterError, match="molar_mass"):
        Fluid("x", -0.028, 126.0, 3.4e6, 0.04)
    with pytest.raises(ParameterError, match="pc"):
        Fluid("x", 0.028, 126.0, float("nan"), 0.04)
    with pytest.raises(ParameterError, match="cv0"):
        Fluid("x", 0.028, 126.0, 3.4e6, 0.04, cv0=0.0)
    with pytest.raises(ParameterError, match="omega"):
        Fluid("x", 0.028, 126.0, 3.4e6, float("inf"))
    with pytest.raises(ParameterError, match="cv0"):
        PengRobinson(cv0=-1.0)


# -- registry -------------------------------------------------------------------------


def test_make_eos_names_and_passthrough():
    assert set(EOS_BY_NAME) == {"ideal", "vdw", "rks", "pr", "span"}
    for short, cls in EOS_BY_NAME.items():
        assert type(make_eos(short)) is cls
        assert type(make_eos(short.upper())) is cls
    assert type(make_eos("Peng-Robinson")) is PengRobinson
    assert type(make_eos("peng robinson")) is PengRobinson
    assert type(make_eos("Redlich-Kwong-Soave")) is RedlichKwongSoave
    assert type(make_eos("van der Waals")) is VanDerWaals
    assert type(make_eos("ideal gas")) is IdealGas
    assert make_eos("pr", fluid=AIR).fluid is AIR
    eos = PengRobinson(AIR)
    assert make_eos(eos) is eos
    with pytest.raises(ParameterError, match="pr.*span|valid names"):
        make_eos("redlich")
    with pytest.raises(ParameterError, match="nitrogen"):
        make_eos("span", fluid=AIR)


# -- symbolic interface ---------------------------------------------------------------


def test_symbolic_interface_in_caller_symbols(gas):
    T, V, m = sp.symbols("T V m", positive=True)
    expr = gas.symbolic(T, V / m)
    assert SYMBOLIC_KEYS == ("p", "u", "h", "s", "cv", "cp", "dpdT_v", "dpdv_T")
    for key in SYMBOLIC_KEYS:
        assert key in expr
        assert expr[key].free_symbols <= {T, V, m}
    numeric = {key: sp.lambdify((T, V, m), expr[key]) for key in expr}
    Tn, Vn, mn = 320.0, 2e-4, 0.03
    rho = mn / Vn
    assert numeric["p"](Tn, Vn, mn) == pytest.approx(gas.pressure(Tn, rho), rel=1e-13)
    assert numeric["u"](Tn, Vn, mn) == pytest.approx(gas.internal_energy(Tn, rho), rel=1e-13)
    assert numeric["cp"](Tn, Vn, mn) == pytest.approx(gas.cp(Tn, rho), rel=1e-13)
    # the gas chamber differentiates these again for its Jacobian
    dp_dm = sp.diff(expr["p"], m)
    assert sp.count_ops(dp_dm) < 500
    v = 1 / rho
    assert float(dp_dm.subs({T: Tn, V: Vn, m: mn})) == pytest.approx(-gas.dpdv_T(Tn, rho) * v / mn, rel=1e-10)


def test_symbolic_accepts_numbers_and_is_a_helmholtz_eos():
    eos = VanDerWaals()
    assert isinstance(eos, HelmholtzEOS)
    value = eos.symbolic(300, sp.Rational(1, 100))["p"]
    assert float(value) == pytest.approx(eos.pressure(300.0, 100.0), rel=1e-14)
    assert eos.v_min == eos.b and IdealGas().v_min == 0.0
    assert "VanDerWaals" in repr(eos) and eos.name == "van der Waals"
    assert SpanNitrogen().v_min == 0.0
