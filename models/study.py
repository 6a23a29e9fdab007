"""The EOS study (seed paper, section 4): quasi-static, dynamic and drop tests
of a strut (by default the seed's own layout, ``seed_two_stage``; ``--strut`` picks another,
e.g. ``naval_two_stage``) with every equation of state; figures and a table.

Run: ``bondsim study eos --out DIR`` or ``python -m bondsim.models.study``.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

import numpy as np

from bondsim.errors import BondsimError, SimulationError

from .params import load_parameters, load_strut
from .rigs import drop_test, dynamic_test, loading_curve, quasi_static_test, recorded_warnings

#: the strut the study runs by default: the seed paper's layout (its quasi-static run makes 11–14
#: events in 6–30 s per EOS; the support seal slides steadily in the second stage)
DEFAULT_STRUT = "seed_two_stage"
EOS_LIST = (
    ("ideal", "Ideal gas"),
    ("vdw", "van der Waals"),
    ("rks", "Redlich-Kwong-Soave"),
    ("pr", "Peng-Robinson"),
    ("span", "Span et al. (reference)"),
)
# Every test runs the shipped parameter set as it is, friction included.
STUDY_OVERRIDES: dict = {}
#: where the quasi-static ramp ends [m] (the rigs' default ramp target)
RAMP_END = 0.44
CHANNELS = ("stroke", "stroke_rate", "force", "p_primary", "p_secondary", "T_primary", "T_secondary")
RIGS = ("quasi-static", "dynamic", "drop")
#: where the drop energy goes up to the maximum stroke (solver-integrated audit, res.info keys)
DROP_ENERGY_COLUMNS = {
    "drop kinetic+potential [kJ]": ("energy_kinetic_potential", "energy_lift"),  # net of the lift's work
    "drop gas stored [kJ]": "energy_gas_stored",
    "drop orifice [kJ]": "energy_orifice",
    "drop friction [kJ]": "energy_friction",
    "drop heat [kJ]": "energy_heat",
    "drop tyre [kJ]": "energy_tyre",
    "drop oil+stops [kJ]": ("energy_oil", "energy_stops"),
}


def engagement_stroke(params: dict) -> float | None:
    """Stroke [m] at which the strut's second stage engages, from its parameters alone (so the same for every
    EOS): the primary stroke of the seed layout (the piston lands on its stops on the orifice support); for the
    floating piston the stroke at which the primary gas, isothermal and ideal, reaches the secondary precharge,
    V0·(1 − p1/p2)/A_p; None for a single-stage strut."""
    kind, g = params.get("kind", "two_stage"), params["geometry"]
    if kind == "seed_two_stage":
        return g["stroke"]
    if kind == "two_stage":
        p1, p2 = params["primary"]["pressure"], params["secondary"]["pressure"]
        return params["primary"]["volume"] * (1 - p1 / p2) / g["pneumatic_area"]
    return None


def checkpoints(params: dict, ramp_end: float = RAMP_END) -> tuple[tuple[str, float], ...]:
    """The quasi-static checkpoints (name, stroke [m]) of a strut's table columns: three quarters of the way to
    the second stage's engagement (inside the primary stroke), midway between the engagement and the ramp's end
    (in the second stage), and the ramp's end.  None falls on the engagement, where the force jumps (the seed
    strut's vertical line) and a reading there interpolates across the jump.  Rounded to the centimetre of the
    column header."""
    x_e = engagement_stroke(params)
    points: tuple[tuple[str, float], ...]
    if x_e is None or not 0 < x_e < ramp_end:
        points = (("mid-stroke", ramp_end / 2), ("ramp end", ramp_end))
    else:
        points = (("primary", 0.75 * x_e), ("second stage", (x_e + ramp_end) / 2), ("ramp end", ramp_end))
    return tuple((name, round(x, 2)) for name, x in points)


def checkpoint_column(name: str, stroke: float) -> str:
    """Table header of a quasi-static checkpoint, e.g. ``F_qs primary @0.30m [kN]``."""
    return f"F_qs {name} @{stroke:.2f}m [kN]"


def _run_case(strut, eos, rig, quasi_duration):
    """One rig with one EOS, in a worker process; returns plain arrays (picklable)."""
    t0 = time.perf_counter()
    component = load_strut(strut, eos=eos, overrides=STUDY_OVERRIDES)
    with recorded_warnings() as notes:  # the rigs' warnings go into the study's log, not a worker's stderr
        if rig == "quasi-static":
            res = quasi_static_test(component, stroke=RAMP_END, duration=quasi_duration)
        elif rig == "dynamic":
            res = dynamic_test(component)
        else:
            res = drop_test(component)
    data = {name: np.asarray(res[name]) for name in CHANNELS}
    data["t"] = res.t
    info = {k: v for k, v in res.info.items() if isinstance(v, float)}
    return eos, rig, data, info, len(res.events), time.perf_counter() - t0, notes


def run_study(
    out="eos-study", strut=DEFAULT_STRUT, eos_list=EOS_LIST, progress=print, quasi_duration=6000.0, workers=None
):
    """Run every rig with every EOS (in parallel worker processes), write figures
    and the table into ``out``; returns the table rows."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    labels = dict(eos_list)
    results, failed = {}, {}
    t_start = time.perf_counter()
    workers = workers or max(1, min(os.cpu_count() or 1, 4))
    # longest first (the reference EOS's quasi-static run), so the workers finish together
    cases = sorted(
        ((key, rig) for rig in RIGS for key, _ in eos_list),
        key=lambda c: (c[1] != "quasi-static", c[0] != "span", RIGS.index(c[1])),
    )
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_run_case, strut, key, rig, quasi_duration) for key, rig in cases]
        for done, fut in enumerate(as_completed(futures), 1):
            case = cases[futures.index(fut)]
            stamp = f"[{time.perf_counter() - t_start:5.1f} s] {done:2d}/{len(cases)} {labels[case[0]]}, {case[1]}"
            try:
                key, rig, data, info, n_events, seconds, notes = fut.result()
            except BondsimError as exc:  # one failing case is reported; the others still make the study
                failed[case] = str(exc).splitlines()[0]
                progress(f"{stamp}: FAILED ({failed[case]})")
                continue
            results[key, rig] = (data, info)
            progress(f"{stamp}: {seconds:.1f} s, {n_events} events")
            for note in notes:
                progress(f"    {note}")
    # an EOS whose quasi-static run failed keeps its dynamic and drop results ("failed" in its F_qs cells)
    complete = [(k, label) for k, label in eos_list if (k, "dynamic") in results and (k, "drop") in results]
    if not complete:
        raise SimulationError(f"every equation of state failed at least one rig: {failed}", None, [])
    if failed:
        progress(f"failed cases (shown as 'failed' in the table): {sorted(f'{labels[k]} {r}' for k, r in failed)}")
    rows = _rows(results, complete, checkpoints(load_parameters(strut)))
    _write_table(rows, out, rows[-1] if complete[-1][0] == "span" else None)  # Span is the reference
    _plot(
        {
            key: (
                label,
                results.get((key, "quasi-static"), (None,))[0],
                results[key, "dynamic"][0],
                results[key, "drop"],
            )
            for key, label in complete
        },
        out,
    )
    progress(f"[{time.perf_counter() - t_start:5.1f} s] done: {out}/")
    return rows


def _rows(results, eos_list, points):
    """One table row per equation of state (all three rigs ran); ``points``: the quasi-static checkpoints
    (name, stroke [m])."""
    rows = []
    for key, label in eos_list:
        qs = results.get((key, "quasi-static"), (None,))[0]
        dyn, _ = results[key, "dynamic"]
        drop, drop_info = results[key, "drop"]
        row = {"eos": label}
        loading = None if qs is None else loading_curve(qs["stroke"], qs["force"])
        for name, x in points:
            value = "failed" if loading is None else float(np.interp(x, *loading)) / 1e3
            row[checkpoint_column(name, x)] = value
        row["dyn max stroke [m]"] = float(np.max(dyn["stroke"]))
        row["drop max stroke [m]"] = drop_info["max_stroke"]
        row["drop max force [kN]"] = drop_info["max_force"] / 1e3
        row["efficiency [-]"] = drop_info["efficiency"]
        for column, keys in DROP_ENERGY_COLUMNS.items():  # (a drop rig without the audit: no columns)
            terms = [drop_info.get(k) for k in ((keys,) if isinstance(keys, str) else keys)]
            if None not in terms:
                row[column] = sum(terms) / 1e3
        row["peak p [MPa]"] = (
            float(
                np.nanmax([np.nanmax(dyn["p_secondary"]), np.nanmax(drop["p_secondary"]), np.nanmax(drop["p_primary"])])
            )
            / 1e6
        )
        row["peak T [K]"] = float(np.nanmax([np.nanmax(drop["T_primary"]), np.nanmax(drop["T_secondary"])]))
        rows.append(row)
    return rows


def deviations(rows, ref):
    """Every numeric column of every row as a deviation from the reference row ``ref`` [%]."""
    table = []
    for row in rows:
        dev = {"eos": row["eos"]}
        for key, value in row.items():
            if key == "eos":
                continue
            dev[f"{key.split(' [')[0]} vs ref [%]"] = _deviation(value, ref[key])
        table.append(dev)
    return table


def _deviation(value, ref):
    """100·(value/ref − 1) [%]; "failed" where either failed; where the reference is zero (a
    rigid ground's tyre energy) 0 if the value is too, else "n/a"."""
    if isinstance(value, str) or isinstance(ref, str):
        return "failed"
    if ref == 0:
        return 0.0 if value == 0 else "n/a"
    return 100 * (value / ref - 1)


def _write_table(rows, out, ref):
    """eos_table.csv (values), eos_deviation.csv (vs the reference row ``ref``, if there is one)
    and eos_table.md with both."""
    text = _write_csv_and_markdown(rows, out / "eos_table.csv")
    if ref is not None:
        dev = deviations(rows, ref)
        text += "\nDeviation from the reference (Span et al.) [%]:\n\n"
        text += _write_csv_and_markdown(dev, out / "eos_deviation.csv")
    (out / "eos_table.md").write_text(text)
    print(text)


def _write_csv_and_markdown(rows, path):
    keys = list(rows[0])
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(v if isinstance(v, str) else f"{v:.4g}" for v in r.values()) + " |")
    return "\n".join(lines) + "\n"


def _plot(curves, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {
        "fig4_force_stroke.png": ("stroke [m]", "force [kN]"),
        "fig6_stroke.png": ("t [s]", "stroke [m]"),
        "fig7_stroke_rate.png": ("t [s]", "stroke rate [m/s]"),
        "drop_test.png": ("stroke [m]", "force [kN]"),
    }
    axes = {}
    for name, (xl, yl) in figs.items():
        fig, ax = plt.subplots(figsize=(7, 4.5))
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(True, alpha=0.3)
        axes[name] = (fig, ax)
    for label, qs, dyn, (drop, drop_info) in curves.values():
        if qs is not None:
            axes["fig4_force_stroke.png"][1].plot(qs["stroke"], qs["force"] / 1e3, label=label)
        axes["fig6_stroke.png"][1].plot(dyn["t"], dyn["stroke"], label=label)
        axes["fig7_stroke_rate.png"][1].plot(dyn["t"], dyn["stroke_rate"], label=label)
        # the compression stroke (touchdown to maximum stroke): the load-stroke curve of a drop test
        upto = drop["t"] <= drop_info["t_max_stroke"]
        axes["drop_test.png"][1].plot(drop["stroke"][upto], drop["force"][upto] / 1e3, label=label)
    titles = {
        "fig4_force_stroke.png": "Quasi-static compression (cf. paper Fig. 4)",
        "fig6_stroke.png": "Dynamic compression: stroke (cf. Fig. 6)",
        "fig7_stroke_rate.png": "Dynamic compression: stroke rate (cf. Fig. 7)",
        "drop_test.png": "Drop test 6000 kg at 6 m/s: force vs stroke (compression)",
    }
    for name, (fig, ax) in axes.items():
        ax.set_title(titles[name])
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bondsim study eos", description=__doc__)
    ap.add_argument("--out", default="eos-study", help="output folder (default ./eos-study)")
    ap.add_argument("--strut", default=DEFAULT_STRUT, help="strut parameter set or TOML path")
    args = ap.parse_args(argv)
    run_study(args.out, args.strut)
    return 0


if __name__ == "__main__":
    sys.exit(main())
