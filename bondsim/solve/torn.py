"""A torn DAE seen as an ODE in its states, for the ODE-only backends.

The semi-explicit index-1 DAE x' = f(x, w), 0 = g(x, w) has, wherever g_w is
regular, the state-space form x' = f(x, w(x)): at every evaluation the torn
unknowns w are found by Newton's method on g from the last solution, and the
Jacobian is the Schur complement  f_x − f_w g_w⁻¹ g_x  of the full one.  A point
where Newton fails gives NaN, so the solver rejects the step.
"""

from __future__ import annotations

import numpy as np

from .segment import Segment, SegmentTask

NEWTON_ITERATIONS = 30
NEWTON_TOLERANCE = 1e-12  # relative step at which w is converged


class TornODE:
    """rhs, jacobian and indicators of the states x alone (torn unknowns solved inside)."""

    def __init__(self, task: SegmentTask):
        self.ns, n = task.n_states, task.n
        self.residual, self.full_jacobian = task.fns["residual"], task.fns["jacobian"]
        self.full_indicators = task.fns["indicators"]
        self.y = np.array(task.y0, dtype=float)
        self.zero, self.res, self.jac = np.zeros(n), np.zeros(n), np.zeros((n, n))

    def solve(self, t: float, x: np.ndarray) -> bool:
        """Make the torn unknowns consistent with the states x (in self.y)."""
        ns, y = self.ns, self.y
        start = y[ns:].copy()
        y[:ns] = x
        for _ in range(NEWTON_ITERATIONS):
            self.residual(t, y, self.zero, self.res)
            self.full_jacobian(t, y, self.jac)
            try:
                step = np.linalg.solve(self.jac[ns:, ns:], -self.res[ns:])
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(step)):
                break
            y[ns:] += step
            if np.all(np.abs(step) <= NEWTON_TOLERANCE * (1.0 + np.abs(y[ns:]))):
                return True
        y[ns:] = start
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
        self.full_jacobian(t, self.y, self.jac)
        j = self.jac
        jj[:, :] = j[:ns, :ns] - j[:ns, ns:] @ np.linalg.solve(j[ns:, ns:], j[ns:, :ns])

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
    return Segment(segment.t, y, segment.fired, segment.t_event, y_event, segment.stats, segment.messages)
