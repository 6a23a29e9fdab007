"""Prescribed force, position and velocity sources (rig actuators, inputs).

The value may be a number, a sympy expression of ``bondsim.t``, a Python
callable of time, or a measured ``(times, values)`` table (cubic spline whose
derivatives index reduction can use).
"""

from __future__ import annotations

import numpy as np
import sympy

from bondsim import Component, Equation, ParameterError, Translational, der
from bondsim.signals import as_signal
from bondsim.symbols import t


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


class Velocity(Component):
    """Velocity source: the flange moves at v(t) from ``s_start``; its position is a state.

    der(s) = v_ref(t) + (s_ref(t) − s)/tracking_time.  Unlike a Position source, whose position is an
    algebraic input that index reduction differentiates, the flange's position here is integrated by
    the solver: a volume swept by the flange is then an affine function of the states, so a mass
    tracked as V_ref·q + ρ_ref·V(s) is conserved to round-off.  :meth:`tracking` builds one that
    follows a stroke history s_ref(t): v_ref its exact derivative, s_start = s_ref(0), and the
    correction (s_ref − s)/tracking_time, which keeps the integration's error from accumulating
    over a long history (the position stays within about the step's local error times
    tracking_time / step of s_ref).  Without a history (``s_ref=None``) there is no correction.

    ``v`` and ``s_ref`` are numbers, sympy expressions of ``bondsim.t``, callables of time or
    ``(times, values)`` tables, in m/s and m (a number ``v`` becomes the tunable parameter ``v_value``).

    Parameters
    ----------
    v_value [m/s]: constant prescribed velocity (when v is a number)
    tracking_time [s]: time constant of the correction towards s_ref (with s_ref)

    States
    ------
    s [m]: position of the driven flange (start value ``s_start``)

    Variables
    ---------
    v_ref [m/s]: prescribed velocity
    s_ref [m]: prescribed position (with s_ref)
    F [N]: force the source exerts on the flange

    Ports
    -----
    flange (Translational): the driven flange (flange.s = s)
    """

    bond_graph = ("Sf", "node")  # a flow source, like a Position (bondsim.bondgraph)

    def __init__(
        self, name: str, v: object = 0.0, s_start: float = 0.0, s_ref: object = None, tracking_time: float = 1.0
    ):
        super().__init__(name)
        self.flange = self.port("flange", Translational)
        self.s = self.variable("s", "m", "position of the driven flange", start=float(s_start), state_priority=2)
        self.v_ref = self.variable("v_ref", "m/s", "prescribed velocity")
        self.F = self.variable("F", "N", "force the source exerts on the flange")
        self.v_value = prescribed(self, v, "v_value", "m/s", "constant prescribed velocity")
        self.s_history = None
        if s_ref is not None:
            self.s_ref = self.variable("s_ref", "m", "prescribed position")
            self.s_history = as_signal(s_ref, "m", f"{name}_s_ref")
            self.tracking_time = self.parameter(
                "tracking_time", tracking_time, "s", "time constant of the correction towards s_ref", positive=True
            )

    @classmethod
    def tracking(cls, name: str, s: object, tracking_time: float = 1.0) -> Velocity:
        """A velocity source whose position follows the stroke history ``s`` [m]: v = ds/dt exactly
        (sympy.diff of an expression of ``bondsim.t``; a table's spline derivative), s_start = s(0), and
        the correction towards s with ``tracking_time`` [s].  A number holds that position.  A bare
        callable has no exact derivative: use Position."""
        if isinstance(s, (int, float)) and not isinstance(s, bool):
            return cls(name, v=0.0, s_start=float(s))
        if callable(s) and not isinstance(s, sympy.Expr):
            raise ParameterError(
                f"{name}: a Python callable stroke history has no exact derivative: drive it with Position"
            )
        history = as_signal(s, "m", f"{name}_s")
        start = sympy.lambdify(t, history, modules="numpy")(0.0)
        if not np.isfinite(start):
            raise ParameterError(f"{name}: the stroke history's start value s(0) = {start} is not finite")
        return cls(name, v=sympy.diff(history, t), s_start=float(start), s_ref=history, tracking_time=tracking_time)

    def equations(self) -> list:
        rate = self.v_ref
        extra = []
        if self.s_history is not None:
            rate = self.v_ref + (self.s_ref - self.s) / self.tracking_time
            extra = [value_equation(self.s_ref, self.s_history, "prescribed position")]
        return [
            value_equation(self.v_ref, self.v_value, "prescribed velocity"),
            *extra,
            Equation(der(self.s), rate, "the position integrates the prescribed velocity"),
            Equation(self.flange.s, self.s, "the flange is at the source's position"),
            Equation(self.flange.f, -self.F, "force of the source on the flange"),
        ]
