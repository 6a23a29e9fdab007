"""Karnopp stick–slip friction (seed eq. 38) with real sticking.

Between the flanges the relative velocity v = der(s_b) − der(s_a) is either
*stuck* (mode ``stuck`` = 1: the equation is dv/dt = 0, and the friction force
is whatever keeps it so) or *slipping* (stuck = 0: the force is the Stribeck
curve F = (F_C + (F_S − F_C)·e^{−3|v|/V_S})·sign(v) + F_V·v).  Both modes share
one equation, stuck·dv/dt + (1 − stuck)·(F − F_slip) = 0, so the structure is
fixed and the block is solved symbolically for either mode.

Events: while stuck, |F| reaching F_S breaks the bond (slip starts in the
direction of F); while slipping, v falling to zero against the slip direction sticks again if the sticking
force needed is within ±F_S, else the slip reverses.  Karnopp's stick band dv
is not needed: the zero crossing is located to solver tolerance.
"""
from __future__ import annotations

import math

import sympy

from bondsim import Component, Equation, Event, Translational, der


class KarnoppFriction(Component):
    """Stick–slip friction between flange_a and flange_b.

    Parameters: F_S [N] stiction, F_C [N] Coulomb, F_V [N·s/m] viscous,
    V_S [m/s] Stribeck velocity.  Modes: stuck (1 = stuck), direction (±1 while slipping).
    Variables: v [m/s] relative velocity, f [N] friction force on flange_b opposing
    its motion (flange_b.f = f, the node receives −f).
    """

    def __init__(self, name, F_S=1000.0, F_C=800.0, F_V=0.0, V_S=0.01, stuck=True, direction=1):
        super().__init__(name)
        self.F_S = self.parameter("F_S", F_S, "N", "stiction force", nonnegative=True)
        self.F_C = self.parameter("F_C", F_C, "N", "Coulomb force", nonnegative=True)
        self.F_V = self.parameter("F_V", F_V, "N*s/m", "viscous coefficient", nonnegative=True)
        self.V_S = self.parameter("V_S", V_S, "m/s", "Stribeck velocity", positive=True)
        if self.parameters["F_C"].value > self.parameters["F_S"].value:
            from bondsim import ParameterError
            raise ParameterError(f"{name}: Coulomb force F_C = {F_C} N exceeds stiction F_S = {F_S} N")
        self.flange_a = self.port("flange_a", Translational)
        self.flange_b = self.port("flange_b", Translational)
        self.v = self.variable("v", "m/s", "relative velocity", start=0.0)
        self.f = self.variable("f", "N", "friction force (opposes the motion of flange_b)")
        self.stuck = self.mode("stuck", 1.0 if stuck else 0.0, "1 while the flanges stick")
        self.dirn = self.mode("direction", 1.0 if direction >= 0 else -1.0, "slip direction", values=(-1.0, 1.0))

    def slip_force(self):
        speed = self.dirn * self.v  # |v| within a slip mode
        return (self.F_C + (self.F_S - self.F_C) * sympy.exp(-3 * speed / self.V_S)) * self.dirn + self.F_V * self.v

    def equations(self):
        stuck = self.stuck
        return [
            sympy.Eq(self.v, der(self.flange_b.s) - der(self.flange_a.s)),
            # each mode's branch is consistent on its own (m/s² resp. N); the
            # mode-weighted sum is not, so this one equation skips the unit check
            Equation(stuck * der(self.v) + (1 - stuck) * (self.f - self.slip_force()), sympy.Integer(0),
                     "stick (dv/dt = 0) or slip (Stribeck force)", check_units=False),
            sympy.Eq(self.flange_b.f, self.f), sympy.Eq(self.flange_a.f, -self.f),
        ]

    def events(self):
        stuck, F_S, f = self.stuck, self.F_S, self.f

        def break_away(ctx):
            direction = 1.0 if ctx[f] > 0 else -1.0  # read the sticking force before leaving the mode
            ctx.set_mode(stuck, 0.0)
            ctx.set_mode(self.dirn, direction)

        def velocity_zero(ctx):
            try:
                hold = ctx.value_with(f, {stuck: 1.0})
            except (ArithmeticError, ValueError):
                hold = math.inf  # sticking impossible (e.g. both flanges prescribed)
            if math.isfinite(hold) and abs(hold) <= ctx[F_S]:
                ctx.set_mode(stuck, 1.0)
            else:
                ctx.set_mode(self.dirn, -ctx[self.dirn])

        return [
            Event("break away (+)", f - F_S, +1, break_away, active=stuck),
            Event("break away (-)", f + F_S, -1, break_away, active=stuck),
            # only a decelerating slip (dirn·v falling through 0) can end in sticking
            Event("velocity reversal", self.dirn * self.v, -1, velocity_zero, active=1 - stuck),
        ]
