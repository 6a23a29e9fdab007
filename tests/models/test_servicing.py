"""Servicing chart: isothermal static equilibrium against closed forms (ideal gas,
near-incompressible oil) and against CoolProp's nitrogen densities (reference EOS)."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models.params import load_parameters
from bondsim.models.servicing import charge, servicing_chart, static_point

STIFF_OIL = {"oil": {"bulk_modulus": 1e15, "expansion": 1e-12}}


def params(**changes):
    p = load_parameters("naval_two_stage")
    for table, values in changes.items():
        p[table].update(values)
    return p


def test_ideal_gas_first_and_second_stage_match_boyle_mariotte():
    p = params(**STIFF_OIL)
    g, prim, sec = p["geometry"], p["primary"], p["secondary"]
    T_ref, T = prim["temperature"], 313.15
    strut = charge(p, "ideal", 2.0e6)
    A = g["pneumatic_area"]
    # first stage: p = p_c (T/T_ref) V_10 / (V_10 - A x)
    load = 60e3
    x = (prim["volume"] - 2.0e6 * T / T_ref * prim["volume"] / (load / A)) / A
    assert static_point(strut, load, T)["stroke"] == pytest.approx(x, rel=1e-7)
    # second stage: both gases at one pressure share the total volume
    load = 200e3
    p_now = load / A
    gas = 2.0e6 * prim["volume"] * T / T_ref + sec["pressure"] * sec["volume"] * T / sec["temperature"]
    x = (prim["volume"] + sec["volume"] - gas / p_now) / A
    point = static_point(strut, load, T)
    assert point["stroke"] == pytest.approx(x, rel=1e-7)
    assert 0 < point["floating_piston"] < p["floating_piston"]["travel"]
    # below the charge force the strut stays on its extension stop
    assert static_point(strut, 0.5 * 2.0e6 * A, T)["state"] == "topped"


def test_reference_eos_matches_coolprop_densities():
    CP = pytest.importorskip("CoolProp.CoolProp")
    p = params()
    g, prim = p["geometry"], p["primary"]
    strut = charge(p, "span", 2.5e6)
    T, load = 273.15, 80e3
    pressure = load / g["pneumatic_area"]
    rho = lambda pp, tt: CP.PropsSI("D", "P", pp, "T", tt, "Nitrogen")  # noqa: E731
    m_1 = rho(2.5e6, prim["temperature"]) * prim["volume"]
    v_oil = strut.m_oil / float(strut.oil.density(pressure, T))
    x = (g["lower_oil_volume"] + prim["volume"] - v_oil - m_1 / rho(pressure, T)) / g["pneumatic_area"]
    assert static_point(strut, load, T)["stroke"] == pytest.approx(x, rel=1e-6)
    # the real gas is stiffer than the ideal one at the same charge
    ideal = static_point(charge(p, "ideal", 2.5e6), 200e3, T)["stroke"]
    assert static_point(strut, 200e3, T)["stroke"] < ideal


def test_chart_writes_csv_and_png_with_both_eos(tmp_path):
    table = servicing_chart(
        tmp_path, temperatures=(263.15, 303.15), charge_factors=(1.0,), loads=np.linspace(20e3, 220e3, 6)
    )
    assert set(table["eos"]) == {"ideal", "span"} and len(table) == 2 * 2 * 6
    assert (tmp_path / "servicing.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "servicing.csv").read_text().startswith("eos,ambient_temperature,charge_pressure,load")
    # a warmer strut stands higher under the same load
    ok = table[table["state"] == "ok"]
    cold, warm = (ok[(ok.eos == "span") & (ok.ambient_temperature == T)].set_index("load") for T in (263.15, 303.15))
    common = cold.index.intersection(warm.index)
    assert len(common) >= 3 and np.all(warm.loc[common, "extension"] > cold.loc[common, "extension"])
