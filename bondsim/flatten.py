"""Flattening: the component tree and its connections → one FlatModel.

Ports are nodes of a networkx graph; each connect() adds edges; every connected
component of the graph is a connection set, which gives the equations
"across variables equal" and "through variables sum to zero".  A port seen from
inside its own (composite) component counts its through variable negatively,
as in Modelica.  An unconnected port has zero through variable.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import sympy

from .component import Component, Equation, Event, Mode, Port, as_equation
from .expressions import renamed, total
from .symbols import ParamInfo, VarInfo


@dataclass
class FlatModel:
    """All namespaced variables, parameters, modes, equations and events.

    Every equation carries ``origin``: the dotted path of its component, or
    ``"connection"`` for connection-set equations.
    """

    name: str
    variables: dict[str, VarInfo]
    parameters: dict[str, ParamInfo]
    modes: dict[str, Mode]
    equations: list[Equation]
    initial_equations: list[Equation]
    events: list[Event]
    components: dict[str, Component] = field(default_factory=dict)

    def symbol(self, name: str) -> sympy.Symbol:
        for table in (self.variables, self.parameters, self.modes):
            if name in table:
                return table[name].symbol
        raise KeyError(name)

    @property
    def by_symbol(self) -> dict[sympy.Symbol, VarInfo]:
        return {v.symbol: v for v in self.variables.values()}


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


class _Flattener:
    """Walks the component tree once, collecting namespaced declarations,
    equations and events, and the graph of ports that the connections join."""

    def __init__(self, root: Component, with_equations: bool = True) -> None:
        self.root, self.with_equations = root, with_equations
        self.variables: dict[str, VarInfo] = {}
        self.parameters: dict[str, ParamInfo] = {}
        self.modes: dict[str, Mode] = {}
        self.equations: list[Equation] = []
        self.initial: list[Equation] = []
        self.events: list[Event] = []
        self.components: dict[str, Component] = {}
        self.graph = nx.Graph()  # nodes (port path, "inside" | "outside")
        self.ports: dict[str, Port] = {}
        self.templates = _EquationTemplates()

    def declare(self, comp: Component) -> dict[sympy.Symbol, sympy.Symbol]:
        """Flat symbols for comp's own variables, parameters and modes; local → flat symbol."""
        prefix, mapping = comp.path, {}
        for local, info in comp.variables.items():
            full = _join(prefix, local)
            mapping[info.symbol] = sym = sympy.Symbol(full, real=True)
            self.variables[full] = info.renamed(full, sym)
        for local, pinfo in comp.parameters.items():
            full = _join(prefix, local)
            mapping[pinfo.symbol] = sym = sympy.Symbol(full, real=True)
            self.parameters[full] = pinfo.renamed(full, sym)
        for local, m in comp.modes.items():
            full = _join(prefix, local)
            mapping[m.symbol] = sym = sympy.Symbol(full, real=True)
            self.modes[full] = Mode(full, m.initial, m.description, sym, m.values)
        for p in comp.ports.values():
            self.ports[p.path] = p
            self.graph.add_node((p.path, "outside"))
        return mapping

    def collect(self, comp: Component, mapping: dict[sympy.Symbol, sympy.Symbol]) -> None:
        """comp's equations, initial equations, events and connections in flat symbols."""
        origin = comp.path or self.root.name
        memo: dict = {}
        if self.with_equations:
            equations, initial = self.templates.flat_equations(comp, origin, mapping)
            self.equations += equations
            self.initial += initial
        for ev in comp.events():
            active = None if ev.active is None else renamed(ev.active, mapping.get, memo)
            affect = _bind_affect(ev.affect, mapping)
            indicator = renamed(ev.indicator, mapping.get, memo)
            self.events.append(Event(ev.name, indicator, ev.direction, affect, active, origin, ev.at_start))
        for conn in comp.connections:
            nodes = [(p.path, "inside" if p.owner is comp else "outside") for p in conn]
            self.graph.add_edges_from(zip(nodes, nodes[1:], strict=False))
            for p in conn:
                self.ports[p.path] = p

    def walk(self, comp: Component) -> dict[sympy.Symbol, sympy.Symbol]:
        """Flatten comp and its children; returns the local → flat map of the subtree."""
        self.components[comp.path] = comp
        mapping = self.declare(comp)
        for child in comp.children.values():  # a parent's equations may use its children's symbols
            mapping.update(self.walk(child))
        self.collect(comp, mapping)
        return mapping

    def port_symbol(self, port_path: str, kind: str) -> sympy.Symbol:
        p = self.ports[port_path]
        local = f"{p.name}.{p.domain.across if kind == 'across' else p.domain.through}"
        return self.variables[_join(p.owner.path, local)].symbol

    def connection_equations(self) -> None:
        """Each connection set: across variables equal, through variables (positive into
        the component; a port seen from inside its own component counts negatively) sum to zero."""
        for cset in nx.connected_components(self.graph):
            members = sorted(cset)
            across = [self.port_symbol(pp, "across") for pp, _ in members]
            through = total(
                *(self.port_symbol(pp, "through") * (1 if side == "outside" else -1) for pp, side in members)
            )
            label = "{" + ", ".join(pp if side == "outside" else f"{pp} (inside)" for pp, side in members) + "}"
            for a in across[1:]:
                self.equations.append(Equation(a, across[0], label=f"connection {label}", origin="connection"))
            self.equations.append(Equation(through, sympy.Integer(0), label=f"connection {label}", origin="connection"))


@dataclass
class _Template:
    """The equation items of the first instance of a class (in its local symbols)."""

    owner: Component
    equations: list
    initial: list
    checked: bool = False  # found equal to a second instance's own equations


def _declared(comp: Component) -> list[sympy.Symbol]:
    """comp's local symbols, in declaration order: variables, parameters, modes."""
    return [
        *(v.symbol for v in comp.variables.values()),
        *(p.symbol for p in comp.parameters.values()),
        *(m.symbol for m in comp.modes.values()),
    ]


class _EquationTemplates:
    """Equations built once per component class that declares ``template_equations``
    (on the class itself, not inherited: a subclass may depend on more) and renamed for
    each further leaf instance with the same declared names: building a component's
    equations with sympy arithmetic was most of flattening a large model.  The second
    instance's own equations are built too and compared; a class whose equations
    differ after all is built per instance from then on."""

    def __init__(self) -> None:
        self.entries: dict[tuple, _Template | None] = {}

    def flat_equations(
        self, comp: Component, origin: str, mapping: dict[sympy.Symbol, sympy.Symbol]
    ) -> tuple[list[Equation], list[Equation]]:
        """comp's equations and initial equations in flat symbols."""
        key = _template_key(comp)
        entry = self.entries.get(key) if key is not None else None
        if key is None or entry is None:
            own = _flat_items(comp.equations(), comp.initial_equations(), origin, mapping)
            if key is not None and key not in self.entries:
                self.entries[key] = _Template(comp, *own[2:])
            return own[0], own[1]
        to_flat = dict(zip(_declared(entry.owner), (mapping[s] for s in _declared(comp)), strict=True))
        renamed_items = _flat_items(entry.equations, entry.initial, origin, to_flat)
        if not entry.checked:
            own = _flat_items(comp.equations(), comp.initial_equations(), origin, mapping)
            if own[:2] != renamed_items[:2]:
                self.entries[key] = None  # (not the same equations: every instance builds its own)
                return own[0], own[1]
            entry.checked = True
        return renamed_items[0], renamed_items[1]


def _template_key(comp: Component) -> tuple | None:
    """The class and declared names of a leaf component whose class declares template equations, else None."""
    kind = type(comp)
    if not kind.__dict__.get("template_equations", False) or comp.children:
        return None
    return (kind, *(tuple(table) for table in (comp.variables, comp.parameters, comp.modes, comp.ports)))


def _flat_items(equations: list, initial: list, origin: str, mapping: dict) -> tuple[list, list, list, list]:
    """(equations, initial equations) in flat symbols, and the items they came from."""
    memo: dict = {}
    flat = [_renamed(as_equation(item, origin), mapping, memo) for item in equations]
    flat_initial = [_renamed(as_equation(item, origin), mapping, memo) for item in initial]
    return flat, flat_initial, list(equations), list(initial)


def flatten(root: Component) -> FlatModel:
    """Flatten a component tree into a FlatModel (entry point of this pass)."""
    f = _Flattener(root)
    f.walk(root)
    f.connection_equations()
    return FlatModel(root.name, f.variables, f.parameters, f.modes, f.equations, f.initial, f.events, f.components)


def declarations(root: Component) -> FlatModel:
    """The flat model of ``root`` without its equations: the namespaced variables,
    parameters, modes, events and components (what a compile from the cache takes
    from the live tree; the equations come from the cache)."""
    f = _Flattener(root, with_equations=False)
    f.walk(root)
    return FlatModel(root.name, f.variables, f.parameters, f.modes, [], [], f.events, f.components)


def _renamed(eq: Equation, mapping: dict[sympy.Symbol, sympy.Symbol], memo: dict) -> Equation:
    """``eq`` in flat symbols (a copy; the sides were checked when ``eq`` was made)."""
    out = copy.copy(eq)
    out.lhs, out.rhs = renamed(eq.lhs, mapping.get, memo), renamed(eq.rhs, mapping.get, memo)
    return out


def _bind_affect(
    affect: Callable[[Any], Any] | None, mapping: dict[sympy.Symbol, sympy.Symbol]
) -> Callable[[Any], Any] | None:
    """Events' affects refer to local symbols; translate to the flat ones."""
    if affect is None:
        return None

    def bound(ctx: Any) -> Any:
        ctx.symbol_map = mapping
        return affect(ctx)

    return bound


def check_units(flat: FlatModel) -> None:
    """Dimension check of every equation; raises UnitError naming equation and component."""
    from .units import check_model

    check_model(flat)
