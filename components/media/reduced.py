"""Helmholtz equations of state in reduced form, alpha(delta, tau) = a / (r T).

Multiparameter reference equations (Span et al. 2000 for nitrogen, and the
other fluids CoolProp ships) are sums of a few kinds of terms in the reduced
density delta = rho / rho_r and inverse reduced temperature tau = T_r / T,
listed in CoolProp's fluid JSON as ``"alpha0"`` (ideal-gas part) and
``"alphar"`` (residual part).  Each term list here gives, from the same
coefficients,

* the sympy expression alpha(delta, tau), from which :class:`HelmholtzEOS`
  derives the symbolic property expressions (model equations, printed C), and
* the numeric partial derivatives of alpha up to second order, numpy-vectorised,
  from which :func:`properties` computes every property in one pass, with no
  symbolic work (CoolProp evaluates its EOS the same way).

Residual terms are all separable, n Delta(delta) Theta(tau), with

    ln Delta = d ln delta - c delta^l - eta (delta - epsilon)^2,
    ln Theta = t ln tau - beta (tau - gamma)^2,

(power terms: c = 0 for l = 0 and c = 1 otherwise, eta = beta = 0; Gaussian
bells: c = 0), so with g = ln Delta

    Delta' = Delta g',  Delta'' = Delta (g'' + g'^2),
    g' = d/delta - c l delta^(l-1) - 2 eta (delta - epsilon),
    g'' = -d/delta^2 - c l (l-1) delta^(l-2) - 2 eta,

and alike for Theta.  The property relations (Span et al. 2000, table 3) are

    p = rho r T (1 + delta ar_d),          u = r T tau (a0_t + ar_t),
    s = r (tau (a0_t + ar_t) - a0 - ar),  c_v = -r tau^2 (a0_tt + ar_tt),
    (dp/dT)_v = rho r (1 + delta ar_d - delta tau ar_dt),
    (dp/drho)_T = r T (1 + 2 delta ar_d + delta^2 ar_dd),
    c_p = c_v + T (dp/dT)_v^2 / (rho^2 (dp/drho)_T),  w = sqrt(c_p/c_v (dp/drho)_T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from bondsim.errors import ParameterError

#: Derivatives of alpha the numeric kernel gives: "" (alpha itself), "d" (d/d delta), "t" (d/d tau), ...
ORDERS = ("", "d", "t", "dd", "dt", "tt")


def _columns(n: int, ndim: int) -> tuple[int, ...]:
    """Shape that broadcasts n term coefficients against states of ``ndim`` dimensions."""
    return (n,) + (1,) * ndim


@dataclass(frozen=True)
class ResidualTerms:
    """Residual part alpha_r(delta, tau) = sum_i n_i Delta_i(delta) Theta_i(tau) (see module docstring).

    Parameters
    ----------
    n [-]: coefficients
    d [-]: delta exponents
    t [-]: tau exponents
    l_exp [-]: exponents l of delta in exp(-c delta^l)
    c [-]: 1 for power terms with l > 0, else 0
    eta [-], epsilon [-]: Gaussian bell in delta
    beta [-], gamma [-]: Gaussian bell in tau
    """

    n: np.ndarray
    d: np.ndarray
    t: np.ndarray
    l_exp: np.ndarray
    c: np.ndarray
    eta: np.ndarray
    epsilon: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray

    @classmethod
    def from_coolprop(cls, terms: list[dict]) -> ResidualTerms:
        """From CoolProp's ``alphar`` list (ResidualHelmholtzPower and ResidualHelmholtzGaussian)."""
        rows = []
        for term in terms:
            kind = term["type"]
            if kind == "ResidualHelmholtzPower":
                for n, d, t, l_exp in zip(term["n"], term["d"], term["t"], term["l"], strict=True):
                    rows.append((n, d, t, l_exp, 1.0 if l_exp > 0 else 0.0, 0.0, 0.0, 0.0, 0.0))
            elif kind == "ResidualHelmholtzGaussian":
                keys = ("n", "d", "t", "eta", "epsilon", "beta", "gamma")
                for n, d, t, eta, eps, beta, gamma in zip(*(term[k] for k in keys), strict=True):
                    rows.append((n, d, t, 0.0, 0.0, eta, eps, beta, gamma))
            else:
                raise ParameterError(f"reduced Helmholtz EOS: unsupported residual term type {kind!r}")
        columns = np.array(rows, dtype=float).T
        return cls(*columns)

    def expression(self, delta: sp.Expr, tau: sp.Expr) -> sp.Expr:
        """alpha_r as a sympy expression (power terms without a zero-weight exponential)."""
        total = sp.Integer(0)
        for n, d, t, l_exp, c, eta, eps, beta, gamma in zip(*self._rows(), strict=True):
            part = n * delta ** _number(d) * tau ** _number(t)
            exponent = -c * delta ** _number(l_exp) if c else sp.Integer(0)
            if eta or beta:
                exponent += -eta * (delta - eps) ** 2 - beta * (tau - gamma) ** 2
            total += part * sp.exp(exponent) if exponent != 0 else part
        return total

    def _rows(self) -> tuple[np.ndarray, ...]:
        return self.n, self.d, self.t, self.l_exp, self.c, self.eta, self.epsilon, self.beta, self.gamma

    def derivatives(self, delta: np.ndarray, tau: np.ndarray) -> dict[str, np.ndarray]:
        """alpha_r and its partial derivatives up to second order (keys: :data:`ORDERS`)."""
        shape = _columns(self.n.size, np.ndim(delta))
        d, t, l_exp, c, eta, eps, beta, gamma = (x.reshape(shape) for x in self._rows()[1:])
        n = self.n.reshape(shape)
        dl = c * delta**l_exp  # c delta^l (zero where c = 0)
        g1 = d / delta - l_exp * dl / delta - 2.0 * eta * (delta - eps)
        g2 = -d / delta**2 - l_exp * (l_exp - 1.0) * dl / delta**2 - 2.0 * eta
        h1 = t / tau - 2.0 * beta * (tau - gamma)
        h2 = -t / tau**2 - 2.0 * beta
        term = n * delta**d * tau**t * np.exp(-dl - eta * (delta - eps) ** 2 - beta * (tau - gamma) ** 2)
        return {
            "": term.sum(axis=0),
            "d": (term * g1).sum(axis=0),
            "t": (term * h1).sum(axis=0),
            "dd": (term * (g2 + g1 * g1)).sum(axis=0),
            "dt": (term * g1 * h1).sum(axis=0),
            "tt": (term * (h2 + h1 * h1)).sum(axis=0),
        }


@dataclass(frozen=True)
class IdealTerms:
    """Ideal-gas part alpha_0(delta, tau) = ln delta + a1 + a2 tau + a ln tau
    + sum_i n_i tau^t_i + sum_k m_k ln(1 - exp(-theta_k tau)).

    Parameters
    ----------
    a1 [-], a2 [-]: constants of the lead term (fix the reference state of u and s)
    a [-]: coefficient of ln tau (c_v0/r - 1 of the translational + rotational part)
    n [-], t [-]: power terms in tau
    m [-], theta [-]: Planck-Einstein (vibrational) terms, theta = Theta_vib / T_crit
    """

    a1: float
    a2: float
    a: float
    n: np.ndarray
    t: np.ndarray
    m: np.ndarray
    theta: np.ndarray

    @classmethod
    def from_coolprop(cls, terms: list[dict]) -> IdealTerms:
        """From CoolProp's ``alpha0`` list."""
        a1 = a2 = a = 0.0
        n, t, m, theta = [], [], [], []
        for term in terms:
            kind = term["type"]
            if kind == "IdealGasHelmholtzLead":
                a1, a2 = a1 + term["a1"], a2 + term["a2"]
            elif kind == "IdealGasHelmholtzLogTau":
                a += term["a"]
            elif kind == "IdealGasHelmholtzPower":
                n += term["n"]
                t += term["t"]
            elif kind == "IdealGasHelmholtzPlanckEinsteinFunctionT":
                # CoolProp: n ln(1 - exp(-v tau / Tcrit)), v [K]; exp(-v / T) when Tcrit is T_r
                m += term["n"]
                theta += [v / float(term["Tcrit"]) for v in term["v"]]
            else:
                raise ParameterError(f"reduced Helmholtz EOS: unsupported ideal-gas term type {kind!r}")
        as_array = np.asarray
        return cls(a1, a2, a, as_array(n, float), as_array(t, float), as_array(m, float), as_array(theta, float))

    @classmethod
    def constant_cv(cls, cv0_over_r: float, T_r: float, rho_r: float, T_ref: float, v_ref: float) -> IdealTerms:
        """Constant c_v0 = cv0_over_r * r with u = 0, s = 0 at (T_ref [K], v_ref [m^3/kg]):

        a0/(r T) = c (1 - T_ref/T) - c ln(T/T_ref) - ln(v/v_ref)
                 = ln delta + [c - c ln(T_r/T_ref) + ln(rho_r v_ref)] - c (T_ref/T_r) tau + c ln tau.
        """
        c = cv0_over_r
        a1 = c - c * np.log(T_r / T_ref) + np.log(rho_r * v_ref)
        empty = np.zeros(0)
        return cls(float(a1), -c * T_ref / T_r, c, empty, empty, empty, empty)

    def expression(self, delta: sp.Expr, tau: sp.Expr) -> sp.Expr:
        """alpha_0 as a sympy expression."""
        total = sp.log(delta) + self.a1 + self.a2 * tau + self.a * sp.log(tau)
        total += sum((n * tau ** _number(t) for n, t in zip(self.n, self.t, strict=True)), sp.Integer(0))
        total += sum(
            (m * sp.log(1 - sp.exp(-theta * tau)) for m, theta in zip(self.m, self.theta, strict=True)),
            sp.Integer(0),
        )
        return total

    def derivatives(self, delta: np.ndarray, tau: np.ndarray) -> dict[str, np.ndarray]:
        """alpha_0 and its partial derivatives up to second order (keys: :data:`ORDERS`)."""
        shape = _columns(self.n.size, np.ndim(tau))
        n, t = self.n.reshape(shape), self.t.reshape(shape)
        power = n * tau**t
        shape = _columns(self.m.size, np.ndim(tau))
        m, theta = self.m.reshape(shape), self.theta.reshape(shape)
        x = theta * tau
        vib = np.expm1(x)  # e^x - 1
        return {
            "": np.log(delta)
            + self.a1
            + self.a2 * tau
            + self.a * np.log(tau)
            + power.sum(axis=0)
            + (m * np.log(-np.expm1(-x))).sum(axis=0),
            "d": 1.0 / delta,
            "t": self.a2 + self.a / tau + (power * t / tau).sum(axis=0) + (m * theta / vib).sum(axis=0),
            "dd": -1.0 / delta**2,
            "dt": np.zeros_like(delta * tau),
            "tt": -self.a / tau**2
            + (power * t * (t - 1.0) / tau**2).sum(axis=0)
            - (m * theta**2 * (vib + 1.0) / vib**2).sum(axis=0),
        }


def _number(x: float) -> sp.Number:
    """An exponent as an exact integer where it is one (sympy prints delta**3, not delta**3.0)."""
    return sp.Integer(int(x)) if float(x).is_integer() else sp.Float(x)


def properties(
    r: float,
    T: np.ndarray,
    v: np.ndarray,
    a0: dict[str, np.ndarray],
    ar: dict[str, np.ndarray],
    delta: np.ndarray,
    tau: np.ndarray,
) -> dict[str, np.ndarray]:
    """Every property at (T [K], v [m^3/kg]) from the derivatives of alpha_0 and alpha_r.

    Keys and units as :meth:`HelmholtzEOS.symbolic`: a, u, h [J/kg]; s, cv, cp [J/(kg K)];
    p [Pa]; dpdT_v [Pa/K]; dpdv_T [Pa kg/m^3]; w [m/s].
    """
    rho = 1.0 / v
    pressure_factor = 1.0 + delta * ar["d"]
    p = rho * r * T * pressure_factor
    u = r * T * tau * (a0["t"] + ar["t"])
    cv = -r * tau**2 * (a0["tt"] + ar["tt"])
    dpdT_v = rho * r * (pressure_factor - delta * tau * ar["dt"])
    dpdrho_T = r * T * (1.0 + 2.0 * delta * ar["d"] + delta**2 * ar["dd"])
    cp = cv + T * dpdT_v**2 / (rho**2 * dpdrho_T)
    with np.errstate(invalid="ignore"):
        w = np.sqrt(cp / cv * dpdrho_T)
    return {
        "a": r * T * (a0[""] + ar[""]),
        "p": p,
        "u": u,
        "h": u + p * v,
        "s": r * (tau * (a0["t"] + ar["t"]) - a0[""] - ar[""]),
        "cv": cv,
        "cp": cp,
        "dpdT_v": dpdT_v,
        "dpdv_T": -(rho**2) * dpdrho_T,
        "w": w,
    }
