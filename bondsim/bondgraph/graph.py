"""The bond graph of any System.

Bond-graph elements enter as themselves. Domain components are read as the elements they
are: a Mass is an I on the 1-junction of its flange's velocity, a Spring a C and a Damper an
R on the 0-junction of the force between two velocities, a Force an Se, a Fixed or a
Position an Sf, a chamber a multiport C bonded to every wall's relative velocity, to its
hydraulic nodes and to its heat port, an Orifice an R on the 1-junction of the flow
between two pressures. A translational connection set is a 1-junction (one velocity, the
forces sum to zero); a hydraulic or thermal set is a 0-junction (one pressure or
temperature, the flows sum to zero); two connected bond ports are one bond.

A component class may declare ``bond_graph = (kind, layout)`` to say how it is read, with
kind one of "Se", "Sf", "C", "I", "R" and layout "node" (a one-port on its port's node),
"between" (an element on the relative flow of two ports) or "multiport" (one bond per port,
each translational port measured against ``housing``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import count

import networkx as nx

from ..component import Component, Port
from ..domains import Hydraulic, Thermal, Translational
from .elements import BondElement

#: how the library's domain components are read (class name -> (kind, layout))
DOMAIN_ELEMENTS: dict[str, tuple[str, str]] = {
    "Mass": ("I", "node"),
    "HeatCapacitor": ("C", "node"),
    "Fixed": ("Sf", "node"),
    "Position": ("Sf", "node"),
    "Force": ("Se", "node"),
    "FixedTemperature": ("Se", "node"),
    "Spring": ("C", "between"),
    "EndStop": ("C", "between"),
    "Damper": ("R", "between"),
    "KarnoppFriction": ("R", "between"),
    "HeatTransfer": ("R", "between"),
    "Orifice": ("R", "between"),
    "RigidLink": ("Sf", "between"),
    "GasChamber": ("C", "multiport"),
    "PolytropicGasChamber": ("C", "multiport"),
    "OilChamber": ("C", "multiport"),
}
STORAGE = ("C", "I")
_PAIRS = (("flange_a", "flange_b"), ("port_a", "port_b"))


@dataclass
class BondGraph:
    """A bond graph: elements and junctions as nodes, bonds as directed edges (half-arrow
    from tail to head). Node attributes: ``kind`` and ``component`` (dotted name, or None
    for a junction); edge attributes: ``bond`` (number)."""

    graph: nx.MultiDiGraph = field(default_factory=nx.MultiDiGraph)
    _ids: count = field(default_factory=lambda: count(1))

    def element(self, name: str, kind: str, component: str | None = None) -> str:
        if name not in self.graph:
            self.graph.add_node(name, kind=kind, component=component)
        return name

    def bond(self, tail: str, head: str) -> int:
        number = next(self._ids)
        self.graph.add_edge(tail, head, key=number, bond=number)
        return number

    def bonds(self) -> list[tuple[str, str, int]]:
        return [(u, v, k) for u, v, k in self.graph.edges(keys=True)]

    def storage(self) -> list[str]:
        return [n for n, kind in self.graph.nodes(data="kind") if kind in STORAGE]


def element_kind(component: Component) -> tuple[str, str]:
    """(kind, layout) of the element ``component`` is read as: a bond-graph element's own kind,
    else the class's ``bond_graph`` declaration, else DOMAIN_ELEMENTS (an R by default)."""
    if isinstance(component, BondElement):
        return component.kind or "adapter", ""
    return getattr(type(component), "bond_graph", None) or DOMAIN_ELEMENTS.get(type(component).__name__, ("R", ""))


def leaves(component: Component) -> list[Component]:
    """The leaf components (those with no children) below ``component``, depth first."""
    if not component.children:
        return [component]
    return [leaf for child in component.children.values() for leaf in leaves(child)]


def connection_sets(system: Component) -> dict[int, int]:
    """Union-find of all ports joined by connections anywhere in the hierarchy: id(port) -> root."""
    parent: dict[int, int] = {}

    def find(x: int) -> int:
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def walk(comp: Component) -> None:
        for ports in comp.connections:
            root = find(id(ports[0]))
            for p in ports[1:]:
                parent[find(id(p))] = root
        for child in comp.children.values():
            walk(child)

    walk(system)
    return {k: find(k) for k in parent}


def _name(comp: Component) -> str:
    return comp.path or comp.name


class _Builder:
    """Builds the BondGraph of a System: one node junction per connection set."""

    def __init__(self, system: Component) -> None:
        self.bg = BondGraph()
        self.sets = connection_sets(system)
        self.leaves = leaves(system)
        self.members: dict[int, list[Port]] = {}
        self.done: set[frozenset[int]] = set()
        for leaf in self.leaves:
            for port in leaf.ports.values():
                self.members.setdefault(self.sets.get(id(port), id(port)), []).append(port)

    def node(self, port: Port) -> str:
        """The junction (or, for a two-port bond, the partner element) a port is bonded to."""
        root = self.sets.get(id(port), id(port))
        kind = "1" if port.domain is Translational else "0"
        return self.bg.element(f"{kind}:{self.members[root][0].path}", kind)

    def direct_partner(self, port: Port) -> Port | None:
        ports = self.members[self.sets.get(id(port), id(port))]
        is_bond = port.domain not in (Translational, Hydraulic, Thermal)
        if is_bond and len(ports) == 2:
            return ports[1] if ports[0] is port else ports[0]
        return None

    def attach(self, element: str, port: Port, outwards: bool) -> None:
        """Bond ``element`` to the node of ``port``; the half-arrow leaves the element if ``outwards``."""
        junction = self.node(port)
        self.bg.bond(element, junction) if outwards else self.bg.bond(junction, element)

    def relative(self, element: str, a: Port, b: Port, outwards: bool, junction: str | None = None) -> None:
        """An element on the difference of two nodes: a junction of the dual kind between them."""
        dual = "0" if a.domain is Translational else "1"
        junction = self.bg.element(junction or f"{dual}:{element}", dual)
        self.bg.bond(self.node(a), junction)
        self.bg.bond(junction, self.node(b))
        self.bg.bond(element, junction) if outwards else self.bg.bond(junction, element)

    def add_bond_element(self, leaf: BondElement) -> None:
        name = self.bg.element(_name(leaf), leaf.kind or "adapter", _name(leaf))
        for pname, port in leaf.ports.items():
            if pname not in leaf.orientation:  # an adapter's domain port: power flows in
                self.attach(name, port, False)
                continue
            outwards = leaf.orientation[pname] == "out"
            partner = self.direct_partner(port)
            if partner is None:
                self.attach(name, port, outwards)
            elif frozenset((id(port), id(partner))) not in self.done:
                self.done.add(frozenset((id(port), id(partner))))
                other = partner.owner
                other_name = self.bg.element(_name(other), getattr(other, "kind", "") or "adapter", _name(other))
                self.bg.bond(name, other_name) if outwards else self.bg.bond(other_name, name)

    def add_domain_component(self, leaf: Component) -> None:
        kind, layout = element_kind(leaf)
        name = self.bg.element(_name(leaf), kind, _name(leaf))
        outwards = kind in ("Se", "Sf")
        ports = leaf.ports
        pair = next((p for p in _PAIRS if p[0] in ports and p[1] in ports), None)
        if layout == "node" or (not layout and len(ports) == 1):
            for port in ports.values():
                self.attach(name, port, outwards)
        elif layout == "between" or (not layout and pair):
            if pair is not None:
                self.relative(name, ports[pair[0]], ports[pair[1]], outwards)
        else:
            self.add_multiport(name, leaf, outwards)

    def add_multiport(self, name: str, leaf: Component, outwards: bool) -> None:
        housing = leaf.ports.get("housing")
        for pname, port in leaf.ports.items():
            if port is housing:
                continue
            if port.domain is Translational and housing is not None:
                self.relative(name, port, housing, outwards, junction=f"0:{name}.{pname}")
            else:
                self.attach(name, port, outwards)

    def build(self) -> BondGraph:
        for leaf in self.leaves:
            if isinstance(leaf, BondElement):
                self.add_bond_element(leaf)
            else:
                self.add_domain_component(leaf)
        return self.bg


def bond_graph(system: Component) -> BondGraph:
    """The bond graph of ``system`` (see the module docstring for how components are read)."""
    return _Builder(system).build()
