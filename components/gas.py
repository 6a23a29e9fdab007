"""Gas chambers: the internal-energy model with any equation of state, and the
polytropic model for comparison.

Internal-energy model (seed paper eq. 16–25, written in the equivalent states
(m, T) with p explicit from the EOS at v = V/m):

    m·c_v·dT/dt = Σṁᵢ(hᵢ − h) + Q̇ − T·(∂p/∂T)_v·(dV/dt − v·ṁ),   dm/dt = ṁ

It follows from u = u(T, v): du = c_v dT + (T(∂p/∂T)_v − p) dv, with
d(mu) = h ṁ + Q̇ − p dV and m dv = dV − v dm.  For a closed chamber (ṁ = 0)
it reduces to m c_v dT/dt = Q̇ − T(∂p/∂T)_v dV/dt, which is isentropic when
Q̇ = 0 (ds = c_v/T dT + (∂p/∂T)_v dv = 0).
"""

from __future__ import annotations

import sympy
from bondsim.components.media import HelmholtzEOS, HydraulicOil, make_eos

from bondsim import Component, Equation, Hydraulic, MediumRangeError, ParameterError, Thermal, der
from bondsim.symbols import ParamInfo

from .hydraulic import adiabatic_bulk_modulus, oil_state, require_stable_oil
from .volumes import MovingWalls, WallSpec


class GasChamber(Component):
    """Gas volume with moving walls, an optional oil fill, and heat ports; internal-energy
    model (m, T) with a replaceable EOS.

    The gas mass m is a state fixed by the initial equations p = p0, T = T0 (so ``params=``
    on p0 or T0 takes effect without recompiling); its start value is the EOS density at
    the declared p0, T0 times the initial gas volume.  With ``liquid=True`` the chamber
    also holds compressible oil (the ``oil`` medium at the chamber's pressure and the oil's own
    temperature T_liquid, eq. 15), tracked as ``liquid_state`` says (default: hydraulic.LIQUID_STATE):

    * ``"pressure"``: states V_liquid and T_liquid; m_liquid = ρ(p, T_liquid)·V_liquid is
      reported and conserved to the integration tolerance (an ODE).
    * ``"mass"``: states m_liquid and T_liquid; the liquid port's mass flow fills it,
      dm_liquid/dt = ṁ_liquid, so the oil is conserved by construction, and its volume follows
      from the oil law, V_liquid = m_liquid/ρ(p, T_liquid).  Gas and oil share the pressure:
      p = p_EOS(T, V/m) with V = V_walls − m_liquid/ρ(p, T_liquid) is one implicit equation in p,
      a Newton block (the model becomes a torn DAE; CVODE integrates it in C, solving p inside every
      evaluation, see docs/solvers.md "Torn DAEs in C").  The default.

    Their volume rates split by their stiffnesses: with K_s the gas's adiabatic modulus
    −v·((∂p/∂v)_T − T·(∂p/∂T)_v²/c_v) and β_s the oil's,

        dp/dt·(1 + K_s·V_liquid/(V·β_s)) = (∂p/∂T)_v·Q̇/(m·c_v) − K_s/V·(dV_walls/dt − D0),
        dV_liquid/dt = D0 − V_liquid·(dp/dt)/β_s,   D0 = ṁ_liquid/ρ_l + α_P·Q̇_l/(ρ_l·c_p),
        m·c_v·dT/dt = Q̇ − T·(∂p/∂T)_v·dV/dt,   dV/dt = dV_walls/dt − dV_liquid/dt

    (the first law of the gas, eq. 16–25, with eq. 8 and 15 of the oil; dV_liquid/dt is the
    derivative of V_liquid = m_liquid/ρ(p, T_liquid) along eq. 15, so with the mass tracked dp/dt
    is the derivative of the Newton block's p).  Gas and oil exchange Q̇_go = G_gas_liquid·(T − T_liquid).

    Parameters
    ----------
    V0 [m^3]: chamber volume with the walls at 0 (gas + initial oil)
    p0 [Pa]: precharge pressure
    T0 [K]: precharge temperature
    area [m^2]: area of the wall ``wall`` (with ``area``)
    area_<name> [m^2]: area of each further wall in ``walls``
    V_liquid0 [m^3]: initial oil volume (with ``liquid``)
    G_gas_liquid [W/K]: gas–oil heat conductance (with ``liquid``)

    States
    ------
    m [kg]: gas mass
    T [K]: gas temperature
    V_liquid [m^3]: oil volume (with ``liquid``, ``liquid_state="pressure"``)
    m_liquid [kg]: oil mass (with ``liquid``, ``liquid_state="mass"``)
    T_liquid [K]: oil temperature (with ``liquid``)

    Variables
    ---------
    V [m^3]: gas volume
    v [m^3/kg]: specific volume
    p [Pa]: pressure
    u [J/kg]: specific internal energy
    s_gas [J/(kg*K)]: specific entropy (EOS reference)
    m_liquid [kg]: oil mass (with ``liquid``, ``liquid_state="pressure"``)
    V_liquid [m^3]: oil volume (with ``liquid``, ``liquid_state="mass"``)
    rho_liquid [kg/m^3]: oil density (with ``liquid``)
    dpdt [Pa/s]: pressure rate (with ``liquid``)
    Q_gas_liquid [W]: heat from the gas to the oil (with ``liquid``)

    Ports
    -----
    wall (Translational): moving wall (with ``area``; V = V0 − A·(wall.s − housing.s))
    <name> (Translational): each further wall in ``walls``
    housing (Translational): chamber body (with walls)
    heat (Thermal): gas heat exchange with the wall
    liquid (Hydraulic): oil entering the chamber (with ``liquid``)
    heat_liquid (Thermal): the oil's heat exchange (with ``liquid``)

    ``walls={name: WallSpec(area, direction, s0)}`` (or tuples) adds walls; ``direction`` +1:
    wall motion in +s compresses; ``wall_s0`` [m] the initial position of ``wall``.
    ``eos``: an EOS object or short name ("ideal", "vdw", "rks", "pr", "span");
    ``inline_eos``: True to write the EOS expressions into the equations, False to call
    them as compiled functions (default: inline when they are small).  ``oil``: the
    HydraulicOil of the fill (default: HydraulicOil(rho0=liquid_density)).
    """

    def __init__(
        self,
        name,
        eos="ideal",
        V0=1e-3,
        p0=1e6,
        T0=293.15,
        area=None,
        direction=1,
        wall_s0=0.0,
        liquid=False,
        liquid_density=850.0,
        walls=None,
        inline_eos=None,
        oil=None,
        V_liquid0=1e-5,
        G_gas_liquid=0.0,
        liquid_state: str | None = None,
    ):
        super().__init__(name)
        self.inline_eos = inline_eos
        self.eos: HelmholtzEOS = make_eos(eos)
        self.V0 = self.parameter("V0", V0, "m^3", "chamber volume with the walls at 0", positive=True)
        self.p0 = self.parameter("p0", p0, "Pa", "precharge pressure", positive=True)
        self.T0 = self.parameter("T0", T0, "K", "precharge temperature", positive=True)
        spec = dict(walls or {})
        if area is not None:
            spec = {"wall": WallSpec(area, direction, wall_s0), **spec}
        self.walls = MovingWalls(self, spec)
        self.housing = self.walls.housing
        self.wall = self.walls["wall"].port if "wall" in self.walls else None
        self.has_liquid = liquid
        V_gas = self.walls.initial_volume(self.parameters["V0"].value)
        if liquid:
            self.liquid_state = oil_state(liquid_state, name, "LIQUID_STATE")
            V_gas -= self._declare_liquid(oil, liquid_density, V_liquid0, G_gas_liquid)
            if not V_gas > 0:
                raise ParameterError(f"{name}: V_liquid0 fills the whole chamber (gas volume {V_gas} m^3)")
        self.heat = self.port("heat", Thermal, "gas heat exchange with the wall")
        m_start = self._precharge_density() * V_gas
        self.m = self.variable("m", "kg", "gas mass", start=m_start, min=0.0, state_priority=1)
        T_start = self.parameters["T0"].value
        bounds = self.eos.validity.bounds()  # the EOS's declared range: a simulation leaving it stops
        T_min, T_max = bounds["T"]
        self.T = self.variable("T", "K", "gas temperature", start=T_start, min=T_min, max=T_max, state_priority=1)
        self.V = self.variable("V", "m^3", "gas volume", min=0.0)
        self.v = self.variable("v", "m^3/kg", "specific volume", min=self.eos.v_min)
        # (over oil, p is the Newton unknown of the pressure equation: the precharge is its first guess)
        p_guess = self.parameters["p0"].value if self.oil_by_mass else None
        self.p = self.variable("p", "Pa", "gas pressure", start=p_guess, max=bounds["p"][1])
        self.u = self.variable("u", "J/kg", "specific internal energy")
        self.s_gas = self.variable("s_gas", "J/(kg*K)", "specific entropy (EOS reference)")

    def _precharge_density(self) -> float:
        # an impossible precharge (outside the EOS's range) must name this chamber and its parameters
        p0, T0 = self.parameters["p0"].value, self.parameters["T0"].value
        try:
            return float(self.eos.density(p0, T0))
        except MediumRangeError as exc:
            raise MediumRangeError(
                f"{self.name}: precharge state p0 = {p0} Pa, T0 = {T0} K is outside "
                f"the range of the {self.eos.name} EOS: {exc}"
            ) from exc

    def _declare_liquid(self, oil, liquid_density, V_liquid0, G_gas_liquid) -> float:
        """Oil fill: medium, parameters, ports and states; returns the initial oil volume [m³]."""
        if oil is None:
            rho0 = ParamInfo("liquid_density", 0.0, "kg/m^3", min=0.0, min_inclusive=False).check(
                liquid_density, self.name
            )
            oil = HydraulicOil(rho0=rho0)
        self.oil = oil
        require_stable_oil(oil, self.parameters["p0"].value, self.parameters["T0"].value, self.name)
        self.V_liquid0 = self.parameter("V_liquid0", V_liquid0, "m^3", "initial oil volume", positive=True)
        self.G_gas_liquid = self.parameter(
            "G_gas_liquid", G_gas_liquid, "W/K", "gas-oil heat conductance", nonnegative=True
        )
        self.liquid = self.port("liquid", Hydraulic, "oil entering the chamber")
        self.heat_liquid = self.port("heat_liquid", Thermal, "heat exchange of the oil")
        V_l = self.parameters["V_liquid0"].value
        T0 = self.parameters["T0"].value
        by_mass = self.liquid_state == "mass"
        m_l = float(oil.density(self.parameters["p0"].value, T0)) * V_l
        self.m_liquid = self.variable(
            "m_liquid", "kg", "oil mass", start=m_l if by_mass else None, min=0.0, state_priority=1 if by_mass else 0
        )
        self.V_liquid = self.variable(
            "V_liquid", "m^3", "oil volume", start=V_l, min=0.0, state_priority=0 if by_mass else 1
        )
        self.T_liquid = self.variable("T_liquid", "K", "oil temperature", start=T0, min=0.0, state_priority=1)
        self.rho_liquid = self.variable("rho_liquid", "kg/m^3", "oil density", min=0.0)
        self.dpdt = self.variable("dpdt", "Pa/s", "pressure rate")
        self.Q_gas_liquid = self.variable("Q_gas_liquid", "W", "heat from the gas to the oil")
        return V_l

    @property
    def oil_by_mass(self) -> bool:
        """True with an oil fill tracked by its mass (``liquid_state="mass"``)."""
        return self.has_liquid and self.liquid_state == "mass"

    def port_density(self, port):
        """Density [kg/m³] of the oil at the liquid port (energy audit's flow work)."""
        return self.rho_liquid

    def stored_energy(self):
        """Internal energy m·u [J] of the gas (energy audit; with an oil fill the stored energy
        is the work in less the gas's heat loss, which also holds the oil's compression)."""
        return None if self.has_liquid else self.m * self.u

    def dissipated_power(self):
        """Heat the gas loses through its heat port (and to its oil) [W] (energy audit)."""
        return -(self.heat.Q_flow - (self.Q_gas_liquid if self.has_liquid else 0))

    def volume_rate(self) -> sympy.Expr:
        """dV/dt [m³/s] of the gas: the walls' rate less the oil's."""
        rate = self.walls.rate()
        if not self.has_liquid:
            return rate
        return rate - (self._liquid_volume_rate() if self.oil_by_mass else der(self.V_liquid))

    def _oil_supply(self) -> sympy.Expr:
        """D0 = ṁ_liquid/ρ_l + α_P·Q̇_l/(ρ_l·c_p) [m³/s]: the oil volume's rate at constant pressure."""
        oil_props = self.oil.symbolic(self.p, self.T_liquid)
        Q_l = self.heat_liquid.Q_flow + self.Q_gas_liquid
        return (self.liquid.m_flow + oil_props["alpha"] * Q_l / oil_props["cp"]) / self.rho_liquid

    def _liquid_volume_rate(self) -> sympy.Expr:
        """dV_liquid/dt [m³/s] = D0 − V_liquid·(dp/dt)/β_s: the derivative of V_liquid = m_liquid/ρ(p, T_liquid)
        along dm_liquid/dt = ṁ_liquid and eq. 15 (D0: _oil_supply); the state equation of V_liquid when
        the oil is tracked by its volume."""
        beta_s = adiabatic_bulk_modulus(self.oil, self.p, self.T_liquid, self.rho_liquid)
        return self._oil_supply() - self.V_liquid * self.dpdt / beta_s

    def _properties(self) -> dict:
        # small EOS inline (readable LaTeX); large ones (Span) as opaque compiled functions
        inline = self.inline_eos if self.inline_eos is not None else self.eos.is_compact
        return (self.eos.symbolic if inline else self.eos.property_functions)(self.T, self.v)

    def equations(self):
        props = self._properties()
        medium = f"{self.eos.name} EOS"
        volume = self.walls.volume(self.V0) - (self.V_liquid if self.has_liquid else 0)
        Q_gas = self.heat.Q_flow - (self.Q_gas_liquid if self.has_liquid else 0)
        eqs = self.walls.force_equations(self.p) + [
            sympy.Eq(self.V, volume),
            sympy.Eq(self.v, self.V / self.m),
            self._pressure_equation(props["p"], medium),
            Equation(self.u, props["u"], f"internal energy from the {medium}", check_units=False),
            Equation(self.s_gas, props["s"], f"entropy from the {medium}", check_units=False),
            sympy.Eq(der(self.m), 0),
            # first law (eq. 16-25 in (m, T) form)
            Equation(
                self.m * props["cv"] * der(self.T),
                Q_gas - self.T * props["dpdT_v"] * self.volume_rate(),
                "first law (internal energy)",
                check_units=False,
            ),
            sympy.Eq(self.heat.T, self.T),
        ]
        return eqs + (self._liquid_equations(props, Q_gas) if self.has_liquid else [])

    def _pressure_equation(self, p_eos: sympy.Expr, medium: str) -> Equation:
        """p from the EOS at v = V/m; over an oil fill with the gas volume written out,
        V = V_walls − m_liquid/ρ(p, T_liquid), so that the loop p → V_liquid → V → v → p is this one
        implicit equation in p (one Newton unknown) and V_liquid, V, v follow from p explicitly."""
        if not self.oil_by_mass:
            return Equation(self.p, p_eos, f"pressure from the {medium}", check_units=False)
        rho_l = self.oil.symbolic(self.p, self.T_liquid)["rho"]
        v_gas = (self.walls.volume(self.V0) - self.m_liquid / rho_l) / self.m
        return Equation(
            self.p, p_eos.xreplace({self.v: v_gas}), f"pressure from the {medium} over the oil", check_units=False
        )

    def _liquid_equations(self, props: dict, Q_gas: sympy.Expr) -> list:
        oil, p, T_l, rho_l = self.oil, self.p, self.T_liquid, self.rho_liquid
        oil_props = oil.symbolic(p, T_l)
        beta_s = adiabatic_bulk_modulus(oil, p, T_l, rho_l)
        K_s = -self.v * (props["dpdv_T"] - self.T * props["dpdT_v"] ** 2 / props["cv"])
        Q_l = self.heat_liquid.Q_flow + self.Q_gas_liquid
        stiff = 1 + K_s * self.V_liquid / (self.V * beta_s)
        if self.oil_by_mass:  # the mass balance; the volume follows from the oil law
            tracking = [
                sympy.Eq(der(self.m_liquid), self.liquid.m_flow),
                sympy.Eq(self.V_liquid * rho_l, self.m_liquid),
            ]
        else:  # the volume's rate (eq. 8 and 15 with the gas in series); the mass is reported
            tracking = [
                sympy.Eq(self.m_liquid, rho_l * self.V_liquid),
                Equation(der(self.V_liquid), self._liquid_volume_rate(), "oil volume rate", check_units=False),
            ]
        return tracking + [
            Equation(rho_l, oil_props["rho"], "density of the oil medium", check_units=False),
            Equation(
                self.m_liquid * oil_props["cp"] * der(T_l),
                Q_l + oil_props["alpha"] * T_l * self.V_liquid * self.dpdt,
                "oil temperature (eq. 15)",
                check_units=False,
            ),
            Equation(
                self.dpdt * stiff,
                props["dpdT_v"] * Q_gas / (self.m * props["cv"])
                - K_s / self.V * (self.walls.rate() - self._oil_supply()),
                "pressure rate of gas and oil in series",
                check_units=False,
            ),
            sympy.Eq(self.Q_gas_liquid, self.G_gas_liquid * (self.T - T_l)),
            sympy.Eq(self.liquid.p, p),
            sympy.Eq(self.heat_liquid.T, T_l),
        ]

    def initial_equations(self):
        """The precharge state fixes the gas mass (and the oil's mass at its volume)."""
        eqs = [sympy.Eq(self.p, self.p0), sympy.Eq(self.T, self.T0)]
        if self.has_liquid:
            eqs += [sympy.Eq(self.T_liquid, self.T0), sympy.Eq(self.V_liquid, self.V_liquid0)]
        return eqs


class PolytropicGasChamber(Component):
    """Gas spring p·V^n = p0·V0^n (no energy equation).

    Parameters
    ----------
    V0 [m^3]: gas volume with the wall at s = 0
    p0 [Pa]: pressure at V0
    area [m^2]: wall area
    n [1]: polytropic exponent

    Variables
    ---------
    V [m^3]: gas volume
    p [Pa]: gas pressure

    Ports
    -----
    wall (Translational): moving wall (relative to s = 0; direction +1: +s compresses)
    """

    def __init__(self, name, V0=1e-3, p0=1e6, area=1e-3, n=1.3, direction=1):
        super().__init__(name)
        self.V0 = self.parameter("V0", V0, "m^3", "gas volume with the wall at s = 0", positive=True)
        self.p0 = self.parameter("p0", p0, "Pa", "pressure at V0", positive=True)
        self.direction = 1 if direction >= 0 else -1
        self.walls = MovingWalls(self, {"wall": WallSpec(area, self.direction)}, housing=False)
        self.area, self.wall = self.walls["wall"].area, self.walls["wall"].port
        self.n = self.parameter("n", n, "1", "polytropic exponent", positive=True)
        self.V = self.variable("V", "m^3", "gas volume", min=0.0)
        self.p = self.variable("p", "Pa", "gas pressure")

    def equations(self):
        return self.walls.force_equations(self.p) + [
            sympy.Eq(self.V, self.walls.volume(self.V0)),
            sympy.Eq(self.p, self.p0 * (self.V0 / self.V) ** self.n),
        ]
