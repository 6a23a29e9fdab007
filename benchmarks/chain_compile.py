"""Compile time of Fixed—spring—mass—spring—mass… chains, per pipeline stage, code cache off.

Each size compiles in a fresh process (so the peak RSS is that size's own).  Stages:
flatten, units, structure; then code generation split into key (cache key), plan
(cse, forward-mode Jacobian, function layout), python (printing), c (printing),
cc (the C compiler) and load (exec of the Python source, dlopen).  Prints the
goals of issue 11 with their measured values:
  N = 1000 cold compile <= 4 s;  N = 10 <= 0.2 s;  growth exponent <= 1.1 over
  N = 100 -> 1000 -> 3000;  N = 3000 peak RSS <= 2 GiB.

Run: python benchmarks/chain_compile.py [N ...]   (default 10 100 1000 3000)
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import time

from bondsim.components.mechanical import Fixed, Mass, Spring

import bondsim as bs

STAGES = ("flatten", "units", "structure", "key", "plan", "python", "c", "cc", "load")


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
    t0 = time.perf_counter()
    model = s.compile()
    total = time.perf_counter() - t0
    res = model.simulate(0.01, initial={f"m{n - 1}.s": 1e-3}, output=3)
    assert res["m0.s"].shape == (3,)
    stages = {k: v for k, v in s.timings.items() if k != "codegen"} | model.code.timings
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"stages": stages, "total": total, "rss": rss, "states": len(model.states)}


def _child(n):
    env = {**os.environ, "BONDSIM_CACHE": "off"}
    here = os.path.dirname(os.path.abspath(__file__))
    out = subprocess.run(
        [sys.executable, os.path.join(here, "chain_compile.py"), "--child", str(n)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(sizes):
    print(f"{'N':>6} " + " ".join(f"{k:>9}" for k in STAGES) + f" {'total':>9} {'peak RSS':>9}  states   [s, MiB]")
    runs = {}
    for n in sizes:
        r = runs[n] = _child(n)
        cells = " ".join(f"{r['stages'].get(k, 0.0):9.3f}" for k in STAGES)
        print(f"{n:>6} {cells} {r['total']:9.3f} {r['rss'] / 2**20:9.0f}  {r['states']}")
    t = {n: r["total"] for n, r in runs.items()}
    print("goals (issue 11), measured in this run:")
    if 1000 in t:
        print(f"  N=1000 cold compile {t[1000]:.2f} s (goal <= 4 s)")
    if 10 in t:
        print(f"  N=10 cold compile {t[10]:.3f} s (goal <= 0.2 s)")
    for a, b in ((100, 1000), (1000, 3000), (100, 3000)):
        if a in t and b in t:
            print(f"  growth exponent N={a}->{b}: {math.log(t[b] / t[a]) / math.log(b / a):.2f} (goal <= 1.1)")
    if 3000 in runs:
        print(f"  N=3000 peak RSS {runs[3000]['rss'] / 2**30:.2f} GiB (goal <= 2 GiB)")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        print(json.dumps(measure(int(sys.argv[2]))))
    else:
        main([int(a) for a in sys.argv[1:]] or [10, 100, 1000, 3000])
