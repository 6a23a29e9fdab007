"""Elastic end-stops (seed eq. 42–43)."""

from __future__ import annotations

import sympy

from bondsim import Component, ParameterError, Translational, der


class EndStop(Component):
    """Elastic stops on the relative displacement x = s_b − s_a.

    Below x_min:  F_min = Kb·(x_min − x) − Db·(1 − e^{−(x_min − x)/Pd})·v   (pushes b up)
    Above x_max:  F_max = Kb·(x − x_max) + Db·(1 − e^{−(x − x_max)/Pd})·v   (pushes b down)
    (eq. 42–43; the damping ramp makes the force start from zero at contact.  The
    damping sign at the upper stop is chosen dissipative.)  Contact onset and
    release are event-generating relations, located by the solver.

    Parameters: x_min, x_max [m]; Kb [N/m]; Db [N·s/m]; Pd [m] penetration for full damping.
    Ports: flange_a, flange_b.  Variables: x [m], f [N] force on b (+ pushes b in +s).
    """

    def __init__(self, name, x_min=0.0, x_max=1.0, Kb=1e8, Db=1e5, Pd=1e-3):
        super().__init__(name)
        self.x_min = self.parameter("x_min", x_min, "m", "lower limit")
        self.x_max = self.parameter("x_max", x_max, "m", "upper limit")
        if self.parameters["x_min"].value > self.parameters["x_max"].value:
            raise ParameterError(f"{name}: lower limit x_min = {x_min} m is above the upper limit x_max = {x_max} m")
        self.Kb = self.parameter("Kb", Kb, "N/m", "contact stiffness", nonnegative=True)
        self.Db = self.parameter("Db", Db, "N*s/m", "contact damping", nonnegative=True)
        self.Pd = self.parameter("Pd", Pd, "m", "penetration for full damping", positive=True)
        self.flange_a = self.port("flange_a", Translational)
        self.flange_b = self.port("flange_b", Translational)
        self.x = self.variable("x", "m", "relative displacement s_b - s_a")
        self.f = self.variable("f", "N", "contact force on flange_b")

    def equations(self):
        x, v = self.x, der(self.flange_b.s) - der(self.flange_a.s)
        pen_lo, pen_hi = self.x_min - x, x - self.x_max
        f_lo = self.Kb * pen_lo - self.Db * (1 - sympy.exp(-pen_lo / self.Pd)) * v
        f_hi = -(self.Kb * pen_hi + self.Db * (1 - sympy.exp(-pen_hi / self.Pd)) * v)
        return [
            sympy.Eq(x, self.flange_b.s - self.flange_a.s),
            sympy.Eq(self.f, sympy.Piecewise((f_lo, x < self.x_min), (f_hi, x > self.x_max), (0, True))),
            sympy.Eq(self.flange_b.f, -self.f),
            sympy.Eq(self.flange_a.f, self.f),
        ]
