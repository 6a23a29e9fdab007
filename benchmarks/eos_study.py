"""Wall time of the full EOS study against one drop test of the two-stage strut.

Prints
  * the full study (``bondsim.models.study.run_study``: 5 EOS × quasi-static,
    dynamic and drop test, figures and table) with a per-EOS, per-rig breakdown
    taken from its progress messages;
  * one drop test of ``naval_two_stage`` with Peng–Robinson (the study's
    overrides, if any): load_strut, System.compile and
    Model.simulate separately, simulate as the median of 5 runs;
  * ratios: study / drop test (compile + simulate), study / simulate,
    compile / simulate.

With ``--cases``: every (EOS, rig) case in this one process, one after the other, split
into load_strut, System.compile and Model.simulate, with its events and CVODE work
(``BONDSIM_CACHE`` warm: the compile is the cached one).

Run: python benchmarks/eos_study.py [--skip-study] [--cases] [--out DIR]
(the study takes about 20 s on 2 cores with a filled code cache, 35 s without).
"""

from __future__ import annotations

import argparse
import re
import statistics
import tempfile
import time

from bondsim.models import drop_test, load_strut
from bondsim.models.rigs import dynamic_test, quasi_static_test
from bondsim.models.study import EOS_LIST, RIGS, STUDY_OVERRIDES, run_study

import bondsim as bs
from bondsim.errors import BondsimError

REPEAT = 5


def time_drop(eos="pr"):
    """(load, compile, [simulate × REPEAT], result) for one drop test."""
    t0 = time.perf_counter()
    strut = load_strut("naval_two_stage", eos=eos, overrides=STUDY_OVERRIDES)
    t_load = time.perf_counter() - t0

    compile_times = []
    original = bs.System.compile

    def timed_compile(self, *args, **kwargs):  # drop_test compiles inside; time just that call
        t = time.perf_counter()
        try:
            return original(self, *args, **kwargs)
        finally:
            compile_times.append(time.perf_counter() - t)

    bs.System.compile = timed_compile
    try:
        t0 = time.perf_counter()
        res = drop_test(strut)
        t_first = time.perf_counter() - t0
    finally:
        bs.System.compile = original
    (t_compile,) = compile_times
    sims = []
    for _ in range(REPEAT):  # the same call drop_test makes, on the already compiled model
        t0 = time.perf_counter()
        again = res.model.simulate(0.6, output=600, rtol=1e-6, atol=1e-9)
        sims.append(time.perf_counter() - t0)
    assert abs(float(again["strut.stops.x"].max()) - res.info["max_stroke"]) < 1e-9
    return t_load, t_compile, t_first, sims, res


def time_study(out):
    stamps = []

    def progress(msg):
        stamps.append((time.perf_counter(), msg))
        print("   ", msg, flush=True)

    t0 = time.perf_counter()
    run_study(out, progress=progress)
    total = time.perf_counter() - t0
    # "[ 17.2 s]  3/15 Ideal gas, dynamic: 1.2 s, 78 events" -> seconds of each (EOS, rig) case in its worker
    steps = {}
    for _, msg in stamps:
        m = re.match(r"\[\s*[\d.]+ s\]\s+\d+/\d+ (.+), (quasi-static|dynamic|drop): ([\d.]+) s", msg)
        if m:
            steps[(m.group(1), m.group(2))] = float(m.group(3))
    return total, steps


class CompileTimer:
    """Adds up System.compile while active (the rigs compile inside)."""

    def __init__(self):
        self.seconds, self._compile = 0.0, bs.System.compile

    def __enter__(self):
        timer, compile_ = self, self._compile

        def timed(system, *args, **kwargs):
            t = time.perf_counter()
            try:
                return compile_(system, *args, **kwargs)
            finally:
                timer.seconds += time.perf_counter() - t

        bs.System.compile = timed
        return self

    def __exit__(self, *exc):
        bs.System.compile = self._compile


def time_cases():
    """Each (EOS, rig) case of the study in this process: load, compile, simulate [s], events, CVODE work."""
    rigs = {"quasi-static": quasi_static_test, "dynamic": dynamic_test, "drop": drop_test}
    heads = ("load", "compile", "simulate", "events", "steps", "rhs")
    print(f"  {'EOS':26s} {'rig':13s} " + " ".join(f"{h:>8s}" for h in heads))
    totals = dict.fromkeys(("load", "compile", "simulate"), 0.0)
    for eos, label in EOS_LIST:
        for rig in RIGS:
            t0 = time.perf_counter()
            strut = load_strut("naval_two_stage", eos=eos, overrides=STUDY_OVERRIDES)
            t_load = time.perf_counter() - t0
            with CompileTimer() as timer:
                t0 = time.perf_counter()
                try:
                    res = rigs[rig](strut)
                except BondsimError as exc:
                    print(f"  {label:26s} {rig:13s} FAILED: {str(exc)[:80]}")
                    continue
                t_run = time.perf_counter() - t0
            stats, t_sim = res.info.get("stats", {}), t_run - timer.seconds
            for key, value in zip(totals, (t_load, timer.seconds, t_sim), strict=True):
                totals[key] += value
            print(
                f"  {label:26s} {rig:13s} {t_load:8.2f} {timer.seconds:8.2f} {t_sim:8.2f} {len(res.events):8d} "
                f"{stats.get('nsteps', 0):8d} {stats.get('nfev', 0):8d}"
            )
    print(
        "  sum: " + ", ".join(f"{k} {v:.1f} s" for k, v in totals.items()) + " (simulate includes the result channels)"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--skip-study", action="store_true", help="only the drop test")
    ap.add_argument("--out", default=None, help="study output folder (default: a temporary one)")
    ap.add_argument("--cases", action="store_true", help="only the per-case breakdown, in this process")
    args = ap.parse_args()
    if args.cases:
        time_cases()
        return 0

    print("drop test, naval_two_stage, Peng-Robinson (study overrides) ...", flush=True)
    t_load, t_compile, t_first, sims, res = time_drop("pr")
    t_sim = statistics.median(sims)
    print(f"  load_strut            {t_load:8.3f} s")
    print(f"  System.compile        {t_compile:8.3f} s")
    print(f"  first drop_test call  {t_first:8.3f} s  (compile + simulate + channels)")
    print(f"  simulate, median of {REPEAT} {t_sim:8.3f} s  (min {min(sims):.3f}, max {max(sims):.3f})")
    print(
        f"  max stroke {res.info['max_stroke']:.4f} m, max force {res.info['max_force'] / 1e3:.1f} kN, "
        f"{len(res.t)} output points, {len(res.events)} events"
    )
    one_drop = t_compile + t_sim
    print(f"  ratio compile / simulate            {t_compile / t_sim:8.2f}")
    if args.skip_study:
        return 0

    print("\nfull EOS study (run_study, 5 EOS x 3 rigs) ...", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        total, steps = time_study(args.out or tmp)
    print(f"\n  full study            {total:8.1f} s")
    rigs = ("quasi-static", "dynamic", "drop")
    print(f"  {'EOS':28s}" + "".join(f"{r:>14s}" for r in rigs) + f"{'sum':>10s}")
    for label in dict.fromkeys(label for label, _ in steps):
        row = [steps.get((label, r), float("nan")) for r in rigs]
        print(f"  {label:28s}" + "".join(f"{v:12.1f} s" for v in row) + f"{sum(row):8.1f} s")
    print("  (seconds of each case in its worker process, load_strut and compile included)")
    per_rig = {r: sum(v for (_, rr), v in steps.items() if rr == r) for r in rigs}
    busy = sum(per_rig.values())
    print(
        "  share of the workers' time: "
        + ", ".join(f"{r} {100 * v / busy:.0f} %" for r, v in per_rig.items())
        + f"; {busy:.1f} s of work in {total:.1f} s wall time"
    )
    print(f"  ratio study / one PR drop test (compile + simulate) {total / one_drop:8.1f}")
    print(f"  ratio study / one PR drop simulate                 {total / t_sim:8.1f}")
    print(
        f"  ratio study / 15 PR drop tests (compile + simulate) {total / (15 * one_drop):8.2f}  (study has 15 rig runs)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
