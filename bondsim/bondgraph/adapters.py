"""Adapters between bondsim's domain ports and power bonds.

Each adapter is lossless and keeps its domain's sign convention: the power that enters
through the domain port leaves through the bond port (half-arrow out of the adapter).

| adapter | domain port | effort e | flow f along the bond |
|---|---|---|---|
| FlangeBond | translational flange (s, f) | force flange.f [N] | velocity der(flange.s) [m/s] |
| HydraulicBond | hydraulic port (p, m_flow) | pressure p [Pa] | volume flow m_flow/ρ [m³/s] |
| ThermalBond | thermal port (T, Q_flow) | temperature T [K] | heat flow Q_flow [W] (a pseudo-bond) |
"""

from __future__ import annotations

from ..domains import Hydraulic, Thermal, Translational
from ..symbols import der
from .elements import HYDRAULIC, MECHANICAL, THERMAL, BondElement, labelled


class FlangeBond(BondElement):
    """A translational flange as a mechanical bond: e = flange.f, f = der(flange.s).

    Ports
    -----
    flange (Translational): the domain side
    bond (bond): the bond-graph side, power out
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.flange = self.port("flange", Translational, "domain side")
        self.bond = self.bond_port("bond", MECHANICAL, "out", "bond-graph side")

    def equations(self) -> list:
        return [
            labelled(self.bond.e, self.flange.f, "force is the effort"),
            labelled(-self.bond.f, der(self.flange.s), "velocity is the flow"),
        ]


class HydraulicBond(BondElement):
    """A hydraulic port as a bond: e = p, f = m_flow/ρ.

    Parameters
    ----------
    density [kg/m^3]: density that converts mass flow to volume flow

    Ports
    -----
    port (Hydraulic): the domain side
    bond (bond): the bond-graph side, power out
    """

    def __init__(self, name: str, density: float = 850.0) -> None:
        super().__init__(name)
        self.density = self.parameter("density", density, "kg/m^3", "fluid density", positive=True)
        self.fluid = self.port("port", Hydraulic, "domain side")
        self.bond = self.bond_port("bond", HYDRAULIC, "out", "bond-graph side")

    def port_density(self, port):
        """Density [kg/m³] at the hydraulic port (the energy audit's flow work p·m_flow/ρ)."""
        return self.density

    def equations(self) -> list:
        return [
            labelled(self.bond.e, self.fluid.p, "pressure is the effort"),
            labelled(-self.bond.f, self.fluid.m_flow / self.density, "volume flow is the flow"),
        ]


class ThermalBond(BondElement):
    """A thermal port as a pseudo-bond: e = T, f = Q_flow (e·f is not a power).

    Ports
    -----
    port (Thermal): the domain side
    bond (bond): the bond-graph side
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.heat = self.port("port", Thermal, "domain side")
        self.bond = self.bond_port("bond", THERMAL, "out", "bond-graph side")

    def equations(self) -> list:
        return [
            labelled(self.bond.e, self.heat.T, "temperature is the effort"),
            labelled(-self.bond.f, self.heat.Q_flow, "heat flow is the flow"),
        ]
