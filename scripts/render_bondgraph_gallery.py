"""Regenerate the pictures of docs/bondgraph.md: ``python scripts/render_bondgraph_gallery.py``."""

from __future__ import annotations

from pathlib import Path

from bondsim.models import load_strut

import bondsim as bs
from bondsim.bondgraph import draw, draw_word
from bondsim.bondgraph.examples import mechanical_rlc, quarter_car_bonds, series_rlc

OUT = Path(__file__).resolve().parents[1] / "docs" / "figures" / "bondgraph"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    draw(series_rlc(), OUT / "series_rlc.png")
    draw(mechanical_rlc(), OUT / "mass_spring_damper.png")
    draw(quarter_car_bonds(), OUT / "quarter_car.png")
    strut = bs.System("naval_two_stage")
    strut.add(load_strut("naval_two_stage", eos="pr"))
    draw_word(strut, OUT / "strut_word.png")
    draw(strut, OUT / "strut_bond_graph.png")
    print(f"written: {', '.join(sorted(p.name for p in OUT.glob('*.png')))}")


if __name__ == "__main__":
    main()
