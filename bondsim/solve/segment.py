"""The one interface every backend implements: integrate a smooth segment.

A segment runs from (t0, y0) under fixed modes over a list of output times (the
last one is the end of the simulation) until that end or the first event.  The
task carries the bound model functions and the solver options; the answer is a
:class:`Segment`.  A backend that fails raises :class:`SegmentFailed` with what
it reached, so the run can hand the user a partial Result.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class SolverOptions:
    """Tolerances and limits shared by every backend.

    rtol [-], atol [units of y]: local error tolerances; max_step [s] (0: none);
    max_num_steps: steps per output interval; max_order: of the BDF formula (None:
    the solver's own); sparse: factor the Jacobian as a sparse matrix (C CVODE only);
    quadratures: positions in y of states that only integrate others and feed nothing
    back (the energy audit's), kept out of the error control (``tolerances``);
    nominals: (position in y, nominal [units of y]) of the states that declare a nominal
    magnitude (``Component.variable(nominal=...)``): their absolute tolerance is rtol·nominal,
    so a state whose physics is sensitive to a small part of its value (an oil mass, whose
    pressure moves by β·δm/m) is controlled on that part.
    """

    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float = 0.0
    max_num_steps: int = 100000
    max_order: int | None = None
    sparse: bool = False
    quadratures: tuple[int, ...] = ()
    nominals: tuple[tuple[int, float], ...] = ()
    _vectors: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def tolerance_vector(self, n: int) -> tuple[float, np.ndarray]:
        """``tolerances(n)`` with atol as a contiguous vector of n entries, computed once per n
        (read-only: every segment of a run shares it)."""
        found = self._vectors.get(n)
        if found is None:
            rtol, atol = self.tolerances(n)
            vector = np.ascontiguousarray(np.broadcast_to(atol, n), dtype=float)
            vector.flags.writeable = False
            found = self._vectors[n] = (float(rtol), vector)
        return found

    def tolerances(self, n: int) -> tuple[float, float | np.ndarray]:
        """(rtol, atol) for a solver of the first ``n`` entries of y.  A state with a nominal has
        atol rtol·nominal.  A quadrature's weight vanishes (atol 1e300), and the other tolerances
        shrink by √(N₀/n) (N₀ of the n are not quadratures), so the weighted RMS norm over n
        entries equals the norm over the N₀: the solver takes the steps it takes without the
        quadratures."""
        quad = [k for k in self.quadratures if k < n]
        nominal = [(k, value) for k, value in self.nominals if k < n]
        if not quad and not nominal:
            return self.rtol, self.atol
        scale = float(np.sqrt((n - len(quad)) / n))
        atol = np.full(n, self.atol * scale)
        for k, value in nominal:
            atol[k] = self.rtol * value * scale
        atol[quad] = 1e300
        return self.rtol * scale, atol


class BoundFunctions(Mapping):
    """A model's solver-facing callables with p and z bound (``bind(p, z)`` of the generated or
    compiled code), bound on first use: the C CVODE driver calls the library itself and never
    needs them, and a stick-slip run starts thousands of segments."""

    def __init__(self, bind: Callable[[Any, Any], dict], p: np.ndarray, z: np.ndarray):
        self._bind, self._p, self._z = bind, p, z
        self._fns: dict | None = None

    def _bound(self) -> dict:
        if self._fns is None:
            self._fns = self._bind(self._p, self._z)
        return self._fns

    def __getitem__(self, name: str) -> Callable:
        return self._bound()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._bound())

    def __len__(self) -> int:
        return len(self._bound())


@dataclass
class SegmentTask:
    """One smooth segment: start, output times, bound model functions, options.

    ``fns`` holds the solver-facing callables of the model with parameters and
    modes bound: ``rhs(t, y, out)`` (ODE) or ``residual(t, y, yp, out)`` (DAE),
    ``jacobian(t, y, jj)`` (dense d(f or g)/dy) and ``indicators(t, y, out)``.
    ``n_states`` leading entries of y are differential, the rest algebraic.
    ``native`` is the model's compiled library (for the C CVODE driver) or None.
    """

    t0: float
    y0: np.ndarray
    t_out: np.ndarray
    fns: Mapping
    n_states: int
    directions: list[int]
    options: SolverOptions
    p: np.ndarray
    z: np.ndarray
    native: Any = None

    @property
    def t_end(self) -> float:
        return float(self.t_out[-1])

    @property
    def n(self) -> int:
        return len(self.y0)

    @property
    def n_indicators(self) -> int:
        return len(self.directions)


@dataclass
class Segment:
    """What a backend reached: output times and states (rows) before any event;
    at an event the fired indicators [(index, +1 rising | -1 falling)], the event
    time [s] and state; solver statistics (steps, function and Jacobian evaluations); what
    the solver printed on the way (bondsim.solve.messages)."""

    t: np.ndarray
    y: np.ndarray
    fired: list[tuple[int, int]] | None = None
    t_event: float | None = None
    y_event: np.ndarray | None = None
    stats: dict = field(default_factory=dict)
    messages: list[str] = field(default_factory=list)


class SegmentFailed(Exception):
    """A backend could not integrate on: the time and state where it stopped and the
    part of the segment it completed (``partial``); the run turns this into a
    SimulationError naming the offending variables."""

    def __init__(self, message: str, t: float, y: np.ndarray, partial: Segment):
        super().__init__(message)
        self.t, self.y, self.partial = t, np.asarray(y, dtype=float), partial

    def __reduce__(self) -> tuple:  # (picklable with its fields: worker processes send errors back)
        return type(self), (str(self), self.t, self.y, self.partial)


def empty_segment(n: int) -> Segment:
    return Segment(np.zeros(0), np.zeros((0, n)))


def add_stats(total: dict, more: dict) -> None:
    """Accumulate solver statistics (counts) of one segment into the run's."""
    for key, value in more.items():
        total[key] = total.get(key, 0) + int(value)
