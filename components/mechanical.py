"""Translational mechanics: masses, springs, dampers, rigid links, ground.

Sign convention: ``flange.f`` is the force *on* the component at that flange
(positive into the component, i.e. in +s direction acting on it).
"""

from __future__ import annotations

from bondsim import Component, Equation, Translational, der

from .interfaces import PartialCompliant, PartialTwoFlanges


class Fixed(Component):
    """Ground: a flange held at a fixed position.

    Parameters
    ----------
    s0 [m]: fixed position

    Ports
    -----
    flange (Translational): the fixed flange
    """

    def __init__(self, name: str, s0: float = 0.0):
        super().__init__(name)
        self.s0 = self.parameter("s0", s0, "m", "fixed position")
        self.flange = self.port("flange", Translational)

    template_equations = True  # (equations of the declared symbols only: built once per class)

    def equations(self) -> list:
        return [Equation(self.flange.s, self.s0, "fixed position")]


class Mass(Component):
    """Point mass with optional gravity along −s (set ``g`` to 9.81 with s up).

    m·dv/dt = flange.f − m·g.

    Parameters
    ----------
    m [kg]: mass (> 0)
    g [m/s^2]: gravitational acceleration, acting along −s

    States
    ------
    s [m]: position (start value ``s_start``)
    v [m/s]: velocity (start value ``v_start``)

    Ports
    -----
    flange (Translational): the body itself
    """

    def __init__(self, name: str, m: float = 1.0, g: float = 0.0, s_start: float = 0.0, v_start: float = 0.0):
        super().__init__(name)
        self.m = self.parameter("m", m, "kg", "mass", positive=True)
        self.g = self.parameter("g", g, "m/s^2", "gravitational acceleration (acts along -s)")
        self.s = self.variable("s", "m", "position", start=s_start, state_priority=2)
        self.v = self.variable("v", "m/s", "velocity", start=v_start, state_priority=2)
        self.flange = self.port("flange", Translational)

    energy_lossless = True  # an ideal store (energy audit): its port work is its energy change
    template_equations = True  # (equations of the declared symbols only: built once per class)

    def stored_energy(self):
        """Kinetic + potential energy ½·m·v² + m·g·s [J] (energy audit)."""
        return self.m * self.v**2 / 2 + self.m * self.g * self.s

    def equations(self) -> list:
        return [
            Equation(self.flange.s, self.s, "the flange is the body"),
            Equation(der(self.s), self.v, "velocity"),
            Equation(self.m * der(self.v), self.flange.f - self.m * self.g, "Newton's second law"),
        ]


class Spring(PartialCompliant):
    """Linear spring f = k·(x − s_rel0), x = s_b − s_a.

    Parameters
    ----------
    k [N/m]: stiffness (≥ 0)
    s_rel0 [m]: unstretched length

    Variables
    ---------
    x [m]: relative position s_b − s_a
    f [N]: spring force on flange_b, tension positive (flange_a.f = −f)

    Ports
    -----
    flange_a (Translational): flange a
    flange_b (Translational): flange b
    """

    def __init__(self, name: str, k: float = 1.0, s_rel0: float = 0.0):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "stiffness", nonnegative=True)
        self.s_rel0 = self.parameter("s_rel0", s_rel0, "m", "unstretched length")

    energy_lossless = True  # an ideal store (energy audit)
    template_equations = True  # (equations of the declared symbols only: built once per class)

    def stored_energy(self):
        """Elastic energy ½·k·(x − s_rel0)² [J] (energy audit)."""
        return self.k * (self.x - self.s_rel0) ** 2 / 2

    def equations(self) -> list:
        return [*super().equations(), Equation(self.f, self.k * (self.x - self.s_rel0), "Hooke's law")]


class Damper(PartialCompliant):
    """Linear damper f = d·(v_b − v_a).

    Parameters
    ----------
    d [N*s/m]: damping coefficient (≥ 0)

    Variables
    ---------
    x [m]: relative position s_b − s_a
    f [N]: damping force on flange_b, tension positive (flange_a.f = −f)

    Ports
    -----
    flange_a (Translational): flange a
    flange_b (Translational): flange b
    """

    def __init__(self, name: str, d: float = 1.0):
        super().__init__(name)
        self.d = self.parameter("d", d, "N*s/m", "damping coefficient", nonnegative=True)

    template_equations = True  # (equations of the declared symbols only: built once per class)

    def equations(self) -> list:
        return [*super().equations(), Equation(self.f, self.d * self.relative_velocity(), "linear damping")]


class RigidLink(PartialTwoFlanges):
    """Massless rigid rod: s_b = s_a + length; the force passes through.

    Parameters
    ----------
    length [m]: distance from flange_a to flange_b

    Ports
    -----
    flange_a (Translational): flange a
    flange_b (Translational): flange b, at s_a + length
    """

    def __init__(self, name: str, length: float = 0.0):
        super().__init__(name)
        self.length = self.parameter("length", length, "m", "distance from flange_a to flange_b")

    def equations(self) -> list:
        return [
            Equation(self.flange_b.s, self.flange_a.s + self.length, "rigid length"),
            Equation(self.flange_a.f + self.flange_b.f, 0, "massless: the forces cancel"),
        ]
