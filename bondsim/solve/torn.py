"""A torn DAE seen as an ODE in its states, for the ODE-only backends.

The semi-explicit index-1 DAE x' = f(x, w), 0 = g(x, w) has, wherever g_w is
regular, the state-space form x' = f(x, w(x)): at every evaluation the torn
unknowns w are found by Newton's method on g from the last solution, and the
Jacobian is the Schur complement  f_x − f_w g_w⁻¹ g_x  of the full one.  A point
where Newton fails gives NaN, so the solver rejects the step.

Newton's steps solve with the last factored g_w (a chord method, as CVODE's own
Newton iteration reuses its Jacobian): the full Jacobian is evaluated only where
there is none yet, where a step on an older one shrank by less than
NEWTON_CONTRACTION, or gave non-finite numbers.  The C driver (cvode_driver.c)
runs the same iteration with these constants.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dgetrf, dgetrs

from .segment import Segment, SegmentTask

NEWTON_ITERATIONS = 30
NEWTON_TOLERANCE = 1e-12  # relative error of w at which it is converged
#: successive steps on one g_w that shrink by a rate above this: the iteration converges too slowly,
#: and g_w is evaluated again at the iterate
NEWTON_CONTRACTION = 0.25


class TornODE:
    """rhs, jacobian and indicators of the states x alone (torn unknowns solved inside)."""

    def __init__(self, task: SegmentTask):
        self.ns, n = task.n_states, task.n
        self.residual, self.full_jacobian = task.fns["residual"], task.fns["jacobian"]
        self.full_indicators = task.fns["indicators"]
        self.y = np.array(task.y0, dtype=float)
        self.zero, self.res, self.jac = np.zeros(n), np.zeros(n), np.zeros((n, n))
        self.lu: tuple[np.ndarray, np.ndarray] | None = None  # g_w factored (LAPACK getrf), if regular
        self.evaluations = [0, 0]  # residuals and full Jacobians Newton's method evaluated

    def refactor(self, t: float) -> bool:
        """g_w at the current iterate, evaluated and factored; False where singular or not finite."""
        self.evaluations[1] += 1
        self.full_jacobian(t, self.y, self.jac)
        return self.factor()

    def factor(self) -> bool:
        """Factor g_w of self.jac (LU with partial pivoting) into self.lu; False where it is singular."""
        ns, self.lu = self.ns, None
        g_w = self.jac[ns:, ns:]
        if np.all(np.isfinite(g_w)):
            lu, pivots, info = dgetrf(g_w)
            self.lu = (lu, pivots) if info == 0 else None
        return self.lu is not None

    def solve(self, t: float, x: np.ndarray) -> bool:
        """Make the torn unknowns consistent with the states x (in self.y); False where Newton's method
        fails (the last solution kept, g_w forgotten).  Converged where the error left, the step's size
        (relative to 1 + |w|, largest entry) times rate/(1 − rate) of successive steps on one g_w (the
        step itself for a first step or a rate above 1/2), is within NEWTON_TOLERANCE."""
        ns, y = self.ns, self.y
        start = y[ns:].copy()
        y[:ns] = x
        refresh, previous = self.lu is None, np.inf
        for _ in range(NEWTON_ITERATIONS):
            fresh = refresh
            self.evaluations[0] += 1
            self.residual(t, y, self.zero, self.res)
            if fresh and not self.refactor(t):
                break
            assert self.lu is not None
            step = dgetrs(*self.lu, -self.res[ns:])[0]
            refresh = not np.all(np.isfinite(step))
            if refresh and fresh:
                break
            if refresh:  # (the step is not taken)
                continue
            y[ns:] += step
            size = float(np.max(np.abs(step) / (1.0 + np.abs(y[ns:]))))
            if fresh:
                previous = np.inf  # (a rate only between steps on one g_w; 0 for a first step)
            rate = size / previous
            if size * (rate / (1.0 - rate) if 0.0 < rate < 0.5 else 1.0) <= NEWTON_TOLERANCE:
                return True
            refresh = rate > NEWTON_CONTRACTION
            previous = size
        y[ns:] = start
        self.lu = None  # (g_w of an iterate that led nowhere: it could lead the next solve to another root)
        return False

    def rhs(self, t: float, x: np.ndarray, out: np.ndarray) -> None:
        if not self.solve(t, x):
            out[:] = np.nan
            return
        self.residual(t, self.y, self.zero, self.res)
        out[:] = -self.res[: self.ns]  # residual = yp − f at yp = 0

    def jacobian(self, t: float, x: np.ndarray, jj: np.ndarray) -> None:
        ns = self.ns
        if not self.solve(t, x):
            jj[:, :] = np.nan
            return
        self.full_jacobian(t, self.y, self.jac)  # (its g_w factored is the freshest for the next solves)
        if not self.factor():
            jj[:, :] = np.nan
            return
        assert self.lu is not None
        j = self.jac
        jj[:, :] = j[:ns, :ns] - j[:ns, ns:] @ dgetrs(*self.lu, j[ns:, :ns])[0]

    def indicators(self, t: float, x: np.ndarray, out: np.ndarray) -> None:
        self.solve(t, x)
        self.full_indicators(t, self.y, out)

    def full(self, t: float, x: np.ndarray) -> np.ndarray:
        """The whole solver vector (states and torn unknowns) at states x."""
        self.solve(t, x)
        return self.y.copy()


def state_task(task: SegmentTask) -> tuple[SegmentTask, TornODE]:
    """The segment task of the states alone, and the adapter that expands it back."""
    ode = TornODE(task)
    fns = {"rhs": ode.rhs, "jacobian": ode.jacobian, "indicators": ode.indicators}
    reduced = SegmentTask(
        task.t0,
        task.y0[: task.n_states].copy(),
        task.t_out,
        fns,
        task.n_states,
        task.directions,
        task.options,
        task.p,
        task.z,
    )
    return reduced, ode


def expand(segment: Segment, ode: TornODE) -> Segment:
    """A state-only segment with the torn unknowns filled in at every output."""
    y = np.array([ode.full(t, x) for t, x in zip(segment.t, segment.y, strict=True)]).reshape(
        len(segment.t), len(ode.y)
    )
    t_event, y_at_event = segment.t_event, segment.y_event
    y_event = None if t_event is None or y_at_event is None else ode.full(float(t_event), y_at_event)
    stats = {**segment.stats, "newton_residuals": ode.evaluations[0], "newton_jacobians": ode.evaluations[1]}
    return Segment(segment.t, y, segment.fired, segment.t_event, y_event, stats, segment.messages)
