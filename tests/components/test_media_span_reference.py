"""The full Span (2000) nitrogen EOS (its own ideal-gas part, the default) against
CoolProp's HEOS evaluation of the same equation, 100-1000 K and up to 500 MPa;
its constant-c_v0 variant against the closed-form ideal gas; the direct
(reduced-form) evaluation against the symbolic expressions models use."""

import numpy as np
import pytest
import sympy as sp
from bondsim.components import Fixed, FixedTemperature, GasChamber, HeatTransfer, Position
from bondsim.components.media import SpanNitrogen, make_eos
from bondsim.components.media.base import P_REF, PROPERTY_UNITS, T_REF, T_SYM, V_SYM

import bondsim as bs
from bondsim.flatten import check_units, flatten
from bondsim.units import dimension_of, parse_unit

CP = pytest.importorskip("CoolProp.CoolProp")

TEMPERATURES = [100.0, 150.0, 200.0, 300.0, 500.0, 700.0, 1000.0]
PRESSURES = [0.1e6, 1e6, 10e6, 50e6, 100e6, 200e6, 500e6]
COOLPROP_KEYS = {"p": "P", "cv": "Cvmass", "cp": "Cpmass", "w": "A", "u": "Umass", "s": "Smass", "h": "Hmass"}
METHODS = {
    "p": "pressure",
    "cv": "cv",
    "cp": "cp",
    "w": "speed_of_sound",
    "u": "internal_energy",
    "s": "entropy",
    "h": "enthalpy",
}


def _states():
    """(T, rho) of the grid where CoolProp has a fluid state (below ~140 K 500 MPa is solid)."""
    T, rho = [], []
    for temperature in TEMPERATURES:
        for pressure in PRESSURES:
            try:
                rho.append(CP.PropsSI("Dmass", "T", temperature, "P", pressure, "HEOS::Nitrogen"))
            except ValueError:
                continue
            T.append(temperature)
    return np.array(T), np.array(rho)


T_GRID, RHO_GRID = _states()


@pytest.fixture(scope="module")
def reference():
    return {
        key: np.array(
            [CP.PropsSI(name, "T", T, "Dmass", rho, "HEOS::Nitrogen") for T, rho in zip(T_GRID, RHO_GRID, strict=True)]
        )
        for key, name in COOLPROP_KEYS.items()
    }


def test_grid_covers_gas_liquid_and_dense_supercritical():
    assert len(T_GRID) >= 45
    assert RHO_GRID.min() < 1.0 and RHO_GRID.max() > 1000.0


@pytest.mark.parametrize("key", ["p", "cv", "cp", "w"])
def test_full_span_matches_coolprop_to_machine_precision(reference, key):
    value = getattr(SpanNitrogen(), METHODS[key])(T_GRID, RHO_GRID)
    error = np.max(np.abs(value / reference[key] - 1.0))
    assert error <= 1e-12, error  # measured: p 1.7e-14, cv 1.4e-15, cp 8.9e-16, w 2.2e-16


@pytest.mark.parametrize("key", ["u", "s", "h"])
def test_full_span_energies_match_coolprop_reference_state_included(reference, key):
    """CoolProp's nitrogen uses the a1, a2 of the shipped alpha0, so u, s, h agree absolutely."""
    eos = SpanNitrogen()
    value = getattr(eos, METHODS[key])(T_GRID, RHO_GRID)
    scale = eos.r * (T_GRID if key != "s" else 1.0)  # J/kg for u, h; J/(kg K) for s
    error = np.max(np.abs(value - reference[key]) / scale)
    assert error <= 1e-12, error  # measured: u 2.4e-15, s 5e-15, h 3.5e-15 (relative to r T, r)


def test_full_ideal_part_cv0_matches_coolprop_ideal_gas():
    """At vanishing density c_v -> c_v0(T) = c_p0(T) - r: CoolProp's ideal-gas c_p0."""
    eos = SpanNitrogen()
    T = np.array([100.0, 300.0, 700.0, 1000.0, 2000.0])
    cp0 = np.array([CP.PropsSI("Cp0mass", "T", t, "Dmass", 1e-8, "HEOS::Nitrogen") for t in T])
    assert np.allclose(eos.cv(T, 1e-8), cp0 - eos.r, rtol=1e-9, atol=0.0)


def test_constant_cv0_option_is_labelled_and_low_at_700K():
    eos = make_eos("span-cv0")
    assert isinstance(eos, SpanNitrogen) and eos.ideal == "constant"
    assert "constant c_v0" in eos.name and "constant" in repr(eos)
    full = make_eos("span")
    assert full.ideal == "span" and "constant" not in full.name
    # issue 15: the constant c_v0 = 5/2 r is 7 % low at 700 K
    low = 1.0 - eos.cv(700.0, 1e-8) / full.cv(700.0, 1e-8)
    assert 0.07 < low < 0.075
    assert eos.cv(700.0, 1e-8) == pytest.approx(2.5 * 8.314462618 / 0.0280134, rel=1e-10)  # 5/2 R/M, as the cubics


def test_constant_cv0_option_closed_form_ideal_gas():
    """u = c_v0 (T - T_ref), s = c_v0 ln(T/T_ref) - r ln(rho/rho_ref) once the residual part vanishes."""
    eos = SpanNitrogen(ideal="constant")
    rho = 1e-9
    T = np.array([150.0, 298.15, 700.0])
    u_ideal = eos.cv0 * (T - T_REF)
    rho_ref = P_REF / (eos.r * T_REF)
    s_ideal = eos.cv0 * np.log(T / T_REF) - eos.r * np.log(rho / rho_ref)
    assert np.allclose(eos.internal_energy(T, rho), u_ideal, rtol=0.0, atol=1e-6)
    assert np.allclose(eos.entropy(T, rho), s_ideal, rtol=0.0, atol=1e-9)


def test_ideal_parts_change_no_pressure(reference):
    """The ideal part only adds r T / v to p: both variants give the same thermal EOS."""
    full, constant = SpanNitrogen(), SpanNitrogen(ideal="constant")
    assert np.array_equal(full.pressure(T_GRID, RHO_GRID), constant.pressure(T_GRID, RHO_GRID))
    # c_v differs by the ideal parts alone, independent of density
    diff = full.cv(T_GRID, RHO_GRID) - constant.cv(T_GRID, RHO_GRID)
    assert np.allclose(diff, full.cv(T_GRID, 1e-8) - constant.cv(T_GRID, 1e-8), rtol=0, atol=1e-9)


@pytest.mark.parametrize("ideal", ["span", "constant"])
def test_direct_evaluation_matches_symbolic_expressions(ideal):
    """The numeric kernel (closed-form alpha derivatives) and the sympy expressions the model
    equations and the printed C use are one EOS, down to 65 K and 2000 K (no overflow)."""
    eos = SpanNitrogen(ideal=ideal)
    T = np.array([65.0, 65.0, 100.0, 300.0, 300.0, 1000.0, 2000.0])
    rho = np.array([1.0, 860.0, 700.0, 10.0, 1000.0, 1200.0, 300.0])
    direct = eos.properties_at(T, 1.0 / rho)
    for key in ("p", "u", "s", "h", "cv", "cp", "dpdT_v", "dpdv_T", "w"):
        f = sp.lambdify((T_SYM, V_SYM), eos.symbolic(T_SYM, V_SYM)[key], modules="numpy")
        with np.errstate(all="raise"):
            symbolic = np.broadcast_to(f(T, 1.0 / rho), T.shape)
        scale = np.abs(direct[key]) + (np.abs(direct["p"]) / rho if key in ("u", "h") else 0.0)
        assert np.all(np.abs(symbolic - direct[key]) <= 1e-10 * scale), key


def test_property_functions_declare_units_and_use_the_direct_values():
    eos = SpanNitrogen()
    T, v = sp.symbols("T v", positive=True)
    funcs = eos.property_functions(T, v)
    dims = {T: parse_unit("K"), v: parse_unit("m^3/kg")}
    for key, call in funcs.items():
        assert call.func.bondsim_unit == PROPERTY_UNITS[key]
        assert dimension_of(call, dims) == parse_unit(PROPERTY_UNITS[key])
    p = funcs["p"]
    assert dimension_of(sp.diff(p, T), dims) == parse_unit("Pa/K")
    assert dimension_of(sp.diff(p, v, 2), dims) == parse_unit("Pa/(m^3/kg)^2")
    # numeric bodies: scalar calls (memoised per state, two alternating states) and arrays
    imp = {key: call.func._imp_ for key, call in funcs.items()}
    states = [(300.0, 0.01), (500.0, 0.002)]
    for _ in range(2):
        for Tn, vn in states:
            for key in ("p", "cv", "u"):
                assert imp[key](Tn, vn) == pytest.approx(float(getattr(eos, METHODS[key])(Tn, 1 / vn)), rel=1e-15)
    Ta, va = np.array([300.0, 500.0]), np.array([0.01, 0.002])
    assert np.allclose(imp["p"](Ta, va), eos.pressure(Ta, 1 / va), rtol=1e-15, atol=0)
    assert np.allclose(imp["dpdT_v"](Ta, va), eos.dpdT_v(Ta, 1 / va), rtol=1e-15, atol=0)


def test_gas_chamber_eos_equations_pass_the_unit_check_with_declared_units():
    """With Span's opaque property functions, the chamber's EOS equations (p, u, s, first law),
    exempt from the unit check today, are dimensionally consistent by the declared units."""
    system = bs.System("units")
    gas = system.add(GasChamber("gas", eos=SpanNitrogen(), V0=1e-3, p0=1e6, area=1e-3))
    ground, piston = system.add(Fixed("ground")), system.add(Position("piston", s=0.0))
    wall, ambient = system.add(HeatTransfer("wall", G=5.0)), system.add(FixedTemperature("ambient"))
    system.connect(gas.housing, ground.flange)
    system.connect(gas.wall, piston.flange)
    system.connect(gas.heat, wall.port_a)
    system.connect(wall.port_b, ambient.port)
    flat = flatten(system)
    with_eos = [eq for eq in flat.equations if any(hasattr(f, "_imp_") for f in eq.rhs.atoms(sp.Function))]
    assert len(with_eos) == 4  # p, u, s_gas and the first law
    for eq in with_eos:
        eq.check_units = True
    check_units(flat)  # raises UnitError on a mismatch


def test_property_functions_declare_their_evaluation_groups():
    """p, c_v and (dp/dT)_v (per derivative order) form one group a code generator may evaluate
    together; each member's body is the group's entry at its index."""
    eos = SpanNitrogen()
    T, v = sp.symbols("T v", positive=True)
    funcs = eos.property_functions(T, v)
    core = [funcs[k].func for k in ("cv", "dpdT_v", "p")]
    assert len({f.c_group[0] for f in core}) == 1 and sorted(f.c_group[1] for f in core) == [0, 1, 2]
    assert funcs["u"].func.c_group[2] == 1 and funcs["u"].func.c_group[0] != core[0].c_group[0]
    dp_dT = sp.diff(funcs["p"], T).func
    assert dp_dT.c_group[0] != core[0].c_group[0]
    for f in (*core, dp_dT):
        exprs, args = f.c_group_expressions()
        body, body_args = f.c_expression()
        assert args == body_args and exprs[f.c_group[1]] == body
