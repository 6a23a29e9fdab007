"""Partial bases of translational elements, in the spirit of Modelica's
``Translational.Interfaces.PartialTwoFlanges`` and ``PartialCompliant``.

A compliant element sits between two flanges and transmits one force: its
relative position is x = s_b − s_a, and the force on flange_b is f, on flange_a
−f (massless: the port forces cancel).  These three equations are written here
once; a spring, damper or friction element adds only its constitutive law for f.
Sign convention (docs/theory.md): a port's f is the force *on* the element,
positive in +s, so f > 0 is tension (the element pulls the flanges together).
"""

from __future__ import annotations

import sympy

from bondsim import Component, Equation, Translational, der


class PartialTwoFlanges(Component):
    """Two translational flanges, a and b; no equations of its own.

    Ports
    -----
    flange_a (Translational): flange a (the reference end)
    flange_b (Translational): flange b
    """

    def __init__(self, name: str):
        super().__init__(name)
        self.flange_a = self.port("flange_a", Translational, "flange a")
        self.flange_b = self.port("flange_b", Translational, "flange b")

    def relative_velocity(self) -> sympy.Expr:
        """v_b − v_a [m/s], the time derivative of x = s_b − s_a written from the flanges
        (so no derivative of an algebraic x enters the equations)."""
        return der(self.flange_b.s) - der(self.flange_a.s)


class PartialCompliant(PartialTwoFlanges):
    """Compliant two-flange element: x = s_b − s_a, flange_b.f = f, flange_a.f = −f.

    Subclasses return ``super().equations()`` plus their law for f.

    Variables
    ---------
    x [m]: relative position s_b − s_a
    f [N]: force on flange_b, tension positive (flange_a.f = −f)

    Ports
    -----
    flange_a (Translational): flange a (the reference end)
    flange_b (Translational): flange b
    """

    def __init__(self, name: str):
        super().__init__(name)
        self.x = self.variable("x", "m", "relative position s_b - s_a")
        self.f = self.variable("f", "N", "force on flange_b, tension positive (flange_a.f = -f)")

    def equations(self) -> list:
        return [
            Equation(self.x, self.flange_b.s - self.flange_a.s, "relative position"),
            Equation(self.flange_b.f, self.f, "force on flange b"),
            Equation(self.flange_a.f, -self.f, "force on flange a (massless element)"),
        ]
