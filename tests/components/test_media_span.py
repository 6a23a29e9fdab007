"""SpanNitrogen against CoolProp's HEOS implementation of Span et al. (2000)
and against the paper's table value."""

import json

import numpy as np
import pytest
import sympy as sp
from bondsim.components.media import AIR, SpanNitrogen
from bondsim.components.media.span import DATA_FILE
from scipy.optimize import brentq

from bondsim.errors import MediumRangeError, ParameterError

CP = pytest.importorskip("CoolProp.CoolProp")

TEMPERATURES = np.array([250.0, 293.15, 350.0, 400.0, 500.0, 600.0])
PRESSURES = np.array([0.1, 1.0, 5.0, 10.0, 20.0, 50.0, 100.0, 150.0, 200.0]) * 1e6
T_GRID, P_GRID = (a.ravel() for a in np.meshgrid(TEMPERATURES, PRESSURES, indexing="ij"))


def coolprop(output, name1, value1, name2, value2):
    return np.array(
        [CP.PropsSI(output, name1, a, name2, b, "HEOS::Nitrogen") for a, b in zip(value1, value2, strict=False)]
    )


@pytest.fixture(scope="module")
def span():
    return SpanNitrogen(ideal="span")


@pytest.fixture(scope="module")
def reference():
    rho = coolprop("Dmass", "P", P_GRID, "T", T_GRID)
    return {
        "rho": rho,
        "u": coolprop("Umass", "T", T_GRID, "Dmass", rho),
        "s": coolprop("Smass", "T", T_GRID, "Dmass", rho),
        "cv": coolprop("Cvmass", "T", T_GRID, "Dmass", rho),
        "cp": coolprop("Cpmass", "T", T_GRID, "Dmass", rho),
        "w": coolprop("A", "T", T_GRID, "Dmass", rho),
    }


def relative(a, b):
    return np.abs(np.asarray(a) / np.asarray(b) - 1.0)


def test_pressure_and_density_match_coolprop(reference):
    eos = SpanNitrogen(ideal="constant")  # the ideal part does not affect p(T, rho)
    assert relative(eos.pressure(T_GRID, reference["rho"]), P_GRID).max() <= 1e-6
    assert relative(eos.density(P_GRID, T_GRID), reference["rho"]).max() <= 1e-6


def test_energy_and_entropy_differences_match_coolprop(span, reference):
    """Reference states differ between codes, so compare differences to state 0."""
    rho = reference["rho"]
    du = span.internal_energy(T_GRID, rho)[1:] - span.internal_energy(T_GRID[0], rho[0])
    ds = span.entropy(T_GRID, rho)[1:] - span.entropy(T_GRID[0], rho[0])
    assert relative(du, reference["u"][1:] - reference["u"][0]).max() <= 1e-6
    assert relative(ds, reference["s"][1:] - reference["s"][0]).max() <= 1e-6


@pytest.mark.parametrize("prop, method", [("cv", "cv"), ("cp", "cp"), ("w", "speed_of_sound")])
def test_caloric_properties_match_coolprop(span, reference, prop, method):
    value = getattr(span, method)(T_GRID, reference["rho"])
    assert relative(value, reference[prop]).max() <= 1e-6


def test_published_table_density():
    """Span et al. (2000), table of thermodynamic properties: 350 K, 20 MPa -> 6.3552 mol/L."""
    eos = SpanNitrogen()
    molar_density = eos.density(20e6, 350.0) / eos.molar_mass / 1000.0  # mol/L
    assert round(molar_density, 4) == 6.3552


def test_isentropic_compression_to_quarter_volume(span):
    """10 MPa, 293.15 K compressed to V/4 at constant s, T solved from s(T, 4 rho0) = s0."""
    rho0 = span.density(10e6, 293.15)
    s0 = span.entropy(293.15, rho0)
    T1 = brentq(lambda T: span.entropy(T, 4 * rho0) - s0, 300.0, 1500.0, xtol=1e-12, rtol=1e-15)
    p1 = span.pressure(T1, 4 * rho0)

    rho0_ref = CP.PropsSI("Dmass", "P", 10e6, "T", 293.15, "HEOS::Nitrogen")
    s0_ref = CP.PropsSI("Smass", "P", 10e6, "T", 293.15, "HEOS::Nitrogen")
    T1_ref = CP.PropsSI("T", "Dmass", 4 * rho0_ref, "Smass", s0_ref, "HEOS::Nitrogen")
    p1_ref = CP.PropsSI("P", "Dmass", 4 * rho0_ref, "Smass", s0_ref, "HEOS::Nitrogen")
    assert pytest.approx(T1_ref, rel=1e-6) == T1
    assert p1 == pytest.approx(p1_ref, rel=1e-6)
    assert pytest.approx(647.7, abs=0.05) == T1 and p1 == pytest.approx(164.5e6, rel=1e-3)


def test_symbolic_interface(span):
    T, V, m = sp.symbols("T V m", positive=True)
    expr = span.symbolic(T, V / m)
    Tn, Vn, mn = 350.0, 1e-4, 0.05
    for key, method in [("p", "pressure"), ("u", "internal_energy"), ("cv", "cv"), ("dpdT_v", "dpdT_v")]:
        value = sp.lambdify((T, V, m), expr[key])(Tn, Vn, mn)
        assert value == pytest.approx(getattr(span, method)(Tn, mn / Vn), rel=1e-12)
    assert sp.count_ops(sp.diff(expr["p"], m)) < 3000


def test_data_file_provenance_and_constants():
    data = json.loads(DATA_FILE.read_text())
    assert "Span" in data["provenance"] and "29" in data["provenance"]
    assert data["generated_from"].startswith("generated from CoolProp")
    assert data["reducing"] == {"T": 126.192, "rhomolar": 11183.9}
    assert sum(len(term["n"]) for term in data["alphar"]) == 36
    eos = SpanNitrogen()
    assert eos.rho_r == pytest.approx(11.1839 * 28.01348, rel=1e-12)


def test_constant_cv_ideal_part():
    eos = SpanNitrogen(ideal="constant")
    # at vanishing density only the ideal part remains: c_v -> 5/2 R/M
    assert eos.cv(300.0, 1e-6) == pytest.approx(eos.fluid.cv0, rel=1e-8)
    assert SpanNitrogen(cv0=700.0, ideal="constant").cv(300.0, 1e-6) == pytest.approx(700.0, rel=1e-8)


def test_span_validation():
    eos = SpanNitrogen()
    with pytest.raises(ParameterError, match="nitrogen"):
        SpanNitrogen(AIR)
    with pytest.raises(ParameterError, match="ideal"):
        SpanNitrogen(ideal="nasa7")
    with pytest.raises(ParameterError, match="cv0"):
        SpanNitrogen(cv0=700.0, ideal="span")
    with pytest.raises(MediumRangeError, match="outside the range"):
        eos.pressure(50.0, 10.0)
    with pytest.raises(MediumRangeError, match="above the range"):
        eos.density(3e9, 400.0)
    with pytest.raises(MediumRangeError, match="temperature"):
        eos.density(1e6, -1.0)
