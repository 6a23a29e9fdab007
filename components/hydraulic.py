"""Hydraulic components: compressible oil chambers and metering-pin orifices."""

from __future__ import annotations

import numpy as np
import sympy
from bondsim.components.media import HydraulicOil

from bondsim import Component, Equation, Hydraulic, ParameterError, Thermal, Translational, der
from bondsim.signals import table as _table
from bondsim.symbols import ParamInfo

from .volumes import MovingWalls, WallSpec


def adiabatic_bulk_modulus(oil: HydraulicOil, p: sympy.Expr, T: sympy.Expr, rho: sympy.Expr) -> sympy.Expr:
    """β_s [Pa] with 1/β_s = 1/β_T − α_P²·T/(ρ·c_p): eq. 8 and 15 combined (no heat, no flow)."""
    props = oil.symbolic(p, T)
    return 1 / (1 / props["beta"] - props["alpha"] ** 2 * T / (rho * props["cp"]))


def require_stable_oil(oil: HydraulicOil, p: float, T: float, owner: str) -> None:
    """ParameterError naming ``owner`` unless the oil has c_v = c_p − T·α_P²·β_T/ρ > 0 at (p, T).

    With c_v ≤ 0 no chamber formulation is well posed: the determinant of eq. 8 and 15 together
    is 1 − T·α_P²·β_T/(ρ·c_p) = c_v/c_p, so heating raises the pressure faster than the
    pressure's own heating can follow and the pressure runs away (a 1e12 Pa bulk modulus with
    the shipped 7e-4 1/K expansion gives c_v = −1.7e5 J/(kg K); the drop's lower chamber fell
    to −7e8 Pa within 3 ms).  A stiff oil needs a matching small expansion.
    """
    props = {k: float(v) for k, v in oil.symbolic(p, T).items()}
    rho, beta, alpha, cp = props["rho"], props["beta"], props["alpha"], props["cp"]
    cv = cp - T * alpha**2 * beta / rho
    if cv > 0:
        return
    raise ParameterError(
        f"{owner}: oil with bulk modulus {beta:.4g} Pa and expansion {alpha:.4g} 1/K is thermodynamically "
        f"impossible at {T:.2f} K: c_v = c_p - T*alpha^2*beta/rho = {cv:.4g} J/(kg K) <= 0. At this expansion "
        f"the bulk modulus must stay below {rho * cp / (T * alpha**2):.3g} Pa; at this bulk modulus the "
        f"expansion below {(rho * cp / (T * beta)) ** 0.5:.3g} 1/K (for stiff oil set both, e.g. "
        "oil.bulk_modulus = 1e12 with oil.expansion = 1e-9)"
    )


def oil_enthalpy_difference(oil: HydraulicOil, p_a, T_a, p_b, T_b, rho: sympy.Expr) -> sympy.Expr:
    """h(p_a, T_a) − h(p_b, T_b) [J/kg] from dh = c_p dT + (1 − α_P T) dp/ρ (eq. 11), to first
    order about the upstream state (density ``rho``)."""
    props = oil.symbolic(p_a, T_a)
    return props["cp"] * (T_a - T_b) + (1 - props["alpha"] * T_a) * (p_a - p_b) / rho


def oil_temperature_rate(
    oil: HydraulicOil, p: sympy.Expr, T: sympy.Expr, rho: sympy.Expr, V: sympy.Expr, net_mass_flow, dVdt, Q_flow
) -> sympy.Expr:
    """dT/dt [K/s] of an oil volume V [m³] at (p, T, ρ) gaining ``net_mass_flow`` [kg/s] and heat ``Q_flow`` [W]
    while its volume grows at ``dVdt`` [m³/s]: eq. 15, ρ·V·c_p·dT/dt = Q̇ + α_P·T·V·dp/dt, with eq. 8's
    dp/dt = β_T·[(ṁ − ρ·dV/dt)/(ρ·V) + α_P·dT/dt] substituted (the derivative of the density law at the
    volume's mass m = ρ·V), so no dp/dt is needed:

        dT/dt = [Q̇ + α_P·T·β_T·(ṁ − ρ·dV/dt)/ρ] / (ρ·V·(c_p − T·α_P²·β_T/ρ)),

    whose denominator holds c_v = c_p − T·α_P²·β_T/ρ (see require_stable_oil)."""
    props = oil.symbolic(p, T)
    beta, alpha, cp = props["beta"], props["alpha"], props["cp"]
    cv = cp - T * alpha**2 * beta / rho
    return (Q_flow + alpha * T * beta * (net_mass_flow - rho * dVdt) / rho) / (rho * V * cv)


def oil_pressure_equation(oil: HydraulicOil, p: sympy.Symbol, T: sympy.Expr, rho: sympy.Expr) -> Equation:
    """The oil law that fixes the pressure p [Pa] of a volume whose density ρ [kg/m³] its mass gives: the
    explicit inverse p(ρ, T) of pure oil, else ρ = ρ(p, T) (with air: a Newton block solves it for p)."""
    inverse = oil.pressure_symbolic(rho, T)
    if inverse is not None:
        return Equation(p, inverse, "pressure from the oil law (inverse of eq. 2)", check_units=False)
    return Equation(
        rho, oil.symbolic(p, T)["rho"], "density of the oil medium (eq. 2, solved for p)", check_units=False
    )


def mass_excess(oil: HydraulicOil, p: float, T: float, m: float) -> float:
    """The part [kg] of an oil mass m [kg] at (p [Pa], T [K]) that its pressure holds, m·p/β_T to first order
    (p at least 1 atm; β_T that of the pure oil where free air softens it): δp = β_T·δm/m, so an error
    rtol·(this) of the mass is a pressure error of rtol·p, the pressure state's own."""
    beta = max(float(oil.bulk_modulus(p, T)), oil.beta_T)
    return m * max(p, ATMOSPHERE) / beta


def reference_density(oil: HydraulicOil, p: float, T: float) -> float:
    """ρ_ref [kg/m³]: the density ρ(p, T) at (p [Pa], T [K]) less the part its pressure holds (mass_excess of
    one cubic metre), about the oil's density at zero pressure.  An oil volume V at density ρ then holds the
    mass excess m − ρ_ref·V ≈ m·p/β_T, whose error weight rtol·|m − ρ_ref·V| is a pressure error rtol·p."""
    rho = float(oil.density(p, T))
    return rho - mass_excess(oil, p, T, rho)


def temperature_excess(oil: HydraulicOil, p: float, T: float) -> float:
    """The temperature rise [K] that moves the pressure of oil held at its mass by p [Pa] at (p, T [K]):
    δp = α_P·β_T·δT, so p/(α_P·β_T) (1 K for the shipped oil at 1 MPa), or T where that is smaller."""
    sensitivity = float(oil.expansion(p, T)) * max(float(oil.bulk_modulus(p, T)), oil.beta_T)
    return min(T, max(p, ATMOSPHERE) / sensitivity)


#: the floor [Pa] of the pressure in mass_excess and temperature_excess
ATMOSPHERE = 101325.0


#: how every OilChamber is tracked unless its constructor says otherwise: "mass" (the default: states
#: q = (m − ρ_ref·V)/V_ref and dT = T − T_ref, the mass conserved by construction, the solver's weights those of a
#: pressure error rtol·p; see OilChamber) or "pressure" (states p and T, seed eq. 8 and 15 as written, the mass
#: m = ρ·V conserved to the integration tolerance only: 1.9e-4 in the naval quasi-static ramp).  Stiff oil
#: (β_T = 1e12 Pa) runs by mass because the excess is referred to the present volume: with the total mass as
#: the state the pressure followed the walls' positions with β_T·A/V, their weights rtol·|s| became pressure
#: errors of β_T·rtol·|s|·A/V, and CVODE stopped (max_num_steps) or drifted (naval drop 691 kN against 513 kN).
#: benchmarks/oil_state.py measures both.
OIL_STATE = "mass"
#: how a GasChamber's oil fill is tracked unless its constructor says otherwise: "mass" (the fill's mass a state,
#: conserved by construction; its volume follows from its density at the gas's pressure, one implicit pressure per
#: chamber, so the strut is a torn DAE, which CVODE integrates in C with the pressure solved inside) or "pressure"
#: (the liquid volume a state, an ODE).
LIQUID_STATE = "mass"
OIL_STATES = ("pressure", "mass")


def oil_state(state: str | None, owner: str, switch: str = "OIL_STATE") -> str:
    """The oil-state choice ``state`` (None: this module's ``switch``, OIL_STATE or LIQUID_STATE, read now), or a
    ParameterError naming ``owner``."""
    chosen = globals()[switch] if state is None else state
    if chosen not in OIL_STATES:
        raise ParameterError(f"{owner}: oil state must be one of {OIL_STATES}, got {chosen!r}")
    return chosen


class OilChamber(Component):
    """Compressible oil volume with a moving wall, flow ports and a heat port.

    ρ(p, T), β_T, α_P, c_p come from the ``oil`` medium (HydraulicOil).  ``state`` chooses what the
    solver integrates (default: the module's OIL_STATE):

    * ``"pressure"``: states p and T, seed eq. 8 and 15,
      dp/dt = β_T·[(ṁ − ρ·dV/dt)/(ρ·V) + α_P·dT/dt],  ρ·V·c_p·dT/dt = Q̇ + α_P·T·V·dp/dt;
      m = ρ(p, T)·V is reported and conserved to the integration tolerance.
    * ``"mass"``: states q = (m − ρ_ref·V)/V_ref and dT = T − T_ref: the mass in excess of the volume's
      present content at a constant reference density ρ_ref, per reference volume V_ref (the start volume),
      V_ref·dq/dt = ṁ_a + ṁ_b − ρ_ref·dV/dt, m = V_ref·q + ρ_ref·V, ρ = ρ_ref + V_ref·q/V, p from the oil law
      ρ(p, T) = ρ (the pure oil's explicit inverse; with air, whose law has none, a Newton block), and eq. 15
      with eq. 8 substituted (oil_temperature_rate).  Where the walls' positions are states the mass m is an
      affine function of the states (V is linear in them) whose rate is the port flows, so a network of
      chambers conserves its oil by construction: a linear invariant, which BDF with Newton keeps to
      round-off.  (A prescribed wall motion enters as the known source −ρ_ref·dV/dt, integrated to the
      solver's tolerance.)  Scaled so that the solver's error weights are pressure errors: ρ_ref is the start
      density less the part the start pressure holds (reference_density), so q ≈ ρ·p/β_T and rtol·|q| is a
      pressure error rtol·p, as the pressure state's (the nominal, ρ₀·1 atm/β_T, sets the absolute floor; a
      property of the oil alone, so a study's ``params=`` on V0 or p_start gives what a fresh build gives).
      At fixed q a wall's position moves p by p·A·δs/V only, and the invariant ties a position error to
      an error V_ref·δq = ρ_ref·A·δs, so the error test on q bounds the pressure error the position makes;
      with the total mass (or its excess over a constant reference) as the state the test saw that error
      only as rtol·|s|, a pressure error β_T·rtol·|s|·A/V, and stiff oil (β_T = 1e12 Pa) failed.  Likewise
      the temperature, which moves p by α_P·β_T·δT, is integrated as its excess dT over
      T_ref = T_start − p_start/(α_P·β_T) (temperature_excess).

    A stream entering at another enthalpy brings its enthalpy difference through the heat port (see
    Orifice), so eq. 15's inflow term is ṁ_in·(h_in − h) with the upwind enthalpy.  ``p_start``,
    ``T_start``: the initial pressure and temperature (start values of the states; with
    ``state="mass"`` parameters of the initial equations p = p_start, T = T_start, which fix the start
    mass at the walls' initial positions, so ``params=`` on them takes effect without recompiling).

    Parameters
    ----------
    V0 [m^3]: oil volume with the wall at s = 0
    area [m^2]: wall area (with ``area``)
    p_start [Pa]: initial pressure (``state="mass"``)
    T_start [K]: initial temperature (``state="mass"``)
    rho_ref [kg/m^3]: reference density: the start density less the part its pressure holds (``state="mass"``)
    V_ref [m^3]: the volume the mass excess is referred to: the start volume (``state="mass"``)
    T_ref [K]: reference temperature: T_start less the rise worth p_start at fixed mass (``state="mass"``)

    States
    ------
    p [Pa]: oil pressure (``state="pressure"``)
    q [kg/m^3]: oil mass excess per reference volume, (m − rho_ref·V)/V_ref (``state="mass"``)
    dT [K]: oil temperature excess T − T_ref (``state="mass"``)
    T [K]: oil temperature (``state="pressure"``)

    Variables
    ---------
    m [kg]: oil mass
    T [K]: oil temperature (``state="mass"``)
    p [Pa]: oil pressure (``state="mass"``)
    V [m^3]: oil volume
    rho [kg/m^3]: oil density

    Ports
    -----
    port_a (Hydraulic): flow port
    port_b (Hydraulic): flow port
    wall (Translational): moving wall (with ``area``; +s compresses for direction +1)
    housing (Translational): chamber body (with ``area``)
    heat (Thermal): heat exchange
    """

    def __init__(
        self,
        name: str,
        oil: HydraulicOil | None = None,
        V0: float = 1e-3,
        area: float | None = None,
        direction: int = 1,
        p_start: float = 1e5,
        T_start: float = 293.15,
        state: str | None = None,
    ) -> None:
        super().__init__(name)
        self.oil = oil or HydraulicOil()
        self.state = oil_state(state, name)
        self.V0 = self.parameter("V0", V0, "m^3", "oil volume with the wall at s = 0", positive=True)
        self.direction = 1 if direction >= 0 else -1
        # start values are not parameters, so nothing checked them: validate them like parameters
        self.p_start = ParamInfo("p_start", 0.0, "Pa", min=0.0).check(p_start, name)
        self.T_start = ParamInfo("T_start", 0.0, "K", min=0.0, min_inclusive=False).check(T_start, name)
        require_stable_oil(self.oil, self.p_start, self.T_start, name)
        self.walls = MovingWalls(self, {} if area is None else {"wall": WallSpec(area, self.direction)})
        if area is not None:
            self.area, self.wall, self.housing = self.walls["wall"].area, self.walls["wall"].port, self.walls.housing
        self.port_a = self.port("port_a", Hydraulic, "flow port")
        self.port_b = self.port("port_b", Hydraulic, "flow port")
        self.heat = self.port("heat", Thermal, "heat exchange")
        by_mass = self.state == "mass"
        if by_mass:
            self.p_start_parameter = self.parameter("p_start", self.p_start, "Pa", "initial pressure", nonnegative=True)
            self.T_start_parameter = self.parameter("T_start", self.T_start, "K", "initial temperature", positive=True)
        V_start = self.walls.initial_volume(V0)
        m_start = float(self.oil.density(self.p_start, self.T_start)) * V_start
        self.p = self.variable("p", "Pa", "oil pressure", start=self.p_start, state_priority=0 if by_mass else 1)
        self.T = self.variable(
            "T", "K", "oil temperature", start=self.T_start, min=0.0, state_priority=0 if by_mass else 1
        )
        self.m = self.variable("m", "kg", "oil mass", start=m_start if by_mass else None, min=0.0)
        self.V = self.variable("V", "m^3", "oil volume", min=0.0)
        if by_mass:
            self._excess_states(m_start, V_start)
        self.rho = self.variable("rho", "kg/m^3", "oil density", min=0.0)

    def _excess_states(self, m_start: float, V_start: float) -> None:
        """The states q = (m − ρ_ref·V)/V_ref, dT = T − T_ref of ``state="mass"`` (see reference_density,
        temperature_excess); their nominals are the oil's alone (at 1 atm and its T0)."""
        oil, p, T = self.oil, self.p_start, self.T_start
        rho_ref, dT_start = reference_density(oil, p, T), temperature_excess(oil, p, T)
        self.rho_ref = self.parameter("rho_ref", rho_ref, "kg/m^3", "reference density", positive=True)
        self.V_ref = self.parameter("V_ref", V_start, "m^3", "volume the mass excess is referred to", positive=True)
        self.T_ref = self.parameter("T_ref", T - dT_start, "K", "reference temperature", nonnegative=True)
        self.q = self.variable(
            "q",
            "kg/m^3",
            "oil mass excess per reference volume (m - rho_ref V)/V_ref",
            start=(m_start - rho_ref * V_start) / V_start,
            state_priority=1,
            nominal=mass_excess(oil, ATMOSPHERE, oil.T0, float(oil.density(ATMOSPHERE, oil.T0))),
        )
        self.dT = self.variable(
            "dT",
            "K",
            "oil temperature excess T - T_ref",
            start=dT_start,
            state_priority=1,
            nominal=temperature_excess(oil, ATMOSPHERE, oil.T0),
        )

    def port_density(self, port):
        """Density [kg/m³] of the oil at a flow port: the chamber's (energy audit's flow work)."""
        return self.rho

    def equations(self) -> list:
        m_flow = self.port_a.m_flow + self.port_b.m_flow
        common = self.walls.force_equations(self.p) + [
            sympy.Eq(self.V, self.walls.volume(self.V0)),
            sympy.Eq(self.port_a.p, self.p),
            sympy.Eq(self.port_b.p, self.p),
            sympy.Eq(self.heat.T, self.T),
        ]
        return common + (self._mass_equations(m_flow) if self.state == "mass" else self._pressure_equations(m_flow))

    def _pressure_equations(self, m_flow: sympy.Expr) -> list:
        """States (p, T): eq. 8 and 15 as the seed writes them; the mass is reported."""
        props = self.oil.symbolic(self.p, self.T)
        beta, alpha, cp = props["beta"], props["alpha"], props["cp"]
        return [
            Equation(self.rho, props["rho"], "density of the oil medium", check_units=False),
            sympy.Eq(self.m, self.rho * self.V),
            Equation(
                der(self.p),
                beta * ((m_flow - self.rho * self.walls.rate()) / (self.rho * self.V) + alpha * der(self.T)),
                "pressure dynamics (eq. 8)",
                check_units=False,
            ),
            Equation(
                self.rho * self.V * cp * der(self.T),
                self.heat.Q_flow + alpha * self.T * self.V * der(self.p),
                "temperature dynamics (eq. 15)",
                check_units=False,
            ),
        ]

    def _mass_equations(self, m_flow: sympy.Expr) -> list:
        """States (q, dT): the mass balance, the oil law solved for p, eq. 15 with eq. 8 substituted."""
        dVdt = self.walls.rate()
        dTdt = oil_temperature_rate(self.oil, self.p, self.T, self.rho, self.V, m_flow, dVdt, self.heat.Q_flow)
        return [
            Equation(self.V_ref * der(self.q), m_flow - self.rho_ref * dVdt, "mass balance, in excess of rho_ref V"),
            sympy.Eq(self.m, self.V_ref * self.q + self.rho_ref * self.V),
            sympy.Eq(self.rho, self.rho_ref + self.V_ref * self.q / self.V),
            oil_pressure_equation(self.oil, self.p, self.T, self.rho),
            sympy.Eq(self.T, self.T_ref + self.dT),
            Equation(
                der(self.dT),
                dTdt,
                "temperature dynamics (eq. 15, pressure dynamics (eq. 8) substituted)",
                check_units=False,
            ),
        ]

    def initial_equations(self) -> list:
        """With ``state="mass"``: the start pressure and temperature fix the start mass (at the walls'
        initial positions)."""
        if self.state != "mass":
            return []
        return [sympy.Eq(self.p, self.p_start_parameter), sympy.Eq(self.T, self.T_start_parameter)]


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
    A_flow = A_recoil + (A − A_recoil)·w(Δp) with the smooth check_valve_weight w over valve_dp.

    With an ``oil`` medium the density is the upstream oil's, ρ(p_u, T_u), read through the
    thermal ports heat_a and heat_b (connected to the two oil volumes' heat ports), and the
    stream's enthalpy is carried upwind: the downstream volume receives ṁ·(h_u − h_d)
    through its heat port, which holds the dissipated power ṁ·Δp/ρ (eq. 15's inflow term).
    The upstream state is blended with w(Δp), so a reversal at rest generates no event.

    Parameters
    ----------
    Cd [1]: discharge coefficient
    rho [kg/m^3]: liquid density (without an ``oil`` medium)
    dp_transition [Pa]: laminar transition pressure
    A0 [m^2]: flow area (constant pin)
    A_ext [m^2]: area at zero stroke (linear pin)
    A_comp [m^2]: area at full stroke (linear pin)
    stroke [m]: metering-pin length (linear pin)
    recoil_area [m^2]: flow area from b to a (with ``recoil_area``)
    valve_dp [Pa]: pressure drop over which the check valve opens (with ``recoil_area``; the
        default 0.1 MPa keeps the conductance smooth at creep speed, where Δp is a few pascal)

    Variables
    ---------
    m_flow [kg/s]: mass flow from port_a to port_b
    dp [Pa]: pressure drop p_a − p_b
    A [m^2]: metering-pin net area
    A_flow [m^2]: area open to the flow (A without a recoil path)
    x [m]: stroke seen by the metering pin (stroke-dependent pins)
    rho_up [kg/m^3]: upstream density (with ``oil``)
    enthalpy_flow [W]: ṁ·(h_a − h_b) delivered to the downstream oil (with ``oil``)

    Ports
    -----
    port_a (Hydraulic): inlet in compression
    port_b (Hydraulic): outlet in compression
    stroke_a (Translational): force-free stroke sensing, cylinder side (stroke-dependent pins)
    stroke_b (Translational): force-free stroke sensing, piston side (x = s_b − s_a)
    heat_a (Thermal): the oil at port_a (with ``oil``)
    heat_b (Thermal): the oil at port_b (with ``oil``)
    """

    def __init__(self, name, pin=None, Cd=0.7, rho=850.0, dp_transition=1e3, recoil_area=None, oil=None, valve_dp=1e5):
        super().__init__(name)
        self.pin = pin or MeteringPin.constant(1e-5)
        self.oil = oil
        self.Cd = self.parameter("Cd", Cd, "1", "discharge coefficient", positive=True, max=1.0)
        if oil is None:
            self.rho = self.parameter("rho", rho, "kg/m^3", "liquid density", positive=True)
        else:
            self.heat_a = self.port("heat_a", Thermal, "the oil at port_a")
            self.heat_b = self.port("heat_b", Thermal, "the oil at port_b")
            self.rho = self.variable("rho_up", "kg/m^3", "upstream density", min=0.0)
            self.enthalpy_flow = self.variable("enthalpy_flow", "W", "m_flow (h_a - h_b) to the downstream oil")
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
            self.valve_dp = self.parameter("valve_dp", valve_dp, "Pa", "check-valve transition pressure", positive=True)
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

    def port_density(self, port):
        """Density [kg/m³] of the oil at ``port``: at its own pressure and its volume's temperature
        (with ``oil``), so the energy audit's flow work matches the volume's; else ``rho``."""
        if self.oil is None:
            return self.rho
        heat = self.heat_a if port is self.port_a else self.heat_b
        return self.oil.symbolic(port.p, heat.T)["rho"]

    def dissipated_power(self):
        """Throttling loss ṁ·Δp/ρ_upstream ≥ 0 [W] (energy audit; the rest of the flow work, the
        oil's change to the downstream density, is booked as the orifice's stored energy)."""
        return self.m_flow * self.dp / self.rho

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
        return self.recoil_area + (self.A - self.recoil_area) * check_valve_weight(self.dp, self.valve_dp)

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
        return eqs + (self.upwind_equations() if self.oil is not None else [])

    def upwind_equations(self) -> list:
        """Upstream density and the enthalpy flow, each volume's share by the flow direction."""
        w = check_valve_weight(self.dp, self.dp_transition)
        (p_a, T_a), (p_b, T_b) = (self.port_a.p, self.heat_a.T), (self.port_b.p, self.heat_b.T)
        rho_a, rho_b = self.oil.symbolic(p_a, T_a)["rho"], self.oil.symbolic(p_b, T_b)["rho"]
        dh = w * oil_enthalpy_difference(self.oil, p_a, T_a, p_b, T_b, rho_a) + (1 - w) * (
            -oil_enthalpy_difference(self.oil, p_b, T_b, p_a, T_a, rho_b)
        )
        return [
            Equation(self.rho, w * rho_a + (1 - w) * rho_b, "upstream oil density", check_units=False),
            Equation(self.enthalpy_flow, self.m_flow * dh, "enthalpy carried upwind", check_units=False),
            # flowing a -> b the stream heats b; flowing b -> a it heats a (through ports: into the orifice)
            sympy.Eq(self.heat_b.Q_flow, -w * self.enthalpy_flow),
            sympy.Eq(self.heat_a.Q_flow, -(1 - w) * self.enthalpy_flow),
        ]
