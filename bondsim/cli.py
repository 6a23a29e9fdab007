"""The ``bondsim`` command: study eos | simulate | latex | info."""

from __future__ import annotations

import argparse
import os
import sys

from .errors import BondsimError, ParameterError


def _overrides(pairs):
    out = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key:
            raise ParameterError(f"--set expects KEY=VALUE (e.g. --set oil.bulk_modulus=1e12), got {item!r}")
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bondsim", description="acausal modelling of oleo-pneumatic struts")
    sub = ap.add_subparsers(dest="command", required=True)
    st = sub.add_parser("study", help="run a study")
    st.add_argument("which", choices=["eos"], help="eos: every EOS on naval_two_stage (takes minutes)")
    st.add_argument("--out", default="eos-study", help="output folder for figures and tables (default ./eos-study)")
    st.add_argument("--strut", default="naval_two_stage", help="strut parameter set or TOML path")
    sim = sub.add_parser("simulate", help="run one rig on a strut")
    sim.add_argument("strut", help="strut TOML path or shipped name")
    sim.add_argument(
        "--rig",
        choices=["quasi-static", "dynamic", "drop"],
        default="drop",
        help="test rig (default drop; quasi-static takes tens of seconds)",
    )
    sim.add_argument(
        "--eos", default="pr", help="equation of state of both gases: ideal, vdw, rks, pr, span (default pr)"
    )
    sim.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a parameter (dotted key as listed by `bondsim info`); repeatable",
    )
    sim.add_argument("--out", default="bondsim-out", help="output folder for RIG.csv and RIG.png")
    lx = sub.add_parser("latex", help="LaTeX document of a strut's equations")
    lx.add_argument("strut", help="strut TOML path or shipped name")
    lx.add_argument(
        "--eos", default="pr", help="equation of state of both gases: ideal, vdw, rks, pr, span (default pr)"
    )
    lx.add_argument("--flat", action="store_true", help="flattened equations instead of the reduced system")
    lx.add_argument("-o", "--output", default="strut.tex", help="output .tex file (default strut.tex)")
    info = sub.add_parser("info", help="parameters, states and equation count of a strut")
    info.add_argument("strut", help="strut TOML path or shipped name")
    info.add_argument(
        "--eos", default="pr", help="equation of state of both gases: ideal, vdw, rks, pr, span (default pr)"
    )
    args = ap.parse_args(argv)
    try:
        return _run(args)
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


def _run(args):
    from pathlib import Path

    from .models.params import SCHEMA, load_strut

    if args.command == "study":
        from .models.study import run_study

        run_study(args.out, args.strut)
        return 0
    if args.command == "simulate":
        from .models.rigs import drop_test, dynamic_test, quasi_static_test

        strut = load_strut(args.strut, eos=args.eos, overrides=_overrides(args.set))
        rig = {"quasi-static": quasi_static_test, "dynamic": dynamic_test, "drop": drop_test}[args.rig]
        res = rig(strut)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        channels = ["stroke", "stroke_rate", "force", "p_primary", "p_secondary", "T_primary", "T_secondary"]
        res.to_csv(out / f"{args.rig}.csv", channels)
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axs = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        res.plot(["stroke"], ax=axs[0])
        res.plot(["force"], ax=axs[1])
        res.plot(["p_primary", "p_secondary"], ax=axs[2])
        fig.tight_layout()
        fig.savefig(out / f"{args.rig}.png", dpi=110)
        plt.close(fig)
        print(f"wrote {out / (args.rig + '.csv')} and {out / (args.rig + '.png')}")
        for key, value in res.info.items():
            if isinstance(value, (int, float)):
                print(f"  {key} = {value:.6g}")
        return 0
    if args.command == "latex":
        from . import System

        strut = load_strut(args.strut, eos=args.eos)
        from .components import Fixed, Force

        system = System("strut_model")
        system.add(strut)
        g, f = system.add(Fixed("ground")), system.add(Force("load", F=0.0))
        system.connect(g.flange, strut.flange_a)
        from .components import Mass

        rod = system.add(Mass("rod", 50.0))
        system.connect(f.flange, rod.flange, strut.flange_b)
        model = system.compile()
        Path(args.output).write_text(model.latex(flat=args.flat, document=True))
        print(f"wrote {args.output}")
        return 0
    if args.command == "info":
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
        from .flatten import flatten

        flat = flatten(strut)
        print(f"  {len(flat.equations)} flat equations, {len(flat.variables)} variables")
        return 0
    return 1


if __name__ == "__main__":
    sys.exit(main())
