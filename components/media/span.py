"""Reference equation of state for nitrogen of Span et al. (2000).

R. Span, E. W. Lemmon, R. T. Jacobsen, W. Wagner, A. Yokozeki, "A Reference
Equation of State for the Thermodynamic Properties of Nitrogen for
Temperatures from 63.151 to 1000 K and Pressures to 2200 MPa",
J. Phys. Chem. Ref. Data 29 (2000) 1361.

The reduced Helmholtz energy alpha = a / (R T) is written in delta = rho/rho_r
and tau = T_r/T. The 36 coefficients of the residual part (32 power terms and
4 Gaussian bells) and the 7 of the ideal-gas part are read from
``data/nitrogen_span2000.json``, extracted from CoolProp by
``scripts/make_span_data.py``; :mod:`.reduced` turns them into the sympy
expression and the numeric derivatives of alpha.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp

from bondsim.errors import ParameterError

from .base import P_REF, T_REF, HelmholtzEOS, ValidityRange
from .fluid import NITROGEN, Fluid
from .reduced import IdealTerms, ResidualTerms, properties

DATA_FILE = Path(__file__).with_name("data") / "nitrogen_span2000.json"


@lru_cache(maxsize=1)
def load_span_data() -> dict:
    """Coefficients of the Span (2000) nitrogen EOS, as shipped in the package."""
    return json.loads(DATA_FILE.read_text())


class SpanNitrogen(HelmholtzEOS):
    """Span et al. (2000) reference EOS for nitrogen, a(T, v) = r T (alpha_0 + alpha_r)(delta, tau).

    alpha_r = sum_{i=1}^{6} n_i delta^d_i tau^t_i + sum_{i=7}^{32} n_i delta^d_i tau^t_i exp(-delta^l_i)
            + sum_{i=33}^{36} n_i delta^d_i tau^t_i exp(-eta_i (delta - 1)^2 - beta_i (tau - gamma_i)^2)

    alpha_0 = ln delta + a1 + a2 tau + 2.5 ln tau + sum_{k=1}^{3} n_k tau^(-k) + n_4 ln(1 - exp(-Theta/T))

    (Span et al. 2000, eq. 5 and table 17), with delta = 1/(v rho_r), tau = T_r/T,
    T_r = 126.192 K, rho_r = 11.1839 mol/L and the vibrational temperature
    Theta = 3364.011 K. The EOS uses its own constants R_m = 8.31451 J/(mol K)
    and M = 0.02801348 kg/mol (from the data file), so ``r`` differs from
    ``NITROGEN.r`` by 6e-6 relative; this keeps it identical to the published
    and CoolProp implementation. Numeric properties come from the closed-form
    derivatives of alpha (:mod:`.reduced`); the symbolic ones, which models
    use, from sympy.

    Valid for 63.151 K <= T <= 2000 K and p <= 2200 MPa (:attr:`validity`;
    the paper states 1000 K and allows extrapolation to 2000 K, as CoolProp does).

    Parameters
    ----------
    fluid [-]: must be nitrogen (``NITROGEN``); supplies the default cv0
    cv0 [J/(kg*K)]: constant ideal-gas c_v of ``ideal="constant"`` (default 5/2 R/M)
    ideal [-]: ``"span"`` (default): the paper's ideal-gas part, with its
        vibrational Planck-Einstein term, so u, s, c_v, c_p and w are the
        reference EOS's (c_v0 lies above 5/2 r by 0.1 % at 300 K, 2.3 % at
        500 K and 8 % at 700 K); ``"constant"``: the constant-c_v ideal part the other gas
        EOS of bondsim use (as the seed does), with u = 0, s = 0 at 298.15 K,
        101325 Pa — a labelled simplification, make_eos name ``"span-cv0"``
    """

    name = "Span (2000) nitrogen"
    IDEAL_PARTS = ("span", "constant")

    def __init__(self, fluid: Fluid = NITROGEN, cv0: float | None = None, ideal: str = "span"):
        if not isinstance(fluid, Fluid) or fluid.name.lower() != "nitrogen":
            raise ParameterError(f"SpanNitrogen: the Span (2000) EOS is for nitrogen only, got fluid {fluid!r}")
        if ideal not in self.IDEAL_PARTS:
            raise ParameterError(f"SpanNitrogen: ideal must be one of {self.IDEAL_PARTS}, got {ideal!r}")
        if ideal == "span" and cv0 is not None:
            raise ParameterError("SpanNitrogen: cv0 applies to ideal='constant' only, not to ideal='span'")
        super().__init__(fluid, cv0)
        data = load_span_data()
        self.ideal = ideal
        if ideal == "constant":
            self.name = "Span (2000) nitrogen, constant c_v0"
        self.molar_mass = float(data["molar_mass"])  # kg/mol
        self._r = float(data["gas_constant"]) / self.molar_mass
        self.T_r = float(data["reducing"]["T"])  # K
        self.rho_r = float(data["reducing"]["rhomolar"]) * self.molar_mass  # kg/m^3
        self.T_min, self.T_max = float(data["T_triple"]), float(data["T_max"])
        self.p_max = float(data["p_max"])
        self.residual_terms = ResidualTerms.from_coolprop(data["alphar"])
        if ideal == "span":
            self.ideal_terms = IdealTerms.from_coolprop(data["alpha0"])
        else:
            v_ref = self._r * T_REF / P_REF
            self.ideal_terms = IdealTerms.constant_cv(self.cv0 / self._r, self.T_r, self.rho_r, T_REF, v_ref)

    @property
    def r(self) -> float:
        return self._r

    @property
    def validity(self) -> ValidityRange:
        """63.151 K (triple point) <= T <= 2000 K, p <= 2200 MPa."""
        return ValidityRange(T_min=self.T_min, T_max=self.T_max, p_max=self.p_max)

    def reduced(self, T, v):
        """(delta, tau) = (1/(v rho_r), T_r/T), sympy or numpy."""
        return 1 / (self.rho_r * v), self.T_r / T

    def residual_helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        """a_r = r T alpha_r(delta, tau) [J/kg]."""
        delta, tau = self.reduced(T, v)
        return self.r * T * self.residual_terms.expression(delta, tau)

    def helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        delta, tau = self.reduced(T, v)
        return self.r * T * self.ideal_terms.expression(delta, tau) + self.residual_helmholtz(T, v)

    def numeric_properties(self):
        return self.properties_at

    def properties_at(self, T, v) -> dict[str, np.ndarray]:
        """Every property at (T [K], v [m^3/kg]) from the closed-form derivatives of alpha,
        numpy-vectorised, with no range check (keys and units: :data:`.base.PROPERTY_UNITS`)."""
        T, v = np.asarray(T, dtype=float), np.asarray(v, dtype=float)
        delta, tau = self.reduced(T, v)
        a0 = self.ideal_terms.derivatives(delta, tau)
        ar = self.residual_terms.derivatives(delta, tau)
        return properties(self._r, T, v, a0, ar, delta, tau)

    def _rho_max(self, T: np.ndarray) -> np.ndarray:
        # The valid range ends near 4.2 rho_r (melting line at 2200 MPa); leave head-room for the search.
        return np.full_like(T, 7.0 * self.rho_r)

    def __repr__(self) -> str:
        if self.ideal == "span":
            return "SpanNitrogen(ideal='span')"
        return f"SpanNitrogen(cv0={self.cv0:.6g}, ideal='constant')"
