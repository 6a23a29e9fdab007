"""The EOS study (seed paper, section 4): quasi-static, dynamic and drop tests
of ``naval_two_stage`` with every equation of state; figures and a table.

Run: ``bondsim study eos --out DIR`` or ``python -m bondsim.models.study``.
"""
from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

from .params import load_strut
from .rigs import drop_test, dynamic_test, quasi_static_test

EOS_LIST = (("ideal", "Ideal gas"), ("vdw", "van der Waals"), ("rks", "Redlich-Kwong-Soave"),
            ("pr", "Peng-Robinson"), ("span", "Span et al. (reference)"))
# The floating piston's stick-slip against its elastic stop chatters (thousands of
# located stick/slip events per second of quasi-static loading); the study runs it
# frictionless and says so in its table.  Seal friction stays on.
STUDY_OVERRIDES = {"friction.floating_piston.stiction": 0.0, "friction.floating_piston.coulomb": 0.0}


def run_study(out="eos-study", strut="naval_two_stage", eos_list=EOS_LIST, progress=print, quasi_duration=60.0):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, curves = [], {}
    t_start = time.perf_counter()
    for key, label in eos_list:
        progress(f"[{time.perf_counter() - t_start:5.1f} s] {label}: quasi-static ...")
        qs = quasi_static_test(load_strut(strut, eos=key, overrides=STUDY_OVERRIDES), duration=quasi_duration)
        progress(f"[{time.perf_counter() - t_start:5.1f} s] {label}: dynamic ...")
        dyn = dynamic_test(load_strut(strut, eos=key, overrides=STUDY_OVERRIDES))
        progress(f"[{time.perf_counter() - t_start:5.1f} s] {label}: drop ...")
        drop = drop_test(load_strut(strut, eos=key, overrides=STUDY_OVERRIDES))
        curves[key] = (label, qs, dyn, drop)
        row = {"eos": label}
        for x in (0.30, 0.40, 0.44):
            row[f"F_qs@{x:.2f}m [kN]"] = float(np.interp(x, qs["stroke"], qs["force"])) / 1e3
        row["dyn max stroke [m]"] = float(np.max(dyn["stroke"]))
        row["drop max stroke [m]"] = drop.info["max_stroke"]
        row["drop max force [kN]"] = drop.info["max_force"] / 1e3
        row["efficiency [-]"] = drop.info["efficiency"]
        row["peak p [MPa]"] = float(np.nanmax([np.nanmax(dyn["p_secondary"]), np.nanmax(drop["p_secondary"]),
                                               np.nanmax(drop["p_primary"])])) / 1e6
        row["peak T [K]"] = float(np.nanmax([np.nanmax(drop["T_primary"]), np.nanmax(drop["T_secondary"])]))
        rows.append(row)
    ref = rows[-1] if eos_list[-1][0] == "span" else None
    if ref is not None:
        for row in rows:
            row["F_qs@0.44 vs Span [%]"] = 100 * (row["F_qs@0.44m [kN]"] / ref["F_qs@0.44m [kN]"] - 1)
            row["drop stroke vs Span [%]"] = 100 * (row["drop max stroke [m]"] / ref["drop max stroke [m]"] - 1)
    _write_table(rows, out)
    _plot(curves, out)
    progress(f"[{time.perf_counter() - t_start:5.1f} s] done: {out}/")
    return rows


def _write_table(rows, out):
    keys = list(rows[0])
    with open(out / "eos_table.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(v if isinstance(v, str) else f"{v:.4g}" for v in r.values()) + " |")
    lines.append("")
    lines.append("Floating-piston friction off in this study (see models/study.py); seal friction on.")
    text = "\n".join(lines) + "\n"
    (out / "eos_table.md").write_text(text)
    print(text)


def _plot(curves, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {"fig4_force_stroke.png": ("stroke [m]", "force [kN]"), "fig6_stroke.png": ("t [s]", "stroke [m]"),
            "fig7_stroke_rate.png": ("t [s]", "stroke rate [m/s]"), "drop_test.png": ("stroke [m]", "force [kN]")}
    axes = {}
    for name, (xl, yl) in figs.items():
        fig, ax = plt.subplots(figsize=(7, 4.5))
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(True, alpha=0.3)
        axes[name] = (fig, ax)
    for key, (label, qs, dyn, drop) in curves.items():
        axes["fig4_force_stroke.png"][1].plot(qs["stroke"], qs["force"] / 1e3, label=label)
        axes["fig6_stroke.png"][1].plot(dyn.t, dyn["stroke"], label=label)
        axes["fig7_stroke_rate.png"][1].plot(dyn.t, dyn["stroke_rate"], label=label)
        axes["drop_test.png"][1].plot(drop["stroke"], drop["force"] / 1e3, label=label)
    titles = {"fig4_force_stroke.png": "Quasi-static compression (cf. paper Fig. 4)",
              "fig6_stroke.png": "Dynamic compression: stroke (cf. Fig. 6)",
              "fig7_stroke_rate.png": "Dynamic compression: stroke rate (cf. Fig. 7)",
              "drop_test.png": "Drop test 6000 kg at 6 m/s: force vs stroke"}
    for name, (fig, ax) in axes.items():
        ax.set_title(titles[name])
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bondsim study eos", description=__doc__)
    ap.add_argument("--out", default="eos-study", help="output folder (default ./eos-study)")
    ap.add_argument("--strut", default="naval_two_stage", help="strut parameter set or TOML path")
    args = ap.parse_args(argv)
    run_study(args.out, args.strut)
    return 0


if __name__ == "__main__":
    sys.exit(main())
