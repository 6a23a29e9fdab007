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
from bondsim.components.media import HelmholtzEOS, make_eos

from bondsim import Component, Equation, Hydraulic, MediumRangeError, Thermal, Translational, der


class GasChamber(Component):
    """Closed gas volume with a moving wall, an optional liquid inflow, and a
    heat port; internal-energy model with a replaceable EOS.

    Parameters: V0 [m³] gas volume with the walls at 0 (relative to the
    housing) and no liquid in; area [m²] wall area; direction (+1: wall motion
    in +s compresses the gas, −1: expands it); ``walls={name: (area, direction,
    s0)}`` adds further walls, each its own port; p0 [Pa], T0 [K] precharge state (at the initial wall
    position wall_s0 [m]) which fixes the gas mass m [kg]; liquid_density
    [kg/m³] of liquid entering through ``liquid`` (it displaces gas).
    eos: an EOS object or short name ("ideal", "vdw", "rks", "pr", "span");
    inline_eos: True to write the EOS expressions into the equations, False
    to call them as compiled functions (default: inline when they are small).
    States: T [K] (and V_liquid [m³] with a liquid port).
    Variables: V [m³], v [m³/kg], p [Pa], s_gas [J/(kg·K)] specific entropy, u [J/kg].
    Ports: wall and housing (translational, if area is given; V = V0 − A·(wall.s − housing.s)),
    one port per extra wall, heat (thermal),
    liquid (hydraulic, if liquid=True).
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
    ):
        super().__init__(name)
        self.inline_eos = inline_eos
        self.eos: HelmholtzEOS = make_eos(eos)
        self.V0 = self.parameter("V0", V0, "m^3", "gas volume with the walls at 0 and no liquid in", positive=True)
        self.p0 = self.parameter("p0", p0, "Pa", "precharge pressure", positive=True)
        self.T0 = self.parameter("T0", T0, "K", "precharge temperature", positive=True)
        # walls: name -> (area symbol, direction, port); all move relative to one housing port
        spec = dict(walls or {})
        if area is not None:
            spec = {"wall": (area, direction, wall_s0), **spec}
        self.walls = {}
        V_init = self.parameters["V0"].value
        for wname, (w_area, w_dir, w_s0) in spec.items():
            pname = "area" if wname == "wall" else f"area_{wname}"
            sym = self.parameter(pname, w_area, "m^2", f"area of the moving wall {wname}", positive=True)
            sign = 1 if w_dir >= 0 else -1
            self.walls[wname] = (sym, sign, self.port(wname, Translational, f"moving wall {wname}"))
            V_init -= sign * float(w_area) * float(w_s0)
        if self.walls:
            self.housing = self.port("housing", Translational, "chamber body (walls move relative to it)")
            self.wall = self.walls.get("wall", (None, None, None))[2]
        if V_init <= 0:
            from bondsim import ParameterError

            raise ParameterError(f"{name}: initial gas volume {V_init} m^3 must be positive")
        # an impossible precharge (outside the EOS's range) must name this chamber and its
        # parameters, not only the EOS (the bare MediumRangeError did not say which chamber)
        p0_val, T0_val = self.parameters["p0"].value, self.parameters["T0"].value
        try:
            rho0 = float(self.eos.density(p0_val, T0_val))
        except MediumRangeError as exc:
            raise MediumRangeError(
                f"{name}: precharge state p0 = {p0_val} Pa, T0 = {T0_val} K is outside "
                f"the range of the {self.eos.name} EOS: {exc}"
            ) from exc
        self.m = self.parameter("m", rho0 * V_init, "kg", "gas mass (from the precharge state)", positive=True)
        self.heat = self.port("heat", Thermal, "wall heat exchange")
        bounds = self.eos.validity.bounds()  # the EOS's declared range: a simulation leaving it stops
        T_min, T_max = bounds["T"]
        self.T = self.variable(
            "T", "K", "gas temperature", start=self.parameters["T0"].value, min=T_min, max=T_max, state_priority=1
        )
        self.V = self.variable("V", "m^3", "gas volume", min=0.0)
        self.v = self.variable("v", "m^3/kg", "specific volume", min=self.eos.v_min)
        self.p = self.variable("p", "Pa", "gas pressure", max=bounds["p"][1])
        self.u = self.variable("u", "J/kg", "specific internal energy")
        self.s_gas = self.variable("s_gas", "J/(kg*K)", "specific entropy (EOS reference)")
        self.has_liquid = liquid
        if liquid:
            self.rho_liquid = self.parameter(
                "liquid_density", liquid_density, "kg/m^3", "density of the liquid displacing gas", positive=True
            )
            self.liquid = self.port("liquid", Hydraulic, "liquid entering the chamber")
            self.V_liquid = self.variable("V_liquid", "m^3", "liquid volume in the chamber", start=0.0)

    def volume_rate(self):
        """dV/dt [m³/s] from the wall and the liquid inflow."""
        rate = sympy.Integer(0)
        for area, sign, port in self.walls.values():
            rate -= sign * area * (der(port.s) - der(self.housing.s))
        if self.has_liquid:
            rate -= self.liquid.m_flow / self.rho_liquid
        return rate

    def equations(self):
        # small EOS inline (readable LaTeX); large ones (Span) as opaque compiled functions
        inline = self.inline_eos if self.inline_eos is not None else self.eos.is_compact
        props = (self.eos.symbolic if inline else self.eos.property_functions)(self.T, self.v)
        volume = self.V0
        eqs = []
        housing_force = sympy.Integer(0)
        for area, sign, port in self.walls.values():
            volume = volume - sign * area * (port.s - self.housing.s)
            # the gas pushes each wall against its compression direction, the housing back
            eqs.append(sympy.Eq(port.f, sign * self.p * area))
            housing_force -= sign * self.p * area
        if self.walls:
            eqs.append(sympy.Eq(self.housing.f, housing_force))
        if self.has_liquid:
            volume = volume - self.V_liquid
            eqs += [sympy.Eq(der(self.V_liquid), self.liquid.m_flow / self.rho_liquid), sympy.Eq(self.liquid.p, self.p)]
        medium = f"{self.eos.name} EOS"
        eqs += [
            sympy.Eq(self.V, volume),
            sympy.Eq(self.v, self.V / self.m),
            Equation(self.p, props["p"], f"pressure from the {medium}", check_units=False),
            Equation(self.u, props["u"], f"internal energy from the {medium}", check_units=False),
            Equation(self.s_gas, props["s"], f"entropy from the {medium}", check_units=False),
            # first law, closed chamber (eq. 16-25 in (m, T) form)
            Equation(
                self.m * props["cv"] * der(self.T),
                self.heat.Q_flow - self.T * props["dpdT_v"] * self.volume_rate(),
                "first law (internal energy)",
                check_units=False,
            ),
            sympy.Eq(self.heat.T, self.T),
        ]
        return eqs


class PolytropicGasChamber(Component):
    """Gas spring p·V^n = p0·V_init^n (no energy equation).

    Parameters: V0 [m³], area [m²], p0 [Pa], n [-] polytropic exponent.
    Variables: V [m³], p [Pa].  Ports: wall (translational).
    """

    def __init__(self, name, V0=1e-3, p0=1e6, area=1e-3, n=1.3, direction=1):
        super().__init__(name)
        self.V0 = self.parameter("V0", V0, "m^3", "gas volume with the wall at s = 0", positive=True)
        self.p0 = self.parameter("p0", p0, "Pa", "pressure at V0", positive=True)
        self.area = self.parameter("area", area, "m^2", "wall area", positive=True)
        self.n = self.parameter("n", n, "1", "polytropic exponent", positive=True)
        self.direction = 1 if direction >= 0 else -1
        self.wall = self.port("wall", Translational)
        self.V = self.variable("V", "m^3", "gas volume", min=0.0)
        self.p = self.variable("p", "Pa", "gas pressure")

    def equations(self):
        return [
            sympy.Eq(self.V, self.V0 - self.direction * self.area * self.wall.s),
            sympy.Eq(self.p, self.p0 * (self.V0 / self.V) ** self.n),
            sympy.Eq(self.wall.f, self.direction * self.p * self.area),
        ]
