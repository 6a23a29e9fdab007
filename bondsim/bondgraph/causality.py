"""Sequential causality assignment (SCAP, Karnopp, Margolis & Rosenberg).

Each bond gets a causal stroke: the end that sets its effort (the other end sets its
flow). The procedure: sources first (Se sets effort, Sf sets flow), each followed by
propagation through junctions, transformers and gyrators; then storage elements, one at a
time, in their preferred integral causality (a C sets its effort, an I takes it) — where
propagation has already fixed a storage bond the other way, that element is in derivative
causality; then resistors, whose free choice marks an algebraic loop; then any bond still
open (a loop of junctions only).

Junction rules: a 0-junction takes its effort from exactly one bond and gives it to all
others; a 1-junction takes its flow from exactly one bond, so it sets the effort of that
one and no other. A TF (or adapter) sets the effort on exactly one of its two bonds; a GY
on both or on neither.
"""

from __future__ import annotations

from collections import deque
from typing import Any

from ..component import Component
from ..errors import StructureError
from .graph import STORAGE, BondGraph, bond_graph

_ONE_SETTER = {"1", "TF", "adapter"}  # exactly one bond whose effort this node sets


class _Assignment:
    """Which end sets the effort of each bond, with propagation; False from a method = conflict."""

    def __init__(self, bg: BondGraph) -> None:
        self.bg = bg
        self.setter: dict[int, str] = {}
        self.ends = {k: (u, v) for u, v, k in bg.bonds()}
        self.at: dict[str, list[int]] = {n: [] for n in bg.graph}
        for k, (u, v) in self.ends.items():
            self.at[u].append(k)
            self.at[v].append(k)

    def kind(self, node: str) -> str:
        return self.bg.graph.nodes[node]["kind"]

    def other(self, k: int, node: str) -> str:
        u, v = self.ends[k]
        return v if u == node else u

    def snapshot(self) -> dict[int, str]:
        return dict(self.setter)

    def set(self, k: int, node: str, queue: deque) -> bool:
        if k in self.setter:
            return self.setter[k] == node
        self.setter[k] = node
        queue.extend(self.ends[k])
        return True

    def assign(self, pairs: list[tuple[int, str]]) -> bool:
        """Set the effort of each bond k from node, then propagate."""
        queue: deque = deque()
        return all(self.set(k, node, queue) for k, node in pairs) and self.propagate(queue)

    def propagate(self, queue: deque) -> bool:
        while queue:
            node = queue.popleft()
            kind = self.kind(node)
            if kind in ("0", *_ONE_SETTER) and not self.exactly_one(node, queue):
                return False
            if kind == "GY" and not self.all_or_none(node, queue):
                return False
        return True

    def special(self, node: str, k: int) -> bool:
        """The one distinguished bond of a junction: effort into a 0, effort out of a 1/TF."""
        sets = self.setter[k] == node
        return not sets if self.kind(node) == "0" else sets

    def exactly_one(self, node: str, queue: deque) -> bool:
        bonds = self.at[node]
        known = [k for k in bonds if k in self.setter]
        specials = [k for k in known if self.special(node, k)]
        free = [k for k in bonds if k not in self.setter]
        if len(specials) > 1 or (not free and not specials):
            return False
        if specials:
            return all(self.set(k, self.plain_setter(node, k), queue) for k in free)
        if len(free) == 1:
            return self.set(free[0], self.special_setter(node, free[0]), queue)
        return True

    def special_setter(self, node: str, k: int) -> str:
        return self.other(k, node) if self.kind(node) == "0" else node

    def plain_setter(self, node: str, k: int) -> str:
        return node if self.kind(node) == "0" else self.other(k, node)

    def all_or_none(self, node: str, queue: deque) -> bool:
        known = [self.setter[k] == node for k in self.at[node] if k in self.setter]
        if not known:
            return True
        if len(set(known)) > 1:
            return False
        return all(self.set(k, node if known[0] else self.other(k, node), queue) for k in self.at[node])


def _preferred(state: _Assignment, node: str, integral: bool) -> list[tuple[int, str]]:
    """The storage element's bonds in integral (or derivative) causality."""
    sets_effort = (state.kind(node) == "C") == integral
    return [(k, node if sets_effort else state.other(k, node)) for k in state.at[node]]


def _sources(state: _Assignment) -> None:
    for node in sorted(state.bg.graph):
        kind = state.kind(node)
        if kind in ("Se", "Sf"):
            pairs = [(k, node if kind == "Se" else state.other(k, node)) for k in state.at[node]]
            if not state.assign(pairs):
                raise StructureError(f"causal conflict at source {node}: two sources impose the same variable")


def _storage(state: _Assignment) -> None:
    for node in sorted(n for n in state.bg.graph if state.kind(n) in STORAGE):
        for integral in (True, False):
            saved = state.snapshot()
            if state.assign(_preferred(state, node, integral)):
                break
            state.setter = saved
        else:
            raise StructureError(f"causal conflict at storage element {node}")


def _free_choices(state: _Assignment, kinds: tuple[str, ...]) -> list[str]:
    """Fix the bonds still open, a node at a time; each such free choice marks an algebraic loop."""
    loops = []
    for node in sorted(state.bg.graph):
        open_bonds = [k for k in state.at[node] if k not in state.setter]
        if state.kind(node) in kinds and open_bonds:
            choice = [(k, node) for k in open_bonds] if state.kind(node) == "R" else [(open_bonds[0], node)]
            saved = state.snapshot()
            if not state.assign(choice):
                state.setter = saved
                if not state.assign([(k, state.other(k, node)) for k, _ in choice]):
                    raise StructureError(f"causal conflict at {node}")
            loops.append(node)
    return loops


def _integral(state: _Assignment, node: str) -> bool:
    return all(state.setter[k] == setter for k, setter in _preferred(state, node, True))


def assign(bg: BondGraph) -> tuple[dict[int, str], dict[str, bool], list[str]]:
    """SCAP on a bond graph: (bond -> node that sets its effort, storage -> integral?, loops)."""
    state = _Assignment(bg)
    _sources(state)
    _storage(state)
    loops = _free_choices(state, ("R",))
    loops += _free_choices(state, tuple({state.kind(n) for n in bg.graph}))
    return state.setter, {n: _integral(state, n) for n in bg.storage()}, loops


def _dummy_derivatives(system: Component, elements: list[str]) -> dict[str, str]:
    """For elements in derivative causality: the dummy derivatives index reduction chose for them."""
    reduced = system.compile().reduced  # type: ignore[attr-defined]
    return {e: ", ".join(d for d in reduced.dummies if d.split("(")[-1].startswith(e + ".")) for e in elements}


def causality(system: Component) -> Any:
    """Causality of every storage element of ``system`` (bond-graph elements and domain components).

    Columns: ``element`` (dotted name), ``kind`` ("C" or "I"), ``causality`` ("integral" or
    "derivative"), ``dummy_derivative`` (the dummy derivatives index reduction chose for a
    derivative-causality element, else ""). ``.attrs["loops"]`` lists the elements whose
    causality was a free choice (algebraic loops); ``.attrs["strokes"]`` maps each bond number
    to the node that sets its effort.
    """
    bg = bond_graph(system)
    strokes, integral, loops = assign(bg)
    rows = [(bg.graph.nodes[n]["component"], bg.graph.nodes[n]["kind"], integral[n]) for n in sorted(integral)]
    derivative = [name for name, _, is_integral in rows if not is_integral]
    dummies = _dummy_derivatives(system, derivative) if derivative else {}
    import pandas as pd  # (imported on use: the energy audit imports this package)

    table = pd.DataFrame(
        [(name, kind, "integral" if ok else "derivative", dummies.get(name, "")) for name, kind, ok in rows],
        columns=["element", "kind", "causality", "dummy_derivative"],
    )
    table.attrs["loops"] = loops
    table.attrs["strokes"] = strokes
    return table
