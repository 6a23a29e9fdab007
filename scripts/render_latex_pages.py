"""Render pages of the shipped strut's LaTeX documents as PNG images for docs/latex.md.

Exports ``naval_two_stage`` (Peng–Robinson) on its own, flattened and reduced, exactly as
``bondsim latex naval_two_stage --eos pr --pdf [--flat]`` does, compiles both with pdflatex and
converts the chosen pages with pdftoppm (poppler-utils).  Prints the time the export took.

Usage::

    python scripts/render_latex_pages.py   # writes docs/figures/latex/{flat,reduced}-N.png
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bondsim.models import load_strut

from bondsim.latex import export_latex

FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures" / "latex"
#: document → pages shown in docs/latex.md
PAGES = {"flat": (1, 13), "reduced": (1, 13)}
RESOLUTION = 90  # dpi: legible on screen, small in the repository


def render(kind: str, workdir: Path) -> list[Path]:
    strut = load_strut("naval_two_stage", eos="pr")
    t0 = time.perf_counter()
    pdf = export_latex(strut, workdir / f"{kind}.tex", flat=kind == "flat", pdf=True, title="naval_two_stage")
    print(f"{kind}: flatten/reduce + LaTeX + 2 pdflatex runs {time.perf_counter() - t0:.2f} s")
    out = []
    for page in PAGES[kind]:
        target = FIGURES / f"{kind}-{page}"
        subprocess.run(
            ["pdftoppm", "-png", "-gray", "-r", str(RESOLUTION), "-f", str(page), "-l", str(page), "-singlefile"]
            + [str(pdf), str(target)],
            check=True,
        )
        out.append(target.with_suffix(".png"))
    return out


def main() -> int:
    if shutil.which("pdftoppm") is None or shutil.which("pdflatex") is None:
        print("needs pdflatex (texlive-latex-base) and pdftoppm (poppler-utils) on PATH", file=sys.stderr)
        return 1
    FIGURES.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for kind in PAGES:
            for png in render(kind, Path(tmp)):
                print(f"wrote {png.relative_to(FIGURES.parent.parent.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
