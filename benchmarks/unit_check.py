"""Compile-time cost of the unit check on the naval two-stage strut (drop rig).

Prints the time of each compile stage (flatten, units, structure, codegen) and the
unit check's share of the whole compile, best of N runs in this process (the code
cache makes codegen cheap after the first run, so the unit share is an upper bound).
"""

from __future__ import annotations

import sys
import time

from bondsim.components import Fixed, Force, Mass
from bondsim.models import load_strut

import bondsim as bs


def build() -> bs.System:
    strut = load_strut("naval_two_stage")
    system = bs.System("drop")
    system.add(strut)
    body = system.add(Mass("body", 6000.0, g=9.81, v_start=-6.0))
    lift = system.add(Force("lift", F=6000.0 * 9.81))
    ground = system.add(Fixed("ground", s0=strut.static_extension))
    system.connect(body.flange, lift.flange, strut.flange_a)
    system.connect(strut.flange_b, ground.flange)
    return system


def main(runs: int = 5) -> None:
    best: dict[str, float] = {}
    for _ in range(runs):
        system = build()
        t0 = time.perf_counter()
        system.compile()
        total = time.perf_counter() - t0
        for stage, seconds in {**system.timings, "total": total}.items():
            best[stage] = min(best.get(stage, float("inf")), seconds)
    for stage, seconds in best.items():
        print(f"{stage:10s} {1e3 * seconds:9.2f} ms")
    print(f"unit check / total compile = {best['units'] / best['total']:.3f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
