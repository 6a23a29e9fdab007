"""Flattening: the component tree and its connections → one FlatModel.

Ports are nodes of a networkx graph; each connect() adds edges; every connected
component of the graph is a connection set, which gives the equations
"across variables equal" and "through variables sum to zero".  A port seen from
inside its own (composite) component counts its through variable negatively,
as in Modelica.  An unconnected port has zero through variable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import sympy

from .component import Component, Equation, Event, Mode, as_equation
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

    def symbol(self, name):
        for table in (self.variables, self.parameters, self.modes):
            if name in table:
                return table[name].symbol
        raise KeyError(name)

    @property
    def by_symbol(self) -> dict:
        return {v.symbol: v for v in self.variables.values()}


def _join(prefix, name):
    return f"{prefix}.{name}" if prefix else name


def flatten(root: Component) -> FlatModel:
    """Flatten a component tree into a FlatModel (entry point of this pass)."""
    variables, parameters, modes = {}, {}, {}
    equations, initial, events = [], [], []
    components = {}
    graph = nx.Graph()
    ports = {}

    def walk(comp: Component):
        prefix = comp.path
        components[prefix] = comp
        mapping = {}
        for local, info in comp.variables.items():
            full = _join(prefix, local)
            sym = sympy.Symbol(full, real=True)
            mapping[info.symbol] = sym
            variables[full] = info.renamed(full, sym)
        for local, info in comp.parameters.items():
            full = _join(prefix, local)
            sym = sympy.Symbol(full, real=True)
            mapping[info.symbol] = sym
            parameters[full] = info.renamed(full, sym)
        for local, m in comp.modes.items():
            full = _join(prefix, local)
            sym = sympy.Symbol(full, real=True)
            mapping[m.symbol] = sym
            modes[full] = Mode(full, m.initial, m.description, sym, m.values)
        for p in comp.ports.values():
            ports[p.path] = p
            graph.add_node((p.path, "outside"))
        child_maps = [walk(c) for c in comp.children.values()]
        for cm in child_maps:  # a parent's equations may use its children's symbols
            mapping.update(cm)
        origin = prefix or root.name
        for item in comp.equations():
            equations.append(as_equation(item, origin).xreplace(mapping))
        for item in comp.initial_equations():
            initial.append(as_equation(item, origin).xreplace(mapping))
        for ev in comp.events():
            events.append(
                Event(
                    ev.name,
                    ev.indicator.xreplace(mapping),
                    ev.direction,
                    _bind_affect(ev.affect, mapping),
                    None if ev.active is None else ev.active.xreplace(mapping),
                    origin,
                    ev.at_start,
                )
            )
        for conn in comp.connections:
            nodes = [(p.path, "inside" if p.owner is comp else "outside") for p in conn]
            for a, b in zip(nodes, nodes[1:], strict=False):
                graph.add_edge(a, b)
            for p in conn:
                ports[p.path] = p
        return mapping

    walk(root)
    names = {p.path: p for p in ports.values()}

    def sym(port_path, kind):
        p = names[port_path]
        local = f"{p.name}.{p.domain.across if kind == 'across' else p.domain.through}"
        return variables[_join(p.owner.path, local)].symbol

    for cset in nx.connected_components(graph):
        members = sorted(cset)
        across = [sym(pp, "across") for pp, _ in members]
        through = sum((sym(pp, "through") if side == "outside" else -sym(pp, "through")) for pp, side in members)
        label = "{" + ", ".join(pp if side == "outside" else f"{pp} (inside)" for pp, side in members) + "}"
        for a in across[1:]:
            equations.append(Equation(a, across[0], label=f"connection {label}", origin="connection"))
        equations.append(Equation(through, sympy.Integer(0), label=f"connection {label}", origin="connection"))

    return FlatModel(root.name, variables, parameters, modes, equations, initial, events, components)


def _bind_affect(affect, mapping):
    """Events' affects refer to local symbols; translate to the flat ones."""
    if affect is None:
        return None

    def bound(ctx):
        ctx.symbol_map = mapping
        return affect(ctx)

    return bound


def check_units(flat: FlatModel):
    """Dimension check of every equation; raises UnitError naming equation and component."""
    from .units import check_model

    check_model(flat)
