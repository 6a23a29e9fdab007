"""Hand calculations of the naval strut, independent of the model's equations (used by the
rig tests): the smooth ramp's speed and the isothermal equilibrium force."""

from __future__ import annotations

import numpy as np
from bondsim.components.media import make_eos
from scipy.optimize import brentq


def ramp_speed(x_target: float, stroke: float, duration: float) -> float:
    """The drive's speed [m/s] where the smooth ramp 0 → stroke passes x_target."""
    tau = brentq(lambda u: stroke * (10 * u**3 - 15 * u**4 + 6 * u**5) - x_target, 0.0, 1.0)
    return stroke * 30 * tau**2 * (1 - tau) ** 2 / duration


def isothermal_force(p: dict, eos_key: str, x: float, piston_force: float, speed: float) -> float:
    """Drive force [N] at stroke x [m], everything at the wall temperature (independent of
    the model's equations): the primary gas mass at its precharge fills the primary volume
    left by the oil (the lower, recoil and primary chambers' 5.8 L, compressed by e^(−Δp/β))
    and the floating piston; the piston either sits on its seat (pressed by p2 − p1 against
    the stop stiffness) or floats with p1 − p2 = piston_force/A_fp; the drive adds the main
    seal's Stribeck force at its speed."""
    eos = make_eos(eos_key)
    g, prim, sec, fp, oil = p["geometry"], p["primary"], p["secondary"], p["floating_piston"], p["oil"]
    T, A, A_fp, Kb = prim["temperature"], g["hydraulic_area"], fp["area"], p["end_stops"]["stiffness"]
    y0 = -(sec["pressure"] - prim["pressure"]) * A_fp / Kb  # the piston's seat penetration at rest
    # the recoil chamber (if any) grows by A_r per metre of stroke as the lower chamber's bore face shrinks by A + A_r:
    # it adds its oil at full extension to the oil and to the volume the gas and oil share
    V_recoil = p.get("recoil", {}).get("volume", 0.0)
    V_oil0 = g["lower_oil_volume"] + prim["oil_volume"] + V_recoil
    V_prim0 = prim["volume"] + prim["oil_volume"]
    m1 = float(eos.density(prim["pressure"], T)) * (V_prim0 + A_fp * y0 - prim["oil_volume"])
    m2 = float(eos.density(sec["pressure"], T)) * (sec["volume"] - A_fp * y0)

    def pressures(y: float) -> tuple[float, float]:
        V2 = sec["volume"] - A_fp * y
        p2 = float(eos.pressure(T, m2 / V2))

        def gas_residual(p1: float) -> float:
            V_oil = V_oil0 * np.exp(-(p1 - prim["pressure"]) / oil["bulk_modulus"])
            V1 = g["lower_oil_volume"] + V_recoil - A * x + V_prim0 + A_fp * y - V_oil
            return float(eos.pressure(T, m1 / V1)) - p1

        return brentq(gas_residual, 1e5, 1e9), p2

    def seated(y: float) -> float:  # stop force Kb·(−y) holds the piston against p2 − p1
        p1, p2 = pressures(y)
        return (p1 - p2) * A_fp - Kb * y

    # the primary gas at 800 kg/m^3 (70 MPa as an ideal gas, more as a real one: above any
    # pressure reached) bounds the piston from below
    y_lo = max(0.0, (A * x + V_oil0 - g["lower_oil_volume"] - V_recoil - V_prim0 + m1 / 800.0) / A_fp)
    if y_lo == 0.0 and seated(0.0) < 0:
        y = brentq(seated, -1e-3, 0.0)
    else:
        y_hi = (sec["volume"] - m2 / 800.0) / A_fp  # the secondary gas at 800 kg/m^3: likewise
        y = brentq(lambda yy: np.subtract(*pressures(yy)) * A_fp - piston_force, y_lo, y_hi)
    fr = p["friction"]["seals"]
    seal = fr["coulomb"] + (fr["stiction"] - fr["coulomb"]) * np.exp(-3 * speed / fr["stribeck_velocity"])
    return pressures(y)[0] * A + seal + fr["viscous"] * speed
