"""Gas equations of state defined by their specific Helmholtz energy a(T, v).

Every property follows from a(T, v) [J/kg] by differentiation, so an EOS is
thermodynamically consistent by construction:

    p = -(da/dv)_T,  s = -(da/dT)_v,  u = a + T s = -T^2 d(a/T)/dT,  h = u + p v,
    c_v = (du/dT)_v,  c_p = c_v + T (dp/dT)_v^2 / (-(dp/dv)_T),
    w = v sqrt(-(c_p/c_v) (dp/dv)_T).

The expressions are derived once per instance (sympy, the derivatives by SymEngine:
``derivative``); numpy evaluates them.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import symengine as se
import sympy as sp

from bondsim.errors import MediumRangeError, ParameterError

from .fluid import NITROGEN, Fluid, _require_positive

#: Symbols the cached expressions are written in: temperature [K], specific volume [m^3/kg].
#: Declared positive so sympy may simplify sqrt/log of physical states.
T_SYM, V_SYM = sp.symbols("T v", positive=True)


def derivative(expr: sp.Expr, wrt: sp.Symbol) -> sp.Expr:
    """d expr / d wrt [sympy], differentiated by SymEngine's C++ core: sympy's own diff of Span's
    36-term Helmholtz energy takes 0.2-0.5 s per derivative (its assumption queries), which every
    cold compile of a Span model paid a dozen times; SymEngine takes about a millisecond, and the
    conversion there and back 50 ms.  The result is written in the caller's symbols again (the
    conversion back makes plain symbols of the same names)."""
    symbols = {sp.Symbol(s.name): s for s in expr.free_symbols if isinstance(s, sp.Symbol)}
    result = sp.sympify(se.sympify(expr).diff(se.Symbol(wrt.name)))
    return result.xreplace(symbols)


#: Reference state of the constant-c_v ideal-gas part: u = 0 and s = 0 at T_REF, P_REF.
T_REF = 298.15  # K
P_REF = 101325.0  # Pa

#: Keys of :meth:`HelmholtzEOS.symbolic` (the interface the gas chamber relies on).
SYMBOLIC_KEYS = ("p", "u", "h", "s", "cv", "cp", "dpdT_v", "dpdv_T")


#: Units of the property expressions and functions (keys of :meth:`HelmholtzEOS.symbolic`).
PROPERTY_UNITS = {
    "a": "J/kg",
    "p": "Pa",
    "u": "J/kg",
    "h": "J/kg",
    "s": "J/(kg*K)",
    "cv": "J/(kg*K)",
    "cp": "J/(kg*K)",
    "dpdT_v": "Pa/K",
    "dpdv_T": "Pa*kg/m^3",
    "w": "m/s",
}

#: Units of the arguments (T, v) of every property function.
ARGUMENT_UNITS = ("K", "m^3/kg")


def _first_bad(values: np.ndarray, bad: np.ndarray) -> float:
    return float(np.asarray(values)[bad].flat[0])


@dataclass(frozen=True)
class ValidityRange:
    """Range of validity an equation of state declares: the states it may be evaluated at.

    A direct property call outside it raises MediumRangeError; a gas chamber
    turns it into bounds on its temperature and pressure (see :meth:`bounds`).

    Parameters
    ----------
    T_min [K]: lowest temperature (0: any positive temperature)
    T_max [K]: highest temperature
    p_max [Pa]: highest pressure
    v_min [m^3/kg]: specific volumes must lie above it (co-volume of a cubic EOS)
    """

    T_min: float = 0.0
    T_max: float = math.inf
    p_max: float = math.inf
    v_min: float = 0.0

    def bounds(self) -> dict[str, tuple[float | None, float | None]]:
        """{variable: (min, max)} of a gas state: "T" [K], "p" [Pa], "v" [m^3/kg]; None where unbounded."""

        def finite(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {"T": (self.T_min, finite(self.T_max)), "p": (None, finite(self.p_max)), "v": (self.v_min, None)}

    def check_temperature(self, owner: str, T: np.ndarray) -> None:
        """MediumRangeError naming ``owner`` unless every T [K] is positive, finite and in range."""
        require_positive_state(owner, "temperature", "T", "K", T)
        bad = (self.T_min > T) | (self.T_max < T)
        if bad.any():
            raise MediumRangeError(
                f"{owner}: T = {_first_bad(T, bad)!r} K outside the range "
                f"[{self.T_min}, {self.T_max}] K of the equation of state"
            )

    def check_pressure(self, owner: str, p: np.ndarray, state: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """MediumRangeError naming ``owner`` for a pressure p [Pa] above ``p_max`` (and the
        state (T [K], rho [kg/m^3]) it was computed from, if given)."""
        bad = p > self.p_max
        if bad.any():
            where = ""
            if state is not None:
                T, rho = state
                where = f" at T = {_first_bad(T, bad)!r} K, rho = {_first_bad(rho, bad)!r} kg/m^3"
            raise MediumRangeError(
                f"{owner}: p = {_first_bad(p, bad):.6g} Pa{where} above the range limit {self.p_max!r} Pa "
                "of the equation of state"
            )

    def check_volume(self, owner: str, rho: np.ndarray) -> None:
        """MediumRangeError naming ``owner`` unless every density rho [kg/m^3] gives v above ``v_min``."""
        require_positive_state(owner, "density", "rho", "kg/m^3", rho)
        bad = 1.0 / rho <= self.v_min
        if bad.any():
            raise MediumRangeError(
                f"{owner}: specific volume v = {1.0 / _first_bad(rho, bad)!r} m^3/kg is not above "
                f"the co-volume b = {self.v_min!r} m^3/kg"
            )


def require_positive_state(owner: str, quantity: str, symbol: str, unit: str, values: np.ndarray) -> None:
    """MediumRangeError naming ``owner`` unless every value is positive and finite."""
    bad = ~(np.isfinite(values) & (values > 0.0))
    if bad.any():
        raise MediumRangeError(
            f"{owner}: {quantity} must be positive and finite, got {symbol} = {_first_bad(values, bad)!r} {unit}"
        )


class _PropertyExpressions(Mapping):
    """Property expressions in (T_SYM, V_SYM) from the Helmholtz energy a, each
    derived on first use: for a large EOS (Span's 36 terms) deriving all of
    them, the sound speed's square root of a huge expression above all, costs
    seconds that a model which never asks for them should not pay."""

    KEYS = ("a", "p", "u", "h", "s", "cv", "cp", "dpdT_v", "dpdv_T", "w")

    def __init__(self, a: sp.Expr):
        self._derived = {"a": a}

    def __getitem__(self, key: str) -> sp.Expr:
        if key not in self._derived:
            self._derived[key] = self._derive(key)
        return self._derived[key]

    def __iter__(self):
        return iter(self.KEYS)

    def __len__(self):
        return len(self.KEYS)

    def _derive(self, key: str) -> sp.Expr:
        T, v = T_SYM, V_SYM
        if key == "p":
            return -derivative(self["a"], v)
        if key == "s":
            return -derivative(self["a"], T)
        if key == "u":  # Gibbs-Helmholtz form: avoids T*ln(T) terms that only cancel numerically
            # (deep=False: an expanded exponent would split exp(-beta (tau - gamma)^2) into factors
            # that overflow below 120 K)
            return sp.expand(-(T**2) * derivative(self["a"] / T, T), deep=False)
        if key == "h":
            return self["u"] + self["p"] * v
        if key == "cv":
            return derivative(self["u"], T)
        if key == "cp":
            return self["cv"] + T * self["dpdT_v"] ** 2 / (-self["dpdv_T"])
        if key == "dpdT_v":
            return derivative(self["p"], T)
        if key == "dpdv_T":
            return derivative(self["p"], v)
        if key == "w":
            return v * sp.sqrt(-self["cp"] / self["cv"] * self["dpdv_T"])
        raise KeyError(key)


class _LazyFunctions(dict):
    """numpy functions f(T, v) of the cached expressions, lambdified on first use."""

    def __init__(self, expressions: Mapping[str, sp.Expr]):
        super().__init__()
        self._expressions = expressions

    def __missing__(self, key: str):
        function = sp.lambdify((T_SYM, V_SYM), self._expressions[key], modules="numpy", cse=True)
        self[key] = function
        return function


class HelmholtzEOS(abc.ABC):
    """Base class of all gas equations of state.

    Subclasses implement :meth:`helmholtz`; everything else is derived. Each
    declares its range of validity, :attr:`validity`.

    Parameters
    ----------
    fluid [-]: fluid constants: molar mass [kg/mol], Tc [K], pc [Pa], omega [-], cv0 [J/(kg*K)]
    cv0 [J/(kg*K)]: ideal-gas isochoric heat capacity of the constant-c_v ideal part (default ``fluid.cv0``)
    """

    #: Human-readable EOS name.
    name = "Helmholtz EOS"

    def __init__(self, fluid: Fluid = NITROGEN, cv0: float | None = None):
        if not isinstance(fluid, Fluid):
            raise ParameterError(f"{type(self).__name__}: fluid must be a Fluid, got {fluid!r}")
        self.fluid = fluid
        owner = type(self).__name__
        self.cv0: float = _require_positive(owner, "cv0", fluid.cv0 if cv0 is None else cv0)

    # -- definition -------------------------------------------------------------------

    @property
    def r(self) -> float:
        """Specific gas constant [J/(kg K)] used by this EOS."""
        return self.fluid.r

    @property
    def v_min(self) -> float:
        """Smallest admissible specific volume [m^3/kg] (co-volume b for cubics)."""
        return 0.0

    @property
    def validity(self) -> ValidityRange:
        """The declared range of validity (default: T > 0, v > v_min, any pressure)."""
        return ValidityRange(v_min=self.v_min)

    @abc.abstractmethod
    def helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        """Specific Helmholtz energy a(T, v) [J/kg] as a sympy expression."""

    def ideal_helmholtz(self, T: sp.Expr, v: sp.Expr) -> sp.Expr:
        """Ideal-gas part with constant c_v0:

        a0 = cv0 (T - T0) - T (cv0 ln(T/T0) + r ln(v/v0)),  v0 = r T0 / p0,

        so that u0 = cv0 (T - T0) and s0 = 0 at (T0, p0) = (298.15 K, 101325 Pa).
        """
        cv0, r = self.cv0, self.r
        v0 = r * T_REF / P_REF
        return cv0 * (T - T_REF) - T * (cv0 * sp.log(T / T_REF) + r * sp.log(v / v0))

    # -- symbolic layer ----------------------------------------------------------------

    @cached_property
    def _expressions(self) -> _PropertyExpressions:
        return _PropertyExpressions(self.helmholtz(T_SYM, V_SYM))

    @cached_property
    def _numeric(self) -> _LazyFunctions:
        return _LazyFunctions(self._expressions)

    def symbolic(self, T, v) -> dict[str, sp.Expr]:
        """Property expressions in the caller's sympy symbols/expressions.

        Parameters
        ----------
        T : sympy expression
            Temperature [K].
        v : sympy expression
            Specific volume [m^3/kg].

        Returns
        -------
        dict
            ``"p"`` [Pa], ``"u"``, ``"h"`` [J/kg], ``"s"``, ``"cv"``, ``"cp"``
            [J/(kg K)], ``"dpdT_v"`` [Pa/K], ``"dpdv_T"`` [Pa kg/m^3]; additionally
            ``"a"`` [J/kg] and ``"w"`` [m/s].
        """
        mapping = {T_SYM: sp.sympify(T), V_SYM: sp.sympify(v)}
        return {key: expr.xreplace(mapping) for key, expr in self._expressions.items()}

    #: Above this many operations in p(T, v), gas chambers use opaque property functions.
    INLINE_LIMIT = 150

    @property
    def is_compact(self) -> bool:
        """True when the property expressions are small enough to inline in model equations."""
        return sp.count_ops(self._expressions["p"]) <= self.INLINE_LIMIT

    def property_functions(self, T, v) -> dict[str, sp.Expr]:
        """Like :meth:`symbolic`, but each property is an opaque function call
        ``p(T, v)`` with a compiled body and exact derivatives (see .opaque)."""
        from .opaque import OpaqueProperties

        if "_opaque" not in self.__dict__:
            self.__dict__["_opaque"] = OpaqueProperties(
                self._expressions, T_SYM, V_SYM, type(self).__name__, self.numeric_properties()
            )
        return {key: self.__dict__["_opaque"](key, T, v) for key in SYMBOLIC_KEYS}

    # -- numeric layer -----------------------------------------------------------------

    def numeric_properties(self) -> Callable[[np.ndarray, np.ndarray], dict[str, np.ndarray]] | None:
        """numpy function (T [K], v [m^3/kg]) -> {key: value} of every property at once (units:
        :data:`PROPERTY_UNITS`), with no range check, for an EOS that evaluates its properties
        directly (the reduced Helmholtz form of :mod:`.reduced`); None: each property is its
        own lambdified sympy expression."""
        return None

    def property_function(self, key: str) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """numpy function f(T [K], v [m^3/kg]) of one property, with no range check."""
        direct = self.numeric_properties()
        if direct is None:
            return self._numeric[key]
        return lambda T, v: direct(T, v)[key]

    def _check_state(self, T: np.ndarray, rho: np.ndarray) -> None:
        """Raise MediumRangeError for a (T, rho) outside the declared range (pressure: see _evaluate)."""
        self.validity.check_temperature(self.name, T)
        self.validity.check_volume(self.name, rho)

    def _evaluate(self, key: str, T, rho):
        T, rho = np.broadcast_arrays(np.asarray(T, dtype=float), np.asarray(rho, dtype=float))
        self._check_state(T, rho)
        v = 1.0 / rho
        direct = self.numeric_properties()
        values = direct(T, v) if direct is not None else {key: self._numeric[key](T, v)}
        if math.isfinite(self.validity.p_max):
            p = values["p"] if "p" in values else self._numeric["p"](T, v)
            self.validity.check_pressure(self.name, np.broadcast_to(p, T.shape), (T, rho))
        out = np.array(np.broadcast_to(values[key], T.shape), dtype=float)
        return out[()]

    def pressure(self, T, rho):
        """Pressure p(T, rho) [Pa]; T [K], rho [kg/m^3]."""
        return self._evaluate("p", T, rho)

    def internal_energy(self, T, rho):
        """Specific internal energy u [J/kg]."""
        return self._evaluate("u", T, rho)

    def enthalpy(self, T, rho):
        """Specific enthalpy h [J/kg]."""
        return self._evaluate("h", T, rho)

    def entropy(self, T, rho):
        """Specific entropy s [J/(kg K)]."""
        return self._evaluate("s", T, rho)

    def helmholtz_energy(self, T, rho):
        """Specific Helmholtz energy a [J/kg]."""
        return self._evaluate("a", T, rho)

    def cv(self, T, rho):
        """Isochoric specific heat capacity c_v [J/(kg K)]."""
        return self._evaluate("cv", T, rho)

    def cp(self, T, rho):
        """Isobaric specific heat capacity c_p [J/(kg K)]."""
        return self._evaluate("cp", T, rho)

    def speed_of_sound(self, T, rho):
        """Speed of sound w [m/s]."""
        return self._evaluate("w", T, rho)

    def dpdT_v(self, T, rho):
        """(dp/dT) at constant v [Pa/K]."""
        return self._evaluate("dpdT_v", T, rho)

    def dpdv_T(self, T, rho):
        """(dp/dv) at constant T [Pa kg/m^3]."""
        return self._evaluate("dpdv_T", T, rho)

    def compressibility(self, T, rho):
        """Compressibility factor Z = p / (rho r T) [-]."""
        T, rho = np.asarray(T, dtype=float), np.asarray(rho, dtype=float)
        return self.pressure(T, rho) / (rho * self.r * T)

    # -- inversion p(T, rho) = p --------------------------------------------------------

    def _rho_max(self, T: np.ndarray) -> np.ndarray:
        """Upper density bound [kg/m^3] of the root search."""
        return np.full_like(T, np.inf)

    def _check_pressure_state(self, p: np.ndarray, T: np.ndarray) -> None:
        self.validity.check_temperature(self.name, T)
        require_positive_state(self.name, "pressure", "p", "Pa", p)
        self.validity.check_pressure(self.name, p)

    def density(self, p, T):
        """Density [kg/m^3] of the gas (or supercritical) root of p(T, rho) = p.

        Parameters: p [Pa], T [K] (broadcast together). Where several roots
        exist (subcritical T) the lowest-density one is returned.
        """
        p, T = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(T, dtype=float))
        self._check_pressure_state(p, T)
        rho = self._gas_root(p.ravel(), T.ravel()).reshape(p.shape)
        return rho[()]

    def _gas_root(self, p: np.ndarray, T: np.ndarray) -> np.ndarray:
        """Safeguarded Newton on p(rho): bracket the lowest-density root, then
        Newton steps that fall back to bisection whenever they leave the bracket."""
        P, DPDV = self.property_function("p"), self.property_function("dpdv_T")

        def pressure(rho):
            return np.broadcast_to(P(T, 1.0 / rho), T.shape)

        rho_max = self._rho_max(T)
        lo = np.zeros_like(p)  # p(0) = 0 < target
        hi = np.minimum(p / (self.r * T), 0.5 * rho_max)  # ideal-gas density
        for _ in range(200):  # expand until p(hi) >= target
            short = ~(pressure(hi) >= p)
            if not short.any():
                break
            lo = np.where(short, hi, lo)
            hi = np.where(short, np.minimum(2.0 * hi, 0.5 * (hi + rho_max)), hi)
        else:
            raise MediumRangeError(f"{self.name}: no gas root of p(T, rho) = p below rho_max; p too high")

        # Below Tc the bracket may also hold liquid/loop roots: narrow it to the
        # first crossing of a fine grid so the lowest-density root is the one found.
        sub = self.fluid.Tc > T
        if sub.any():
            grid = hi[sub, None] * np.geomspace(1e-4, 1.0, 400)[None, :]
            above = P(T[sub, None], 1.0 / grid) >= p[sub, None]
            k = np.argmax(above, axis=1)
            idx = np.arange(k.size)
            lo[sub] = np.where(k > 0, grid[idx, np.maximum(k - 1, 0)], 0.0)
            hi[sub] = grid[idx, k]

        rho = np.where(sub, 0.5 * (lo + hi), np.clip(p / (self.r * T), lo, hi))
        for _ in range(100):
            v = 1.0 / rho
            f = pressure(rho) - p
            dfdrho = -np.broadcast_to(DPDV(T, v), T.shape) * v * v
            lo = np.where(f < 0.0, rho, lo)
            hi = np.where(f > 0.0, rho, hi)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = f / dfdrho
            newton = rho - step
            ok = (dfdrho > 0.0) & (newton >= lo) & (newton <= hi)
            converged = ok & (np.abs(step) <= 4e-15 * rho)
            rho = np.where(ok, newton, 0.5 * (lo + hi))
            if converged.all():
                break
        residual = np.abs(pressure(rho) - p) / p
        if not (residual < 1e-9).all():
            raise MediumRangeError(f"{self.name}: density iteration did not converge (p = {p!r} Pa, T = {T!r} K)")
        return rho

    def __repr__(self) -> str:
        return f"{type(self).__name__}(fluid={self.fluid.name!r}, cv0={self.cv0:.6g})"
