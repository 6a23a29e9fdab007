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

#: [m] how far beyond a free-range bound the friction lets go again (1 nm: far
#: below any seal's compliance, far above the rounding of positions of order metres)
RANGE_HYSTERESIS = 1e-9


class KarnoppFriction(Component):
    """Stick–slip friction between flange_a and flange_b.

    Parameters: F_S [N] stiction, F_C [N] Coulomb, F_V [N·s/m] viscous,
    V_S [m/s] Stribeck velocity; with ``free_range=(x_lo, x_hi)`` [m] the friction
    acts only while x = s_b − s_a is strictly inside the range — outside it the
    part rests on a stop that carries the load (a separator piston on its seat),
    so stick and slip there are the stop's business, not the seal's.
    Modes: stuck (1 = stuck), direction (±1 while slipping), engaged (1 = friction acts).
    Variables: v [m/s] relative velocity, f [N] friction force on flange_b opposing
    its motion (flange_b.f = f, the node receives −f).
    """

    def __init__(self, name, F_S=1000.0, F_C=800.0, F_V=0.0, V_S=0.01, stuck=True, direction=1, free_range=None):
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
        self.free_range = free_range is not None
        if self.free_range:
            lo, hi = free_range
            if not lo < hi:
                from bondsim import ParameterError

                raise ParameterError(f"{name}: free_range lower bound {lo} m must be below the upper {hi} m")
            self.x_lo = self.parameter("x_lo", lo, "m", "friction acts above this relative position")
            self.x_hi = self.parameter("x_hi", hi, "m", "friction acts below this relative position")
            self.x = self.variable("x", "m", "relative position s_b - s_a")
            self.engaged = self.mode("engaged", 1.0, "1 while the friction acts (inside free_range)")
        else:
            self.engaged = sympy.Integer(1)

    def slip_force(self):
        # |v| = dirn·v within a slip mode (a mode, not Abs, so v ≈ 0 while stuck
        # generates no events); generated code maps an exp overflow at a trial
        # point against the slip direction to inf, which the solver rejects
        speed = self.dirn * self.v
        return (self.F_C + (self.F_S - self.F_C) * sympy.exp(-3 * speed / self.V_S)) * self.dirn + self.F_V * self.v

    def equations(self):
        stuck, engaged = self.stuck, self.engaged
        law = stuck * der(self.v) + (1 - stuck) * (self.f - self.slip_force())
        eqs = [
            sympy.Eq(self.v, der(self.flange_b.s) - der(self.flange_a.s)),
            # each mode's branch is consistent on its own (m/s² resp. N); the
            # mode-weighted sum is not, so this one equation skips the unit check
            Equation(
                engaged * law + (1 - engaged) * self.f,
                sympy.Integer(0),
                "stick (dv/dt = 0) or slip (Stribeck force); no force when disengaged",
                check_units=False,
            ),
            sympy.Eq(self.flange_b.f, self.f),
            sympy.Eq(self.flange_a.f, -self.f),
        ]
        if self.free_range:
            eqs.append(sympy.Eq(self.x, self.flange_b.s - self.flange_a.s))
        return eqs

    def events(self):
        stuck, F_S, f, engaged = self.stuck, self.F_S, self.f, self.engaged

        def break_away(ctx):
            direction = 1.0 if ctx[f] > 0 else -1.0  # read the sticking force before leaving the mode
            ctx.set_mode(stuck, 0.0)
            ctx.set_mode(self.dirn, direction)

        def velocity_zero(ctx):
            hold = ctx.value_with(f, {stuck: 1.0})  # the force sticking would need
            if not math.isfinite(hold):
                hold = -ctx[self.dirn] * math.inf  # sticking impossible (e.g. both flanges prescribed)
            if abs(hold) <= ctx[F_S]:
                ctx.set_mode(stuck, 1.0)
                ctx.set_state(self.v, 0.0)  # stick exactly (the root is located to tolerance)
            else:  # slip on, in the direction the unbalanced force drives
                ctx.set_mode(self.dirn, 1.0 if hold > 0 else -1.0)

        def engage(ctx):  # entering the free range: slipping in the direction of motion
            ctx.set_mode(engaged, 1.0)
            ctx.set_mode(stuck, 0.0)
            ctx.set_mode(self.dirn, 1.0 if ctx[self.v] >= 0 else -1.0)

        def disengage(ctx):
            ctx.set_mode(engaged, 0.0)
            ctx.set_mode(stuck, 0.0)

        def initial_mode(ctx):
            v = ctx[self.v]
            if self.free_range and not ctx[self.x_lo] < ctx[self.x] < ctx[self.x_hi]:
                disengage(ctx)
            elif v != 0.0:  # moving at the start: slipping in the direction of motion
                ctx.set_mode(stuck, 0.0)
                ctx.set_mode(self.dirn, 1.0 if v > 0 else -1.0)
            elif ctx[stuck] == 1.0:
                hold = ctx[f]
                if not math.isfinite(hold) or abs(hold) > ctx[F_S]:  # cannot stick
                    ctx.set_mode(stuck, 0.0)
                    ctx.set_mode(self.dirn, -1.0 if hold < 0 else 1.0)

        events = [
            Event("initial mode", sympy.Integer(0), 0, initial_mode, at_start=True),
            Event("break away (+)", f - F_S, +1, break_away, active=stuck * engaged),
            Event("break away (-)", f + F_S, -1, break_away, active=stuck * engaged),
            # only a decelerating slip (dirn·v falling through 0) can end in sticking
            Event("velocity reversal", self.dirn * self.v, -1, velocity_zero, active=(1 - stuck) * engaged),
        ]
        if self.free_range:
            # leaving needs RANGE_HYSTERESIS beyond the bound: a part that lifts off its seat at
            # creep speed and sticks a few femtometres later would otherwise see x - x_lo
            # flip sign with the rounding of positions of order metres, and chatter
            x, lo, hi, eps = self.x, self.x_lo, self.x_hi, RANGE_HYSTERESIS
            events += [
                Event("enter free range (lower)", x - lo, +1, engage, active=1 - engaged),
                Event("enter free range (upper)", hi - x, +1, engage, active=1 - engaged),
                Event("leave free range (lower)", x - lo + eps, -1, disengage, active=engaged),
                Event("leave free range (upper)", hi - x + eps, -1, disengage, active=engaged),
            ]
        return events
