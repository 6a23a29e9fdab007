"""Compressible hydraulic oil, seed paper eq. 2-5."""

from __future__ import annotations

from functools import cached_property

import numpy as np
import sympy as sp
from sympy.codegen.cfunctions import log1p

from bondsim.errors import MediumRangeError, ParameterError

from .base import _first_bad, require_positive_state
from .fluid import _require_positive

P_SYM, T_SYM = sp.symbols("p T", real=True)


class HydraulicOil:
    """Hydraulic oil with bulk modulus beta_T and thermal expansion alpha_P.

    The seed paper defines (eq. 4, 5)

        beta_T = rho / (d rho/d p)_T,   alpha_P = -(1/rho) (d rho/d T)_p,

    so d ln rho = dp / beta_T(p) - alpha_P dT (eq. 2). Integrated from (p0, T0):

        constant beta_T:            rho = rho0 exp((p - p0)/beta_T - alpha_P (T - T0))
        beta(p) = beta_T + k (p - p0): rho = rho0 (1 + k (p - p0)/beta_T)^(1/k) exp(-alpha_P (T - T0))

    (the second tends to the first as k -> 0).

    Parameters
    ----------
    rho0 [kg/m^3]: density at (p0, T0)
    T0 [K]: reference temperature
    p0 [Pa]: reference pressure
    bulk_modulus [Pa]: isothermal bulk modulus beta_T at p0
    expansion [1/K]: isobaric volumetric expansion coefficient alpha_P
    cp [J/(kg*K)]: isobaric specific heat capacity
    bulk_modulus_slope [-]: d beta / d p; 0 (default) for a constant bulk modulus, typically 5..12 for oils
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
    ):
        owner = type(self).__name__
        self.rho0 = _require_positive(owner, "rho0", rho0)
        self.T0 = _require_positive(owner, "T0", T0)
        self.p0 = _require_positive(owner, "p0", p0)
        self.beta_T = _require_positive(owner, "bulk_modulus", bulk_modulus)
        self.alpha_P = _require_positive(owner, "expansion", expansion)
        self.cp_value = _require_positive(owner, "cp", cp)
        slope = float(bulk_modulus_slope) if np.isscalar(bulk_modulus_slope) else np.nan
        if not (np.isfinite(slope) and slope >= 0.0):
            raise ParameterError(f"{owner}: bulk_modulus_slope must be finite and >= 0, got {bulk_modulus_slope!r}")
        self.bulk_modulus_slope = slope

    # -- symbolic layer (single source of truth) --------------------------------------

    def symbolic(self, p, T) -> dict[str, sp.Expr]:
        """Expressions in the caller's sympy p [Pa], T [K]:
        ``"rho"`` [kg/m^3], ``"beta"`` [Pa], ``"alpha"`` [1/K], ``"cp"`` [J/(kg K)]."""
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
        out = np.array(np.broadcast_to(self._numeric[key](p, T), p.shape), dtype=float)
        return out[()]

    def density(self, p, T):
        """Density rho(p, T) [kg/m^3]; p [Pa], T [K]."""
        return self._evaluate("rho", p, T)

    def bulk_modulus(self, p, T):
        """Isothermal bulk modulus beta_T(p) [Pa] (eq. 4)."""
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
            f"expansion={self.alpha_P:g}, cp={self.cp_value:g}, bulk_modulus_slope={self.bulk_modulus_slope:g})"
        )
