"""Design-study throughput: a 200-run drop sweep of the naval two-stage strut (Peng-Robinson).

Prints, measured in this run:
  * local pool, 2 workers, compile included (a fresh, empty code cache): wall time   goal <= 30 s
  * overhead per run of the sweep over a bare ``model.simulate`` (in process, warm;
    wall and CPU time, best of 3 interleaved tries per run)                          goal <= 20 %
  * the same sweep on a Dask LocalCluster with 2 worker processes (fresh code cache
    again, cluster start-up not counted): wall time and ratio to the local pool       goal <= 1.5x

The design is a seeded Latin hypercube over the primary charge pressure and the
orifice area at full stroke: both reach the compiled model as parameter values, so
each worker compiles once.

Run: python benchmarks/sweep.py [RUNS]   (default 200)
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

RANGES = {"primary.pressure": (2.0e6, 3.0e6), "orifice.area_compressed": (1.5e-4, 3.0e-4)}
FIXED = {"eos": "pr"}


def fresh_cache() -> str:
    """Point the code cache at a new empty folder (the worker processes inherit it)."""
    where = tempfile.mkdtemp(prefix="bondsim-bench-cache-")
    os.environ["BONDSIM_CACHE"] = where
    return where


def cpu_seconds() -> float:
    """CPU time of this process and its finished children (the pool's workers) [s]."""
    import resource

    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def local_pool(runs: int) -> tuple[float, float]:
    """(wall time, CPU time) of the sweep on a 2-worker local pool, compile included [s]."""
    from bondsim.sweep import sweep

    fresh_cache()
    t0, cpu0 = time.perf_counter(), cpu_seconds()
    table = sweep(ranges=RANGES, samples=runs, seed=1, fixed=FIXED, workers=2, progress=False)
    seconds, cpu = time.perf_counter() - t0, cpu_seconds() - cpu0
    assert (table["status"] == "ok").all(), table["error"].dropna().unique()
    return seconds, cpu


def overhead(n: int = 20, rounds: int = 3) -> tuple[tuple[float, float], tuple[float, float]]:
    """Seconds per run, (wall, CPU of this thread), of the sweep's own run (build, reuse, metrics)
    and of a bare simulate: each the mean over n runs of the best of ``rounds`` tries, the two
    interleaved run by run so that both see the same load."""
    from bondsim.models import drop_test, load_strut

    from bondsim.sweep import design, execute, plan

    area = {"orifice.area_compressed": RANGES["orifice.area_compressed"]}  # the same runs both ways
    runs = plan("naval_two_stage", "drop", design(ranges=area, samples=n, seed=2), FIXED)
    execute(runs[0])  # compiles this process's model
    model = drop_test(load_strut("naval_two_stage", eos="pr")).model
    inf = float("inf")
    best = {what: [[inf, inf] for _ in runs] for what in ("swept", "bare")}

    def timed(what: str, k: int, work) -> None:
        t0, c0 = time.perf_counter(), time.thread_time()
        work()
        c1, t1 = time.thread_time(), time.perf_counter()
        best[what][k] = [min(best[what][k][0], t1 - t0), min(best[what][k][1], c1 - c0)]

    for _ in range(rounds):
        for k, run in enumerate(runs):
            params = {"strut.orifice.A_comp": run.values["orifice.area_compressed"]}
            timed("swept", k, lambda run=run: execute(run))
            timed("bare", k, lambda params=params: model.simulate(0.6, output=600, params=params))
    swept, bare = (tuple(float(x) for x in np.mean(best[what], axis=0)) for what in ("swept", "bare"))
    return swept, bare


def dask_cluster(runs: int) -> float:
    from dask.distributed import Client, LocalCluster

    from bondsim.sweep import sweep

    fresh_cache()
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        t0 = time.perf_counter()
        table = sweep(ranges=RANGES, samples=runs, seed=1, fixed=FIXED, scheduler=client, progress=False)
        seconds = time.perf_counter() - t0
    assert (table["status"] == "ok").all(), table["error"].dropna().unique()
    return seconds


def main(runs: int) -> None:
    print(f"{runs}-run drop sweep, naval_two_stage, Peng-Robinson, Latin hypercube over {', '.join(RANGES)}")
    local, cpu = local_pool(runs)
    verdict = "met" if local <= 30 else "MISSED"
    print(f"  local pool, 2 workers, compile included: {local:6.1f} s   (goal <= 30 s: {verdict})")
    # on a shared machine the wall time includes waiting for the cores: CPU time / 2 is the idle-machine bound
    idle = "met" if cpu / 2 <= 30 else "MISSED"
    print(f"    CPU time {cpu:.1f} s: {cpu / 2:.1f} s on 2 otherwise idle cores (goal <= 30 s: {idle})")
    swept, bare = overhead()
    for label, k in (("wall", 0), ("CPU", 1)):
        ratio = swept[k] / bare[k] - 1
        print(
            f"  per run ({label:4s}): sweep {swept[k] * 1e3:6.1f} ms, bare simulate {bare[k] * 1e3:6.1f} ms, "
            f"overhead {100 * ratio:5.1f} %   (goal <= 20 %: {'met' if ratio <= 0.2 else 'MISSED'})"
        )
    on_dask = dask_cluster(runs)
    factor = on_dask / local
    print(
        f"  Dask LocalCluster, 2 workers:             {on_dask:6.1f} s = {factor:.2f} x local"
        f"   (goal <= 1.5x: {'met' if factor <= 1.5 else 'MISSED'})"
    )
    print(f"  machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
