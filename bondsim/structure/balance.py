"""Balance check: the integer incidence graph of the equations left after alias
elimination, and a count of equations against unknown families (a variable and
its derivatives count once) by maximum matching.  A model that does not balance
is reported with its Dulmage–Mendelsohn parts: the over-determined equations
and the under-determined variables together with the equations that contain them.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from ..errors import StructureError
from .matching import dulmage_mendelsohn, maximum_matching

if TYPE_CHECKING:
    from .state import SystemStructure

__all__ = ["check_balance"]

MAX_NAMED = 20  # equations and variables quoted in an error message


def _with_graph(s: SystemStructure) -> SystemStructure:
    """Unknowns (variables, then the derivatives that appear) numbered, incidence as index sets."""
    pairs = [(x, s.derivatives[x]) for x in s.variables if x in s.derivatives]
    syms = s.variables + [dx for _, dx in pairs]
    index = {v: j for j, v in enumerate(syms)}
    var_der: list[int | None] = [None] * len(syms)
    var_base: list[int | None] = [None] * len(syms)
    for x, dx in pairs:
        var_der[index[x]], var_base[index[dx]] = index[dx], index[x]
    by_sym = s.flat.by_symbol
    n = len(s.equations)
    return replace(
        s,
        variables=syms,
        incidence=[{index[v] for v in e.free_symbols if v in index} for e in s.equations],
        var_der=var_der,
        var_base=var_base,
        eq_der=[None] * n,
        eq_base=[None] * n,
        priority=[by_sym[v].state_priority if v in by_sym else 0 for v in syms],
        n_original=n,
    )


def _kind(n_eq: int, n_var: int, over: bool, under: bool) -> str:
    if n_eq > n_var or (over and not under):
        return f"over-determined ({n_eq} equations, {n_var} variables)"
    if n_eq < n_var or (under and not over):
        return f"under-determined ({n_eq} equations, {n_var} variables)"
    return "structurally singular"


def _imbalance(s: SystemStructure, over_e: set[int], under_e: set[int], under_v: set[int], n: int) -> StructureError:
    """The error naming the Dulmage–Mendelsohn parts.

    ``equations`` holds the over-determined equations (with the alias equations
    they contradict); when there are none, the equations of the under-determined
    part, i.e. those that contain a variable no equation determines.
    """
    conflicting = [s.descriptions[i] for i in sorted(over_e)]
    for i in sorted(over_e):  # alias equations consumed earlier that this one contradicts
        conflicting += [d for d in s.conflicts.get(i, []) if d not in conflicting]
    undetermined = [s.descriptions[i] for i in sorted(under_e - over_e)]
    variables = [s.variables[j].name for j in sorted(under_v)]
    msg = "the model is " + _kind(len(s.equations), n, bool(over_e), bool(under_v))
    if conflicting:
        msg += "; conflicting equations: " + "; ".join(conflicting[:MAX_NAMED])
    if variables:
        msg += "; variables no equation determines: " + ", ".join(variables[:MAX_NAMED])
    if undetermined:
        msg += "; equations that contain them: " + "; ".join(undetermined[:MAX_NAMED])
    return StructureError(msg, conflicting or undetermined, variables)


def check_balance(s: SystemStructure) -> SystemStructure:
    """Pass 4: number the unknowns, build the incidence graph, and check that the
    equations match the unknown families one to one.

    Returns the structure with its integer part (``incidence``, ``var_der``,
    ``var_base``, ``eq_der``, ``eq_base``, ``priority``, ``n_original``).
    Raises StructureError naming the over- or under-determined part.
    """
    s = _with_graph(s)
    families = [{s.family(j) for j in vs} for vs in s.incidence]
    n = len(s.variables)
    e2v, v2e = maximum_matching(families, n)
    bases = {j for j in range(n) if s.var_base[j] is None}
    if len(e2v) == len(s.equations) == len(bases):
        return s
    over_e, _, under_e, under_v = dulmage_mendelsohn(families, n, e2v, v2e, bases)
    raise _imbalance(s, over_e, under_e, under_v, len(bases))
