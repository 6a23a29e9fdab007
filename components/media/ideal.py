"""Ideal gas, seed paper eq. 26: p V = m r T."""

from __future__ import annotations

import numpy as np
import sympy as sp

from .base import HelmholtzEOS


class IdealGas(HelmholtzEOS):
    """Ideal gas with constant c_v0: p v = r T (seed paper eq. 26).

    a(T, v) = a0(T, v) (no residual part), so u = cv0 (T - T0) and c_p - c_v = r.

    Valid for every T > 0 and v > 0 (``validity``).

    Parameters
    ----------
    fluid [-]: supplies r = R/M [J/(kg*K)] and the default cv0
    cv0 [J/(kg*K)]: constant isochoric heat capacity (default ``fluid.cv0``)
    """

    name = "ideal gas"

    def helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        return self.ideal_helmholtz(T, v)

    def residual_helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        return sp.Integer(0)

    def _gas_root(self, p: np.ndarray, T: np.ndarray) -> np.ndarray:
        return p / (self.r * T)
