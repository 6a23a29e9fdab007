"""Compressible hydraulic oil with entrained free air, seed paper eq. 2-5."""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np
import sympy as sp
from sympy.codegen.cfunctions import log1p

from bondsim.errors import MediumRangeError, ParameterError

from .base import _first_bad, require_positive_state
from .fluid import AIR, _require_positive

P_SYM, T_SYM = sp.symbols("p T", real=True)

#: Isobaric specific heat of the entrained air [J/(kg K)]: ideal gas, c_p = c_v0 + r.
AIR_CP = float(AIR.cv0 or 0.0) + AIR.r  # (cv0 is set by Fluid: 5/2 r for air)


class HydraulicOil:
    """Hydraulic oil with bulk modulus beta_T and thermal expansion alpha_P, and entrained free air.

    The seed paper defines (eq. 4, 5)

        beta_T = rho / (d rho/d p)_T,   alpha_P = -(1/rho) (d rho/d T)_p,

    so d ln rho = dp / beta_T(p) - alpha_P dT (eq. 2). Integrated from (p0, T0), the pure oil has

        constant beta_T:            rho = rho0 exp((p - p0)/beta_T - alpha_P (T - T0))
        beta(p) = beta_T + k (p - p0): rho = rho0 (1 + k (p - p0)/beta_T)^(1/k) exp(-alpha_P (T - T0))

    (the second tends to the first as k -> 0).

    Free (undissolved) air of volume fraction a at (p0, T0) is carried as a homogeneous
    mixture of air mass fraction x = a·rho_air0 / (a·rho_air0 + (1 − a)·rho0),
    rho_air0 = p0/(r_air·T0).  The air is an ideal gas at the oil's temperature (isothermal
    with the oil, whose heat capacity dwarfs the air's), none of it dissolves or comes out
    of solution, and the bubbles neither slip nor coalesce: the mixture's specific volume is

        v(p, T) = (1 − x)/rho_oil(p, T) + x·r_air·T/p,

    the usual effective-bulk-modulus-with-air treatment (Merritt, Hydraulic Control Systems,
    sec. 2.6; Amesim's hydraulic fluid properties).  rho = 1/v; beta and alpha are the
    derivatives of this same law, c_p the mass-weighted mean.  v grows without bound as
    p -> 0, so a volume of oil with air never reaches zero absolute pressure: it cavitates
    gas-wise, the air filling the space the oil leaves.  air_fraction = 0 is the pure oil,
    whose expressions are exactly the laws above.

    Parameters
    ----------
    rho0 [kg/m^3]: density of the oil (without its air) at (p0, T0)
    T0 [K]: reference temperature
    p0 [Pa]: reference pressure
    bulk_modulus [Pa]: isothermal bulk modulus beta_T of the oil at p0
    expansion [1/K]: isobaric volumetric expansion coefficient alpha_P of the oil
    cp [J/(kg*K)]: isobaric specific heat capacity of the oil
    bulk_modulus_slope [-]: d beta / d p; 0 (default) for a constant bulk modulus, typically 5..12 for oils
    air_fraction [-]: free-air volume fraction at (p0, T0), 0 <= a < 1; 0 (default) for pure oil
    vapour_pressure [Pa]: absolute pressure below which the oil is taken to cavitate (rigs warn);
        default 1 kPa, above the 1-100 Pa of mineral hydraulic oils at working temperature, so
        the warning errs on the safe side
    """

    name = "hydraulic oil"

    def __init__(
        self,
        rho0: float = 850.0,
        T0: float = 293.15,
        p0: float = 101325.0,
        bulk_modulus: float = 1.5e9,
        expansion: float = 7e-4,
        cp: float = 1900.0,
        bulk_modulus_slope: float = 0.0,
        air_fraction: float = 0.0,
        vapour_pressure: float = 1.0e3,
    ):
        owner = type(self).__name__
        self.rho0 = _require_positive(owner, "rho0", rho0)
        self.T0 = _require_positive(owner, "T0", T0)
        self.p0 = _require_positive(owner, "p0", p0)
        self.beta_T = _require_positive(owner, "bulk_modulus", bulk_modulus)
        self.alpha_P = _require_positive(owner, "expansion", expansion)
        self.cp_value = _require_positive(owner, "cp", cp)
        self.bulk_modulus_slope = _require_in(owner, "bulk_modulus_slope", bulk_modulus_slope, np.inf)
        self.air_fraction = _require_in(owner, "air_fraction", air_fraction, 1.0)
        self.vapour_pressure = _require_in(owner, "vapour_pressure", vapour_pressure, np.inf)

    @property
    def air_mass_fraction(self) -> float:
        """Air mass per mixture mass x [-], from air_fraction at (p0, T0)."""
        a, rho_air0 = self.air_fraction, self.p0 / (AIR.r * self.T0)
        return a * rho_air0 / (a * rho_air0 + (1.0 - a) * self.rho0)

    # -- symbolic layer (single source of truth) --------------------------------------

    def oil_symbolic(self, p, T) -> dict[str, sp.Expr]:
        """The oil without its air: ``"rho"`` [kg/m^3], ``"beta"`` [Pa], ``"alpha"`` [1/K], ``"cp"`` [J/(kg K)]."""
        p, T = sp.sympify(p), sp.sympify(T)
        k = self.bulk_modulus_slope
        # ln(rho/rho0) = int_p0^p dp'/beta(p') - alpha_P (T - T0); log1p keeps small k accurate.
        x = (p - self.p0) / self.beta_T
        compression = x if k == 0.0 else log1p(k * x) / k
        return {
            "rho": self.rho0 * sp.exp(compression - self.alpha_P * (T - self.T0)),
            "beta": self.beta_T + k * (p - self.p0),
            "alpha": sp.Float(self.alpha_P),
            "cp": sp.Float(self.cp_value),
        }

    def pressure_symbolic(self, rho, T) -> sp.Expr | None:
        """The inverse of the density law, p(rho, T) [Pa] in the caller's sympy rho [kg/m^3], T [K], where it
        is explicit: the pure oil (air_fraction = 0), whose ln(rho/rho0) = int_p0^p dp'/beta(p') - alpha_P (T - T0)
        gives

            constant beta_T:  p = p0 + beta_T·[ln(rho/rho0) + alpha_P (T - T0)]
            beta(p):          p = p0 + beta_T·[(rho/rho0)^k·exp(k alpha_P (T - T0)) - 1]/k

        (the second loses digits as k -> 0, of order beta_T·eps/k: 0.3 µPa at k = 1, 1 kPa at k = 1e-9, where the
        first applies; sympy folds expm1 of this argument back into exp - 1, so it is written so).  None with
        air, whose mixture law
        v = (1 - x)/rho_oil(p, T) + x·r_air·T/p has no closed-form inverse: a caller solves rho(p, T) = rho
        for p instead."""
        if self.air_fraction > 0.0:
            return None
        rho, T = sp.sympify(rho), sp.sympify(T)
        dilation = log1p(rho / self.rho0 - 1) + self.alpha_P * (T - self.T0)  # int_p0^p dp'/beta(p')
        k = self.bulk_modulus_slope
        return self.p0 + self.beta_T * (dilation if k == 0.0 else (sp.exp(k * dilation) - 1) / k)

    def symbolic(self, p, T) -> dict[str, sp.Expr]:
        """Expressions of the oil with its air in the caller's sympy p [Pa], T [K]:
        ``"rho"`` [kg/m^3], ``"beta"`` [Pa], ``"alpha"`` [1/K], ``"cp"`` [J/(kg K)]."""
        if self.air_fraction == 0.0:
            return self.oil_symbolic(p, T)
        return {key: expr.subs({P_SYM: p, T_SYM: T}, simultaneous=True) for key, expr in self._mixture.items()}

    @cached_property
    def _mixture(self) -> dict[str, sp.Expr]:
        """The mixture law in (P_SYM, T_SYM): v = (1 − x)/rho_oil + x·r_air·T/p and its derivatives."""
        x = self.air_mass_fraction
        oil = self.oil_symbolic(P_SYM, T_SYM)
        v = (1 - x) / oil["rho"] + x * AIR.r * T_SYM / P_SYM
        return {
            "rho": 1 / v,
            "beta": -v / sp.diff(v, P_SYM),  # rho/(d rho/d p) = -v/(d v/d p)
            "alpha": sp.diff(v, T_SYM) / v,  # -(1/rho)(d rho/d T) = (1/v)(d v/d T)
            "cp": (1 - x) * oil["cp"] + x * AIR_CP,
        }

    @cached_property
    def _numeric(self) -> dict:
        return {
            key: sp.lambdify((P_SYM, T_SYM), expr, modules="numpy") for key, expr in self.symbolic(P_SYM, T_SYM).items()
        }

    # -- numeric layer ----------------------------------------------------------------

    def _evaluate(self, key: str, p, T):
        p, T = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(T, dtype=float))
        require_positive_state(self.name, "temperature", "T", "K", T)
        bad = ~np.isfinite(p)
        if bad.any():
            raise MediumRangeError(f"{self.name}: pressure must be finite, got p = {_first_bad(p, bad)!r} Pa")
        # beta(p) must stay positive, else the integrated density law has no meaning.
        bad = self.beta_T + self.bulk_modulus_slope * (p - self.p0) <= 0.0
        if bad.any():
            raise MediumRangeError(f"{self.name}: bulk modulus not positive at p = {_first_bad(p, bad)!r} Pa")
        if self.air_fraction > 0.0 and (p <= 0.0).any():
            raise MediumRangeError(
                f"{self.name}: with air_fraction = {self.air_fraction:g} the pressure must be > 0 "
                f"(the air's volume grows without bound as p -> 0), got p = {_first_bad(p, p <= 0.0)!r} Pa"
            )
        out = np.array(np.broadcast_to(self._numeric[key](p, T), p.shape), dtype=float)
        return out[()]

    def density(self, p, T):
        """Density rho(p, T) [kg/m^3] of the oil with its air; p [Pa], T [K]."""
        return self._evaluate("rho", p, T)

    def bulk_modulus(self, p, T):
        """Isothermal (effective) bulk modulus beta_T(p, T) [Pa] (eq. 4)."""
        return self._evaluate("beta", p, T)

    def expansion(self, p, T):
        """Isobaric expansion coefficient alpha_P [1/K] (eq. 5)."""
        return self._evaluate("alpha", p, T)

    def cp(self, p, T):
        """Isobaric specific heat capacity [J/(kg K)]."""
        return self._evaluate("cp", p, T)

    def __repr__(self) -> str:
        return (
            f"HydraulicOil(rho0={self.rho0:g}, T0={self.T0:g}, p0={self.p0:g}, bulk_modulus={self.beta_T:g}, "
            f"expansion={self.alpha_P:g}, cp={self.cp_value:g}, bulk_modulus_slope={self.bulk_modulus_slope:g}, "
            f"air_fraction={self.air_fraction:g}, vapour_pressure={self.vapour_pressure:g})"
        )


def _require_in(owner: str, field: str, value: Any, upper: float) -> float:
    """``value`` as a float in [0, upper) (finite), else a ParameterError naming ``owner`` and ``field``."""
    number = float(value) if isinstance(value, (int, float, np.number)) and not isinstance(value, bool) else np.nan
    if not (np.isfinite(number) and 0.0 <= number < upper):
        bound = "finite" if upper == np.inf else f"below {upper:g}"
        raise ParameterError(f"{owner}: {field} must be >= 0 and {bound}, got {value!r}")
    return number
