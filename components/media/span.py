"""Reference equation of state for nitrogen of Span et al. (2000).

R. Span, E. W. Lemmon, R. T. Jacobsen, W. Wagner, A. Yokozeki, "A Reference
Equation of State for the Thermodynamic Properties of Nitrogen for
Temperatures from 63.151 to 1000 K and Pressures to 2200 MPa",
J. Phys. Chem. Ref. Data 29 (2000) 1361.

The reduced Helmholtz energy alpha = a / (R T) is written in delta = rho/rho_r
and tau = T_r/T. The 36 coefficients of the residual part (32 power terms and
4 Gaussian bells) and the ideal-gas part are read from
``data/nitrogen_span2000.json``, extracted from CoolProp by
``scripts/make_span_data.py``.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp

from bondsim.errors import MediumRangeError, ParameterError

from .base import HelmholtzEOS, _first_bad
from .fluid import NITROGEN, Fluid

DATA_FILE = Path(__file__).with_name("data") / "nitrogen_span2000.json"


@lru_cache(maxsize=1)
def load_span_data() -> dict:
    """Coefficients of the Span (2000) nitrogen EOS, as shipped in the package."""
    return json.loads(DATA_FILE.read_text())


def residual_alpha(terms: list[dict], delta: sp.Expr, tau: sp.Expr) -> sp.Expr:
    """alpha_r(delta, tau) from CoolProp-style term lists.

    ResidualHelmholtzPower:    n delta^d tau^t exp(-delta^l)   (exp factor only for l > 0)
    ResidualHelmholtzGaussian: n delta^d tau^t exp(-eta (delta - epsilon)^2 - beta (tau - gamma)^2)
    """
    total = sp.Integer(0)
    for term in terms:
        kind = term["type"]
        if kind == "ResidualHelmholtzPower":
            for n, d, t, l in zip(term["n"], term["d"], term["t"], term["l"], strict=False):
                part = n * delta**d * tau**t
                total += part * sp.exp(-(delta**l)) if l > 0 else part
        elif kind == "ResidualHelmholtzGaussian":
            for n, d, t, eta, eps, beta, gamma in zip(
                term["n"], term["d"], term["t"], term["eta"], term["epsilon"], term["beta"], term["gamma"], strict=False
            ):
                total += n * delta**d * tau**t * sp.exp(-eta * (delta - eps) ** 2 - beta * (tau - gamma) ** 2)
        else:
            raise ParameterError(f"SpanNitrogen: unsupported residual term type {kind!r}")
    return total


def ideal_alpha(terms: list[dict], delta: sp.Expr, tau: sp.Expr) -> sp.Expr:
    """alpha_0(delta, tau) from CoolProp-style term lists.

    IdealGasHelmholtzLead:                    ln(delta) + a1 + a2 tau
    IdealGasHelmholtzLogTau:                  a ln(tau)
    IdealGasHelmholtzPower:                   sum n tau^t
    IdealGasHelmholtzPlanckEinsteinFunctionT: sum n ln(1 - exp(-v tau / Tcrit))
                                              (v [K]: vibrational temperature; v tau / Tcrit = v / T
                                              when Tcrit is the reducing temperature)
    """
    total = sp.Integer(0)
    for term in terms:
        kind = term["type"]
        if kind == "IdealGasHelmholtzLead":
            total += sp.log(delta) + term["a1"] + term["a2"] * tau
        elif kind == "IdealGasHelmholtzLogTau":
            total += term["a"] * sp.log(tau)
        elif kind == "IdealGasHelmholtzPower":
            total += sum(n * tau**t for n, t in zip(term["n"], term["t"], strict=False))
        elif kind == "IdealGasHelmholtzPlanckEinsteinFunctionT":
            total += sum(
                n * sp.log(1 - sp.exp(-theta / term["Tcrit"] * tau))
                for n, theta in zip(term["n"], term["v"], strict=False)
            )
        else:
            raise ParameterError(f"SpanNitrogen: unsupported ideal-gas term type {kind!r}")
    return total


class SpanNitrogen(HelmholtzEOS):
    """Span et al. (2000) reference EOS for nitrogen, a(T, v) = R_m T alpha(delta, tau) / M.

    alpha_r = sum_{i=1}^{6} n_i delta^d_i tau^t_i + sum_{i=7}^{32} n_i delta^d_i tau^t_i exp(-delta^l_i)
            + sum_{i=33}^{36} n_i delta^d_i tau^t_i exp(-eta_i (delta - 1)^2 - beta_i (tau - gamma_i)^2)

    (residual part of Span et al. 2000), with delta = 1/(v rho_r), tau = T_r / T,
    T_r = 126.192 K, rho_r = 11.1839 mol/L. The EOS uses its own constants
    R_m = 8.31451 J/(mol K) and M = 0.02801348 kg/mol (from the data file), so
    ``r`` differs from ``NITROGEN.r`` by 6e-6 relative; this keeps it identical
    to the published/CoolProp implementation.

    Parameters
    ----------
    fluid : Fluid
        Must be nitrogen (``NITROGEN``); supplies the default cv0 [J/(kg K)].
    cv0 : float, optional
        Constant ideal-gas c_v [J/(kg K)] for ``ideal="constant"``.
    ideal : {"constant", "span"}
        ``"constant"`` (default): the constant-c_v ideal part shared by all gas
        EOS in bondsim (c_v0 = 5/2 R/M unless overridden). ``"span"``: the
        paper's ideal-gas part (with its vibrational Planck-Einstein term),
        so u, s, c_v, c_p and w match the reference EOS.

    Valid for 63.151 K <= T <= 1000 K and p <= 2200 MPa (the data file allows
    extrapolation to T <= 2000 K as CoolProp does).
    """

    name = "Span (2000) nitrogen"
    IDEAL_PARTS = ("constant", "span")

    def __init__(self, fluid: Fluid = NITROGEN, cv0: float | None = None, ideal: str = "constant"):
        if not isinstance(fluid, Fluid) or fluid.name.lower() != "nitrogen":
            raise ParameterError(f"SpanNitrogen: the Span (2000) EOS is for nitrogen only, got fluid {fluid!r}")
        if ideal not in self.IDEAL_PARTS:
            raise ParameterError(f"SpanNitrogen: ideal must be one of {self.IDEAL_PARTS}, got {ideal!r}")
        if ideal == "span" and cv0 is not None:
            raise ParameterError("SpanNitrogen: cv0 applies to ideal='constant' only, not to ideal='span'")
        super().__init__(fluid, cv0)
        data = load_span_data()
        self.ideal = ideal
        self.molar_mass = float(data["molar_mass"])  # kg/mol
        self._r = float(data["gas_constant"]) / self.molar_mass
        self.T_r = float(data["reducing"]["T"])  # K
        self.rho_r = float(data["reducing"]["rhomolar"]) * self.molar_mass  # kg/m^3
        self.T_min, self.T_max = float(data["T_triple"]), float(data["T_max"])
        self.p_max = float(data["p_max"])

    @property
    def r(self) -> float:
        return self._r

    def reduced(self, T: sp.Expr, v: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """(delta, tau) = (1/(v rho_r), T_r/T)."""
        return 1 / (self.rho_r * v), self.T_r / T

    def residual_helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        """a_r = r T alpha_r(delta, tau) [J/kg]."""
        delta, tau = self.reduced(T, v)
        return self.r * T * residual_alpha(load_span_data()["alphar"], delta, tau)

    def helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        if self.ideal == "span":
            delta, tau = self.reduced(T, v)
            a0 = self.r * T * ideal_alpha(load_span_data()["alpha0"], delta, tau)
        else:
            a0 = self.ideal_helmholtz(T, v)
        return a0 + self.residual_helmholtz(T, v)

    def _check_temperature(self, T: np.ndarray) -> None:
        super()._check_temperature(T)
        bad = (self.T_min > T) | (self.T_max < T)
        if bad.any():
            raise MediumRangeError(
                f"{self.name}: T = {_first_bad(T, bad)!r} K outside the range "
                f"[{self.T_min}, {self.T_max}] K of the equation of state"
            )

    def _check_pressure_state(self, p: np.ndarray, T: np.ndarray) -> None:
        super()._check_pressure_state(p, T)
        bad = p > self.p_max
        if bad.any():
            raise MediumRangeError(
                f"{self.name}: p = {_first_bad(p, bad)!r} Pa above the range limit {self.p_max!r} Pa"
            )

    def _rho_max(self, T: np.ndarray) -> np.ndarray:
        # The valid range ends near 4.2 rho_r (melting line at 2200 MPa); leave head-room for the search.
        return np.full_like(T, 7.0 * self.rho_r)

    def __repr__(self) -> str:
        if self.ideal == "span":
            return "SpanNitrogen(ideal='span')"
        return f"SpanNitrogen(cv0={self.cv0:.6g}, ideal='constant')"
