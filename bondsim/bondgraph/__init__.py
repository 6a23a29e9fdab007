"""The bond-graph view of bondsim models.

* :mod:`.elements` — Se, Sf, MSe, MSf, C, I, R, TF, MTF, GY, ZeroJunction, OneJunction on
  generic or unit-carrying power bonds; they work in the same System as domain components;
* :mod:`.adapters` — FlangeBond, HydraulicBond, ThermalBond between domain ports and bonds;
* :mod:`.graph` — the bond graph of any System (domain components read as elements);
* :mod:`.causality` — sequential causality assignment (SCAP);
* :mod:`.draw` — pictures of the bond graph and the word bond graph.
"""

from .adapters import FlangeBond, HydraulicBond, ThermalBond
from .causality import causality
from .draw import draw, draw_word
from .elements import (
    GENERIC,
    GY,
    HYDRAULIC,
    MECHANICAL,
    MTF,
    TF,
    THERMAL,
    BondDomain,
    C,
    I,
    MSe,
    MSf,
    OneJunction,
    R,
    Se,
    Sf,
    ZeroJunction,
)
from .graph import BondGraph, bond_graph

__all__ = [
    "BondDomain",
    "GENERIC",
    "MECHANICAL",
    "HYDRAULIC",
    "THERMAL",
    "Se",
    "Sf",
    "MSe",
    "MSf",
    "C",
    "I",
    "R",
    "TF",
    "MTF",
    "GY",
    "ZeroJunction",
    "OneJunction",
    "FlangeBond",
    "HydraulicBond",
    "ThermalBond",
    "BondGraph",
    "bond_graph",
    "causality",
    "draw",
    "draw_word",
]
