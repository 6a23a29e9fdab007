"""Units: pint parses unit strings (dimension and scale); the dimension check of equations.

A unit string is anything pint reads: ``"N/m"``, ``"kg/(m^2*s)"``, ``"J/(kg*K)"``,
``"kN/mm"``, ``"bar"``, ``"L"``, ``"ms"``; ``"1"``, ``""`` and ``"-"`` mean dimensionless.
:func:`parse` gives its dimension over the SI base quantities (mass, length, time,
temperature, amount) *and* its scale, the SI value of one unit (1 kN/mm = 1e6 N/m).
Inside bondsim every value is SI: a parameter declared in a non-coherent unit has its
value converted at declaration (:func:`to_si`); a variable must be declared in a
coherent unit (its symbol stands for an SI value in equations and results).

The check (:func:`check_model`) walks each equation's expression tree: terms of a sum
and both sides of a relation share one dimension; transcendental functions take and
give dimensionless quantities; a literal zero fits any dimension.  An equation that
switches its law with discrete modes (``stuck·dv/dt + (1 − stuck)·(f − F_slip) = 0``)
is checked once per combination of its modes' values, so each branch must be
consistent on its own.  An opaque function declares its result unit as
``bondsim_unit`` and its argument units as ``bondsim_arg_units`` (one per argument) or
``bondsim_arg_unit`` (one argument, default time).  An equation whose right side's unit
is fixed by an API rather than by its symbols (a medium property with baked numeric
constants) declares it, ``Equation(p, eos_p, rhs_unit="Pa")``, and its left side is
checked against it.
"""

from __future__ import annotations

import collections
import functools
import itertools
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import sympy

from .errors import UnitError

if TYPE_CHECKING:
    import pint

BASE = ("M", "L", "T", "Θ", "N")
_PINT_BASE = ("[mass]", "[length]", "[time]", "[temperature]", "[substance]")
_DIMENSIONLESS = ("", "1", "-")

#: Coherent SI symbols preferred when a non-coherent unit is rewritten in SI (bar -> Pa).
_NAMED_SI = ("N", "Pa", "J", "W", "m^3", "kg", "m", "s", "K", "mol")

#: Most mode combinations an equation may switch between (2^6); more is refused as unclear.
MAX_MODE_COMBINATIONS = 64


class Dimension(tuple):
    """Exponents over (M, L, T, Θ, N)."""

    def __new__(cls, exps: Iterable = (0, 0, 0, 0, 0)) -> Dimension:
        return super().__new__(cls, tuple(Fraction(e) for e in exps))

    def __mul__(self, other: Dimension) -> Dimension:  # type: ignore[override]
        return _product_of(self, other)

    def __truediv__(self, other: Dimension) -> Dimension:
        return _product_of(self, other**-1)

    def __pow__(self, k: Any) -> Dimension:
        return _power_of(self, Fraction(k))

    def __hash__(self) -> int:
        # computed once per object: a model has few distinct dimensions (products and powers are
        # memoised) but looks them up hundreds of thousands of times, and the hash of a tuple of
        # Fractions costs a modular inverse per Fraction
        h = self.__dict__.get("_hash")
        if h is None:
            h = self.__dict__["_hash"] = tuple.__hash__(self)
        return h

    @property
    def dimensionless(self) -> bool:
        return all(e == 0 for e in self)

    def __str__(self) -> str:
        if self.dimensionless:
            return "1"
        return "·".join(f"{b}^{e}" if e != 1 else b for b, e in zip(BASE, self, strict=True) if e != 0)


# memoised: a model has few distinct dimensions, and Fraction arithmetic dominated the check
@functools.cache
def _product_of(a: Dimension, b: Dimension) -> Dimension:
    return tuple.__new__(Dimension, (x + y for x, y in zip(a, b, strict=True)))


@functools.cache
def _power_of(a: Dimension, k: Fraction) -> Dimension:
    return tuple.__new__(Dimension, (x * k for x in a))


ONE = Dimension()


@dataclass(frozen=True)
class Unit:
    """A parsed unit: its text, dimension, scale (SI value of one unit) and the coherent SI unit."""

    text: str
    dimension: Dimension
    scale: float
    si: str

    @property
    def coherent(self) -> bool:
        """True when one of this unit is one of its SI unit (N/m, Pa, J/(kg*K); not kN, bar, L)."""
        return self.scale == 1.0


@functools.cache
def registry() -> pint.UnitRegistry:
    """The process's pint registry (pint is imported and the registry built on first use; its
    parsed definitions are cached on disk)."""
    import pint

    from .codegen.cache import cache_dir

    folder = cache_dir()
    if folder is not None:
        try:
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)  # private, as the code cache is
            return pint.UnitRegistry(cache_folder=folder / "pint")
        except OSError:  # an unwritable cache only costs the definitions' parse time
            pass
    return pint.UnitRegistry()


def _normalised(text: str) -> str:
    return text.strip().replace("·", "*").replace("⋅", "*")


def _dimension(quantity: Any, text: str) -> Dimension:
    dims = dict(quantity.dimensionality)
    extra = sorted(set(dims) - set(_PINT_BASE))
    if extra:
        raise UnitError(f"unit {text!r} has dimension {', '.join(extra)}, which bondsim does not model")
    return Dimension(Fraction(float(dims.get(b, 0))).limit_denominator(1000) for b in _PINT_BASE)


def _named_si(dimension: Dimension) -> str | None:
    return next((name for name in _NAMED_SI if parse(name).dimension == dimension), None)


def _si_text(unit: pint.Unit, dimension: Dimension) -> str:
    """The coherent SI unit of ``unit``: a named SI unit of its dimension, else factor by factor
    (prefixes stripped, each non-coherent factor by its named SI unit: bar/mm -> Pa/m)."""
    named = _named_si(dimension)
    if named:
        return named
    from pint.util import to_units_container

    ureg, factors = registry(), []
    for name, exp in to_units_container(unit, ureg).items():
        _, base, _ = ureg.parse_unit_name(name)[0]
        one = ureg.Quantity(1, base).to_base_units()
        si = base if one.magnitude == 1 else _named_si(_dimension(one, base)) or f"{one.units}"
        factors.append(f"({si})**({exp})")
    return f"{ureg.parse_units('*'.join(factors)):~C}".replace("**", "^")


def _clean_scale(magnitude: float) -> float:
    """The scale with pint's rounding noise removed (1 L = 1e-3 m^3, not 1.0000000000000002e-3)."""
    rounded = float(f"{magnitude:.12g}")
    return rounded if abs(rounded - magnitude) <= 4e-16 * abs(magnitude) else float(magnitude)


@functools.cache
def parse(text: str) -> Unit:
    """Dimension and scale of a unit string; raises UnitError for an unknown or offset unit."""
    if not isinstance(text, str):
        raise UnitError(f"a unit must be a string, got {text!r}")
    clean = _normalised(text)
    if clean in _DIMENSIONLESS:
        return Unit(text, ONE, 1.0, "1")
    ureg = registry()
    try:
        unit = ureg.parse_units(clean)
        one, zero = ureg.Quantity(1.0, unit).to_base_units(), ureg.Quantity(0.0, unit).to_base_units()
    except Exception as exc:  # pint's parser fails in many ways (AssertionError on "kg/"): all mean "not a unit"
        raise UnitError(f"cannot parse unit {text!r}: {exc}") from None
    if zero.magnitude != 0.0:
        raise UnitError(f"unit {text!r} has an offset (like °C); declare the value in K")
    dimension = _dimension(one, text)
    scale = _clean_scale(one.magnitude)
    return Unit(text, dimension, scale, text if scale == 1.0 else _si_text(unit, dimension))


def parse_unit(text: str) -> Dimension:
    """Dimension of a unit string; raises UnitError for an unknown unit."""
    return parse(text).dimension


def is_quantity(value: object) -> bool:
    """True for a pint Quantity (a number with its own unit)."""
    pint = sys.modules.get("pint")  # a Quantity exists only once pint is imported
    return pint is not None and isinstance(value, pint.Quantity)


def to_si(value: Any, unit: str, where: str) -> Any:
    """``value`` (a number in ``unit``, or a pint Quantity) in SI.

    A number is multiplied by the unit's scale; a Quantity is converted from its own
    unit (``Quantity(20, "degC")`` gives 293.15) and must have the unit's dimension,
    else a UnitError names ``where``.  Anything else is returned unchanged (the caller
    reports it as not a number).
    """
    target = parse(unit)
    if is_quantity(value):
        base = value.to_base_units()
        got = _dimension(base, f"{value.units}")
        if got != target.dimension:
            raise UnitError(f"{where}: {value} has dimension {got}, but {unit!r} is {target.dimension}")
        return float(base.magnitude)
    if target.coherent or isinstance(value, bool):
        return value
    try:
        return float(value) * target.scale
    except (TypeError, ValueError):
        return value


# -- the dimension check of equations --------------------------------------------------------


class _Wild:
    """Dimension of a literal zero: fits anything."""


WILD = _Wild()


class DimensionMismatch(Exception):
    """Two parts of an expression that must share a dimension do not."""

    def __init__(self, left: object, right: object, where: str):
        self.left, self.right, self.where = left, right, where
        super().__init__(f"{left} vs {right} in {where}")


def dimension_of(expr: sympy.Basic, dims: Mapping) -> Dimension | _Wild:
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
        return common([dimension_of(a, dims) for a in expr.args], expr)
    if isinstance(expr, sympy.Mul):
        return _product(expr, dims)
    if isinstance(expr, sympy.Pow):
        return _power(expr, dims)
    return _function_dimension(expr, dims)


def _product(expr: sympy.Mul, dims: Mapping) -> Dimension | _Wild:
    d = ONE
    for a in expr.args:
        da = dimension_of(a, dims)
        if isinstance(da, _Wild):
            return WILD
        d = d * da
    return d


def _power(expr: sympy.Pow, dims: Mapping) -> Dimension | _Wild:
    base, exp = expr.args
    db = dimension_of(base, dims)
    if isinstance(db, _Wild):
        return WILD
    if db.dimensionless:
        _require_dimensionless(dimension_of(exp, dims), exp)
        return ONE
    if not exp.is_Rational:
        raise DimensionMismatch(db, ONE, f"non-rational power of a dimensional base: {expr}")
    return db ** Fraction(int(exp.p), int(exp.q))


def _function_dimension(expr: sympy.Basic, dims: Mapping) -> Dimension | _Wild:  # noqa: C901 - one case per kind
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
        return common(branches, expr)
    if isinstance(expr, sympy.core.relational.Relational):
        common([dimension_of(expr.lhs, dims), dimension_of(expr.rhs, dims)], expr)
        return ONE
    if isinstance(expr, (sympy.And, sympy.Or, sympy.Not)):
        for a in expr.args:
            dimension_of(a, dims)
        return ONE
    if hasattr(expr.func, "bondsim_unit"):  # signals, tables, opaque properties: declared units
        return _declared_function(expr, dims)
    if isinstance(expr, sympy.Function):
        for a in expr.args:
            _require_dimensionless(dimension_of(a, dims), expr)
        return ONE
    raise UnitError(f"cannot determine the dimension of {expr}")


def _declared_function(expr: sympy.Function, dims: Mapping) -> Dimension:
    func = expr.func
    wanted = getattr(func, "bondsim_arg_units", None) or (getattr(func, "bondsim_arg_unit", "s"),) * len(expr.args)
    if len(wanted) != len(expr.args):
        raise UnitError(f"{func.__name__} declares {len(wanted)} argument units for {len(expr.args)} arguments")
    for i, (arg, unit) in enumerate(zip(expr.args, wanted, strict=True)):
        got, want = dimension_of(arg, dims), parse_unit(unit)
        if not isinstance(got, _Wild) and got != want:
            raise DimensionMismatch(got, want, f"argument {i + 1} of {func.__name__}")
    return parse_unit(func.bondsim_unit)


def common(ds: list, expr: object) -> Dimension | _Wild:
    """The one dimension of ``ds`` (WILD entries fit any); DimensionMismatch if they differ."""
    ref = next((d for d in ds if not isinstance(d, _Wild)), WILD)
    for d in ds:
        if not isinstance(d, _Wild) and d != ref:
            raise DimensionMismatch(ref, d, str(expr))
    return ref


_common = common  # the name bondsim.flatten imported before check_model moved here


def _require_dimensionless(d: Dimension | _Wild, expr: object) -> None:
    if not isinstance(d, _Wild) and not d.dimensionless:
        raise DimensionMismatch(d, ONE, f"argument of {expr}")


class SymbolDimensions(dict):
    """{symbol: Dimension} of a model; der(x) of a variable x is entered on its first lookup
    (x's dimension per second): building der(x) for every variable up front cost more than
    checking the equations of a large model."""

    def __init__(self, variables: Iterable[sympy.Symbol]) -> None:
        super().__init__()
        self.variables = set(variables)

    def _derivative(self, key: object) -> Dimension | None:
        from .symbols import der

        if isinstance(key, der) and key.args[0] in self.variables:
            return dict.__getitem__(self, key.args[0]) * parse_unit("1/s")
        return None

    def __contains__(self, key: object) -> bool:
        return dict.__contains__(self, key) or self._derivative(key) is not None

    def __missing__(self, key: object) -> Dimension:
        d = self._derivative(key)
        if d is None:
            raise KeyError(key)
        self[key] = d
        return d


def symbol_dimensions(flat: Any) -> SymbolDimensions:
    """Dimensions of a flat model's variables (and their derivatives), parameters, modes and t."""
    from .symbols import t

    dims = SymbolDimensions(v.symbol for v in flat.variables.values())
    dims[t] = parse_unit("s")
    for v in flat.variables.values():
        dims[v.symbol] = parse_unit(v.unit)
    for p in flat.parameters.values():
        dims[p.symbol] = parse_unit(p.unit)
    for m in flat.modes.values():
        dims[m.symbol] = ONE
    return dims


def _sides_agree(eq: Any, dims: Mapping) -> None:
    """Both sides of ``eq`` share one dimension; a declared ``rhs_unit`` stands for the right side's."""
    declared = getattr(eq, "rhs_unit", None)
    right = parse_unit(declared) if declared is not None else dimension_of(eq.rhs, dims)
    common([dimension_of(eq.lhs, dims), right], eq)


def _mode_only(expr: sympy.Basic, modes: Mapping, found: set) -> bool:
    """True if ``expr`` is built of modes and numbers only; collects such subexpressions with a mode."""
    if expr in modes:
        found.add(expr)
        return True
    if not expr.args:
        return bool(expr.is_Number)
    flags = [_mode_only(a, modes, found) for a in expr.args]  # every argument visited
    if all(flags) and any(a in found for a in expr.args):
        found.add(expr)
        return True
    return False


def _check_per_mode(eq: Any, dims: Mapping, modes: Mapping) -> bool:
    """Check ``eq`` once per combination of the values of the modes it uses; False if it uses none.

    A mode factor that vanishes for a combination (``1 − stuck`` at stuck = 1) makes its
    term a zero, which fits any dimension; the other terms must agree."""
    weights: set = set()
    _mode_only(eq.lhs, modes, weights)
    _mode_only(eq.rhs, modes, weights)
    used = [m for m in modes if m in weights]
    combinations = list(itertools.product(*(modes[m] for m in used)))
    if not used or len(combinations) > MAX_MODE_COMBINATIONS:
        return False
    for values in combinations:
        case = {m: sympy.Integer(int(v)) if v == int(v) else sympy.Float(v) for m, v in zip(used, values, strict=True)}
        overlay = {w: WILD if w.xreplace(case) == 0 else ONE for w in weights}
        try:
            _sides_agree(eq, collections.ChainMap(overlay, dims))  # type: ignore[arg-type]  # (only read)
        except DimensionMismatch as exc:
            modes_text = ", ".join(f"{m} = {v}" for m, v in case.items())
            raise DimensionMismatch(exc.left, exc.right, f"{exc.where}, with {modes_text}") from None
    return True


def check_equation(eq: Any, dims: Mapping, modes: Mapping | None = None) -> None:
    """Dimension check of one equation (``lhs``, ``rhs``, ``origin``); UnitError naming it.

    ``modes`` maps mode symbols to the values they take: an equation that fails as a
    whole passes if it is consistent for every combination of its modes' values.
    """
    try:
        try:
            _sides_agree(eq, dims)
        except DimensionMismatch:
            if not _check_per_mode(eq, dims, modes or {}):
                raise
    except DimensionMismatch as exc:
        raise UnitError(
            f"unit mismatch in equation '{eq}' of component {eq.origin}: {exc.left} vs {exc.right} (in {exc.where})"
        ) from None
    except UnitError as exc:
        raise UnitError(f"equation '{eq}' of component {eq.origin}: {exc}") from None


def check_model(flat: Any) -> None:
    """Dimension check of every equation and initial equation of a flat model.

    Equations marked ``check_units=False`` are skipped (a legacy exemption: declare the
    units of opaque functions instead, and write mode-switched laws branch by branch).
    """
    dims = symbol_dimensions(flat)
    modes = {m.symbol: tuple(m.values) for m in flat.modes.values()}
    for eq in [*flat.equations, *flat.initial_equations]:
        if eq.check_units:
            check_equation(eq, dims, modes)
