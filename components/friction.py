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

from bondsim import Equation, Event, ParameterError, der

from .interfaces import PartialCompliant

#: [m] how far beyond a free-range bound the friction lets go again (1 nm: far
#: below any seal's compliance, far above the rounding of positions of order metres)
RANGE_HYSTERESIS = 1e-9
#: [1] the Stribeck law's |v| is smoothed over this fraction of V_S (|v|_ε = √(v² + (ε·V_S)²)):
#: the slip force at v = 0 is F_S − 3ε·(F_S − F_C) (3e-8 of F_S − F_C below the stiction, still
#: five orders above the rounding of a force balance of 1e5 N), and it differs from eq. 38 by
#: (F_S − F_C)·1.5·ε²·V_S/|v| at speed |v| (1.5e-12 N at 1 mm/s for 1 kN and 10 mm/s)
STRIBECK_SMOOTHING = 1e-8


class KarnoppFriction(PartialCompliant):
    """Stick–slip friction between flange_a and flange_b (seed eq. 38).

    With ``free_range=(x_lo, x_hi)`` the friction acts only while x = s_b − s_a is
    strictly inside the range — outside it the part rests on a stop that carries the
    load (a separator piston on its seat), so stick and slip there are the stop's
    business, not the seal's.  ``stuck`` and ``direction`` give the initial modes.

    Parameters
    ----------
    F_S [N]: stiction force (≥ F_C)
    F_C [N]: Coulomb force
    F_V [N*s/m]: viscous coefficient
    V_S [m/s]: Stribeck velocity (> 0)
    x_lo [m]: friction acts above this relative position (with free_range)
    x_hi [m]: friction acts below this relative position (with free_range)

    States
    ------
    v [m/s]: relative velocity v_b − v_a (held by dv/dt = 0 while stuck)

    Variables
    ---------
    x [m]: relative position s_b − s_a
    f [N]: friction force on flange_b, opposing its motion (flange_a.f = −f)

    Modes
    -----
    stuck [1]: 1 while the flanges stick
    direction [1]: slip direction, ±1
    engaged [1]: 1 while the friction acts, inside free_range (with free_range)

    Ports
    -----
    flange_a (Translational): flange a (e.g. the housing)
    flange_b (Translational): flange b (e.g. the sliding part)
    """

    def __init__(
        self,
        name: str,
        F_S: float = 1000.0,
        F_C: float = 800.0,
        F_V: float = 0.0,
        V_S: float = 0.01,
        stuck: bool = True,
        direction: int = 1,
        free_range: tuple[float, float] | None = None,
    ):
        super().__init__(name)
        self.F_S = self.parameter("F_S", F_S, "N", "stiction force", nonnegative=True)
        self.F_C = self.parameter("F_C", F_C, "N", "Coulomb force", nonnegative=True)
        self.F_V = self.parameter("F_V", F_V, "N*s/m", "viscous coefficient", nonnegative=True)
        self.V_S = self.parameter("V_S", V_S, "m/s", "Stribeck velocity", positive=True)
        self.v = self.variable("v", "m/s", "relative velocity", start=0.0)
        self.stuck = self.mode("stuck", 1.0 if stuck else 0.0, "1 while the flanges stick")
        self.direction = self.mode("direction", 1.0 if direction >= 0 else -1.0, "slip direction", values=(-1.0, 1.0))
        self.engaged: sympy.Expr = sympy.Integer(1)  # the mode "engaged" with a free range
        self.free_range = None if free_range is None else self._declare_range(*free_range)
        self.check_parameters({k: info.value for k, info in self.parameters.items()})

    def check_parameters(self, values: dict[str, float]) -> None:
        """The relations between the parameters (also for a run's params=): F_C <= F_S [N], and
        x_lo < x_hi [m] with a free range; ParameterError else."""
        if values["F_C"] > values["F_S"]:
            raise ParameterError(
                f"{self.name}: Coulomb force F_C = {values['F_C']} N exceeds stiction F_S = {values['F_S']} N"
            )
        if "x_lo" in values and not values["x_lo"] < values["x_hi"]:
            raise ParameterError(
                f"{self.name}: free_range lower bound x_lo = {values['x_lo']} m must be below the upper "
                f"x_hi = {values['x_hi']} m"
            )

    def _declare_range(self, lo: float, hi: float) -> tuple[sympy.Symbol, sympy.Symbol]:
        if not lo < hi:
            raise ParameterError(f"{self.name}: free_range lower bound {lo} m must be below the upper {hi} m")
        self.x_lo = self.parameter("x_lo", lo, "m", "friction acts above this relative position")
        self.x_hi = self.parameter("x_hi", hi, "m", "friction acts below this relative position")
        self.engaged = self.mode("engaged", 1.0, "1 while the friction acts (inside free_range)")
        return self.x_lo, self.x_hi

    def slip_force(self) -> sympy.Expr:
        """Stribeck force (F_C + (F_S − F_C)·e^{−3|v|_ε/V_S})·direction + F_V·v [N].

        The slip direction is a mode (not sign(v), so v ≈ 0 while stuck generates no events).
        |v|_ε = √(v² + (ε·V_S)²) with ε = STRIBECK_SMOOTHING: the Stribeck decay is even in v,
        so a velocity against the slip direction (a slip that starts from v = 0 with the
        unbalanced force F − F_S ≈ 0, where rounding decides the first step's sign) meets a
        *smaller* force and turns back, instead of the law's mirror image e^{+3|v|/V_S} whose
        negative slope ran away until the exponential overflowed; and the law is smooth at
        v = 0, so a break-away starts with the unbalanced force ≥ (F_S − F_C)·3ε ≥ 0.
        """
        speed = sympy.sqrt(self.v**2 + (STRIBECK_SMOOTHING * self.V_S) ** 2)
        return (
            self.F_C + (self.F_S - self.F_C) * sympy.exp(-3 * speed / self.V_S)
        ) * self.direction + self.F_V * self.v

    def equations(self) -> list:
        stuck, engaged = self.stuck, self.engaged
        law = stuck * der(self.v) + (1 - stuck) * (self.f - self.slip_force())
        return [
            *super().equations(),
            Equation(self.v, self.relative_velocity(), "relative velocity"),
            # checked per mode: dv/dt = 0 [m/s^2] while stuck, f = F_slip [N] while slipping, f = 0 disengaged
            Equation(
                engaged * law + (1 - engaged) * self.f,
                0,
                "stick (dv/dt = 0) or slip (Stribeck force); no force when disengaged",
            ),
        ]

    def friction_free(self) -> dict[str, float]:
        """This friction at rest and carrying no force: slipping (mode stuck = 0) with stiction and
        Coulomb force zeroed [N], so its law is f = F_V·v, zero at rest, and its relative velocity
        zero [m/s].  Static equilibrium (bondsim.solve.equilibrium) finds the rest position with
        these, then lets it stick there."""
        return {"F_S": 0.0, "F_C": 0.0, "v": 0.0, "stuck": 0.0}

    # -- events --------------------------------------------------------------------------
    def _break_away(self, ctx) -> None:
        direction = 1.0 if ctx[self.f] > 0 else -1.0  # read the sticking force before leaving the mode
        ctx.set_mode(self.stuck, 0.0)
        ctx.set_mode(self.direction, direction)

    def _velocity_zero(self, ctx) -> None:
        hold = ctx.value_with(self.f, {self.stuck: 1.0})  # the force sticking would need
        if not math.isfinite(hold):
            hold = -ctx[self.direction] * math.inf  # sticking impossible (e.g. both flanges prescribed)
        if abs(hold) <= ctx[self.F_S]:
            ctx.set_mode(self.stuck, 1.0)
            ctx.set_state(self.v, 0.0)  # stick exactly (the root is located to tolerance)
        else:  # slip on, in the direction the unbalanced force drives
            ctx.set_mode(self.direction, 1.0 if hold > 0 else -1.0)

    def _engage(self, ctx) -> None:  # entering the free range: slipping in the direction of motion
        ctx.set_mode(self.engaged, 1.0)
        ctx.set_mode(self.stuck, 0.0)
        ctx.set_mode(self.direction, 1.0 if ctx[self.v] >= 0 else -1.0)

    def _disengage(self, ctx) -> None:
        ctx.set_mode(self.engaged, 0.0)
        ctx.set_mode(self.stuck, 0.0)

    def _initial_mode(self, ctx) -> None:
        v = ctx[self.v]
        if self.free_range is not None and not ctx[self.x_lo] < ctx[self.x] < ctx[self.x_hi]:
            self._disengage(ctx)
        elif v != 0.0:  # moving at the start: slipping in the direction of motion
            ctx.set_mode(self.stuck, 0.0)
            ctx.set_mode(self.direction, 1.0 if v > 0 else -1.0)
        elif ctx[self.stuck] == 1.0:
            hold = ctx[self.f]
            if not math.isfinite(hold) or abs(hold) > ctx[self.F_S]:  # cannot stick
                ctx.set_mode(self.stuck, 0.0)
                ctx.set_mode(self.direction, -1.0 if hold < 0 else 1.0)

    def events(self) -> list:
        stuck, F_S, f, engaged = self.stuck, self.F_S, self.f, self.engaged
        events = [
            Event("initial mode", sympy.Integer(0), 0, self._initial_mode, at_start=True),
            Event("break away (+)", f - F_S, +1, self._break_away, active=stuck * engaged),
            Event("break away (-)", f + F_S, -1, self._break_away, active=stuck * engaged),
            # only a decelerating slip (direction·v falling through 0) can end in sticking
            Event("velocity reversal", self.direction * self.v, -1, self._velocity_zero, active=(1 - stuck) * engaged),
        ]
        return events if self.free_range is None else events + self._range_events()

    def _range_events(self) -> list:
        # leaving needs RANGE_HYSTERESIS beyond the bound: a part that lifts off its seat at
        # creep speed and sticks a few femtometres later would otherwise see x - x_lo
        # flip sign with the rounding of positions of order metres, and chatter
        x, lo, hi, eps, engaged = self.x, self.x_lo, self.x_hi, RANGE_HYSTERESIS, self.engaged
        return [
            Event("enter free range (lower)", x - lo, +1, self._engage, active=1 - engaged),
            Event("enter free range (upper)", hi - x, +1, self._engage, active=1 - engaged),
            Event("leave free range (lower)", x - lo + eps, -1, self._disengage, active=engaged),
            Event("leave free range (upper)", hi - x + eps, -1, self._disengage, active=engaged),
        ]
