"""SUNDIALS CVODE (BDF) and IDA through scikit-sundae's Python interface.

CVODE takes an ODE (a torn DAE reaches it through bondsim.solve.torn); IDA
takes the residual form F(t, y, y') = 0 of either kind: a DAE's generated
residual, or y' − f(y) for an ODE.  CVODE first tries SUNDIALS' own output loop
(fast); where that fails, and always for IDA, the segment is stepped output by
output so a failure is located and diagnosed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import sksundae as sun

from . import messages
from .segment import Segment, SegmentFailed, SegmentTask


def _options(task: SegmentTask, with_yp: bool) -> dict:
    opt = task.options
    rtol, atol = opt.tolerances(task.n)
    opts: dict[str, Any] = {
        "rtol": rtol,
        "atol": atol,
        "max_num_steps": opt.max_num_steps,
        "max_step": opt.max_step,
    }
    if opt.max_order:
        opts["max_order"] = int(opt.max_order)
    if task.n_indicators:
        indicators = task.fns["indicators"]

        def events_ida(t, y, yp, ev):
            indicators(t, y, ev)

        def events_cvode(t, y, ev):
            indicators(t, y, ev)

        eventsfn = events_ida if with_yp else events_cvode
        eventsfn.terminal = [True] * task.n_indicators  # type: ignore[union-attr]
        eventsfn.direction = list(task.directions)  # type: ignore[union-attr]
        opts.update(eventsfn=eventsfn, num_events=task.n_indicators)
    return opts


def _fired(i_events: Any) -> list[tuple[int, int]]:
    info = np.asarray(i_events)
    info = info[-1] if info.ndim > 1 else info
    return [(k, int(np.sign(d))) for k, d in enumerate(info) if d != 0]


def _stats(sol: Any) -> dict:
    return {"nfev": int(getattr(sol, "nfev", 0) or 0), "njev": int(getattr(sol, "njev", 0) or 0)}


def cvode(task: SegmentTask) -> Segment:
    """An ODE segment with CVODE (BDF, dense direct linear solver, analytic Jacobian)."""
    return _quietly(_cvode, task)


def ida(task: SegmentTask) -> Segment:
    """A segment of F(t, y, y') = 0 with IDA (the torn unknowns algebraic)."""
    return _quietly(_ida, task)


def _quietly(backend: Callable, task: SegmentTask) -> Segment:
    """Run a backend with what scikit-sundae prints collected: carried in the failure or the segment."""
    try:
        with messages.collected() as said:
            seg = backend(task)
    except SegmentFailed as fail:
        if said:
            fail.args = (f"{fail.args[0]}; SUNDIALS said: {messages.summary(said)}",)
        raise
    seg.messages = said
    return seg


def _cvode(task: SegmentTask) -> Segment:
    jacobian = task.fns["jacobian"]

    def jacfn(t, y, yp, jj):
        jacobian(t, y, jj)

    def make():
        return sun.cvode.CVODE(task.fns["rhs"], jacfn=jacfn, method="BDF", **_options(task, False))

    fast = _whole_segment(make(), task)
    if fast is not None:
        return fast
    solver = make()
    return _stepped(solver, solver.init_step(task.t0, task.y0), task, "CVODE")


def _ida(task: SegmentTask) -> Segment:
    ns, n = task.n_states, task.n
    residual = task.fns.get("residual") or _ode_residual(task.fns["rhs"])
    jacobian, jtmp = task.fns["jacobian"], np.zeros((n, n))
    diagonal = np.arange(ns)

    def jacfn(t, y, yp, res, cj, jj):  # dF/dy + cj dF/dy'
        jacobian(t, y, jtmp)
        jj[:ns, :] = -jtmp[:ns, :]
        jj[ns:, :] = jtmp[ns:, :]
        jj[diagonal, diagonal] += cj

    f = np.zeros(n)
    residual(task.t0, task.y0, np.zeros(n), f)
    yp0 = np.zeros(n)
    yp0[:ns] = -f[:ns]  # residual = y' − f(y) at y' = 0
    algebraic = list(range(ns, n)) or None
    solver = sun.ida.IDA(residual, jacfn=jacfn, algebraic_idx=algebraic, **_options(task, True))
    return _stepped(solver, solver.init_step(task.t0, task.y0, yp0), task, "IDA")


def _ode_residual(rhs: Callable) -> Callable:
    def residual(t, y, yp, res):
        rhs(t, y, res)
        res[:] = yp - res

    return residual


def _whole_segment(solver: Any, task: SegmentTask) -> Segment | None:
    """The whole segment in SUNDIALS' own output loop; None where it does not
    succeed (the caller then steps, which diagnoses and copes with restarts)."""
    tspan = np.concatenate([[task.t0], task.t_out])
    try:
        sol = solver.solve(tspan, task.y0)
    except (RuntimeError, ValueError):
        return None
    if not sol.success:
        return None
    ts, ys = np.asarray(sol.t, dtype=float)[1:], np.asarray(sol.y, dtype=float)[1:]
    if sol.t_events is not None and len(sol.t_events):
        t_hit, y_hit = float(sol.t_events[-1]), np.asarray(sol.y_events[-1], dtype=float)
        keep = ts < t_hit  # the terminal point is appended; it becomes the event's left limit
        return Segment(ts[keep], ys[keep], _fired(sol.i_events), t_hit, y_hit, _stats(sol))
    return Segment(ts, ys, stats=_stats(sol))


def _stepped(solver: Any, start: Any, task: SegmentTask, name: str) -> Segment:
    """Step output time by output time, so events and restarts stay under our control."""
    out_t: list[float] = []
    out_y: list[np.ndarray] = []

    def partial() -> Segment:
        return Segment(np.array(out_t), np.array(out_y).reshape(-1, task.n))

    if not start.success:
        raise SegmentFailed(
            f"{name} could not start at t = {task.t0:.9g} s: {start.message}", task.t0, task.y0, partial()
        )
    for tout in task.t_out:
        step = solver.step(float(tout), tstop=task.t_end)
        t_now = float(np.atleast_1d(step.t)[-1])
        y_now = np.asarray(step.y, dtype=float).reshape(-1)
        if not step.success:
            seg = partial()
            seg.stats = _stats(step)
            raise SegmentFailed(f"{name} failed at t = {t_now:.9g} s: {step.message}", t_now, y_now, seg)
        if step.status == 2:  # root found: the segment ends at the event
            seg = partial()
            return Segment(seg.t, seg.y, _fired(step.i_events), t_now, y_now, _stats(step))
        out_t.append(t_now)
        out_y.append(y_now)
    seg = partial()
    seg.stats = _stats(step) if task.t_out.size else {}
    return seg
