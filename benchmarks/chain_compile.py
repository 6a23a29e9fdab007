"""Compile time of Fixed—spring—mass—spring—mass… chains, per pipeline stage.

Run: python benchmarks/chain_compile.py [N ...]   (default 10 100 1000)
"""

from __future__ import annotations

import math
import sys
import time

from bondsim.components.mechanical import Fixed, Mass, Spring

import bondsim as bs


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


def main(sizes):
    totals = {}
    print(f"{'N':>6} {'flatten':>9} {'units':>9} {'structure':>10} {'codegen':>9} {'total':>9}  states")
    for n in sizes:
        s = chain(n)
        t0 = time.perf_counter()
        model = s.compile()
        total = time.perf_counter() - t0
        totals[n] = total
        tm = s.timings
        print(
            f"{n:>6} {tm['flatten']:9.3f} {tm['units']:9.3f} {tm['structure']:10.3f} {tm['codegen']:9.3f} "
            f"{total:9.3f}  {len(model.states)}"
        )
        res = model.simulate(0.01, initial={f"m{n - 1}.s": 1e-3}, output=3)
        assert res["m0.s"].shape == (3,)
    if 100 in totals and 1000 in totals:
        print(f"growth exponent log(t1000/t100)/log(10) = {math.log(totals[1000] / totals[100]) / math.log(10):.2f}")


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [10, 100, 1000])
