"""Small components with implicit (torn) equations, shared by the solver, algebraic-loop and
equilibrium tests.  (In tests/, not tests/bondsim/, which must not shadow the bondsim package.)"""

from __future__ import annotations

import sympy
from bondsim.components import EndStop, Fixed, Mass

import bondsim as bs
from bondsim import der


class Implicit(bs.Component):
    """x + exp(x) = 2 + sin(w t) (dimensionless x, torn), and q = ∫ x dt."""

    def __init__(self, name, w=3.0):
        super().__init__(name)
        self.w = self.parameter("w", w, "1/s", "angular frequency")
        self.x = self.variable("x", "1", "implicit unknown")
        self.q = self.variable("q", "s", "integral of x", start=0.0)

    def equations(self):
        return [sympy.Eq(self.x + sympy.exp(self.x), 2 + sympy.sin(self.w * bs.t)), sympy.Eq(der(self.q), self.x)]


class SoftSpring(bs.Component):
    """A spring whose force solves f + F0·sin(f/F0)/2 = k·x implicitly (a torn unknown)."""

    def __init__(self, name, k=2e3, F0=10.0):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "stiffness")
        self.F0 = self.parameter("F0", F0, "N", "force scale")
        self.flange_a = self.port("flange_a", bs.Translational)
        self.flange_b = self.port("flange_b", bs.Translational)
        self.f = self.variable("f", "N", "force on flange_b (pulls towards a)")

    def equations(self):
        x = self.flange_b.s - self.flange_a.s
        return [
            sympy.Eq(self.f + self.F0 * sympy.sin(self.f / self.F0) / 2, self.k * x),
            sympy.Eq(self.flange_b.f, self.f),
            sympy.Eq(self.flange_a.f, -self.f),
        ]


def dropped_on(spring: bs.Component, name: str) -> bs.CompiledModel:
    """A 1 kg body under gravity released at 0.05 m onto ``spring`` (ports flange_a, flange_b), in
    parallel with a stop at 0: a torn DAE with events where the spring's force is implicit."""
    sys = bs.System(name)
    ground, body = sys.add(Fixed("ground")), sys.add(Mass("body", m=1.0, g=9.81, s_start=0.05))
    sys.add(spring)
    stop = sys.add(EndStop("stop", x_min=0.0, x_max=10.0, Kb=1e4, Db=20.0, Pd=1e-3))
    sys.connect(ground.flange, spring.flange_a, stop.flange_a)
    sys.connect(spring.flange_b, stop.flange_b, body.flange)
    return sys.compile()
