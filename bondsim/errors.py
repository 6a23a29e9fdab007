"""Typed errors of bondsim.

Every error raised on bad input or a failed simulation is one of these, and its
message names the component, port, parameter, equation or variable at fault.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """A hint naming the candidates closest to ``name`` (difflib), e.g. ``"; did you mean 'k'?"``, or ``""``."""
    close = difflib.get_close_matches(name, [str(c) for c in candidates], n=3, cutoff=0.6)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


class BondsimError(Exception):
    """Base class of every error bondsim raises on purpose."""


class ConnectionError(BondsimError):  # noqa: A001 - the domain name is the right one
    """Ports that cannot be connected (different domains, unknown port, duplicate)."""


class StructureError(BondsimError):
    """The equation system is structurally over- or under-determined or singular.

    Attributes
    ----------
    equations : list[str]
        The offending equations, each with the component it came from.
    variables : list[str]
        The variables that no equation determines (or that are over-determined).
    """

    def __init__(self, message: str, equations: Iterable[str] = (), variables: Iterable[str] = ()) -> None:
        self.equations = list(equations)
        self.variables = list(variables)
        super().__init__(message)


class UnitError(BondsimError):
    """A unit that cannot be parsed, a value in the wrong unit, or an equation whose terms
    disagree in physical dimension."""


class EquationError(BondsimError, TypeError):
    """An equation that is not one: a side that is neither a number nor a sympy expression."""


class ParameterError(BondsimError, ValueError):
    """A parameter (or parameter-file key) that is missing, unknown, mistyped or unphysical."""


class MediumRangeError(BondsimError, ValueError):
    """A medium (equation of state) evaluated outside its valid range."""


class SimulationError(BondsimError):
    """The solver failed or a variable left its physical range.

    Attributes
    ----------
    time : float or None
        Simulation time [s] at which the failure was detected.
    variables : list[str]
        The variables that went non-finite or out of bounds.
    result : bondsim.Result or None
        The partial result, up to the last good time (None where the run did not start).
    stats : dict
        Solver statistics up to the failure (steps, function and Jacobian evaluations, events).
    """

    def __init__(self, message, time=None, variables=(), result=None, stats=None):
        self.time = time
        self.variables = list(variables)
        self.result = result
        self.stats = dict(stats or {})
        super().__init__(message)
