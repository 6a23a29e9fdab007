"""Drop test of the naval two-stage strut: Span (2000) reference EOS vs Peng-Robinson.

Goal (issue 11, goal 3): the Span drop simulate takes at most 3x the PR drop on the
same strut (compile excluded); main at 120ccd6 took PR 0.06 s, Span 1.46 s (24x).

Measured in the same run, for eos in ("pr", "span"):
* first  — the simulate inside the first ``drop_test`` of the EOS in the process (drop_test
  time minus its System.compile, after an ideal-gas drop has paid the process-wide one-offs),
  which pays every lazy set-up of the EOS's Python evaluation;
* repeat — the best of REPEAT further simulates of the same compiled model with the
  arguments drop_test uses, PR and Span interleaved so both see the same machine load.

Run: python benchmarks/span_drop.py   (BONDSIM_CACHE is honoured; default: a fresh cache)
"""

from __future__ import annotations

import os
import tempfile
import time

os.environ.setdefault("BONDSIM_CACHE", tempfile.mkdtemp(prefix="bondsim-bench-cache-"))
from bondsim.models import drop_test, load_strut  # noqa: E402

import bondsim as bs  # noqa: E402

GOAL = 3.0
REPEAT = 7
SIMULATE = dict(output=600, rtol=1e-6, atol=1e-9)  # drop_test's defaults
DURATION, SINK_SPEED = 0.6, 6.0


class CompileTimer:
    """Measures System.compile while active (drop_test compiles inside)."""

    def __init__(self):
        self.seconds = 0.0
        self._compile = bs.System.compile

    def __enter__(self):
        timer, compile_ = self, self._compile

        def timed(system, *args, **kwargs):
            start = time.perf_counter()
            try:
                return compile_(system, *args, **kwargs)
            finally:
                timer.seconds += time.perf_counter() - start

        bs.System.compile = timed
        return self

    def __exit__(self, *exc):
        bs.System.compile = self._compile


def first_drop(eos: str):
    """(compiled model, its initial values, compile [s], first simulate [s], result info)."""
    strut = load_strut("naval_two_stage", eos=eos)
    with CompileTimer() as timer:
        start = time.perf_counter()
        res = drop_test(strut, sink_speed=SINK_SPEED, duration=DURATION, **SIMULATE)
        total = time.perf_counter() - start
    model = res.model
    piston_v = f"{strut.name}.floating_piston.v"
    initial = {piston_v: -SINK_SPEED} if piston_v in model.states else {}
    return model, initial, timer.seconds, total - timer.seconds, res.info


def main() -> None:
    first_drop("ideal")  # process-wide one-offs (solver driver, imports) before either EOS is timed
    runs = {eos: first_drop(eos) for eos in ("pr", "span")}
    best = {eos: float("inf") for eos in runs}
    for _ in range(REPEAT):
        for eos, (model, initial, *_rest) in runs.items():
            start = time.perf_counter()
            model.simulate(DURATION, initial=initial, **SIMULATE)
            best[eos] = min(best[eos], time.perf_counter() - start)
    print(
        f"{'EOS':6s} {'compile [s]':>12s} {'first simulate [s]':>19s} {'repeat simulate [s]':>20s} "
        f"{'max stroke [m]':>15s} {'max force [kN]':>15s}"
    )
    for eos, (_model, _initial, t_compile, t_first, info) in runs.items():
        print(
            f"{eos:6s} {t_compile:12.2f} {t_first:19.3f} {best[eos]:20.4f} "
            f"{info['max_stroke']:15.4f} {info['max_force'] / 1e3:15.1f}"
        )
    first_ratio = runs["span"][3] / runs["pr"][3]
    ratio = best["span"] / best["pr"]
    print(f"Span/PR drop simulate, first in process: {first_ratio:.2f}x")
    print(
        f"Span/PR drop simulate, repeated (best of {REPEAT}): {ratio:.2f}x  "
        f"(goal <= {GOAL:g}x: {'met' if ratio <= GOAL else 'NOT met'})"
    )


if __name__ == "__main__":
    main()
