"""The strut drop as a torn DAE (the gas chamber's oil fill tracked by mass, hydraulic.LIQUID_STATE = "mass": the
primary pressure a torn unknown): CVODE in C with the pressure solved inside (cvode_driver.c), IDA (scikit-sundae,
Python call-backs into the compiled library) and CVODE through Python (bondsim.solve.torn.TornODE, the C driver
switched off), against the same drop with the fill tracked by (p, T) (an ODE, CVODE in C).

Prints per strut and EOS the simulate time (compile excluded; best of REPEAT, the solvers interleaved so they see
the same machine load), the ratios to C-torn, the Newton residuals and Jacobians per right-hand side, and the
largest relative drift of the strut's total oil mass (the fill by mass adds nothing to it; by (p, T) its share
drifts with the integration tolerance; the other oil volumes follow hydraulic.OIL_STATE).

Run: python benchmarks/torn_cvode.py [--struts seed_two_stage,naval_two_stage] [--eos ideal,pr,span]
(BONDSIM_CACHE is honoured; default: a fresh cache)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings

os.environ.setdefault("BONDSIM_CACHE", tempfile.mkdtemp(prefix="bondsim-bench-cache-"))
import numpy as np  # noqa: E402
from bondsim.components import hydraulic  # noqa: E402
from bondsim.models import drop_test, load_strut  # noqa: E402
from bondsim.models.study import STUDY_OVERRIDES  # noqa: E402

from bondsim.compiled import CompiledModel  # noqa: E402
from bondsim.solve import native_cvode  # noqa: E402

REPEAT = 5
OIL_MASSES = ("lower.m", "support_oil.m", "recoil.m", "primary.m_liquid")  # those the strut has
#: label -> (LIQUID_STATE, solver, C driver on)
PATHS = {
    "C-torn": ("mass", "cvode", True),
    "IDA": ("mass", "ida", True),
    "py-torn": ("mass", "cvode", False),
    "(p,T) ODE": ("pressure", "cvode", True),
}


def drop_model(strut_name: str, eos: str, liquid_state: str) -> tuple[CompiledModel, float, dict]:
    """The compiled drop model and the arguments drop_test simulates it with (its last simulate call)."""
    calls = []
    simulate = CompiledModel.simulate

    def record(model, t_end, **kwargs):
        calls.append((model, t_end, kwargs))
        return simulate(model, t_end, **kwargs)

    default = hydraulic.LIQUID_STATE
    hydraulic.LIQUID_STATE, CompiledModel.simulate = liquid_state, record
    try:
        drop_test(load_strut(strut_name, eos=eos, overrides=STUDY_OVERRIDES))
    finally:
        hydraulic.LIQUID_STATE, CompiledModel.simulate = default, simulate
    return calls[-1]


def run(model: CompiledModel, t_end: float, kwargs: dict, solver: str, in_c: bool):
    """One simulate on the chosen path: (seconds, result)."""
    driver = native_cvode.cvode_driver
    if not in_c:
        native_cvode.cvode_driver = lambda: None
    try:
        t0 = time.perf_counter()
        res = model.simulate(t_end, **{**kwargs, "solver": solver})
        return time.perf_counter() - t0, res
    finally:
        native_cvode.cvode_driver = driver


def oil_drift(res) -> float:
    """Largest relative change of the oil mass summed over the strut's oil volumes (the fill by mass
    conserves its share by construction; the other volumes follow hydraulic.OIL_STATE)."""
    total = sum(res[f"strut.{name}"] for name in OIL_MASSES if f"strut.{name}" in res)
    return float(np.max(np.abs(total / total[0] - 1)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--struts", default="seed_two_stage,naval_two_stage")
    parser.add_argument("--eos", default="ideal,pr,span")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    for strut_name in args.struts.split(","):
        for eos in args.eos.split(","):
            models = {state: drop_model(strut_name, eos, state) for state in ("mass", "pressure")}
            best, results = dict.fromkeys(PATHS, np.inf), {}
            for _ in range(REPEAT):
                for label, (state, solver, in_c) in PATHS.items():
                    seconds, results[label] = run(*models[state], solver, in_c)
                    best[label] = min(best[label], seconds)
            print(f"{strut_name} {eos}: {len(models['mass'][0].layout.tears)} torn unknown(s) by mass")
            for label in PATHS:
                stats, res = results[label].info["stats"], results[label]
                newton = ""
                if "newton_residuals" in stats:
                    per = stats["newton_residuals"] / stats["nfev"]
                    newton = f"  Newton {per:.2f} residuals/rhs, {stats['newton_jacobians']} Jacobians"
                force = res["strut.flange_b.f"].max()
                print(
                    f"    {label:10s} {best[label] * 1e3:8.1f} ms  x{best[label] / best['C-torn']:5.2f} of C-torn"
                    f"  oil mass drift {oil_drift(res):8.1e}  max force {force / 1e3:9.3f} kN{newton}"
                )


if __name__ == "__main__":
    main()
