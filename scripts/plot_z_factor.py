"""Compare the gas EOS for nitrogen: Z(p) figure and density-error table for docs/media.md.

Usage::

    python scripts/plot_z_factor.py   # writes docs/figures/z_factor.png, prints the table
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from bondsim.components.media import EOS_BY_NAME, make_eos  # noqa: E402

FIGURE = Path(__file__).resolve().parent.parent / "docs" / "figures" / "z_factor.png"
TEMPERATURES = (293.15, 400.0)  # K
TABLE_PRESSURES = (10e6, 50e6, 100e6, 150e6)  # Pa


def main() -> None:
    eos_list = [make_eos(name) for name in EOS_BY_NAME]
    p = np.linspace(1e6, 150e6, 300)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, T in zip(axes, TEMPERATURES, strict=False):
        for eos in eos_list:
            style = {"color": "k", "lw": 2.2} if eos.name.startswith("Span") else {"lw": 1.4}
            ax.plot(p / 1e6, eos.compressibility(T, eos.density(p, T)), label=eos.name, **style)
        ax.set_title(f"nitrogen, T = {T:g} K")
        ax.set_xlabel("p [MPa]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("Z = p / (rho r T) [-]")
    axes[0].legend()
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=130)
    print(f"wrote {FIGURE}")

    span = eos_list[-1]
    T = TEMPERATURES[0]
    reference = span.density(np.array(TABLE_PRESSURES), T)
    print(f"\nrelative density error vs Span (2000) at {T} K")
    print("| EOS | " + " | ".join(f"{pp / 1e6:g} MPa" for pp in TABLE_PRESSURES) + " |")
    print("|---|" + "---:|" * len(TABLE_PRESSURES))
    print("| Span (2000) density [kg/m^3] | " + " | ".join(f"{r:.2f}" for r in reference) + " |")
    for eos in eos_list[:-1]:
        error = eos.density(np.array(TABLE_PRESSURES), T) / reference - 1.0
        print(f"| {eos.name} | " + " | ".join(f"{100 * e:+.2f} %" for e in error) + " |")


if __name__ == "__main__":
    main()
