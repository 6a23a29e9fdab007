"""Cubic equations of state: van der Waals, Redlich-Kwong-Soave, Peng-Robinson.

All three share one form (the generalised cubic)

    p = r T / (v - b) - a alpha(T) / D(v),   D(v) = (v + d1 b)(v + d2 b),

with a = Omega_a r^2 Tc^2 / pc and b = Omega_b r Tc / pc. Its residual
Helmholtz energy follows by integrating p - r T / v from v to infinity:

    a_r = -r T ln(1 - b/v) - a alpha(T) I(v),   I(v) = int_v^inf dv'/D(v')
        = ln((v + d1 b)/(v + d2 b)) / ((d1 - d2) b)   (d1 != d2),
        = 1 / (v + d1 b)                               (d1 == d2).

A subclass only names its constants (Omega_a, Omega_b, d1, d2) and alpha(T).
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np
import sympy as sp

from .base import T_SYM, HelmholtzEOS
from .fluid import NITROGEN, Fluid


class CubicEOS(HelmholtzEOS):
    """Generalised two-parameter cubic EOS (see module docstring).

    Parameters
    ----------
    fluid [-]: fluid constants: Tc [K], pc [Pa], omega [-], r [J/(kg*K)] and the default cv0
    cv0 [J/(kg*K)]: constant ideal-gas isochoric heat capacity (default ``fluid.cv0``)

    Variables
    ---------
    a [Pa*m^6/kg^2]: attraction parameter (derived)
    b [m^3/kg]: co-volume (derived); states need v > b, the declared ``validity``
    """

    omega_a: float
    omega_b: float
    d1: float = 0.0
    d2: float = 0.0

    def __init__(self, fluid: Fluid = NITROGEN, cv0: float | None = None):
        super().__init__(fluid, cv0)
        r, Tc, pc = self.r, fluid.Tc, fluid.pc
        self.a = self.omega_a * r**2 * Tc**2 / pc
        self.b = self.omega_b * r * Tc / pc

    @property
    def v_min(self) -> float:
        return self.b

    def alpha(self, T: sp.Expr) -> sp.Expr:
        """Dimensionless temperature function of the attraction term."""
        return sp.Integer(1)

    def attraction_denominator(self, v: sp.Expr) -> sp.Expr:
        """D(v) = (v + d1 b)(v + d2 b) [m^6/kg^2]."""
        return (v + self.d1 * self.b) * (v + self.d2 * self.b)

    def attraction_integral(self, v: sp.Expr) -> sp.Expr:
        """I(v) = int_v^inf dv'/D(v') [kg/m^3], so that -d(-a alpha I)/dv = -a alpha / D."""
        b, d1, d2 = self.b, self.d1, self.d2
        if d1 == d2:
            return 1 / (v + d1 * b)
        return sp.log((v + d1 * b) / (v + d2 * b)) / ((d1 - d2) * b)

    def residual_helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        """a_r = -r T ln(1 - b/v) - a alpha(T) I(v) [J/kg]."""
        return -self.r * T * sp.log(1 - self.b / v) - self.a * self.alpha(T) * self.attraction_integral(v)

    def helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        return self.ideal_helmholtz(T, v) + self.residual_helmholtz(T, v)

    # -- density: largest real root Z > B of the cubic in Z ------------------------------

    def _rho_max(self, T: np.ndarray) -> np.ndarray:
        return np.full_like(T, 1.0 / self.b)

    @cached_property
    def _a_alpha(self):
        return sp.lambdify(T_SYM, self.a * self.alpha(T_SYM), modules="numpy")

    def _gas_root(self, p: np.ndarray, T: np.ndarray) -> np.ndarray:
        rT = self.r * T
        A = np.broadcast_to(self._a_alpha(T), T.shape) * p / rT**2
        B = self.b * p / rT
        s, q = self.d1 + self.d2, self.d1 * self.d2
        # Z^3 + c2 Z^2 + c1 Z + c0 = 0, from p v = Z r T substituted into p(T, v).
        c2 = (s - 1.0) * B - 1.0
        c1 = A + q * B**2 - s * B * (B + 1.0)
        c0 = -(A * B + q * B**2 * (B + 1.0))
        companion = np.zeros(p.shape + (3, 3))
        companion[..., 0, :] = np.stack([-c2, -c1, -c0], axis=-1)
        companion[..., 1, 0] = companion[..., 2, 1] = 1.0
        roots = np.linalg.eigvals(companion)
        # A near-double root may come back as a pair with a round-off imaginary part.
        real = np.abs(roots.imag) <= 1e-8 * np.abs(roots)
        candidates = np.where(real & (roots.real > B[..., None]), roots.real, -np.inf)
        Z = candidates.max(axis=-1)
        rho = p / (Z * rT)
        # Two Newton steps on p(rho) recover the digits lost in the eigenvalue solve.
        P, DPDV = self._numeric["p"], self._numeric["dpdv_T"]
        for _ in range(2):
            v = 1.0 / rho
            step = (P(T, v) - p) / (-DPDV(T, v) * v * v)
            rho = np.where(np.isfinite(step) & (np.abs(step) < 1e-3 * rho), rho - step, rho)
        return rho

    def __repr__(self) -> str:
        return f"{type(self).__name__}(fluid={self.fluid.name!r}, cv0={self.cv0:.6g}, a={self.a:.6g}, b={self.b:.6g})"


class VanDerWaals(CubicEOS):
    """Van der Waals EOS, seed paper eq. 27-29.

    (p + a/v^2)(v - b) = r T,  a = 27 r^2 Tc^2 / (64 pc),  b = r Tc / (8 pc);
    a_r = -r T ln(1 - b/v) - a/v.

    Parameters
    ----------
    fluid [-]: fluid constants: Tc [K], pc [Pa], r [J/(kg*K)] and the default cv0
    cv0 [J/(kg*K)]: constant ideal-gas isochoric heat capacity (default ``fluid.cv0``)
    """

    name = "van der Waals"
    omega_a = 27.0 / 64.0
    omega_b = 1.0 / 8.0


class _SoaveCubic(CubicEOS):
    """Cubic with Soave's alpha(T) = (1 + m (1 - sqrt(T/Tc)))^2 (seed paper eq. 33).

    Note alpha is non-monotonic above T = Tc (1 + 1/m)^2 (about 1400 K for N2 with PR).
    """

    @staticmethod
    def soave_m(omega: float) -> float:
        raise NotImplementedError

    @property
    def m(self) -> float:
        """Soave slope m(omega) [-]."""
        return self.soave_m(self.fluid.omega)

    def alpha(self, T: sp.Expr) -> sp.Expr:
        return (1 + self.m * (1 - sp.sqrt(T / self.fluid.Tc))) ** 2


class RedlichKwongSoave(_SoaveCubic):
    """Redlich-Kwong-Soave EOS, seed paper eq. 30-35.

    (p + a alpha(T) / (v (v + b)))(v - b) = r T,
    a = 0.42748024 r^2 Tc^2 / pc,  b = 0.08664035 r Tc / pc,
    alpha = (1 + m (1 - sqrt(T/Tc)))^2,  m = 0.48 + 1.574 omega - 0.176 omega^2;
    a_r = -r T ln(1 - b/v) - (a alpha / b) ln(1 + b/v).

    Parameters
    ----------
    fluid [-]: fluid constants: Tc [K], pc [Pa], omega [-], r [J/(kg*K)] and the default cv0
    cv0 [J/(kg*K)]: constant ideal-gas isochoric heat capacity (default ``fluid.cv0``)
    """

    name = "Redlich-Kwong-Soave"
    omega_a = 0.42748024
    omega_b = 0.08664035
    d1, d2 = 1.0, 0.0

    @staticmethod
    def soave_m(omega: float) -> float:
        return 0.48 + 1.574 * omega - 0.176 * omega**2


class PengRobinson(_SoaveCubic):
    """Peng-Robinson EOS, seed paper eq. 36-37.

    (p + a alpha(T) / (v^2 + 2 b v - b^2))(v - b) = r T,
    a = 0.45723553 r^2 Tc^2 / pc,  b = 0.07779607 r Tc / pc,
    alpha as RKS with m = 0.37464 + 1.54226 omega - 0.26992 omega^2;
    a_r = -r T ln(1 - b/v) - a alpha / (2 sqrt2 b) ln((v + (1+sqrt2) b) / (v + (1-sqrt2) b)).

    Parameters
    ----------
    fluid [-]: fluid constants: Tc [K], pc [Pa], omega [-], r [J/(kg*K)] and the default cv0
    cv0 [J/(kg*K)]: constant ideal-gas isochoric heat capacity (default ``fluid.cv0``)
    """

    name = "Peng-Robinson"
    omega_a = 0.45723553
    omega_b = 0.07779607
    d1, d2 = 1.0 + math.sqrt(2.0), 1.0 - math.sqrt(2.0)

    @staticmethod
    def soave_m(omega: float) -> float:
        return 0.37464 + 1.54226 * omega - 0.26992 * omega**2
