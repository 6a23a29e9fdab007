"""Prescribed force and position sources (rig actuators, inputs).

The value may be a number, a sympy expression of ``bondsim.t``, a Python
callable of time, or a measured ``(times, values)`` table (cubic spline whose
derivatives index reduction can use).
"""

from __future__ import annotations

import sympy

from bondsim import Component, Equation, Translational
from bondsim.signals import as_signal


# Unevaluated equations: sympy.Eq would try to decide each equation with assumption
# queries (~2 ms apiece), which dominated flattening of large models.
def _Eq(lhs, rhs):
    return sympy.Eq(lhs, rhs, evaluate=False)


def _prescribed(comp, value, pname, unit, description):
    """A constant becomes a tunable parameter; anything else a signal of t."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return comp.parameter(pname, value, unit, description)
    return as_signal(value, unit, f"{comp.name}_{pname}")


def _value_equation(var, value, label):
    # literal numbers in a user's time expression carry no units: they are
    # taken in the source's unit, so this one equation skips the dimension check
    return Equation(
        var,
        value,
        label=label,
        check_units=not isinstance(value, sympy.Expr)
        or not value.has(sympy.Symbol("t", real=True))
        or hasattr(value.func, "bondsim_unit"),
    )


class Force(Component):
    """Force source: pushes the connected flange with F(t) [N] in +s direction.

    Ports: flange.  Variables: F [N].
    """

    def __init__(self, name, F=0.0):
        super().__init__(name)
        self.flange = self.port("flange", Translational)
        self.F = self.variable("F", "N", "applied force")
        self._value = _prescribed(self, F, "F_value", "N", "constant applied force")

    def equations(self):
        return [_value_equation(self.F, self._value, "prescribed force"), _Eq(self.flange.f, -self.F)]


class Position(Component):
    """Position source: the flange follows s(t) [m] exactly (index reduction
    differentiates s(t) to get velocity and acceleration).

    Ports: flange.  Variables: s_ref [m], F [N] (force the source exerts).
    """

    def __init__(self, name, s=0.0):
        super().__init__(name)
        self.flange = self.port("flange", Translational)
        self.s_ref = self.variable("s_ref", "m", "prescribed position")
        self.F = self.variable("F", "N", "force the source exerts on the flange")
        self._value = _prescribed(self, s, "s_value", "m", "constant prescribed position")

    def equations(self):
        return [
            _value_equation(self.s_ref, self._value, "prescribed position"),
            _Eq(self.flange.s, self.s_ref),
            _Eq(self.flange.f, -self.F),
        ]
