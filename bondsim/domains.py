"""Physical domains and their port variables (bond-graph effort/flow pairs).

| domain        | across (effort-like) | through (flow-like) |
|---------------|----------------------|---------------------|
| translational | position s [m]       | force f [N]         |
| hydraulic     | pressure p [Pa]      | mass flow m_flow [kg/s] |
| thermal       | temperature T [K]    | heat flow Q_flow [W] |

Connection sets equate the across variables and sum the through variables to
zero.  A through variable is positive *into* the component.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Domain:
    """A physical domain: the names, units (SI-coherent) and descriptions of its port variables.

    A port of the domain has the attributes ``across`` and ``through`` under these names
    (``flange.s``, ``flange.f``); connection sets equate the across variables and sum the
    through variables to zero.
    """

    name: str
    across: str
    across_unit: str
    across_description: str
    through: str
    through_unit: str
    through_description: str


Translational = Domain("translational", "s", "m", "position", "f", "N", "force into the component")
Hydraulic = Domain("hydraulic", "p", "Pa", "pressure", "m_flow", "kg/s", "mass flow into the component")
Thermal = Domain("thermal", "T", "K", "temperature", "Q_flow", "W", "heat flow into the component")

DOMAINS = (Translational, Hydraulic, Thermal)
