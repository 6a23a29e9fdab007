"""Hydraulic components: compressible oil chambers and metering-pin orifices."""

from __future__ import annotations

import numpy as np
import sympy
from bondsim.components.media import HydraulicOil

from bondsim import Component, Equation, Hydraulic, ParameterError, Thermal, Translational, der
from bondsim.signals import table as _table
from bondsim.symbols import ParamInfo


class OilChamber(Component):
    """Compressible liquid volume with moving wall, flow ports and a heat port.

    Pressure (seed eq. 8):  dp/dt = β_T·[ (ṁ − ρ·dV/dt)/(ρ·V) + α_P·dT/dt ]
    Temperature (eq. 15, inflow at the chamber temperature):
        ρ·V·c_p·dT/dt = Q̇ + α_P·T·V·dp/dt
    ρ(p, T), β_T, α_P, c_p come from the ``oil`` medium (HydraulicOil).

    Parameters: V0 [m³] volume with the wall at s = 0; area [m²] wall area
    (optional); direction (+1: +s compresses); p_start [Pa]; T_start [K].
    States: p [Pa], T [K].  Variables: V [m³], rho [kg/m³].
    Ports: port_a, port_b (hydraulic), wall and housing (translational, with area;
    V = V0 − A·(wall.s − housing.s)), heat (thermal).
    """

    def __init__(self, name, oil=None, V0=1e-3, area=None, direction=1, p_start=1e5, T_start=293.15):
        super().__init__(name)
        self.oil = oil or HydraulicOil()
        self.V0 = self.parameter("V0", V0, "m^3", "oil volume with the wall at s = 0", positive=True)
        self.direction = 1 if direction >= 0 else -1
        # start values are not parameters, so nothing checked them (T_start = -5 K or a nan
        # pressure only failed inside the solver): validate them like parameters
        p_start = ParamInfo("p_start", 0.0, "Pa").check(p_start, name)
        T_start = ParamInfo("T_start", 0.0, "K", min=0.0, min_inclusive=False).check(T_start, name)
        if area is not None:
            self.area = self.parameter("area", area, "m^2", "wall area", positive=True)
            self.wall = self.port("wall", Translational, "moving wall")
            self.housing = self.port("housing", Translational, "chamber body")
        self.port_a = self.port("port_a", Hydraulic)
        self.port_b = self.port("port_b", Hydraulic)
        self.heat = self.port("heat", Thermal)
        self.p = self.variable("p", "Pa", "oil pressure", start=p_start, state_priority=1)
        self.T = self.variable("T", "K", "oil temperature", start=T_start, min=0.0, state_priority=1)
        self.V = self.variable("V", "m^3", "oil volume", min=0.0)
        self.rho = self.variable("rho", "kg/m^3", "oil density", min=0.0)

    def equations(self):
        props = self.oil.symbolic(self.p, self.T)
        beta, alpha, cp = props["beta"], props["alpha"], props["cp"]
        volume, dVdt, eqs = self.V0, sympy.Integer(0), []
        if "area" in self.parameters:
            volume = volume - self.direction * self.area * (self.wall.s - self.housing.s)
            dVdt = -self.direction * self.area * (der(self.wall.s) - der(self.housing.s))
            eqs += [
                sympy.Eq(self.wall.f, self.direction * self.p * self.area),
                sympy.Eq(self.housing.f, -self.direction * self.p * self.area),
            ]
        m_flow = self.port_a.m_flow + self.port_b.m_flow
        return eqs + [
            sympy.Eq(self.V, volume),
            Equation(self.rho, props["rho"], "density of the oil medium", check_units=False),
            Equation(
                der(self.p),
                beta * ((m_flow - self.rho * dVdt) / (self.rho * self.V) + alpha * der(self.T)),
                "pressure dynamics (eq. 8)",
                check_units=False,
            ),
            Equation(
                self.rho * self.V * cp * der(self.T),
                self.heat.Q_flow + alpha * self.T * self.V * der(self.p),
                "temperature dynamics (eq. 15)",
                check_units=False,
            ),
            sympy.Eq(self.port_a.p, self.p),
            sympy.Eq(self.port_b.p, self.p),
            sympy.Eq(self.heat.T, self.T),
        ]


class MeteringPin:
    """Orifice net flow area as a function of stroke x [m] → A [m²].

    ``MeteringPin.constant(A)``, ``MeteringPin.linear(A_ext, A_comp, stroke)``
    (A_ext at x = 0 falling linearly to A_comp at x = stroke, held beyond), or
    ``MeteringPin.table(x, A)`` (C² spline).
    """

    def __init__(self, kind, data):
        self.kind, self.data = kind, data

    @classmethod
    def constant(cls, area):
        return cls("constant", (float(area),))

    @classmethod
    def linear(cls, area_extended, area_compressed, stroke):
        if stroke <= 0:
            raise ParameterError(f"MeteringPin.linear: stroke must be > 0, got {stroke}")
        return cls("linear", (float(area_extended), float(area_compressed), float(stroke)))

    @classmethod
    def table(cls, strokes, areas):
        strokes, areas = np.asarray(strokes, float), np.asarray(areas, float)
        # nan areas passed the `areas <= 0` test, and unsorted strokes failed only at compile
        # time inside scipy's CubicSpline: check shape, finiteness and ordering here
        if strokes.ndim != 1 or strokes.shape != areas.shape or len(strokes) < 2:
            raise ParameterError("MeteringPin.table: strokes and areas must be 1-D arrays of equal length >= 2")
        if not (np.all(np.isfinite(strokes)) and np.all(np.isfinite(areas))):
            raise ParameterError("MeteringPin.table: strokes and areas must be finite")
        if not np.all(np.diff(strokes) > 0):
            raise ParameterError("MeteringPin.table: strokes must increase strictly")
        if np.any(areas <= 0):
            raise ParameterError("MeteringPin.table: areas must be > 0")
        return cls("table", (strokes, areas))

    @property
    def depends_on_stroke(self):
        return self.kind != "constant"


def check_valve_weight(dp: sympy.Expr, dp_transition: sympy.Expr) -> sympy.Expr:
    """Smooth 0…1 weight of a flow direction: ½(1 + Δp/√(Δp² + Δp_t²)) → 1 for Δp ≫ Δp_t,
    → 0 for −Δp ≫ Δp_t (no event: a flow reversal at rest would chatter)."""
    return (1 + dp / sympy.sqrt(dp**2 + dp_transition**2)) / 2


class Orifice(Component):
    """Turbulent orifice, seed eq. 44: ṁ = c_q·A·sqrt(2ρ|Δp|)·sign(Δp), Δp = p_a − p_b.

    Regularised near Δp = 0 as ṁ = c_q·A·sqrt(2ρ)·Δp/(Δp² + Δp_t²)^¼, which is
    smooth (finite Jacobian) and within (Δp_t/Δp)²/4 of eq. 44 for |Δp| ≫ Δp_t.
    With ``recoil_area`` the flow from b to a (the strut's extension) passes a
    recoil path of that area only: a flapper (check) valve closes the rest, so
    A_flow = A_recoil + (A − A_recoil)·w(Δp) with the smooth check_valve_weight w.

    Parameters
    ----------
    Cd [1]: discharge coefficient
    rho [kg/m^3]: liquid density
    dp_transition [Pa]: laminar transition pressure
    A0 [m^2]: flow area (constant pin)
    A_ext [m^2]: area at zero stroke (linear pin)
    A_comp [m^2]: area at full stroke (linear pin)
    stroke [m]: metering-pin length (linear pin)
    recoil_area [m^2]: flow area from b to a (with ``recoil_area``)

    Variables
    ---------
    m_flow [kg/s]: mass flow from port_a to port_b
    dp [Pa]: pressure drop p_a − p_b
    A [m^2]: metering-pin net area
    A_flow [m^2]: area open to the flow (A without a recoil path)
    x [m]: stroke seen by the metering pin (stroke-dependent pins)

    Ports
    -----
    port_a (Hydraulic): inlet in compression
    port_b (Hydraulic): outlet in compression
    stroke_a (Translational): force-free stroke sensing, cylinder side (stroke-dependent pins)
    stroke_b (Translational): force-free stroke sensing, piston side (x = s_b − s_a)
    """

    def __init__(self, name, pin=None, Cd=0.7, rho=850.0, dp_transition=1e3, recoil_area=None):
        super().__init__(name)
        self.pin = pin or MeteringPin.constant(1e-5)
        self.Cd = self.parameter("Cd", Cd, "1", "discharge coefficient", positive=True, max=1.0)
        self.rho = self.parameter("rho", rho, "kg/m^3", "liquid density", positive=True)
        self.dp_transition = self.parameter(
            "dp_transition", dp_transition, "Pa", "laminar transition pressure", positive=True
        )
        self.port_a = self.port("port_a", Hydraulic, "inlet in compression")
        self.port_b = self.port("port_b", Hydraulic, "outlet in compression")
        self.m_flow = self.variable("m_flow", "kg/s", "mass flow from port_a to port_b")
        self.dp = self.variable("dp", "Pa", "pressure drop p_a - p_b")
        self.A = self.variable("A", "m^2", "net flow area", min=0.0)
        self.A_flow = self.variable("A_flow", "m^2", "area open to the flow", min=0.0)
        self.recoil_area = None
        if recoil_area is not None:
            self.recoil_area = self.parameter("recoil_area", recoil_area, "m^2", "flow area from b to a", positive=True)
        kind, data = self.pin.kind, self.pin.data
        if kind == "constant":
            self.A0 = self.parameter("A0", data[0], "m^2", "flow area", positive=True)
        else:
            self.stroke_a = self.port("stroke_a", Translational, "stroke sensing, cylinder side")
            self.stroke_b = self.port("stroke_b", Translational, "stroke sensing, piston side")
            self.x = self.variable("x", "m", "stroke seen by the metering pin")
            if kind == "linear":
                self.A_ext = self.parameter("A_ext", data[0], "m^2", "area at zero stroke", positive=True)
                self.A_comp = self.parameter("A_comp", data[1], "m^2", "area at full stroke", positive=True)
                self.stroke = self.parameter("stroke", data[2], "m", "metering-pin length", positive=True)

    def area_law(self):
        kind, data = self.pin.kind, self.pin.data
        if kind == "constant":
            return self.A0
        if kind == "linear":
            xi = sympy.Min(sympy.Max(self.x / self.stroke, 0), 1)
            return self.A_ext + (self.A_comp - self.A_ext) * xi
        return _table(data[0], data[1], "m^2", f"{self.name}_pin_area", arg=self.x, arg_unit="m")

    def flow_area(self) -> sympy.Expr:
        """Area open to the flow [m²]: the pin's, or the recoil path's in reverse flow."""
        if self.recoil_area is None:
            return self.A
        return self.recoil_area + (self.A - self.recoil_area) * check_valve_weight(self.dp, self.dp_transition)

    def equations(self):
        eqs = []
        if self.pin.depends_on_stroke:
            eqs += [
                sympy.Eq(self.x, self.stroke_b.s - self.stroke_a.s),
                sympy.Eq(self.stroke_a.f, 0),
                sympy.Eq(self.stroke_b.f, 0),
            ]
        eqs += [
            Equation(self.A, self.area_law(), "metering-pin area law"),
            sympy.Eq(self.dp, self.port_a.p - self.port_b.p),
            Equation(self.A_flow, self.flow_area(), "open flow area"),
            Equation(
                self.m_flow,
                self.Cd
                * self.A_flow
                * sympy.sqrt(2 * self.rho)
                * self.dp
                / (self.dp**2 + self.dp_transition**2) ** sympy.Rational(1, 4),
                "orifice flow (eq. 44, regularised)",
            ),
            sympy.Eq(self.port_a.m_flow, self.m_flow),
            sympy.Eq(self.port_b.m_flow, -self.m_flow),
        ]
        return eqs
