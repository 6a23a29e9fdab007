"""Structural simplification: FlatModel → ReducedModel.

The passes and their order are listed in :mod:`bondsim.structure.pipeline`;
they share one record, :class:`~bondsim.structure.state.SystemStructure`.
"""

from __future__ import annotations

from ..flatten import FlatModel
from .pipeline import run
from .relations import Relation
from .state import Assign, ReducedModel, SystemStructure, TornBlock

__all__ = ["ReducedModel", "SystemStructure", "reduce", "Assign", "TornBlock", "Relation"]


def reduce(flat: FlatModel) -> ReducedModel:
    """Entry point: structural simplification of a flat model."""
    return ReducedModel.from_structure(run(flat))
