"""Servicing chart: static extension of a strut against static load, for ambient
temperatures and charge pressures (isothermal static equilibrium).

The strut is serviced at full extension at the reference temperature T_ref (the
parameter file's ``primary.temperature``): the oil fills the lower chamber at the
charge pressure, and each gas is charged to its pressure, which fixes the gas masses
m_i = ρ_gas(p_i, T_ref)·V_i0 and the oil mass m_oil = ρ_oil(p_1, T_ref)·V_L0.  At rest
under a static load F at ambient temperature T (no flow, so one pressure p in the oil
and the primary gas; friction and end-stop compliance ignored):

    F = p·A_p,    V_gas1 = V_L0 + V_10 − A_p·x + A_f·y − m_oil/ρ_oil(p, T),
    p = p_gas(T, m_1/V_gas1),   p_gas(T, m_2/(V_20 − A_f·y)) = p  (0 < y < travel)

with x the stroke and y the floating piston's travel into the secondary (y = 0 while p
is below the secondary's pressure, y = travel once it bottoms).  Each gas follows the
chosen EOS, the oil the file's HydraulicOil.  The static extension is stroke_max − x.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bondsim.errors import ParameterError

from .params import load_parameters, oil_medium

EOS_LABELS = {"ideal": "Ideal gas", "span": "Span et al. (reference)", "pr": "Peng-Robinson"}


@dataclass(frozen=True)
class ChargedStrut:
    """A serviced strut: geometry, charge masses and media.

    Parameters
    ----------
    A_p [m^2]: pneumatic area
    A_f [m^2]: floating piston area (0: single stage)
    travel [m]: floating piston travel
    stroke [m]: full stroke
    V_L0 [m^3]: lower oil volume at full extension
    V_10 [m^3]: primary gas volume at full extension
    V_20 [m^3]: secondary gas volume
    m_1 [kg]: primary gas mass
    m_2 [kg]: secondary gas mass
    m_oil [kg]: oil mass
    """

    A_p: float
    A_f: float
    travel: float
    stroke: float
    V_L0: float
    V_10: float
    V_20: float
    m_1: float
    m_2: float
    m_oil: float
    gas: Any
    oil: Any


def charge(params: dict, eos: Any, charge_pressure: float | None = None) -> ChargedStrut:
    """The strut of a parameter set charged at T_ref (``charge_pressure`` [Pa] replaces the primary's)."""
    from bondsim.components.media import make_eos

    g, prim = params["geometry"], params["primary"]
    gas = make_eos(eos)
    oil = oil_medium(params)
    T_ref = prim["temperature"]
    p_1 = float(prim["pressure"] if charge_pressure is None else charge_pressure)
    two_stage = params.get("kind", "two_stage") == "two_stage"
    sec, fp = params.get("secondary", {}), params.get("floating_piston", {})
    if two_stage and sec["pressure"] <= p_1:
        raise ParameterError(f"charge pressure {p_1} Pa must stay below secondary.pressure {sec['pressure']} Pa")
    return ChargedStrut(
        A_p=g["pneumatic_area"],
        A_f=fp.get("area", 0.0) if two_stage else 0.0,
        travel=fp.get("travel", 0.0) if two_stage else 0.0,
        stroke=g["stroke"],
        V_L0=g["lower_oil_volume"],
        V_10=prim["volume"],
        V_20=sec.get("volume", 1.0) if two_stage else 1.0,
        m_1=float(gas.density(p_1, T_ref)) * prim["volume"],
        m_2=float(gas.density(sec["pressure"], sec["temperature"])) * sec["volume"] if two_stage else 0.0,
        m_oil=float(oil.density(p_1, T_ref)) * g["lower_oil_volume"],
        gas=gas,
        oil=oil,
    )


def stroke_at_pressure(strut: ChargedStrut, p: float, T: float) -> tuple[float, float]:
    """(stroke x [m], floating piston travel y [m]) at which the primary holds pressure p [Pa] at T [K]."""
    y = 0.0
    if strut.m_2 > 0:  # the floating piston sits where the secondary gas holds p (within its travel)
        y = (strut.V_20 - strut.m_2 / float(strut.gas.density(p, T))) / strut.A_f
        y = min(max(y, 0.0), strut.travel)
    v_gas1 = 1.0 / float(strut.gas.density(p, T)) * strut.m_1
    v_oil = strut.m_oil / float(strut.oil.density(p, T))
    x = (strut.V_L0 + strut.V_10 + strut.A_f * y - v_oil - v_gas1) / strut.A_p
    return x, y


def static_point(strut: ChargedStrut, load: float, T: float) -> dict[str, Any]:
    """Static equilibrium under ``load`` [N] at ambient T [K]: stroke, extension, pressures."""
    p = load / strut.A_p
    x, y = stroke_at_pressure(strut, p, T)
    status = "ok"
    if x < 0.0:
        x, status = 0.0, "topped"  # the gas holds the strut on its extension stop
    elif x > strut.stroke:
        x, status = strut.stroke, "bottomed"
    return {
        "load": load,
        "stroke": x,
        "extension": strut.stroke - x,
        "floating_piston": y,
        "p_primary": p,
        "state": status,
    }


def servicing_table(
    strut: str = "naval_two_stage",
    eos_list: Sequence[str] = ("ideal", "span"),
    temperatures: Sequence[float] = (253.15, 273.15, 293.15, 313.15),
    charge_factors: Sequence[float] = (0.9, 1.0, 1.1),
    loads: Sequence[float] | None = None,
) -> Any:
    """One row per (EOS, ambient temperature, charge pressure, load): a pandas DataFrame."""
    import pandas as pd

    params = load_parameters(strut)
    p_nominal = params["primary"]["pressure"]
    if loads is None:
        top = params["secondary"]["pressure"] if "secondary" in params else 4 * p_nominal
        loads = np.linspace(0.5 * p_nominal, 1.6 * top, 60) * params["geometry"]["pneumatic_area"]
    rows = []
    for eos in eos_list:
        for factor in charge_factors:
            charged = charge(params, eos, factor * p_nominal)
            for T in temperatures:
                for load in loads:
                    point = static_point(charged, float(load), float(T))
                    rows.append({"eos": eos, "ambient_temperature": T, "charge_pressure": factor * p_nominal, **point})
    return pd.DataFrame(rows)


def servicing_chart(out: str | Path = "servicing", strut: str = "naval_two_stage", **kwargs: Any) -> Any:
    """Write ``servicing.csv`` and ``servicing.png`` (one panel per EOS, side by side) into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = servicing_table(strut, **kwargs)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "servicing.csv", index=False)
    eos_list = list(dict.fromkeys(table["eos"]))
    fig, axes = plt.subplots(1, len(eos_list), figsize=(6 * len(eos_list), 4.8), sharey=True, squeeze=False)
    temperatures = sorted(set(table["ambient_temperature"]))
    colours = plt.get_cmap("coolwarm")(np.linspace(0, 1, len(temperatures)))
    styles = ["--", "-", ":", "-.", (0, (5, 1))]
    charges = sorted(set(table["charge_pressure"]))
    for ax, eos in zip(axes[0], eos_list, strict=True):
        for T, colour in zip(temperatures, colours, strict=True):
            for k, p_c in enumerate(charges):
                part = table[
                    (table["eos"] == eos) & (table["ambient_temperature"] == T) & (table["charge_pressure"] == p_c)
                ]
                label = f"{T - 273.15:.0f} °C, {p_c / 1e6:.3g} MPa"
                ax.plot(
                    part["load"] / 1e3, part["extension"], linestyle=styles[k % len(styles)], color=colour, label=label
                )
        ax.set_title(EOS_LABELS.get(eos, eos))
        ax.set_xlabel("static load [kN]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("static extension [m]")
    axes[0, -1].legend(fontsize=7, title="ambient, charge", ncol=2)
    fig.suptitle(f"Servicing chart: {strut} (charged at full extension, {table.shape[0]} points)")
    fig.tight_layout()
    fig.savefig(out / "servicing.png", dpi=110)
    plt.close(fig)
    return table
