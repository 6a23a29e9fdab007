"""Dense vs sparse direct linear solver in CVODE, on Fixed—spring—mass… chains
with light damping (each mass on a damper to ground), released from a stretched
first spring.

Prints, per chain length, the simulate time with the dense LU and with
SuperLU_MT on the Jacobian's compressed-column pattern (both in the C CVODE
driver, same run otherwise; SuperLU_MT on one thread), their ratio, and the
largest difference of the last mass's displacement between the two (they solve
the same equations).  The measurement runs while a second process keeps a core
busy (as on a shared machine or under a parallel sweep), where a multi-threaded
SuperLU_MT was 10–383x slower than the dense LU; the goal is sparse <= dense
from 80 unknowns on.

Run: python benchmarks/sparse_chain.py [--idle] [N ...]   (default 5 10 20 40 100 300;
--idle: without the busy process)
"""

from __future__ import annotations

import multiprocessing
import statistics
import sys
import time

import numpy as np
from bondsim.components.mechanical import Damper, Fixed, Mass, Spring

import bondsim as bs


def chain(n):
    s = bs.System(f"damped_chain{n}")
    ground = s.add(Fixed("ground"))
    prev = ground.flange
    for i in range(n):
        k = s.add(Spring(f"k{i}", k=1e4))
        m = s.add(Mass(f"m{i}", m=1.0))
        d = s.add(Damper(f"d{i}", d=5.0))
        s.connect(prev, k.flange_a)
        s.connect(k.flange_b, m.flange, d.flange_b)
        s.connect(ground.flange, d.flange_a)
        prev = m.flange
    return s


def timed(model, linear_solver, repeat):
    times, res = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = model.simulate(0.5, initial={"m0.s": 0.01}, rtol=1e-6, atol=1e-9, output=101, linear_solver=linear_solver)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), res


def busy():
    """Keep one core busy until terminated."""
    x = 0
    while True:
        x = (x * 1103515245 + 12345) % 2147483648


def main(sizes, load=True):
    burner = multiprocessing.Process(target=busy, daemon=True) if load else None
    if burner is not None:
        burner.start()
    try:
        ratios = measure(sizes)
    finally:
        if burner is not None:
            burner.terminate()
            burner.join()
    large = {n: r for n, r in ratios.items() if 2 * n >= 80}
    met = all(r <= 1.0 for r in large.values())
    print(
        f"goal: sparse <= dense from 80 unknowns on, {'with' if load else 'without'} a busy second process: "
        f"{'met' if met else 'NOT met'} (ratios {', '.join(f'{2 * n}: {r:.2f}' for n, r in large.items())})"
    )


def measure(sizes):
    ratios = {}
    print(f"{'N':>5} {'states':>7} {'dense [ms]':>11} {'sparse [ms]':>12} {'sparse/dense':>13} {'max diff [m]':>13}")
    for n in sizes:
        model = chain(n).compile()
        repeat = 5 if n <= 100 else 1
        t_dense, r_dense = timed(model, "dense", repeat)
        t_sparse, r_sparse = timed(model, "sparse", repeat)
        last = f"m{n - 1}.s"
        diff = float(np.max(np.abs(r_dense[last] - r_sparse[last])))
        print(
            f"{n:5d} {len(model.states):7d} {1e3 * t_dense:11.2f} {1e3 * t_sparse:12.2f} "
            f"{t_sparse / t_dense:13.2f} {diff:13.2e}"
        )
        ratios[n] = t_sparse / t_dense
    return ratios


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--idle"]
    main([int(a) for a in args] or [5, 10, 20, 40, 100, 300], load="--idle" not in sys.argv)
