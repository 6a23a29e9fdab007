"""Time to document the shipped strut in LaTeX (issue 14 goal: under 2 s).

For naval_two_stage with Peng–Robinson (inline) and Span (opaque functions), measures each step
once, cold, as ``bondsim latex`` runs it (sympy's caches make repeats several times faster):
loading the strut, flattening, structural reduction, and printing the flattened and the reduced
document (``bondsim.latex.to_latex``); prints each, and each document's total from the loaded
strut (flatten [+ reduce] + print) with its ratio to the 2 s goal.  pdflatex is not timed.

Run: python benchmarks/latex_export.py
"""

from __future__ import annotations

import time

from bondsim.models import load_strut

from bondsim.flatten import flatten
from bondsim.latex import to_latex
from bondsim.structure import reduce
from bondsim.system import System

GOAL = 2.0  # [s] the strut document generated in under 2 s
REPEAT = 1  # cold: the first call is what a user waits for


def best(fn, repeat=REPEAT):
    times, value = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return min(times), value


def main() -> None:
    head = f"{'EOS':5} {'load':>5} {'flatten':>8} {'reduce':>7} {'flat doc':>9} {'reduced doc':>12}"
    print(head + f" | {'flat total':>10} {'/goal':>6} {'reduced total':>13} {'/goal':>6}   [s]")
    for eos in ("pr", "span"):
        t_load, strut = best(lambda eos=eos: load_strut("naval_two_stage", eos=eos))
        root = System("naval_two_stage")
        root.add(strut)
        t_flat, flat = best(lambda root=root: flatten(root))
        t_red, reduced = best(lambda flat=flat: reduce(flat))
        t_doc_f, _ = best(lambda flat=flat: to_latex(flat, flat=True, document=True))
        t_doc_r, _ = best(lambda reduced=reduced: to_latex(reduced, document=True))
        flat_total, reduced_total = t_flat + t_doc_f, t_flat + t_red + t_doc_r
        print(
            f"{eos:5} {t_load:5.2f} {t_flat:8.2f} {t_red:7.2f} {t_doc_f:9.2f} {t_doc_r:12.2f} | "
            f"{flat_total:10.2f} {flat_total / GOAL:6.2f} {reduced_total:13.2f} {reduced_total / GOAL:6.2f}"
        )


if __name__ == "__main__":
    main()
