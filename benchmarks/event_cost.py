"""Cost per located event of the EOS study's quasi-static case (thousands of stick-slip events).

For each EOS: compile the quasi-static rig once, then time ``Model.simulate`` (median of 3) and
split it into the time inside the C CVODE segments and everything else (Python per event:
restart set-up, event affects, consistency, result table), per event. Also prints the CVODE
work per segment for slip (< 0.1 s) and stick segments, and the cost of one right-hand side,
since the C time is steps x right-hand sides. Goal (issue 11, goal 4): the study <= 10 s warm on
2 cores; this script shows where a quasi-static case spends it.

Run: python benchmarks/event_cost.py [pr span ...]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from bondsim.models import load_strut
from bondsim.models.rigs import quasi_static_test

from bondsim.solve import native_cvode
from bondsim.solve import run as run_module

REPEAT = 3


def timed_segments(log: list):
    """A wrapper of the C segment that logs (duration [s], steps, rhs, wall [s]) of each segment."""
    segment = native_cvode.segment

    def timed(task):
        t0 = time.perf_counter()
        seg = segment(task)
        if seg is not None:
            end = seg.t_event if seg.fired else task.t_end
            log.append((end - task.t0, seg.stats["nsteps"], seg.stats["nfev"], time.perf_counter() - t0))
        return seg

    return segment, timed


def rhs_cost(model) -> float:
    """Seconds per call of the compiled right-hand side (through cffi) at the start state."""
    code = model.code.native
    n = len(model.layout.y)
    y, out, z = np.array(model.initial_assignment({})[0], dtype=float), np.zeros(n), model.initial_mode_vector()
    rhs = code.bind(model.parameter_vector({}), z)["rhs"]
    t0 = time.perf_counter()
    for _ in range(2000):
        rhs(0.0, y, out)
    return (time.perf_counter() - t0) / 2000


def one(eos: str) -> None:
    res = quasi_static_test(load_strut("naval_two_stage", eos=eos))
    model, runs = res.model, []
    for _ in range(REPEAT):
        log: list = []
        original, timed = timed_segments(log)
        run_module.native_cvode.segment = timed
        try:
            t0 = time.perf_counter()
            again = model.simulate(6000.0, output=400, rtol=1e-6, atol=1e-9, max_events=200000)
            runs.append((time.perf_counter() - t0, log))
        finally:
            run_module.native_cvode.segment = original
    wall, log = sorted(runs, key=lambda r: r[0])[len(runs) // 2]  # the median run, its own segments
    events = len(again.events)
    a = np.array(log)
    c_time = a[:, 3].sum()
    print(f"{eos}: simulate {wall:.2f} s, {events} events, {1e3 * wall / events:.3f} ms per event")
    print(
        f"    in C CVODE segments {c_time:.2f} s ({100 * c_time / wall:.0f} %), "
        f"the rest {1e3 * (wall - c_time) / events:.3f} ms per event"
    )
    for label, mask in (("slip (< 0.1 s)", a[:, 0] < 0.1), ("stick", a[:, 0] >= 0.1)):
        if mask.any():
            print(
                f"    {label:15s} {int(mask.sum()):5d} segments, {a[mask, 1].mean():6.1f} steps, "
                f"{a[mask, 2].mean():6.1f} right-hand sides, {1e3 * a[mask, 3].mean():.3f} ms each"
            )
    print(f"    one right-hand side {1e6 * rhs_cost(model):.2f} us")


def main(names: list[str]) -> None:
    for eos in names or ["pr", "span"]:
        one(eos)


if __name__ == "__main__":
    main(sys.argv[1:])
