"""Prescribed force and position sources (rig actuators, inputs).

The value may be a number, a sympy expression of ``bondsim.t``, a Python
callable of time, or a measured ``(times, values)`` table (cubic spline whose
derivatives index reduction can use).
"""

from __future__ import annotations

import sympy

from bondsim import Component, Equation, Translational
from bondsim.signals import as_signal


def prescribed(comp: Component, value: object, pname: str, unit: str, description: str) -> sympy.Expr:
    """A constant becomes a tunable parameter; anything else a signal of t."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return comp.parameter(pname, value, unit, description)
    return as_signal(value, unit, f"{comp.name}_{pname}")


def value_equation(var: sympy.Symbol, value: sympy.Expr, label: str) -> Equation:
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
    """Force source: pushes the connected flange with F(t) in +s direction.

    ``F`` is a number (then the tunable parameter ``F_value``), a sympy expression of
    ``bondsim.t``, a callable of time or a ``(times, values)`` table, in N.

    Parameters
    ----------
    F_value [N]: constant applied force (when F is a number)

    Variables
    ---------
    F [N]: applied force

    Ports
    -----
    flange (Translational): the driven flange (flange.f = −F)
    """

    def __init__(self, name: str, F: object = 0.0):
        super().__init__(name)
        self.flange = self.port("flange", Translational)
        self.F = self.variable("F", "N", "applied force")
        self.F_value = prescribed(self, F, "F_value", "N", "constant applied force")

    def equations(self) -> list:
        return [
            value_equation(self.F, self.F_value, "prescribed force"),
            Equation(self.flange.f, -self.F, "the source pushes the flange"),
        ]


class Position(Component):
    """Position source: the flange follows s(t) exactly (index reduction
    differentiates s(t) to get velocity and acceleration).

    ``s`` is a number (then the tunable parameter ``s_value``), a sympy expression of
    ``bondsim.t``, a callable of time or a ``(times, values)`` table, in m.

    Parameters
    ----------
    s_value [m]: constant prescribed position (when s is a number)

    Variables
    ---------
    s_ref [m]: prescribed position
    F [N]: force the source exerts on the flange

    Ports
    -----
    flange (Translational): the driven flange (flange.s = s_ref)
    """

    def __init__(self, name: str, s: object = 0.0):
        super().__init__(name)
        self.flange = self.port("flange", Translational)
        self.s_ref = self.variable("s_ref", "m", "prescribed position")
        self.F = self.variable("F", "N", "force the source exerts on the flange")
        self.s_value = prescribed(self, s, "s_value", "m", "constant prescribed position")

    def equations(self) -> list:
        return [
            value_equation(self.s_ref, self.s_value, "prescribed position"),
            Equation(self.flange.s, self.s_ref, "the flange follows the prescribed position"),
            Equation(self.flange.f, -self.F, "force of the source on the flange"),
        ]
