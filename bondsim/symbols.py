"""Symbols of bondsim models: time, the derivative operator, and the metadata
that variables and parameters carry (unit, default, bounds, description)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import sympy

#: Simulation time [s], shared by every component.
t = sympy.Symbol("t", real=True)


class der(sympy.Function):
    """Time derivative of a model variable: ``der(x)`` is dx/dt."""

    nargs = 1
    # model variables are real, so are their derivatives; without this sympy cannot
    # rewrite Abs(der(x)), sign(der(x)), Max/Min of derivatives as Piecewise, and the
    # event-generating relation on a velocity sign (e.g. v*|v| orifice laws) was lost
    is_real = True

    def _latex(self, printer):
        return r"\dot{" + printer._print(self.args[0]) + "}"


@dataclass
class VarInfo:
    """A model variable: unknown function of time.

    Attributes: name (dotted, local or flat), unit, description, start (the
    default initial value or initial guess), min/max (physical bounds, checked
    during simulation), state_priority (higher = preferred as a state when
    index reduction must choose).
    """

    name: str
    unit: str
    description: str = ""
    start: float | None = None
    min: float | None = None
    max: float | None = None
    state_priority: int = 0
    symbol: sympy.Symbol | None = field(default=None, repr=False)

    def renamed(self, name, symbol):
        return VarInfo(name, self.unit, self.description, self.start, self.min, self.max, self.state_priority, symbol)


@dataclass
class ParamInfo:
    """A model parameter: a constant kept symbolic in generated code.

    ``min``/``max`` bound the value (``min_inclusive`` False means strictly
    greater); ``structural`` parameters are not tunable after compile."""

    name: str
    value: float
    unit: str
    description: str = ""
    min: float | None = None
    max: float | None = None
    min_inclusive: bool = True
    symbol: sympy.Symbol | None = field(default=None, repr=False)

    def renamed(self, name, symbol):
        return ParamInfo(name, self.value, self.unit, self.description, self.min, self.max, self.min_inclusive, symbol)

    def check(self, value, owner="") -> float:
        """Validated float value; raises ParameterError naming the parameter."""
        from .errors import ParameterError

        where = f"{owner}.{self.name}" if owner else self.name
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {where} must be a number [{self.unit}], got {value!r}") from None
        if not math.isfinite(value):
            raise ParameterError(f"parameter {where} must be finite [{self.unit}], got {value}")
        if self.min is not None:
            bad = value < self.min if self.min_inclusive else value <= self.min
            if bad:
                rel = ">=" if self.min_inclusive else ">"
                raise ParameterError(f"parameter {where} = {value} [{self.unit}] must be {rel} {self.min}")
        if self.max is not None and value > self.max:
            raise ParameterError(f"parameter {where} = {value} [{self.unit}] must be <= {self.max}")
        return value


#: The order sympy's Add and Mul sort their arguments in.
CANONICAL_ORDER = functools.cmp_to_key(sympy.Basic.compare)

Replacement = Callable[[sympy.Basic], "sympy.Basic | None"]


def renamed(expr: sympy.Basic, replacement: Replacement, memo: dict | None = None) -> sympy.Basic:
    """``expr`` with every subtree for which ``replacement`` gives a value replaced by it.

    For a *renaming*: distinct subtrees (symbols, ``der(x)``) become distinct symbols, so
    no term can merge with another and no factor cancel.  A sum or product then needs
    only its arguments put back in sympy's canonical order (number first, then sorted as
    ``Add``/``Mul`` sort them); it is built without sympy's flattening, about half the
    cost of ``xreplace``.  Any other node is rebuilt by its constructor.  ``memo``
    (subtree → result) may be shared between the expressions of one renaming.
    """
    memo = {} if memo is None else memo

    def walk(e: sympy.Basic) -> sympy.Basic:
        out = memo.get(e)
        if out is not None:
            return out
        out = replacement(e)
        if out is None:
            out = _rebuilt(e, [walk(a) for a in e.args]) if e.args else e
        memo[e] = out
        return out

    return walk(expr)


def _rebuilt(e: sympy.Basic, args: list[sympy.Basic]) -> sympy.Basic:
    if all(a is b for a, b in zip(args, e.args, strict=True)):
        return e
    kind = type(e)
    if kind is sympy.Add or kind is sympy.Mul:
        first = 1 if args[0].is_Number else 0
        args[first:] = sorted(args[first:], key=CANONICAL_ORDER)
        return kind._from_args(args)
    return e.func(*args)
