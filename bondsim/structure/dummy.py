"""Dummy derivatives (Mattsson & Söderlind 1993), chosen structurally, and the
matching of the resulting index-1 system.

After Pantelides, each differentiated equation needs one derivative unknown of
its level made algebraic (a dummy derivative); the variables whose derivative
stays a derivative are the states.  Among candidates, a lower
``state_priority`` is made dummy first, so the preferred variables stay states.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from ..errors import StructureError
from .matching import dulmage_mendelsohn, maximum_matching

if TYPE_CHECKING:
    from .state import SystemStructure

__all__ = ["select_dummy_derivatives"]


def _greedy_match(s: SystemStructure, rows: list[int], ordered_cols: list[int]) -> dict[int, int]:
    """Maximum matching of rows to columns that prefers early columns."""
    rank = {j: r for r, j in enumerate(ordered_cols)}
    match_v: dict[int, int] = {}

    def try_row(i: int, seen: set[int]) -> bool:
        for j in sorted((j for j in s.incidence[i] if j in rank), key=rank.__getitem__):
            if j in seen:
                continue
            seen.add(j)
            if j not in match_v or try_row(match_v[j], seen):
                match_v[j] = i
                return True
        return False

    for i in rows:
        try_row(i, set())
    return {i: j for j, i in match_v.items()}


def _dummies(s: SystemStructure) -> set[int]:
    """Level by level from the highest differentiated equations down: the
    derivative unknowns that become algebraic."""
    dummies: set[int] = set()
    rows = [i for i in range(len(s.equations)) if s.eq_der[i] is None and s.eq_base[i] is not None]
    while rows:
        cols: set[int] = set()
        for i in rows:
            cols |= {j for j in s.incidence[i] if s.var_der[j] is None or s.var_der[j] in dummies}
        cols = {j for j in cols if s.var_base[j] is not None and j not in dummies}
        ordered = sorted(cols, key=lambda j: (s.priority[j], -j))  # low priority first
        dummies |= set(_greedy_match(s, rows, ordered).values())
        # one level down: the equations these were differentiated from, if differentiated themselves
        rows = [base for i in rows if (base := s.eq_base[i]) is not None and s.eq_base[base] is not None]
    return dummies


def select_dummy_derivatives(s: SystemStructure) -> SystemStructure:
    """Pass 6: choose the dummy derivatives, hence the states, and match every
    equation to an algebraic unknown or a state derivative.

    Returns the structure with ``dummies``, ``states`` (unknowns whose derivative
    stays a derivative), ``unknowns`` (everything else, in index order) and
    ``matching`` (equation → unknown).  Raises StructureError if the index-1
    system is structurally singular.
    """
    dummies = _dummies(s) if len(s.equations) > s.n_original else set()
    states = [j for j in range(len(s.variables)) if (d := s.var_der[j]) is not None and d not in dummies]
    state_set = set(states)
    unknowns = [j for j in range(len(s.variables)) if j not in state_set]
    candidates = set(unknowns)
    e2v, v2e = maximum_matching(s.incidence, len(s.variables), candidates)
    if len(e2v) != len(s.equations) or len(unknowns) != len(s.equations):
        over_e, _, _, under_v = dulmage_mendelsohn(s.incidence, len(s.variables), e2v, v2e, candidates)
        raise StructureError(
            "after index reduction the system is structurally singular",
            [s.descriptions[i] for i in sorted(over_e)],
            [s.variables[j].name for j in sorted(under_v)],
        )
    return replace(s, dummies=dummies, states=states, unknowns=unknowns, matching=e2v)
