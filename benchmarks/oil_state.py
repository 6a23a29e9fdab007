"""The oil volumes' state choices side by side, every rig of the seed and naval struts (Peng-Robinson), pure oil,
0.1 % free air, stiff oil (bulk modulus 1e12 Pa, expansion 1e-9 1/K) and stiff oil with 0.1 % air: "pressure"
(every oil volume by (p, T): the former default), "mass" (OilChamber by its mass excess over the present
volume's content at a reference density, q = (m - rho_ref*V)/V_ref, hydraulic.OIL_STATE; the gas chamber's oil
fill by (p, T), hydraulic.LIQUID_STATE = "pressure") and "all-mass" (the default: the gas chamber's oil fill by
mass too, a torn DAE that CVODE integrates in C).

Prints per case: the run time (warm: the second of two runs, the model compiled and cached), the oil mass's
largest relative drift summed over all oil volumes (by "mass" the gas chamber's oil fill, tracked by (p, T), can
drift; a stroke history that is a bare Python callable is driven by a Position source, whose prescribed
volume rate the chambers' excesses integrate to the solver's tolerance), the quasi-static forces at the
study's checkpoints, the drop's and the dynamic test's peak force and stroke, and the ratios of the run times
to the (p, T) run's.

Run: ``python benchmarks/oil_state.py [--cases base,air,stiff,stiff-air] [--struts seed_two_stage,naval_two_stage]
[--states mass,all-mass]``
(several minutes; set BONDSIM_CACHE to keep the generated code apart).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from bondsim.components import hydraulic
from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test
from bondsim.models.params import load_parameters
from bondsim.models.rigs import loading_curve
from bondsim.models.study import checkpoints

from bondsim import BondsimError

CASES = {
    "base": {},
    "air": {"oil.air_fraction": 1e-3},
    "stiff": {"oil.bulk_modulus": 1e12, "oil.expansion": 1e-9},
    "stiff-air": {"oil.bulk_modulus": 1e12, "oil.expansion": 1e-9, "oil.air_fraction": 1e-3},
}
RIGS = {"quasi-static": quasi_static_test, "dynamic": dynamic_test, "drop": drop_test}
OIL_MASSES = ("lower.m", "support_oil.m", "recoil.m", "primary.m_liquid")  # those the strut has
#: state choice -> (hydraulic.OIL_STATE, hydraulic.LIQUID_STATE)
STATES = {"pressure": ("pressure", "pressure"), "mass": ("mass", "pressure"), "all-mass": ("mass", "mass")}


def oil_mass_drift(res) -> float:
    """Largest relative change of the oil mass summed over the strut's oil volumes."""
    total = sum(res[f"strut.{name}"] for name in OIL_MASSES if f"strut.{name}" in res)
    return float(np.max(np.abs(total / total[0] - 1)))


def run(strut_name: str, rig: str, overrides: dict, state: str) -> dict:
    """One rig with the oil tracked as ``state``: timings of two runs and the result's key numbers."""
    hydraulic.OIL_STATE, hydraulic.LIQUID_STATE = STATES[state]
    times, res = [], None
    for _ in range(2):
        strut = load_strut(strut_name, eos="pr", overrides=overrides)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                res = RIGS[rig](strut)
            except BondsimError as exc:
                return {"error": f"{type(exc).__name__}: {str(exc).splitlines()[0][:140]}"}
        times.append(time.perf_counter() - t0)
    out = {"time": times[-1], "drift": oil_mass_drift(res), "F_max": float(np.max(res["force"]))}
    out["x_max"] = float(np.max(res["stroke"]))
    if rig == "quasi-static":
        x, f = loading_curve(res["stroke"], res["force"])
        for _, stroke in checkpoints(load_parameters(strut_name)):
            out[f"F@{stroke:.2f}"] = float(np.interp(stroke, x, f))
    return out


def report(case: str, strut_name: str, rig: str, by_state: dict) -> None:
    pressure = by_state["pressure"]
    print(f"{case:5s} {strut_name:15s} {rig:12s}")
    for state, row in by_state.items():
        if "error" in row:
            print(f"    {state:8s} FAILED: {row['error']}")
            continue
        forces = "  ".join(f"{k} {v / 1e3:9.3f} kN" for k, v in row.items() if k.startswith("F@"))
        print(
            f"    {state:8s} {row['time']:7.2f} s  drift {row['drift']:8.1e}  F_max {row['F_max'] / 1e3:9.3f} kN  "
            f"x_max {row['x_max']:.5f} m  {forces}"
        )
    for state, row in by_state.items():
        if state != "pressure" and "error" not in pressure and "error" not in row:
            print(f"    time ratio {state}/(p, T): {row['time'] / pressure['time']:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument("--struts", default="seed_two_stage,naval_two_stage")
    parser.add_argument("--states", default=",".join(STATES))
    args = parser.parse_args()
    states = ["pressure", *(s for s in args.states.split(",") if s != "pressure")]
    default = hydraulic.OIL_STATE, hydraulic.LIQUID_STATE
    try:
        for case in args.cases.split(","):
            for strut_name in args.struts.split(","):
                for rig in RIGS:
                    by_state = {state: run(strut_name, rig, CASES[case], state) for state in states}
                    report(case, strut_name, rig, by_state)
    finally:
        hydraulic.OIL_STATE, hydraulic.LIQUID_STATE = default


if __name__ == "__main__":
    main()
