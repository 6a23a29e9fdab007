"""Design-study throughput: a 200-run drop sweep of the naval two-stage strut (Peng-Robinson).

Prints, measured in this run:
  * local pool, 2 workers, compile included (a fresh, empty code cache): wall time   goal <= 30 s
  * overhead per run of the sweep over a bare ``model.simulate`` (in process, warm)  goal <= 20 %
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


def overhead(n: int = 20) -> tuple[float, float]:
    """Mean seconds per run: the sweep's own run (build, reuse, metrics) vs a bare simulate."""
    from bondsim.models import drop_test, load_strut

    from bondsim.sweep import design, execute, plan

    area = {"orifice.area_compressed": RANGES["orifice.area_compressed"]}  # the same runs both ways
    runs = plan("naval_two_stage", "drop", design(ranges=area, samples=n, seed=2), FIXED)
    execute(runs[0])  # compiles this process's model
    swept = np.mean([execute(run)["seconds"] for run in runs])
    model = drop_test(load_strut("naval_two_stage", eos="pr")).model
    bare = []
    for run in runs:
        params = {"strut.orifice.A_comp": run.values["orifice.area_compressed"]}
        t0 = time.perf_counter()
        model.simulate(0.6, output=600, params=params)
        bare.append(time.perf_counter() - t0)
    return float(swept), float(np.mean(bare))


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
    ratio = swept / bare - 1
    print(
        f"  per run: sweep {swept * 1e3:6.1f} ms, bare simulate {bare * 1e3:6.1f} ms, overhead {100 * ratio:5.1f} %"
        f"   (goal <= 20 %: {'met' if ratio <= 0.2 else 'MISSED'})"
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
