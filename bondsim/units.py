"""Physical dimensions of units and the dimension check of equations.

A dimension is a vector of rational exponents over the SI base quantities
(mass, length, time, temperature, amount).  Unit strings are products and
quotients of known units with integer or rational powers: ``"N/m"``,
``"kg/(m^2*s)"``, ``"J/(kg*K)"``, ``"m^3/kg"``, ``"1"``.

The check walks each equation's expression tree: terms of a sum and both sides
of a relation must share one dimension; transcendental functions take and give
dimensionless quantities.  A literal zero fits any dimension.
"""

from __future__ import annotations

import re
from fractions import Fraction

import sympy

from .errors import UnitError

BASE = ("M", "L", "T", "Θ", "N")


class Dimension(tuple):
    """Exponents over (M, L, T, Θ, N)."""

    def __new__(cls, exps=(0, 0, 0, 0, 0)):
        return super().__new__(cls, tuple(Fraction(e) for e in exps))

    def __mul__(self, other):
        return Dimension(a + b for a, b in zip(self, other, strict=False))

    def __truediv__(self, other):
        return Dimension(a - b for a, b in zip(self, other, strict=False))

    def __pow__(self, k):
        return Dimension(a * Fraction(k) for a in self)

    @property
    def dimensionless(self):
        return all(e == 0 for e in self)

    def __str__(self):
        if self.dimensionless:
            return "1"
        return "·".join(f"{b}^{e}" if e != 1 else b for b, e in zip(BASE, self, strict=False) if e != 0)


ONE = Dimension()
_M, _L, _T, _K, _N = (Dimension([int(i == j) for j in range(5)]) for i in range(5))

UNITS = {
    "1": ONE,
    "": ONE,
    "-": ONE,
    "rad": ONE,
    "kg": _M,
    "g": _M,
    "m": _L,
    "mm": _L,
    "s": _T,
    "ms": _T,
    "K": _K,
    "mol": _N,
    "N": _M * _L / _T**2,
    "kN": _M * _L / _T**2,
    "Pa": _M / _L / _T**2,
    "kPa": _M / _L / _T**2,
    "MPa": _M / _L / _T**2,
    "bar": _M / _L / _T**2,
    "J": _M * _L**2 / _T**2,
    "W": _M * _L**2 / _T**3,
    "L": _L**3,
}

_TOKEN = re.compile(r"\s*(\(|\)|\*|/|\^|\*\*|[A-Za-zΘ_]+|-?\d+(?:\.\d+)?(?:/\d+)?)")


def parse_unit(text: str) -> Dimension:
    """Dimension of a unit string; raises UnitError for an unknown unit."""
    text = text.strip().replace("**", "^").replace("·", "*")
    if text in UNITS:
        return UNITS[text]
    tokens = [tok for tok in _TOKEN.findall(text)]
    if "".join(tokens).replace(" ", "") != text.replace(" ", ""):
        raise UnitError(f"cannot parse unit {text!r}")
    pos = 0

    def atom():
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        if tok == "(":
            d = product()
            pos += 1  # ")"
        elif tok in UNITS:
            d = UNITS[tok]
        elif tok == "1":
            d = ONE
        else:
            raise UnitError(f"unknown unit {tok!r} in {text!r}")
        if pos < len(tokens) and tokens[pos] == "^":
            d = d ** Fraction(tokens[pos + 1])
            pos += 2
        return d

    def product():
        nonlocal pos
        d = atom()
        while pos < len(tokens) and tokens[pos] in "*/":
            op = tokens[pos]
            pos += 1
            d = d * atom() if op == "*" else d / atom()
        return d

    try:
        return product()
    except IndexError:
        raise UnitError(f"cannot parse unit {text!r}") from None


class _Wild:
    """Dimension of a literal zero: fits anything."""


WILD = _Wild()


class DimensionMismatch(Exception):
    def __init__(self, left, right, where):
        self.left, self.right, self.where = left, right, where
        super().__init__(f"{left} vs {right} in {where}")


def dimension_of(expr, dims: dict) -> Dimension | _Wild:
    """Dimension of a sympy expression given the dimensions of its symbols.

    ``dims`` maps symbols (and derivative symbols) to Dimension.  Raises
    DimensionMismatch naming the two disagreeing dimensions.
    """
    if expr in dims:
        return dims[expr]
    if isinstance(expr, sympy.Number) or expr in (sympy.pi, sympy.E):
        return WILD if expr == 0 else ONE
    if isinstance(expr, (sympy.logic.boolalg.BooleanTrue, sympy.logic.boolalg.BooleanFalse)):
        return ONE
    if expr.is_Symbol:
        raise UnitError(f"symbol {expr} has no declared unit")
    if isinstance(expr, (sympy.Add, sympy.Max, sympy.Min)):
        return _common([dimension_of(a, dims) for a in expr.args], expr)
    if isinstance(expr, sympy.Mul):
        d = ONE
        for a in expr.args:
            da = dimension_of(a, dims)
            if da is WILD:
                return WILD
            d = d * da
        return d
    if isinstance(expr, sympy.Pow):
        base, exp = expr.args
        db = dimension_of(base, dims)
        if db is WILD:
            return WILD
        if db.dimensionless:
            _require_dimensionless(dimension_of(exp, dims), exp)
            return ONE
        if not exp.is_Rational:
            raise DimensionMismatch(db, ONE, f"non-rational power of a dimensional base: {expr}")
        return db ** Fraction(int(exp.p), int(exp.q))
    if isinstance(expr, sympy.Abs) or expr.func.__name__ in ("re", "im"):
        return dimension_of(expr.args[0], dims)
    if isinstance(expr, sympy.sign):
        dimension_of(expr.args[0], dims)
        return ONE
    if isinstance(expr, sympy.Piecewise):
        branches = []
        for value, cond in expr.args:
            dimension_of(cond, dims)
            branches.append(dimension_of(value, dims))
        return _common(branches, expr)
    if isinstance(expr, sympy.core.relational.Relational):
        _common([dimension_of(expr.lhs, dims), dimension_of(expr.rhs, dims)], expr)
        return ONE
    if isinstance(expr, (sympy.And, sympy.Or, sympy.Not)):
        for a in expr.args:
            dimension_of(a, dims)
        return ONE
    if hasattr(expr.func, "bondsim_unit"):  # signals and tables: declared result and argument units
        want = parse_unit(getattr(expr.func, "bondsim_arg_unit", "s"))
        got = dimension_of(expr.args[0], dims)
        if got is not WILD and got != want:
            raise DimensionMismatch(got, want, f"argument of signal {expr.func.__name__}")
        return parse_unit(expr.func.bondsim_unit)
    if isinstance(expr, sympy.Function):
        for a in expr.args:
            _require_dimensionless(dimension_of(a, dims), expr)
        return ONE
    raise UnitError(f"cannot determine the dimension of {expr}")


def _common(ds, expr):
    ref = next((d for d in ds if d is not WILD), WILD)
    for d in ds:
        if d is not WILD and d != ref:
            raise DimensionMismatch(ref, d, str(expr))
    return ref


def _require_dimensionless(d, expr):
    if d is not WILD and not d.dimensionless:
        raise DimensionMismatch(d, ONE, f"argument of {expr}")
