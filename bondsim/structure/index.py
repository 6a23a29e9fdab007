"""Index reduction: Pantelides' algorithm (Pantelides 1988).

Works on the integer incidence structure; sympy is only used to differentiate
the individual equations that the algorithm marks.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import sympy

from ..errors import StructureError
from ..symbols import t
from .matching import augment, maximum_matching
from .state import der_symbol

if TYPE_CHECKING:
    from .state import SystemStructure

__all__ = ["pantelides"]

MAX_ROUNDS = 50  # differentiations of one equation before giving up


class _Growing:
    """A structure that index reduction extends by derivative unknowns and
    differentiated equations (a private copy: the input record is left as it is)."""

    def __init__(self, s: SystemStructure) -> None:
        self.s = replace(
            s,
            equations=list(s.equations),
            origins=list(s.origins),
            descriptions=s.descriptions.copy(),
            variables=list(s.variables),
            incidence=list(s.incidence),
            var_der=list(s.var_der),
            var_base=list(s.var_base),
            eq_der=list(s.eq_der),
            eq_base=list(s.eq_base),
            priority=list(s.priority),
        )
        self.index = {v: j for j, v in enumerate(s.variables)}

    def der_var(self, j: int) -> int:
        """Index of der(unknown j), appended if it is not yet an unknown."""
        s = self.s
        d = s.var_der[j]
        if d is not None:
            return d
        new = len(s.variables)
        sym = der_symbol(s.variables[j])
        s.variables.append(sym)
        self.index[sym] = new
        s.var_der.append(None)
        s.var_base.append(j)
        s.priority.append(s.priority[j])
        s.var_der[j] = new
        return new

    def differentiate(self, i: int) -> int:
        """Index of d/dt of equation i (the total derivative), appended if new."""
        s = self.s
        d = s.eq_der[i]
        if d is not None:
            return d
        expr = s.equations[i]
        total = sympy.diff(expr, t)
        for j in sorted(s.incidence[i]):
            partial = sympy.diff(expr, s.variables[j])
            if partial != 0:
                total += partial * s.variables[self.der_var(j)]
        new = len(s.equations)
        s.equations.append(total)
        s.origins.append(s.origins[i])
        s.incidence.append({self.index[v] for v in total.free_symbols if v in self.index})
        s.eq_der.append(None)
        s.eq_base.append(i)
        s.eq_der[i] = new
        k = s.order(new)
        s.descriptions.append(f"d^{k}/dt^{k} of [{s.descriptions[s.original(new)]}]")
        return new


def _unassignable(s: SystemStructure, i: int) -> StructureError:
    return StructureError(
        f"equation '{s.equations[i]} = 0' of {s.origins[i]} cannot be assigned a variable (structurally singular)",
        [f"{s.origins[i]}: {s.equations[i]} = 0"],
        [],
    )


def _not_converged(s: SystemStructure, k: int) -> StructureError:
    return StructureError(
        f"index reduction did not converge after {MAX_ROUNDS} differentiations of "
        f"'{s.equations[k]} = 0' ({s.origins[k]})",
        [f"{s.origins[k]}: {s.equations[k]} = 0"],
        [],
    )


def _assign_equation(g: _Growing, k: int, assign: dict[int, int]) -> None:
    """Pantelides' loop for the unassigned original equation k: while no augmenting
    path through highest derivatives exists, differentiate every equation the
    search visited and move the assignment up to the new derivatives."""
    s, i = g.s, k
    for _round in range(MAX_ROUNDS):
        visited_eqs: set[int] = set()
        visited_vars: set[int] = set()

        def candidates(eq: int) -> list[int]:
            return [j for j in sorted(s.incidence[eq]) if s.highest(j)]

        if augment(i, candidates, assign, seen=visited_vars, visited_eqs=visited_eqs):
            return
        if not s.incidence[i]:
            raise _unassignable(s, i)
        for j in visited_vars:
            g.der_var(j)
        for e in visited_eqs:
            g.differentiate(e)
        for j in visited_vars:  # both exist now: the lookups only read them
            assign[g.der_var(j)] = g.differentiate(assign[j])
        i = g.differentiate(i)
    raise _not_converged(s, k)


def pantelides(s: SystemStructure) -> SystemStructure:
    """Pass 5: differentiate equations until every equation can be matched to a
    highest-derivative unknown.

    Returns the structure with the differentiated equations (``eq_base`` points
    each at the equation it is the derivative of), the new derivative unknowns
    appended, and ``matching``: each equation that is not differentiated further →
    the highest-derivative unknown it is assigned.  Raises StructureError if an equation can never be
    assigned or the differentiation does not converge.
    """
    g = _Growing(s)
    highest = {j for j in range(len(s.variables)) if s.highest(j)}
    _, v2e = maximum_matching(s.incidence, len(s.variables), highest)
    assign = dict(v2e)  # unknown -> equation
    matched = set(assign.values())
    for k in range(len(s.equations)):
        if k not in matched:
            _assign_equation(g, k, assign)
    final = g.s
    return replace(final, matching={e: v for v, e in sorted(assign.items()) if final.eq_der[e] is None})
