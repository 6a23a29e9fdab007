"""Symbols of bondsim models: time, the derivative operator, and the metadata
that variables and parameters carry (unit, default, bounds, description)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import sympy

#: Simulation time [s], shared by every component.
t = sympy.Symbol("t", real=True)


_ONE_ARGUMENT = sympy.FiniteSet(1)


class der(sympy.Function):
    """Time derivative of a model variable: ``der(x)`` is dx/dt."""

    nargs = 1
    # model variables are real, so are their derivatives; without this sympy cannot
    # rewrite Abs(der(x)), sign(der(x)), Max/Min of derivatives as Piecewise, and the
    # event-generating relation on a velocity sign (e.g. v*|v| orifice laws) was lost
    is_real = True

    def __new__(cls, x: object, **options: object) -> der:
        """der(x) holds x and nothing else: it never evaluates, so sympy's function
        construction (which builds a FiniteSet of the admissible argument counts for
        every instance, and whose cache is smaller than a large model's derivatives)
        is bypassed; ``evaluate`` is accepted and has nothing to do."""
        options.pop("evaluate", None)
        if options:
            raise TypeError(f"der() got unexpected options {sorted(options)}")
        obj = sympy.Expr.__new__(cls, sympy.sympify(x))
        obj.nargs = _ONE_ARGUMENT
        return obj

    def _latex(self, printer):
        return r"\dot{" + printer._print(self.args[0]) + "}"


@dataclass
class VarInfo:
    """A model variable: unknown function of time.

    Attributes: name (dotted, local or flat), unit, description, start (the
    default initial value or initial guess), min/max (physical bounds, checked
    during simulation), state_priority (higher = preferred as a state when
    index reduction must choose), nominal (None, or the variable's magnitude [unit]: as a
    state its absolute tolerance is rtol·nominal in place of the run's atol).
    """

    name: str
    unit: str
    description: str = ""
    start: float | None = None
    min: float | None = None
    max: float | None = None
    state_priority: int = 0
    symbol: sympy.Symbol | None = field(default=None, repr=False)
    nominal: float | None = None

    def renamed(self, name, symbol):
        return VarInfo(
            name, self.unit, self.description, self.start, self.min, self.max, self.state_priority, symbol, self.nominal
        )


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
