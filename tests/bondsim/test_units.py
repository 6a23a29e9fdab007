"""Units: pint gives dimension and scale; values in non-coherent units are converted to SI at
declaration (parameters) or refused (variables); the dimension check still catches mismatches,
also branch by branch in mode-switched laws."""

from __future__ import annotations

import numpy as np
import pint
import pytest
import sympy
from bondsim.components import Fixed, Mass, Spring
from bondsim.components.interfaces import PartialCompliant

import bondsim as bs
from bondsim import Component, Equation, UnitError, units

Q_ = units.registry().Quantity


class KiloNewtonSpring(PartialCompliant):
    """A spring whose stiffness is declared in kN/mm (as a data sheet gives it)."""

    def __init__(self, name, k=10.0):
        super().__init__(name)
        self.k = self.parameter("k", k, "kN/mm", "stiffness")

    def equations(self):
        return [*super().equations(), Equation(self.f, self.k * self.x)]


def _period(spring, m, x0=1e-3):
    sys = bs.System("osc")
    ground, body = sys.add(Fixed("ground")), sys.add(Mass("body", m=m, s_start=x0))
    sys.add(spring)
    sys.connect(ground.flange, spring.flange_a)
    sys.connect(spring.flange_b, body.flange)
    res = sys.compile().simulate(0.05, rtol=1e-10, atol=1e-14, output=20001)
    s = res["body.s"]
    up = np.where((s[:-1] < 0) & (s[1:] >= 0))[0]  # upward zero crossings, linearly interpolated
    tz = res.t[up] - s[up] * (res.t[up + 1] - res.t[up]) / (s[up + 1] - s[up])
    return float(np.mean(np.diff(tz)))


def test_10_kN_per_mm_spring_is_1e7_N_per_m():
    """m = 10 kg on 10 kN/mm = 1e7 N/m: ω = 1000 rad/s, period 2π ms (10 N/m would give 6.3 s)."""
    spring = KiloNewtonSpring("spring", k=10.0)
    info = spring.parameters["k"]
    assert info.value == pytest.approx(1e7, rel=1e-15) and units.parse(info.unit).coherent
    assert _period(spring, m=10.0) == pytest.approx(2 * np.pi / 1000.0, rel=1e-6)


def test_quantity_value_is_converted_to_the_declared_unit():
    spring = Spring("spring", k=Q_(10.0, "kN/mm"))
    assert spring.parameters["k"].value == pytest.approx(1e7, rel=1e-15)
    assert _period(spring, m=10.0) == pytest.approx(2 * np.pi / 1000.0, rel=1e-6)
    hot = bs.components.FixedTemperature("hot", T=Q_(20.0, "degC"))  # an offset unit, converted by pint
    assert hot.parameters["T"].value == pytest.approx(293.15, rel=1e-15)


@pytest.mark.parametrize(
    "unit, si_value, si_unit",
    [
        ("bar", 1e5, "Pa"),  # 1 bar = 1e5 Pa exactly
        ("MPa", 1e6, "Pa"),
        ("L", 1e-3, "m^3"),  # 1 L = 1 dm^3
        ("g", 1e-3, "kg"),
        ("ms", 1e-3, "s"),
        ("mm", 1e-3, "m"),
        ("kN/mm", 1e6, "N/m"),
        ("L/min", 1e-3 / 60.0, "m^3/s"),
        ("bar/mm", 1e8, "Pa/m"),
    ],
)
def test_parameter_in_non_coherent_unit_holds_si_value(unit, si_value, si_unit):
    comp = Component("c")
    comp.parameter("a", 2.0, unit, min=1.0)
    info = comp.parameters["a"]
    assert info.value == pytest.approx(2.0 * si_value, rel=1e-15)
    assert info.min == pytest.approx(si_value, rel=1e-15)  # bounds are converted too
    assert units.parse(info.unit).dimension == units.parse(si_unit).dimension
    assert units.parse(info.unit).coherent


def test_variable_in_non_coherent_unit_is_refused():
    comp = Component("c")
    with pytest.raises(UnitError, match=r"c\.p.*'bar'.*Pa"):
        comp.variable("p", "bar")
    with pytest.raises(UnitError, match=r"c\.x.*'mm'"):
        comp.variable("x", "mm")
    # a start value may come with its own unit
    comp.variable("q", "Pa", start=Q_(2.0, "bar"))
    assert comp.variables["q"].start == pytest.approx(2e5, rel=1e-15)


def test_bad_units_are_typed_errors_naming_the_declaration():
    comp = Component("c")
    with pytest.raises(UnitError, match=r"c\.a.*furlongs_per_fortnite"):
        comp.parameter("a", 1.0, "furlongs_per_fortnite")
    with pytest.raises(UnitError, match=r"c\.b.*offset"):
        comp.parameter("b", 20.0, "degC")
    with pytest.raises(UnitError, match=r"c\.c"):
        comp.parameter("c", 1.0, "kg/")
    with pytest.raises(UnitError, match=r"c\.d"):
        comp.parameter("d", Q_(1.0, "m"), "Pa")  # a length given for a pressure
    with pytest.raises(UnitError, match="current"):
        units.parse("A")


class Stretch(Component):
    """f = k·x with k declared in N (a wrong unit: the check must say so)."""

    def __init__(self, name, k_unit):
        super().__init__(name)
        self.k = self.parameter("k", 1.0, k_unit)
        self.L = self.parameter("L", 0.1, "m")
        self.x = self.variable("x", "m")
        self.f = self.variable("f", "N")

    def equations(self):
        return [Equation(self.x, self.L), Equation(self.f, self.k * self.x, "Hooke")]


def test_dimension_mismatch_is_still_caught():
    sys = bs.System("s")
    sys.add(Stretch("st", "N"))
    with pytest.raises(UnitError, match=r"'st.f = st.k\*st.x' of component st: M·L·T\^-2 vs M·L\^2·T\^-2"):
        sys.compile()
    ok = bs.System("s")
    ok.add(Stretch("st", "kN/mm"))  # right dimension, other scale: passes, value converted
    ok.compile()


class Switched(Component):
    """A mode-switched law: stuck·dv/dt + (1 − stuck)·(f − F) = 0 (each branch consistent)."""

    def __init__(self, name, F_unit="N"):
        super().__init__(name)
        self.F = self.parameter("F", 1.0, F_unit)
        self.v = self.variable("v", "m/s", start=0.0)
        self.f = self.variable("f", "N")
        self.stuck = self.mode("stuck", 1.0)

    def equations(self):
        return [
            Equation(self.stuck * bs.der(self.v) + (1 - self.stuck) * (self.f - self.F), 0, "stick or slip"),
            Equation(self.f, 0.5 * self.F),
        ]


def test_mode_switched_law_is_checked_per_branch():
    flat_ok = _flat(Switched("sw"))
    units.check_model(flat_ok)  # m/s^2 when stuck, N when slipping: both consistent
    with pytest.raises(UnitError, match=r"stuck = 0"):
        units.check_model(_flat(Switched("sw", F_unit="m")))  # the slip branch subtracts a length from a force


def _flat(comp):
    from bondsim.flatten import flatten

    sys = bs.System("s")
    sys.add(comp)
    return flatten(sys)


def test_declared_argument_units_of_an_opaque_function():
    pressure = type(
        "p_eos", (sympy.Function,), {"nargs": 2, "bondsim_unit": "Pa", "bondsim_arg_units": ("K", "m^3/kg")}
    )
    T, v, x = sympy.symbols("T v x", real=True)
    dims = {T: units.parse_unit("K"), v: units.parse_unit("m^3/kg"), x: units.parse_unit("m")}
    assert units.dimension_of(pressure(T, v), dims) == units.parse_unit("Pa")
    with pytest.raises(units.DimensionMismatch, match="argument 2"):
        units.dimension_of(pressure(T, x), dims)


def test_registry_is_pint():
    assert isinstance(units.registry(), pint.UnitRegistry)
    assert units.parse("N*s/m").dimension == units.parse("kg/s").dimension


class Declared(Component):
    """p = r·T/(v − b) with r, b baked in as numbers: the right side's unit is declared."""

    def __init__(self, name, p_unit="Pa"):
        super().__init__(name)
        self.T = self.parameter("T", 300.0, "K")
        self.v = self.parameter("v", 0.01, "m^3/kg")
        self.p = self.variable("p", p_unit)

    def equations(self):
        return [Equation(self.p, 296.8 * self.T / (self.v - 0.0013), "ideal-ish gas", rhs_unit="Pa")]


def test_declared_right_side_unit():
    # without the declaration the baked co-volume 0.0013 (a bare number) cannot be subtracted from v
    with pytest.raises(UnitError):
        units.check_model(_flat(_undeclared(Declared("gas"))))
    flat = _flat(Declared("gas"))
    assert flat.equations[0].rhs_unit == "Pa"  # kept through flattening
    units.check_model(flat)
    with pytest.raises(UnitError, match="gas"):
        units.check_model(_flat(Declared("gas", p_unit="m")))  # the left side is still checked
    with pytest.raises(UnitError, match="parsecs_per_fortnight"):
        Equation(sympy.Symbol("p"), 1.0, rhs_unit="parsecs_per_fortnight")


def _undeclared(comp):
    original = comp.equations
    comp.equations = lambda: [Equation(eq.lhs, eq.rhs, eq.label) for eq in original()]
    return comp
