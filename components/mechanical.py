"""Translational mechanics: masses, springs, dampers, rigid links, ground.

Sign convention: ``flange.f`` is the force *on* the component at that flange
(positive into the component, i.e. in +s direction acting on it).
"""

from __future__ import annotations

import sympy

from bondsim import Component, Translational, der
from bondsim.symbols import ParamInfo


# Unevaluated equations: sympy.Eq would try to decide each equation with assumption
# queries (~2 ms apiece), which dominated flattening of large models.
def _Eq(lhs, rhs):
    return sympy.Eq(lhs, rhs, evaluate=False)


class Fixed(Component):
    """Ground: a flange held at position ``s0`` [m].

    Ports: flange (translational).  Parameters: s0 [m].
    """

    def __init__(self, name, s0=0.0):
        super().__init__(name)
        self.s0 = self.parameter("s0", s0, "m", "fixed position")
        self.flange = self.port("flange", Translational)

    def equations(self):
        return [_Eq(self.flange.s, self.s0)]


class Mass(Component):
    """Point mass with optional gravity along -s (set ``g`` to 9.81 with s up).

    m·dv/dt = flange.f − m·g.  Parameters: m [kg] (> 0), g [m/s²].
    States: s [m], v [m/s].  Ports: flange.
    """

    def __init__(self, name, m=1.0, g=0.0, s_start=0.0, v_start=0.0):
        super().__init__(name)
        self.m = self.parameter("m", m, "kg", "mass", positive=True)
        self.g = self.parameter("g", g, "m/s^2", "gravitational acceleration (acts along -s)")
        # start values are not parameters, so nothing checked them: a nan start surfaced only as a
        # solver failure; validate them like parameters (ParameterError naming body.s_start)
        s_start = ParamInfo("s_start", 0.0, "m").check(s_start, name)
        v_start = ParamInfo("v_start", 0.0, "m/s").check(v_start, name)
        self.s = self.variable("s", "m", "position", start=s_start, state_priority=2)
        self.v = self.variable("v", "m/s", "velocity", start=v_start, state_priority=2)
        self.flange = self.port("flange", Translational)

    def equations(self):
        return [
            _Eq(self.flange.s, self.s),
            _Eq(der(self.s), self.v),
            _Eq(self.m * der(self.v), self.flange.f - self.m * self.g),
        ]


class _Compliant(Component):
    """Two-flange element with a force f between the flanges (f > 0 pulls them together)."""

    def __init__(self, name):
        super().__init__(name)
        self.flange_a = self.port("flange_a", Translational)
        self.flange_b = self.port("flange_b", Translational)
        self.f = self.variable("f", "N", "force in the element (tension positive)")

    def _balance(self):
        return [_Eq(self.flange_b.f, self.f), _Eq(self.flange_a.f, -self.f)]


class Spring(_Compliant):
    """Linear spring f = k·(s_b − s_a − s_rel0).

    Parameters: k [N/m] (≥ 0), s_rel0 [m] unstretched length.  Ports: flange_a, flange_b.
    """

    def __init__(self, name, k=1.0, s_rel0=0.0):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "stiffness", nonnegative=True)
        self.s_rel0 = self.parameter("s_rel0", s_rel0, "m", "unstretched length")

    def equations(self):
        return [_Eq(self.f, self.k * (self.flange_b.s - self.flange_a.s - self.s_rel0))] + self._balance()


class Damper(_Compliant):
    """Linear damper f = d·(v_b − v_a).  Parameters: d [N·s/m] (≥ 0)."""

    def __init__(self, name, d=1.0):
        super().__init__(name)
        self.d = self.parameter("d", d, "N*s/m", "damping coefficient", nonnegative=True)

    def equations(self):
        return [_Eq(self.f, self.d * (der(self.flange_b.s) - der(self.flange_a.s)))] + self._balance()


class RigidLink(Component):
    """Massless rigid rod: s_b = s_a + length; the force passes through.

    Parameters: length [m].  Ports: flange_a, flange_b.
    """

    def __init__(self, name, length=0.0):
        super().__init__(name)
        self.length = self.parameter("length", length, "m", "distance from flange_a to flange_b")
        self.flange_a = self.port("flange_a", Translational)
        self.flange_b = self.port("flange_b", Translational)

    def equations(self):
        return [_Eq(self.flange_b.s, self.flange_a.s + self.length), _Eq(self.flange_a.f + self.flange_b.f, 0)]
