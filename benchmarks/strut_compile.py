"""Compile time of the two-stage naval strut in its drop rig: cold (empty code
cache) and warm (the same model compiled before), each in a fresh process.

The warm compile keys the component tree (bondsim.codegen.tree_cache), finds
its entry, restores the flat equations and the reduced structure from it (no
flattening, unit check, structural passes or code generation) and loads the
generated Python code and C library.  Prints the stages and the goal of issue 11
with its ratio: warm-cache compile <= 100 ms in a fresh process.

Run: python benchmarks/strut_compile.py [repeats]   (default 3 warm runs)
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, time
import bondsim as bs
from bondsim.components import Fixed, Force, Mass
from bondsim.models import load_strut

strut = load_strut("naval_two_stage")
system = bs.System("drop")
system.add(strut)
body = system.add(Mass("body", 6000.0, g=9.81, s_start=0.0, v_start=-6.0))
lift = system.add(Force("lift", F=6000.0 * 9.81))
ground = system.add(Fixed("ground", s0=strut.static_extension))
system.connect(body.flange, lift.flange, strut.flange_a)
system.connect(strut.flange_b, ground.flange)
t0, c0 = time.perf_counter(), time.process_time()
model = system.compile()
total, cpu = time.perf_counter() - t0, time.process_time() - c0
print(json.dumps({"total": total, "cpu": cpu, "stages": system.timings, "code": model.code.timings,
                  "tree_cached": model.tree_from_cache, "code_cached": model.code.from_cache}))
"""


def run(env):
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, env=env)
    if out.returncode:
        raise SystemExit(out.stderr[-3000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def show(label, r):
    stages = ", ".join(f"{k} {v * 1e3:.0f}" for k, v in r["stages"].items())
    code = ", ".join(f"{k} {v * 1e3:.0f}" for k, v in r["code"].items())
    print(f"{label:>6}: {r['total'] * 1e3:8.0f} ms (CPU {r['cpu'] * 1e3:.0f})  [{stages}]  codegen: [{code}] ms")


def main(repeats):
    with tempfile.TemporaryDirectory(prefix="bondsim-bench-cache-") as folder:
        env = {**os.environ, "BONDSIM_CACHE": folder}
        t0 = time.perf_counter()
        cold = run(env)
        print(f"(cold process {time.perf_counter() - t0:.1f} s)")
        show("cold", cold)
        warm = []
        for _ in range(repeats):
            r = run(env)
            assert r["tree_cached"] and r["code_cached"]
            show("warm", r)
            warm.append(r["total"])
    med = statistics.median(warm)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (wall times grow with it)")
    print(
        f"goal (issue 11): warm-cache compile in a fresh process {med * 1e3:.0f} ms, median of {repeats}: "
        f"{med / 0.1:.2f} x the goal (<= 100 ms)"
    )
    print(f"cold / warm = {cold['total'] / med:.1f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
