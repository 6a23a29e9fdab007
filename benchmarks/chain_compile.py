"""Compile time of Fixed—spring—mass—spring—mass… chains, per pipeline stage, code cache off.

Each size compiles in a fresh process (so the peak RSS is that size's own), with the code
cache off (no keys computed), and N = 1000 once more into an empty cache (keys computed,
entries written: the first compile of a model on a machine).  Stages:
tree (the component-tree cache key, bondsim.codegen.tree_cache), flatten, units,
structure; then code generation split into key (cache key), plan (cse, forward-mode
Jacobian, function layout), python (printing), c (printing), cc (the C compiler, in
the background: its wall time overlaps the printing) and load (Python module
set-up, dlopen).  Besides the wall time of compile() it prints the CPU time of the
process and of the compiler it ran: on a shared machine the wall time grows with
the load, the CPU time much less.  Prints the goals of issue 11 with their measured
values and ratios:
  N = 1000 cold compile <= 4 s;  N = 10 <= 0.2 s;  growth exponent <= 1.1 over
  N = 100 -> 1000 -> 3000;  N = 3000 peak RSS <= 2 GiB.

Run: python benchmarks/chain_compile.py [--repeat R] [N ...]   (default 10 100 1000 3000)

With ``--repeat R`` each size is compiled R times, each in a fresh process, one size after
the other, and the fastest run is the one reported (its stages, totals and exponents; the
others' totals are listed after it): on a shared machine other jobs only ever add time,
and a single run's growth exponent moves by +-0.1 with the load.
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

from bondsim.components.mechanical import Fixed, Mass, Spring

import bondsim as bs

STAGES = ("tree cache", "flatten", "units", "structure", "key", "plan", "python", "c", "cc", "load")
RECORDED_N1000 = 35.0  # [s] N = 1000 in issue 11 (main 120ccd6): the "8x faster" goal's reference


def chain(n):
    s = bs.System(f"chain{n}")
    prev = s.add(Fixed("ground")).flange
    for i in range(n):
        k = s.add(Spring(f"k{i}", k=1e4))
        m = s.add(Mass(f"m{i}", m=1.0))
        s.connect(prev, k.flange_a)
        s.connect(k.flange_b, m.flange)
        prev = m.flange
    return s


def measure(n):
    """One compile of the N-chain in this process: {stage: s, total: s, rss: bytes, states}."""
    s = chain(n)
    t0, c0, k0 = time.perf_counter(), time.process_time(), _children_cpu()
    model = s.compile()
    total = time.perf_counter() - t0
    cpu, cc_cpu = time.process_time() - c0, _children_cpu() - k0
    res = model.simulate(0.01, initial={f"m{n - 1}.s": 1e-3}, output=3)
    assert res["m0.s"].shape == (3,)
    stages = {k: v for k, v in s.timings.items() if k != "codegen"} | model.code.timings
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"stages": stages, "total": total, "cpu": cpu + cc_cpu, "rss": rss, "states": len(model.states)}


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _child(n, cache="off"):
    """One compile in a fresh process; ``cache``: BONDSIM_CACHE ("off", or an empty folder)."""
    env = {**os.environ, "BONDSIM_CACHE": cache}
    here = os.path.dirname(os.path.abspath(__file__))
    out = subprocess.run(
        [sys.executable, os.path.join(here, "chain_compile.py"), "--child", str(n)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def _row(label, r):
    cells = " ".join(f"{r['stages'].get(k, 0.0):9.3f}" for k in STAGES)
    print(f"{label:>6} {cells} {r['total']:9.3f} {r['cpu']:9.3f} {r['rss'] / 2**20:9.0f}  {r['states']}")


def _fastest(n, repeat):
    """The fastest of ``repeat`` compiles of the N-chain, each in a fresh process; the others' totals after it."""
    runs = sorted((_child(n) for _ in range(repeat)), key=lambda r: r["total"])
    _row(str(n), runs[0])
    if repeat > 1:
        print(f"{'':>6} (the {repeat} runs: " + ", ".join(f"{r['total']:.3f} [{r['cpu']:.3f}]" for r in runs) + " s)")
    return runs[0]


def main(sizes, repeat=1):
    head = " ".join(f"{k.split()[0]:>9}" for k in STAGES)
    print(f"{'N':>6} {head} {'total':>9} {'cpu':>9} {'peak RSS':>9}  states   [s, MiB]")
    load = os.getloadavg()[0]
    runs = {n: _fastest(n, repeat) for n in sizes}
    empty = None
    if 1000 in runs:  # the same compile into an empty code cache: keys computed, entries written
        with tempfile.TemporaryDirectory(prefix="bondsim-bench-cache-") as folder:
            empty = _child(1000, folder)
        _row("1000e", empty)
    print("(1000e: N = 1000 into an empty code cache; the other rows with the cache off)")
    print(f"load average {load:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (wall times grow with it)")
    if repeat > 1:
        print(f"(each size: the fastest of {repeat} runs)")
    print("goals (issue 11), measured in this run (wall; CPU of process + compiler in brackets):")
    t = {n: r["total"] for n, r in runs.items()}
    c = {n: r["cpu"] for n, r in runs.items()}
    if 1000 in t:
        print(f"  N=1000 cold compile {t[1000]:.2f} s [{c[1000]:.2f} s]: {t[1000] / 4:.2f} x the goal (<= 4 s)")
    if empty is not None:
        te, ce = empty["total"], empty["cpu"]
        print(f"  N=1000 cold compile, empty cache {te:.2f} s [{ce:.2f} s]: {te / 4:.2f} x the goal (<= 4 s)")
        speedup = RECORDED_N1000 / t[1000]
        print(f"  N=1000 speed-up over the {RECORDED_N1000} s recorded in issue 11: {speedup:.1f} x (goal >= 8)")
    if 10 in t:
        print(f"  N=10 cold compile {t[10]:.3f} s [{c[10]:.3f} s]: {t[10] / 0.2:.2f} x the goal (<= 0.2 s)")
    for a, b in ((100, 1000), (1000, 3000), (100, 3000)):
        if a in t and b in t:
            wall, cpu = (math.log(x[b] / x[a]) / math.log(b / a) for x in (t, c))
            print(f"  growth exponent N={a}->{b}: {wall:.2f} [{cpu:.2f}] (goal <= 1.1)")
    if 3000 in runs:
        print(f"  N=3000 peak RSS {runs[3000]['rss'] / 2**30:.2f} GiB (goal <= 2 GiB)")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        print(json.dumps(measure(int(sys.argv[2]))))
    else:
        args = sys.argv[1:]
        repeat = int(args.pop(args.index("--repeat") + 1)) if "--repeat" in args else 1
        args = [a for a in args if a != "--repeat"]
        main([int(a) for a in args] or [10, 100, 1000, 3000], repeat)
