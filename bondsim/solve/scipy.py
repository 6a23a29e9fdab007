"""scipy's ``solve_ivp`` (Radau, BDF, LSODA): the fallback backend, ODE segments.

Events are scipy's terminal events on the same indicators.  scipy places the
located time on either side of the zero; the event state is taken just past it
(on the dense output), where the indicator has changed sign, as SUNDIALS does,
so the restarted segment does not find the same crossing again.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from .segment import Segment, SegmentFailed, SegmentTask, empty_segment

METHODS = {"scipy-radau": "Radau", "scipy-bdf": "BDF", "scipy-lsoda": "LSODA"}
EVALUATIONS_PER_STEP = 10


def integrate(task: SegmentTask, solver: str) -> Segment:
    """An ODE segment with ``solve_ivp`` (``solver`` one of METHODS)."""
    method = METHODS[solver]
    rhs, jacobian = task.fns["rhs"], task.fns["jacobian"]
    n = task.n
    budget = _evaluation_budget(task)
    last: list[Any] = [task.t0, task.y0, 0]  # time, state and count of the latest evaluation

    def fun(t, y):
        last[:] = t, y, last[2] + 1
        if last[2] > budget:
            raise _OverBudget
        out = np.empty(n)
        rhs(t, np.ascontiguousarray(y, dtype=float), out)
        return out

    def jac(t, y):
        jj = np.zeros((n, n))
        jacobian(t, np.ascontiguousarray(y, dtype=float), jj)
        if not np.all(np.isfinite(jj)):  # scipy's LU would raise a bare ValueError
            raise _NonFiniteJacobian(t, y)
        return jj

    opt = task.options
    indicators = _Indicators(task)
    try:
        sol = _solve_ivp(task, method, fun, jac, indicators)
    except _OverBudget:
        message = (
            f"{method} failed at t = {last[0]:.9g} s: too much work (more than {budget} right-hand side "
            f"evaluations, max_num_steps = {opt.max_num_steps} steps per output interval)"
        )
        raise SegmentFailed(message, float(last[0]), last[1], empty_segment(n)) from None
    except _NonFiniteJacobian as bad:
        message = f"{method} failed at t = {bad.t:.9g} s: the Jacobian is not finite (the model left its domain)"
        raise SegmentFailed(message, bad.t, bad.y, empty_segment(n)) from None
    ts, ys = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float).reshape(n, -1).T
    stats = {"nfev": int(sol.nfev), "njev": int(sol.njev)}
    if sol.status < 0:
        t_fail = float(ts[-1]) if len(ts) else task.t0
        y_fail = ys[-1] if len(ts) else task.y0
        raise SegmentFailed(
            f"{method} failed at t = {t_fail:.9g} s: {sol.message}", t_fail, y_fail, Segment(ts, ys, stats=stats)
        )
    if sol.status == 1:
        return _at_event(task, sol, ts, ys, stats, indicators)
    return Segment(ts, ys, stats=stats)


class _OverBudget(Exception):
    """Raised inside the right-hand side when a segment has used up its evaluations."""


class _NonFiniteJacobian(Exception):
    """Raised inside the Jacobian when it holds NaN or Inf, with the time and state."""

    def __init__(self, t: float, y: np.ndarray):
        super().__init__(t)
        self.t, self.y = float(t), np.array(y, dtype=float)


def _evaluation_budget(task: SegmentTask) -> int:
    """Right-hand side evaluations a segment may take: scipy has no step limit, so
    max_num_steps (steps per output interval) is enforced on the evaluations, at
    EVALUATIONS_PER_STEP per step (a few Newton iterations of an implicit step)."""
    return EVALUATIONS_PER_STEP * task.options.max_num_steps * max(1, len(task.t_out))


def _solve_ivp(task: SegmentTask, method: str, fun: Callable, jac: Callable, indicators: _Indicators) -> Any:
    opt = task.options
    rtol, atol = opt.tolerances(task.n)
    return solve_ivp(
        fun,
        (task.t0, task.t_end),
        task.y0,
        method=method,
        t_eval=task.t_out,
        events=_events(task, indicators) or None,
        dense_output=task.n_indicators > 0,
        rtol=rtol,
        atol=atol,
        jac=jac,
        max_step=opt.max_step or np.inf,
    )


def _events(task: SegmentTask, indicators: _Indicators) -> list[Callable]:
    events = []
    for k, direction in enumerate(task.directions):

        def event(t, y, k=k):
            return indicators(t, y)[k]

        event.terminal, event.direction = True, direction  # type: ignore[attr-defined]
        events.append(event)
    return events


class _Indicators:
    """The indicators at a time of the segment, one value per time.  scipy detects a crossing on
    the values at the step ends, then brackets it on the dense output, which differs from the step
    ends by round-off: an indicator at round-off from zero there (a part at rest on a contact) would
    change sign and leave brentq with no bracket.  A time asked again gets the value it had."""

    def __init__(self, task: SegmentTask):
        self.fn, self.n = task.fns["indicators"], task.n_indicators
        self.at: dict[float, np.ndarray] = {}
        self.latest = -np.inf

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        t = float(t)
        if t not in self.at:
            if t > self.latest:  # a new step end: only the last one can bracket a crossing
                self.at = {s: g for s, g in self.at.items() if s >= self.latest}
                self.latest = t
            g = np.zeros(self.n)
            self.fn(t, np.ascontiguousarray(y, dtype=float), g)
            self.at[t] = g
        return self.at[t]


def _at_event(task: SegmentTask, sol: Any, ts: np.ndarray, ys: np.ndarray, stats: dict, memo: _Indicators) -> Segment:
    """The earliest terminal event, its state taken just past the zero crossing."""
    k, t_root = min(((k, float(te[0])) for k, te in enumerate(sol.t_events) if len(te)), key=lambda kt: kt[1])
    indicators, g = task.fns["indicators"], np.zeros(task.n_indicators)
    t_prev = float(ts[ts < t_root][-1]) if np.any(ts < t_root) else task.t0
    before = np.sign(memo(t_prev, sol.sol(t_prev))[k]) or -np.sign(task.directions[k] or 1)
    step = 4 * np.finfo(float).eps * max(1.0, abs(t_root))
    t_hit, y_hit = t_root, np.asarray(sol.y_events[k][0], dtype=float)
    for _ in range(20):  # move right until the indicator has crossed
        indicators(t_hit, np.ascontiguousarray(y_hit, dtype=float), g)
        if np.sign(g[k]) == -before:
            break
        t_hit += step
        step *= 2.0
        y_hit = np.asarray(sol.sol(t_hit), dtype=float)
    keep = ts < t_hit
    return Segment(ts[keep], ys[keep], [(k, -int(before))], float(t_hit), y_hit, stats)
