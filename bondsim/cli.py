"""The ``bondsim`` command: study | simulate | sweep | sweep-plot | fit | latex | info.

Each subcommand is a short function that parses its arguments into calls of
bondsim.models, bondsim.sweep or bondsim.fit; no model is assembled here.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .errors import BondsimError, ParameterError

EOS_HELP = "equation of state of both gases: ideal, vdw, rks, pr, span (default pr)"
CHANNELS = ["stroke", "stroke_rate", "force", "p_primary", "p_secondary", "T_primary", "T_secondary"]


def _number_or_text(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def _overrides(pairs: list[str] | None, flag: str = "--set") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key:
            raise ParameterError(f"{flag} expects KEY=VALUE (e.g. {flag} oil.bulk_modulus=1e12), got {item!r}")
        out[key] = _number_or_text(value)
    return out


def _variations(pairs: list[str] | None, lhs: bool) -> tuple[dict, dict]:
    """``--vary`` items as (grid, ranges): KEY=LO:HI:N (N points), KEY=LO:HI (a range, with --lhs),
    KEY=A,B,C (listed values)."""
    grid: dict[str, list] = {}
    ranges: dict[str, tuple[float, float]] = {}
    for key, spec in _overrides(pairs, "--vary").items():
        parts = str(spec).split(":")
        try:
            if len(parts) == 3:
                grid[key] = [float(v) for v in np.linspace(float(parts[0]), float(parts[1]), int(parts[2]))]
            elif len(parts) == 2 and lhs:
                ranges[key] = (float(parts[0]), float(parts[1]))
            elif len(parts) == 1:
                grid[key] = [_number_or_text(v.strip()) for v in str(spec).split(",")]
            else:
                raise ValueError
        except ValueError:
            raise ParameterError(f"--vary {key}={spec}: expected LO:HI:N, LO:HI (with --lhs) or a list A,B,C") from None
    return grid, ranges


def _free(pairs: list[str] | None) -> dict[str, tuple[float, float]]:
    free = {}
    for key, spec in _overrides(pairs, "--free").items():
        parts = str(spec).split(":")
        try:
            free[key] = (float(parts[0]), float(parts[1]))
        except (ValueError, IndexError):
            raise ParameterError(f"--free {key}={spec}: expected LO:HI") from None
    return free


# ----------------------------------------------------------------------- commands


def cmd_study(args: argparse.Namespace) -> int:
    if args.which == "servicing":
        from .models.servicing import servicing_chart

        out = args.out or "servicing"
        table = servicing_chart(out, args.strut or "naval_two_stage")
        print(f"wrote {Path(out) / 'servicing.csv'} and {Path(out) / 'servicing.png'} ({len(table)} points)")
        return 0
    from .models.study import DEFAULT_STRUT, run_study

    run_study(args.out or "eos-study", args.strut or DEFAULT_STRUT)
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from .models.keys import rig_function
    from .models.params import load_strut

    strut = load_strut(args.strut, eos=args.eos, overrides=_overrides(args.set))
    res = rig_function(args.rig)(strut)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res.to_csv(out / f"{args.rig}.csv", CHANNELS)
    _plot_channels(res, out / f"{args.rig}.png")
    print(f"wrote {out / (args.rig + '.csv')} and {out / (args.rig + '.png')}")
    for key, value in res.info.items():
        if isinstance(value, (int, float)):
            print(f"  {key} = {value:.6g}")
    return 0


def _plot_channels(res: Any, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    res.plot(["stroke"], ax=axs[0])
    res.plot(["force"], ax=axs[1])
    res.plot(["p_primary", "p_secondary"], ax=axs[2])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import sweep

    grid, ranges = _variations(args.vary, lhs=args.lhs is not None)
    fixed = _overrides(args.set)
    if "eos" not in grid:
        fixed.setdefault("eos", args.eos)
    table = sweep(
        args.strut,
        args.rig,
        grid=grid or None,
        ranges=ranges or None,
        samples=args.lhs,
        seed=args.seed,
        fixed=fixed,
        workers=args.workers,
        scheduler=args.dask,
        out=args.out,
        progress=not args.quiet,
    )
    failed = int((table["status"] == "failed").sum())
    print(f"wrote {args.out}: {len(table)} runs, {failed} failed")
    columns = [c for c in table.columns if c in (*grid, *ranges, "max_stroke", "max_force", "efficiency", "status")]
    print(table[columns].to_string(max_rows=20))
    return 0 if failed == 0 else 1


def cmd_sweep_plot(args: argparse.Namespace) -> int:
    from .sweep import plot_sweep, read_rows

    if not Path(args.table).is_file():
        raise ParameterError(f"no sweep table {args.table!r}")
    plot_sweep(read_rows(args.table), args.x, args.y, hue=args.hue, path=args.output)
    print(f"wrote {args.output}")
    return 0


def cmd_fit(args: argparse.Namespace) -> int:
    from .fit import fit

    fixed = {"eos": args.eos, **_overrides(args.set)}
    result = fit(args.strut, args.rig, args.data, _free(args.free), fixed=fixed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result.plot(out / "fit.png")
    result.fitted.to_csv(out / "fitted.csv", index=False)
    for key, value in result.values.items():
        print(f"  {key} = {value:.6g} ± {result.stderr[key]:.2g}")
    print(f"  rms = {result.rms:.4g} ({result.nfev} evaluations: {result.message})")
    print(f"wrote {out / 'fit.png'} and {out / 'fitted.csv'}")
    return 0


def cmd_latex(args: argparse.Namespace) -> int:
    from .latex import export_latex
    from .models import load_strut

    strut = load_strut(args.strut, eos=args.eos)  # the strut on its own, no hidden rig
    title = strut.params.get("name") or Path(args.strut).stem
    written = export_latex(strut, args.output, flat=args.flat, pdf=args.pdf, title=title)
    print(f"wrote {written}")
    return 0


def cmd_cache(args: argparse.Namespace) -> int:
    from .codegen.cache import cache_info, clear_cache

    if args.action == "clear":
        print(f"removed {clear_cache()} files from the code cache")
    for key, value in cache_info().items():
        print(f"{key:>10}: {value}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    from .flatten import flatten
    from .models.params import SCHEMA, load_strut

    strut = load_strut(args.strut, eos=args.eos)
    print(f"strut {args.strut} ({type(strut).__name__}, EOS {args.eos})")
    for key, (unit, rule, desc) in SCHEMA.items():
        node = strut.params
        try:
            for part in key.split("."):
                node = node[part]
        except KeyError:  # a key this kind of strut does not use (or an optional one left out)
            node = "-"
        if rule == "str":
            print(f"  {key:45s} {node!s}")
        else:
            print(f"  {key:45s} {node!s:>12} [{unit}]  {desc}")
    flat = flatten(strut)
    print(f"  {len(flat.equations)} flat equations, {len(flat.variables)} variables")
    return 0


# ------------------------------------------------------------------------- parser


def _strut_arguments(parser: argparse.ArgumentParser, set_help: str) -> None:
    parser.add_argument("strut", help="strut TOML path or shipped name")
    parser.add_argument("--eos", default="pr", help=EOS_HELP)
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", help=set_help)


def _add_study_commands(sub: Any) -> None:
    st = sub.add_parser("study", help="run a study")
    st.add_argument(
        "which",
        choices=["eos", "servicing"],
        help="eos: every EOS on seed_two_stage (--strut picks another; takes minutes); "
        "servicing: static extension against static load for ambient temperatures and charge pressures",
    )
    st.add_argument("--out", default=None, help="output folder (default ./eos-study or ./servicing)")
    st.add_argument(
        "--strut",
        default=None,
        help="strut TOML path or shipped name (default: seed_two_stage, servicing naval_two_stage)",
    )
    sim = sub.add_parser("simulate", help="run one rig on a strut")
    _strut_arguments(sim, "override a parameter (dotted key as listed by `bondsim info`); repeatable")
    sim.add_argument(
        "--rig",
        choices=["quasi-static", "dynamic", "drop"],
        default="drop",
        help="test rig (default drop; quasi-static takes tens of seconds)",
    )
    sim.add_argument("--out", default="bondsim-out", help="output folder for RIG.csv and RIG.png")


def _add_sweep_commands(sub: Any) -> None:
    sw = sub.add_parser("sweep", help="parameter sweep or Latin hypercube on a rig (local processes or Dask)")
    _strut_arguments(sw, "fixed value for every run: a file key, eos or rig.<argument>; repeatable")
    sw.add_argument(
        "--rig", choices=["quasi_static", "dynamic", "drop"], default="drop", help="test rig (default drop)"
    )
    sw.add_argument(
        "--vary",
        action="append",
        metavar="KEY=SPEC",
        help="KEY=LO:HI:N (N points), KEY=A,B,C (values, e.g. eos=ideal,pr) or KEY=LO:HI with --lhs; repeatable",
    )
    sw.add_argument("--lhs", type=int, metavar="N", help="N runs of a Latin hypercube over the LO:HI ranges")
    sw.add_argument("--seed", type=int, default=0, help="seed of the Latin hypercube (default 0)")
    sw.add_argument("--workers", type=int, default=None, help="local worker processes (default: one per core)")
    sw.add_argument("--dask", metavar="ADDRESS", default=None, help="run on a Dask scheduler, e.g. tcp://host:8786")
    sw.add_argument(
        "--out", default="sweep.parquet", help="Parquet table, resumed if it exists (default sweep.parquet)"
    )
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sp = sub.add_parser("sweep-plot", help="plot one column of a sweep table against another")
    sp.add_argument("table", help="Parquet table written by `bondsim sweep`")
    sp.add_argument("--x", required=True, help="column on the x axis, e.g. primary.pressure")
    sp.add_argument("--y", required=True, help="column on the y axis, e.g. max_stroke")
    sp.add_argument("--hue", default=None, help="column whose values get one line each, e.g. eos")
    sp.add_argument("-o", "--output", default="sweep.png", help="image file (default sweep.png)")
    ft = sub.add_parser("fit", help="calibrate free parameters to a measured curve (least squares)")
    _strut_arguments(ft, "fixed value for every evaluation: a file key or rig.<argument>; repeatable")
    ft.add_argument("--rig", choices=["quasi_static", "dynamic", "drop"], default="quasi_static", help="test rig")
    ft.add_argument("--data", required=True, help="measured CSV: stroke,force (quasi_static) or t,stroke/force")
    ft.add_argument("--free", action="append", metavar="KEY=LO:HI", required=True, help="free key with its bounds")
    ft.add_argument("--out", default="fit-out", help="output folder for fit.png and fitted.csv")


def _add_model_commands(sub: Any) -> None:
    lx = sub.add_parser("latex", help="LaTeX document of a strut's equations")
    lx.add_argument("strut", help="strut TOML path or shipped name")
    lx.add_argument("--eos", default="pr", help=EOS_HELP)
    lx.add_argument("--flat", action="store_true", help="flattened equations instead of the reduced system")
    lx.add_argument("-o", "--output", default="strut.tex", help="output .tex file (default strut.tex)")
    lx.add_argument("--pdf", action="store_true", help="also compile the .tex to PDF with pdflatex (must be installed)")
    info = sub.add_parser("info", help="parameters, states and equation count of a strut")
    info.add_argument("strut", help="strut TOML path or shipped name")
    info.add_argument("--eos", default="pr", help=EOS_HELP)
    cache = sub.add_parser("cache", help="the generated-code cache: where it is, what it holds; clear it")
    cache.add_argument("action", choices=["info", "clear"])


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "study": cmd_study,
    "simulate": cmd_simulate,
    "sweep": cmd_sweep,
    "sweep-plot": cmd_sweep_plot,
    "fit": cmd_fit,
    "latex": cmd_latex,
    "info": cmd_info,
    "cache": cmd_cache,
}


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="bondsim", description="acausal modelling of oleo-pneumatic struts")
    sub = ap.add_subparsers(dest="command", required=True)
    _add_study_commands(sub)
    _add_sweep_commands(sub)
    _add_model_commands(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except BondsimError as exc:
        print(f"bondsim: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # output folder or file not writable, input not readable
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"bondsim: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bondsim: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug, not bad input: one line unless asked for the traceback
        if os.environ.get("BONDSIM_DEBUG"):
            raise
        print(
            f"bondsim: internal error ({type(exc).__name__}): {exc}\n"
            "  this is a bug in bondsim; rerun with BONDSIM_DEBUG=1 for the traceback",
            file=sys.stderr,
        )
        return 3


if __name__ == "__main__":
    sys.exit(main())
