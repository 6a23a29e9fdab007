"""Bad input to components and media raises the typed error, naming component and parameter."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy
from bondsim.components import (
    Damper,
    EndStop,
    FixedTemperature,
    Force,
    GasChamber,
    HeatCapacitor,
    HeatTransfer,
    KarnoppFriction,
    Mass,
    MeteringPin,
    OilChamber,
    Orifice,
    PolytropicGasChamber,
    Position,
    Spring,
)
from bondsim.components.media import HydraulicOil, IdealGas, PengRobinson, SpanNitrogen

import bondsim as bs
from bondsim import ConnectionError, MediumRangeError, ParameterError
from bondsim.errors import EquationError

NAN, INF = math.nan, math.inf

# (constructor, the text the message must contain: component.parameter)
PARAMETER_CASES = [
    (lambda: GasChamber("gas", V0=0.0), "gas.V0"),
    (lambda: GasChamber("gas", V0=-1e-3), "gas.V0"),
    (lambda: GasChamber("gas", area=0.0), "gas.area"),
    (lambda: GasChamber("gas", area=1e-3, walls={"rod": (-1e-4, 1, 0.0)}), "gas.area_rod"),
    (lambda: GasChamber("gas", T0=-5.0), "gas.T0"),
    (lambda: GasChamber("gas", T0=0.0), "gas.T0"),
    (lambda: GasChamber("gas", p0=NAN), "gas.p0"),
    (lambda: GasChamber("gas", V0=INF), "gas.V0"),
    (lambda: GasChamber("gas", area=1e-3, liquid=True, liquid_density=0.0), "gas.liquid_density"),
    (lambda: GasChamber("gas", V0=1e-3, area=1e-3, wall_s0=2.0), "gas"),  # V(s0) < 0
    (lambda: PolytropicGasChamber("poly", V0=0.0), "poly.V0"),
    (lambda: PolytropicGasChamber("poly", n=-1.0), "poly.n"),
    (lambda: OilChamber("oil", area=-1), "oil.area"),
    (lambda: OilChamber("oil", V0=0.0), "oil.V0"),
    (lambda: OilChamber("oil", T_start=-5.0), "oil.T_start"),
    (lambda: OilChamber("oil", p_start=NAN), "oil.p_start"),
    (lambda: Mass("body", m=0.0), "body.m"),
    (lambda: Mass("body", m=-1.0), "body.m"),
    (lambda: Mass("body", m=INF), "body.m"),
    (lambda: Mass("body", s_start=NAN), "body.s_start"),
    (lambda: Mass("body", v_start=INF), "body.v_start"),
    (lambda: Spring("spring", k=-1.0), "spring.k"),
    (lambda: Damper("damper", d=NAN), "damper.d"),
    (lambda: Orifice("orf", Cd=0.0), "orf.Cd"),
    (lambda: Orifice("orf", Cd=1.2), "orf.Cd"),
    (lambda: Orifice("orf", Cd=NAN), "orf.Cd"),
    (lambda: Orifice("orf", rho=0.0), "orf.rho"),
    (lambda: Orifice("orf", dp_transition=0.0), "orf.dp_transition"),
    (lambda: Orifice("orf", pin=MeteringPin.constant(0.0)), "orf.A0"),
    (lambda: Orifice("orf", pin=MeteringPin.linear(-1e-5, 1e-6, 0.3)), "orf.A_ext"),
    (lambda: Orifice("orf", pin=MeteringPin.linear(1e-5, 1e-6, 0.3), Cd=INF), "orf.Cd"),
    (lambda: MeteringPin.linear(1e-5, 1e-6, 0.0), "MeteringPin.linear"),
    (lambda: MeteringPin.table([0.0, 0.1], [1e-5, 0.0]), "MeteringPin.table"),
    (lambda: MeteringPin.table([0.0, 0.1], [1e-5, NAN]), "MeteringPin.table"),
    (lambda: MeteringPin.table([0.1, 0.0], [1e-5, 2e-5]), "MeteringPin.table"),
    (lambda: EndStop("stop", Pd=0.0), "stop.Pd"),
    (lambda: EndStop("stop", Kb=-1.0), "stop.Kb"),
    (lambda: EndStop("stop", Db=NAN), "stop.Db"),
    (lambda: EndStop("stop", x_min=0.2, x_max=0.1), "stop: lower limit x_min = 0.2"),
    (lambda: KarnoppFriction("fric", V_S=0.0), "fric.V_S"),
    (lambda: KarnoppFriction("fric", F_S=INF), "fric.F_S"),
    (lambda: KarnoppFriction("fric", F_S=100.0, F_C=200.0), "fric"),
    (lambda: FixedTemperature("amb", T=-5.0), "amb.T"),
    (lambda: HeatTransfer("ht", G=-1.0), "ht.G"),
    (lambda: HeatCapacitor("cap", C=0.0), "cap.C"),
    (lambda: HeatCapacitor("cap", T_start=-5.0), "cap.T_start"),
    (lambda: HeatCapacitor("cap", T_start=0.0), "cap.T_start"),
    (lambda: HeatCapacitor("cap", T_start="warm"), "cap.T_start"),
    (lambda: KarnoppFriction("fric", free_range=(0.2, 0.1)), "fric: free_range"),
    (lambda: Force("push", F=NAN), "push.F_value"),
    (lambda: Position("pos", s=INF), "pos.s_value"),
]


@pytest.mark.parametrize("make, where", PARAMETER_CASES, ids=[w for _, w in PARAMETER_CASES])
def test_bad_parameter_raises_parameter_error(make, where):
    with pytest.raises(ParameterError) as info:
        make()
    assert where in str(info.value)


def test_parameter_error_is_a_value_error():
    # the typed error also satisfies callers that catch ValueError
    with pytest.raises(ValueError):
        Mass("body", m=0.0)


def test_bad_parameter_at_simulate_time_names_it():
    sys = bs.System("one")
    body = sys.add(Mass("body", m=1.0))
    push = sys.add(Force("push", F=1.0))
    sys.connect(body.flange, push.flange)
    model = sys.compile()
    for bad in (0.0, -2.0, NAN, INF):
        with pytest.raises(ParameterError, match=r"body\.m"):
            model.simulate(1.0, params={"body.m": bad})
    with pytest.raises(ParameterError, match="body.mass"):
        model.simulate(1.0, params={"body.mass": 1.0})


@pytest.mark.parametrize("eos", [PengRobinson(), IdealGas(), SpanNitrogen()], ids=lambda e: e.name)
def test_medium_out_of_range(eos):
    with pytest.raises(MediumRangeError, match="temperature|T ="):
        eos.pressure(-5.0, 10.0)
    with pytest.raises(MediumRangeError, match="density"):
        eos.pressure(300.0, NAN)
    with pytest.raises(MediumRangeError, match="density"):
        eos.entropy(300.0, -1.0)
    with pytest.raises(MediumRangeError, match="pressure"):
        eos.density(-1e6, 300.0)
    with pytest.raises(MediumRangeError):
        eos.density(INF, 300.0)


def test_peng_robinson_below_covolume():
    eos = PengRobinson()
    for v in (eos.b, 0.9 * eos.b):  # 1/rho <= b
        with pytest.raises(MediumRangeError, match="co-volume") as info:
            eos.pressure(300.0, 1.0 / v)
        assert eos.name in str(info.value)
    # vectorised: one bad entry is enough
    with pytest.raises(MediumRangeError):
        eos.internal_energy([300.0, 300.0], [10.0, 1.0 / (0.5 * eos.b)])
    assert np.isfinite(eos.pressure(300.0, 1.0 / (1.01 * eos.b)))


def test_span_range_limits():
    eos = SpanNitrogen()
    with pytest.raises(MediumRangeError, match="range"):
        eos.pressure(3000.0, 10.0)
    with pytest.raises(MediumRangeError, match="range"):
        eos.density(3e9, 300.0)


def test_oil_out_of_range():
    oil = HydraulicOil()
    with pytest.raises(MediumRangeError, match="temperature"):
        oil.density(1e5, -5.0)
    with pytest.raises(MediumRangeError, match="pressure"):
        oil.density(NAN, 300.0)
    with pytest.raises(ParameterError, match="bulk_modulus"):
        HydraulicOil(bulk_modulus=-1.0)


@pytest.mark.parametrize("kwargs, what", [(dict(p0=3e9), "p0"), (dict(T0=30.0), "T0")])
def test_gas_chamber_impossible_precharge_names_chamber(kwargs, what):
    """A precharge outside the EOS's range: MediumRangeError naming the chamber and p0/T0."""
    with pytest.raises(MediumRangeError) as info:
        GasChamber("primary_gas", eos=SpanNitrogen(), **kwargs)
    msg = str(info.value)
    assert msg.startswith("primary_gas:") and what in msg and "Span" in msg


def test_equation_sides_are_numbers_or_expressions():
    """Equation(x, 1) is the equation x = 1; a side that is no expression is an EquationError."""
    x = sympy.Symbol("x", real=True)
    eq = bs.Equation(x, 1)
    assert eq.rhs == sympy.Integer(1) and eq.residual == x - 1
    for bad in ("abc", [1.0], None, {"a": 1}):
        with pytest.raises(EquationError, match="right side of equation 'law'"):
            bs.Equation(x, bad, "law")
    with pytest.raises(EquationError, match="left side"):
        bs.Equation("x", x)


def test_component_returning_a_non_equation_names_it():
    class Broken(bs.Component):
        def __init__(self, name):
            super().__init__(name)
            self.x = self.variable("x", "m")

        def equations(self):
            return [(self.x, 1.0)]  # a tuple is not an equation

    sys = bs.System("s")
    sys.add(Broken("broken"))
    with pytest.raises(EquationError, match="broken: an equation must be"):
        sys.compile()


def test_unknown_component_and_port_names_get_difflib_hints():
    sys = bs.System("msd")
    sys.add(Spring("spring"))
    sys.add(Mass("body"))
    with pytest.raises(ConnectionError, match="no component 'sprin'; did you mean 'spring'"):
        sys.connect("sprin.flange_a", "body.flange")
    with pytest.raises(ConnectionError, match="no port 'flange_c'; did you mean 'flange_[ab]' or 'flange_[ab]'"):
        sys.connect("spring.flange_c", "body.flange")
    sys.connect("spring.flange_b", "body.flange")  # paths resolve to the ports
    assert sys.connections[-1] == (sys.children["spring"].flange_b, sys.children["body"].flange)
    with pytest.raises(KeyError, match="did you mean 'k'"):
        sys.children["spring"]["kk"]
