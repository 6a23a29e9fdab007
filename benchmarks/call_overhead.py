"""Per-call cost of the generated functions: C vs Python (math) for the solver's
right-hand side, and scalar math code vs numpy code for evaluating every model
variable — at one instant (what an event affect needs) and over 1000 instants
(what a Result needs).

Models: Fixed—spring—mass… chains of N masses (2N states).  Prints microseconds
per call and the ratios that decide which code serves which use:
  * rhs:        Python / C          (C serves the solvers whenever a compiler is there)
  * one point:  numpy / math        (math serves single instants)
  * 1000 points: math loop / numpy  (numpy serves output series)

Run: python benchmarks/call_overhead.py [N ...]   (default 1 10 100)
"""

from __future__ import annotations

import sys
import timeit

import numpy as np
from chain_compile import chain  # the same spring–mass chains (this folder is on sys.path when run)


def per_call(fn, number):
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6  # µs


def main(sizes):
    print(
        f"{'N':>5} {'rhs C':>9} {'rhs py':>9} {'py/C':>6} | {'1pt math':>9} {'1pt numpy':>10} {'np/math':>8} |"
        f" {'1000pt math':>12} {'1000pt numpy':>13} {'math/np':>8}   [µs]"
    )
    for n in sizes:
        _measure(n)


def _measure(n):
    """One chain size (a function of its own, so each closure binds this size's objects)."""
    model = chain(n).compile()
    code, p, z = model.code, model._p, model.initial_mode_vector()
    y = model.initial_vector({}) + 1e-3
    out = np.zeros_like(y)
    reps = max(20, 20000 // (n + 1))
    t_py = per_call(lambda: code.rhs(0.1, y, p, z, out), reps)
    t_c = float("nan")
    if code.native is not None:
        rhs_c = code.native.bind(p, z)["rhs"]
        t_c = per_call(lambda: rhs_c(0.1, y, out), reps)
    t_math1 = per_call(lambda: code.values(0.1, y, p, z), reps)
    t_np1 = per_call(lambda: code.outputs(0.1, y, p, z), reps)
    ts = np.linspace(0.0, 1.0, 1000)
    ys = np.repeat(y[:, None], 1000, axis=1)
    reps_k = max(2, reps // 500)
    t_math_k = per_call(lambda: [code.values(t, ys[:, j], p, z) for j, t in enumerate(ts)], reps_k)
    t_np_k = per_call(lambda: code.outputs(ts, ys, p, z), reps_k)
    print(
        f"{n:5d} {t_c:9.2f} {t_py:9.2f} {t_py / t_c:6.1f} | {t_math1:9.2f} {t_np1:10.2f} {t_np1 / t_math1:8.1f} |"
        f" {t_math_k:12.0f} {t_np_k:13.0f} {t_math_k / t_np_k:8.1f}"
    )


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [1, 10, 100])
