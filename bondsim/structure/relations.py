"""Event-generating relations: every state- or time-dependent relation in a
``Piecewise`` (also ``Abs``, ``sign``, ``Max``, ``Min``, ``Heaviside``) is
replaced by a discrete mode symbol, and its two sides become a zero-crossing
indicator.  Between events the equations are smooth; the solver locates each
crossing and flips the mode (as Modelica does with event-generating relations).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import sympy
from sympy.core.relational import Relational

from ..expressions import contains
from ..symbols import t

if TYPE_CHECKING:
    from .state import ModeValues, SystemStructure

__all__ = ["Relation", "find_relations"]


@dataclass
class Relation:
    """A zero-crossing: ``indicator > 0`` (``>=`` when not strict) sets ``mode`` to 1."""

    mode: sympy.Symbol
    indicator: sympy.Expr
    strict: bool
    origin: str

    def initial_mode(self, value: float) -> float:
        return 1.0 if (value > 0 or (not self.strict and value == 0)) else 0.0


_REWRITE = (sympy.Abs, sympy.sign, sympy.Max, sympy.Min, sympy.Heaviside)


def _rewrite(expr: sympy.Expr) -> sympy.Expr:
    if not expr.has(*_REWRITE):
        return expr
    return expr.replace(lambda e: isinstance(e, _REWRITE), lambda e: e.rewrite(sympy.Piecewise))


class _RelationTable:
    """Collects relations across equations, one mode per distinct indicator."""

    def __init__(self, variables: set[sympy.Symbol]) -> None:
        self.variables = set(variables)
        self.relations: list[Relation] = []
        self._index: dict[tuple[sympy.Expr, bool], sympy.Symbol] = {}

    def _mode_for(self, rel: Relational, origin: str) -> Any:
        if isinstance(rel, (sympy.StrictGreaterThan, sympy.GreaterThan)):
            g, strict = rel.lhs - rel.rhs, isinstance(rel, sympy.StrictGreaterThan)
        elif isinstance(rel, (sympy.StrictLessThan, sympy.LessThan)):
            g, strict = rel.rhs - rel.lhs, isinstance(rel, sympy.StrictLessThan)
        else:
            return None
        if not (g.free_symbols & self.variables) and not g.has(t):
            return None  # parameter-only relation: constant between compiles
        key = (g, strict)
        if key not in self._index:
            mode = sympy.Symbol(f"__rel{len(self.relations)}", real=True)
            self.relations.append(Relation(mode, g, strict, origin))
            self._index[key] = mode
        return sympy.StrictGreaterThan(self._index[key], sympy.Rational(1, 2))

    def replace(self, expr: sympy.Expr, origin: str) -> sympy.Expr:
        if not contains(expr, sympy.Piecewise, *_REWRITE):  # (most equations: one walk)
            return expr
        expr = _rewrite(expr)
        if not expr.has(sympy.Piecewise):
            return expr

        def swap_condition(cond: Any) -> Any:
            if isinstance(cond, Relational):
                mode_cond = self._mode_for(cond, origin)
                # not `or`: the truth value of a sympy relational is undefined (TypeError)
                return cond if mode_cond is None else mode_cond
            if isinstance(cond, (sympy.And, sympy.Or, sympy.Not)):
                return cond.func(*[swap_condition(a) for a in cond.args])
            return cond

        def swap(pw: sympy.Piecewise) -> sympy.Piecewise:
            return sympy.Piecewise(*[(self.replace(v, origin), swap_condition(c)) for v, c in pw.args])

        return expr.replace(lambda e: isinstance(e, sympy.Piecewise), swap)


def find_relations(s: SystemStructure) -> SystemStructure:
    """Pass 1: every state- or time-dependent relation of the equations and of the
    event indicators becomes a mode symbol (one per distinct indicator, numbered
    in order of appearance, equations first) that can take the values 0 and 1."""
    table = _RelationTable(set(s.variables))
    equations = [table.replace(r, o) for r, o in zip(s.equations, s.origins, strict=True)]
    events = [replace(ev, indicator=table.replace(ev.indicator, ev.origin)) for ev in s.events]
    modes: ModeValues = {r.mode: (0.0, 1.0) for r in table.relations}
    modes.update({m.symbol: tuple(m.values) for m in s.flat.modes.values()})
    return replace(s, equations=equations, events=events, relations=table.relations, mode_values=modes)
