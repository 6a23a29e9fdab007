"""Thermal components: fixed temperatures, convective conductances, heat capacitors."""

from __future__ import annotations

from bondsim import Component, Equation, Thermal, der


class FixedTemperature(Component):
    """Wall or ambient at a fixed temperature.

    Parameters
    ----------
    T [K]: fixed temperature (> 0)

    Ports
    -----
    port (Thermal): the wall (port.T = T)
    """

    def __init__(self, name: str, T: float = 293.15):
        super().__init__(name)
        self.T = self.parameter("T", T, "K", "fixed temperature", positive=True)
        self.port = Component.port(self, "port", Thermal)

    def equations(self) -> list:
        return [Equation(self.port.T, self.T, "fixed temperature")]


class HeatTransfer(Component):
    """Convective heat transfer Q_flow = G·(T_a − T_b), G = h·A (0 = adiabatic).

    Parameters
    ----------
    G [W/K]: thermal conductance h·A (≥ 0)

    Variables
    ---------
    Q_flow [W]: heat flow from port_a to port_b

    Ports
    -----
    port_a (Thermal): side a
    port_b (Thermal): side b
    """

    def __init__(self, name: str, G: float = 10.0):
        super().__init__(name)
        self.G = self.parameter("G", G, "W/K", "thermal conductance h·A", nonnegative=True)
        self.port_a = self.port("port_a", Thermal)
        self.port_b = self.port("port_b", Thermal)
        self.Q_flow = self.variable("Q_flow", "W", "heat flow from port_a to port_b")

    def equations(self) -> list:
        return [
            Equation(self.Q_flow, self.G * (self.port_a.T - self.port_b.T), "convective heat transfer"),
            Equation(self.port_a.Q_flow, self.Q_flow, "heat leaving side a"),
            Equation(self.port_b.Q_flow, -self.Q_flow, "heat entering side b"),
        ]


class HeatCapacitor(Component):
    """Lumped thermal mass C·dT/dt = port.Q_flow.

    Parameters
    ----------
    C [J/K]: heat capacity (> 0)

    States
    ------
    T [K]: temperature (start value ``T_start`` > 0)

    Ports
    -----
    port (Thermal): the thermal mass's surface (port.T = T)
    """

    def __init__(self, name: str, C: float = 1000.0, T_start: float = 293.15):
        super().__init__(name)
        self.C = self.parameter("C", C, "J/K", "heat capacity", positive=True)
        self.port = Component.port(self, "port", Thermal)
        self.T = self.variable("T", "K", "temperature", start=T_start, positive=True)

    def equations(self) -> list:
        return [
            Equation(self.port.T, self.T, "the port is the thermal mass"),
            Equation(self.C * der(self.T), self.port.Q_flow, "energy balance"),
        ]
