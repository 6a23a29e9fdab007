"""The structural passes, in order.

Each pass is one function ``SystemStructure -> SystemStructure`` in its own
module; none reaches back to an earlier one.

1. ``find_relations``: event-generating relations → mode symbols (relations.py)
2. ``name_derivatives``: der(x) → derivative symbols (derivatives.py)
3. ``eliminate_aliases``: a = ±b and a = k removed, observables kept (alias.py)
4. ``check_balance``: incidence graph; equations vs unknowns by matching (balance.py)
5. ``pantelides``: index reduction by differentiating equations (index.py)
6. ``select_dummy_derivatives``: dummy derivatives, states, final matching (dummy.py)
7. ``sort_and_tear``: BLT order, per-block solving and tearing (blt.py)
"""

from __future__ import annotations

from collections.abc import Callable

from ..flatten import FlatModel
from .alias import eliminate_aliases
from .balance import check_balance
from .blt import sort_and_tear
from .derivatives import name_derivatives
from .dummy import select_dummy_derivatives
from .index import pantelides
from .relations import find_relations
from .state import SystemStructure

__all__ = ["PASSES", "run"]

Pass = Callable[[SystemStructure], SystemStructure]

PASSES: tuple[Pass, ...] = (
    find_relations,
    name_derivatives,
    eliminate_aliases,
    check_balance,
    pantelides,
    select_dummy_derivatives,
    sort_and_tear,
)


def run(flat: FlatModel, passes: tuple[Pass, ...] = PASSES) -> SystemStructure:
    """Every pass in order on the flat model; returns the final structure.

    ``passes`` may be a prefix of PASSES, to inspect an intermediate stage.
    """
    s = SystemStructure.from_flat(flat)
    for step in passes:
        s = step(s)
    return s
