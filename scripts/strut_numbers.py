"""The strut numbers quoted in docs/struts.md, measured: quasi-static force at the EOS study's
checkpoints (bondsim.models.study.checkpoints: inside the primary stroke, in the second stage, ramp end)
per EOS, drop max stroke and force, peak gas and oil temperatures in the drop and dynamic
tests, and the primary gas's effective polytropic index n (p·V^n = const fitted over the
compression of the drop, from p_primary and primary.V).

Run: ``python scripts/strut_numbers.py [STRUT] [--quick]`` (--quick: the 600 s ramp).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test
from bondsim.models.params import load_parameters
from bondsim.models.rigs import loading_curve
from bondsim.models.study import RAMP_END, checkpoints

EOS = ("ideal", "vdw", "rks", "pr", "span")


def polytropic_index(res, prefix="strut") -> float:
    """n from the least-squares slope of ln p against −ln V up to the maximum stroke."""
    i_max = int(np.argmax(res["stroke"]))
    p, V = res[f"{prefix}.primary.p"][: i_max + 1], res[f"{prefix}.primary.V"][: i_max + 1]
    return float(-np.polyfit(np.log(V), np.log(p), 1)[0])


def peaks(res, prefix="strut") -> dict:
    """Peak gas and oil temperatures [K] of a result."""
    out = {"T_primary": float(np.max(res["T_primary"])), "T_oil_lower": float(np.max(res[f"{prefix}.lower.T"]))}
    out["T_oil_primary"] = float(np.max(res[f"{prefix}.primary.T_liquid"]))
    if "T_secondary" in res and np.all(np.isfinite(res["T_secondary"])):
        out["T_secondary"] = float(np.max(res["T_secondary"]))
    return out


def main(strut="naval_two_stage", quick=False) -> None:
    duration = 600.0 if quick else 6000.0
    print(f"strut {strut}; quasi-static ramp {duration:.0f} s")
    points = checkpoints(load_parameters(strut))
    print(
        "| eos | "
        + "".join(f"F_qs@{x:.2f} [kN] | " for _, x in points)
        + "qs events | drop max stroke [m] | drop max force [kN] | n (drop) | drop peak T gas/oil [K] |"
        " dynamic peak T gas/oil [K] |"
    )
    print("|---|" + "---|" * (len(points) + 6))
    for eos in EOS:
        t0 = time.perf_counter()
        qs = quasi_static_test(load_strut(strut, eos=eos), stroke=RAMP_END, duration=duration)
        x, F = loading_curve(qs["stroke"], qs["force"])
        drop = drop_test(load_strut(strut, eos=eos))
        dyn = dynamic_test(load_strut(strut, eos=eos))
        d, y = peaks(drop), peaks(dyn)
        oil_d, oil_y = max(d["T_oil_lower"], d["T_oil_primary"]), max(y["T_oil_lower"], y["T_oil_primary"])
        print(
            f"| {eos} | "
            + "".join(f"{np.interp(min(s, x[-1]), x, F) / 1e3:.1f} | " for _, s in points)
            + f"{len(qs.events)} | "
            f"{drop.info['max_stroke']:.4f} | {drop.info['max_force'] / 1e3:.1f} | {polytropic_index(drop):.3f} | "
            f"{d['T_primary']:.1f} / {oil_d:.1f} | {y['T_primary']:.1f} / {oil_y:.1f} |",
            flush=True,
        )
        print(f"  ({eos}: {time.perf_counter() - t0:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(args[0] if args else "naval_two_stage", quick="--quick" in sys.argv)
