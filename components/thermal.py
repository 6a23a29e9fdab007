"""Thermal components: fixed temperatures, convective conductances, heat capacitors."""

from __future__ import annotations

import sympy

from bondsim import Component, Thermal, der
from bondsim.symbols import ParamInfo


class FixedTemperature(Component):
    """Wall or ambient at fixed temperature T [K].  Ports: port."""

    def __init__(self, name, T=293.15):
        super().__init__(name)
        self.T = self.parameter("T", T, "K", "fixed temperature", positive=True)
        self.port = Component.port(self, "port", Thermal)

    def equations(self):
        return [sympy.Eq(self.port.T, self.T)]


class HeatTransfer(Component):
    """Convective heat transfer Q = G·(T_a − T_b), G = h·A [W/K] (0 = adiabatic).

    Ports: port_a, port_b (thermal).  Variables: Q_flow [W] from a to b.
    """

    def __init__(self, name, G=10.0):
        super().__init__(name)
        self.G = self.parameter("G", G, "W/K", "thermal conductance h·A", nonnegative=True)
        self.port_a = self.port("port_a", Thermal)
        self.port_b = self.port("port_b", Thermal)
        self.Q_flow = self.variable("Q_flow", "W", "heat flow from port_a to port_b")

    def equations(self):
        return [
            sympy.Eq(self.Q_flow, self.G * (self.port_a.T - self.port_b.T)),
            sympy.Eq(self.port_a.Q_flow, self.Q_flow),
            sympy.Eq(self.port_b.Q_flow, -self.Q_flow),
        ]


class HeatCapacitor(Component):
    """Lumped thermal mass C·dT/dt = Q_flow.  Parameters: C [J/K].  States: T [K]."""

    def __init__(self, name, C=1000.0, T_start=293.15):
        super().__init__(name)
        self.C = self.parameter("C", C, "J/K", "heat capacity", positive=True)
        # the start temperature is not a parameter: validate it like one (finite, > 0 K)
        T_start = ParamInfo("T_start", 0.0, "K", min=0.0, min_inclusive=False).check(T_start, name)
        self.port = Component.port(self, "port", Thermal)
        self.T = self.variable("T", "K", "temperature", start=T_start, min=0.0)

    def equations(self):
        return [sympy.Eq(self.port.T, self.T), sympy.Eq(self.C * der(self.T), self.port.Q_flow)]
