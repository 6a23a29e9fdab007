"""Derivative symbols: every ``der(x)`` of a model variable becomes the plain
symbol ``der(x)``, so the later passes see the derivative as one more unknown.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import sympy

from ..errors import StructureError
from ..expressions import contains, renamed
from ..symbols import der
from .state import der_symbol

if TYPE_CHECKING:
    from .state import SystemStructure

__all__ = ["name_derivatives"]


def _replacer(
    variables: set[sympy.Symbol], seen: dict[sympy.Symbol, sympy.Symbol] | None
) -> Callable[[sympy.Expr], sympy.Expr]:
    """A function that rewrites der(x) in an expression; records x → der(x) in ``seen``."""

    def symbol_for(e: sympy.Expr) -> sympy.Symbol:
        x = e.args[0]
        if x not in variables:
            raise StructureError(f"der() applied to {x}, which is not a model variable")
        dx = der_symbol(x)
        if seen is not None:
            seen.setdefault(x, dx)
        return dx

    def replacement(e: sympy.Basic) -> sympy.Basic | None:
        return symbol_for(e) if isinstance(e, der) else None

    memo: dict = {}  # (shared by every expression: one subtree is rewritten once)

    def rewrite(expr: sympy.Expr) -> sympy.Expr:
        if not contains(expr, der):  # (most equations: one plain walk, no rebuilding)
            return expr
        return renamed(expr, replacement, memo)  # (each der(x) becomes its own symbol: a renaming)

    return rewrite


def name_derivatives(s: SystemStructure) -> SystemStructure:
    """Pass 2: der(x) → symbol in the equations, the event indicators and the
    relation indicators.

    ``derivatives`` records x → der(x) for the variables differentiated in the
    equations only: a derivative that appears only in an indicator is computed
    from the equations (by the alias pass or code generation), never an unknown.
    Raises StructureError for der() of something that is not a model variable.
    """
    variables = set(s.variables)
    derivatives: dict[sympy.Symbol, sympy.Symbol] = {}
    in_equations = _replacer(variables, derivatives)
    equations = [in_equations(r) for r in s.equations]
    elsewhere = _replacer(variables, None)
    events = [replace(ev, indicator=elsewhere(ev.indicator)) for ev in s.events]
    relations = [replace(r, indicator=elsewhere(r.indicator)) for r in s.relations]
    return replace(s, equations=equations, derivatives=derivatives, events=events, relations=relations)
