"""Cost of the solver-integrated energy audit (bondsim.energy) on the strut rigs.

Each rig runs twice with the same strut: compiled with the audit (its quadrature states in
the solver's error control, as the rigs do) and without it (``compiler=`` hook).  Prints the
simulate times (compiled models from the cache; best of ``--repeat`` runs), their ratio,
the number of solver steps, and the audit's relative closure.

Run: python benchmarks/energy_audit.py [--strut naval_two_stage] [--eos pr] [--repeat 2]
"""

from __future__ import annotations

import argparse
import time
import warnings

from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test

RIGS = {
    "drop (rigid)": lambda s, c: drop_test(s, compiler=c),
    "drop (tyre)": lambda s, c: drop_test(s, tyre={}, compiler=c),
    "dynamic": lambda s, c: dynamic_test(s, compiler=c),
    "quasi-static 600 s": lambda s, c: quasi_static_test(s, duration=600.0, compiler=c),
}


def _timed(run, strut, energy, repeat):
    compiled = {}

    def compiler(system):
        if "model" not in compiled:
            compiled["model"] = system.compile(energy=energy)
        return compiled["model"]

    best, res = float("inf"), None
    for _ in range(repeat + 1):  # the first run compiles (from the code cache): not timed
        t0 = time.perf_counter()
        res = run(strut, compiler)
        if "timed" in compiled:
            best = min(best, time.perf_counter() - t0)
        compiled["timed"] = True
    return best, res


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--strut", default="naval_two_stage")
    ap.add_argument("--eos", default="pr")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    print(f"{'rig':<20} {'off [s]':>8} {'on [s]':>8} {'on/off':>7} {'steps off':>10} {'steps on':>9} {'closure':>9}")
    for name, run in RIGS.items():
        strut = load_strut(args.strut, eos=args.eos)
        t_off, res_off = _timed(run, strut, False, args.repeat)
        t_on, res_on = _timed(run, strut, True, args.repeat)
        closure = res_on.energy().attrs["relative_closure"]
        steps = (res_off.info["stats"].get("nsteps", 0), res_on.info["stats"].get("nsteps", 0))
        print(f"{name:<20} {t_off:8.3f} {t_on:8.3f} {t_on / t_off:7.2f} {steps[0]:10d} {steps[1]:9d} {closure:9.1e}")


if __name__ == "__main__":
    main()
