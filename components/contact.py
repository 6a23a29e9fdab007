"""One-sided contacts: elastic end-stops (seed eq. 42–43) and a tyre.

A contact pushes and never pulls.  Its force law (spring + damping, the damping
ramped in over a penetration Pd so the force starts from zero at contact) is
clipped at zero, as in Amesim's elastic contact: when the damping would make the
force pull during a separation, the contact lets go although the bodies still
overlap, and it takes hold again when the law gives a pushing force.  Contact
and release are located by events on two modes per contact side:
``inside`` (penetration > 0) and ``pressed`` (the law pushes: the force acts).
The law is evaluated only while ``inside``, so the exponential ramp never
overflows far from contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from bondsim import Component, Event, ParameterError, Translational, der
from bondsim.signals import table as _table


@dataclass(frozen=True)
class ContactSide:
    """One contact side: penetration = sign·(x − limit) [m]; ``law`` is the variable holding
    the pushing-force law [N] while ``inside`` (0 outside); ``pressed`` while it pushes."""

    label: str
    x: sympy.Symbol
    v: sympy.Symbol | None
    limit: sympy.Symbol
    sign: int
    law: sympy.Symbol
    inside: sympy.Symbol
    pressed: sympy.Symbol

    @property
    def penetration(self) -> sympy.Expr:
        return self.sign * (self.x - self.limit)

    def law_equation(self, spring: sympy.Expr, damping: sympy.Expr, ramp: sympy.Expr, rate: sympy.Expr) -> sympy.Eq:
        """law = spring + damping·(1 − e^(−pen/ramp))·rate while inside, else 0 (seed eq. 42 with
        rate = −V_rel: the penetration rate); evaluated only inside, so the ramp never overflows."""
        pushing = spring + damping * (1 - sympy.exp(-self.penetration / ramp)) * rate
        return sympy.Eq(self.law, sympy.Piecewise((pushing, self.inside > sympy.Rational(1, 2)), (0, True)))

    def force(self) -> sympy.Expr:
        """The clipped contact force [N]: the law while pressed, else 0."""
        return sympy.Piecewise((self.law, self.pressed > sympy.Rational(1, 2)), (0, True))


def contact_events(side: ContactSide) -> list[Event]:
    """Contact, release and re-contact events of one side (see the module docstring)."""
    inside, pressed, pen, law = side.inside, side.pressed, side.penetration, side.law

    def penetration(ctx) -> float:
        return side.sign * (ctx[side.x] - ctx[side.limit])

    def enter(ctx):
        ctx.set_mode(inside, 1.0)
        ctx.set_mode(pressed, 1.0)

    def leave(ctx):
        ctx.set_mode(inside, 0.0)
        ctx.set_mode(pressed, 0.0)

    def let_go(ctx):
        ctx.set_mode(pressed, 0.0)
        if penetration(ctx) <= 0.0:
            ctx.set_mode(inside, 0.0)

    def take_hold(ctx):  # (not when the penetration ends at the same instant)
        if ctx[inside] == 1.0 and penetration(ctx) > 0.0:
            ctx.set_mode(pressed, 1.0)

    def initial(ctx):
        # starting exactly at touch and closing in (a landing at t = 0): in contact, since a
        # zero-crossing that starts at its zero is never located
        pen0 = penetration(ctx)
        closing = side.v is not None and side.sign * ctx[side.v] > 0.0
        is_inside = pen0 > 0.0 or (pen0 == 0.0 and closing)
        pushes = ctx.value_with(law, {inside: 1.0}) > 0.0 or (pen0 == 0.0 and closing)
        ctx.set_mode(inside, 1.0 if is_inside else 0.0)
        ctx.set_mode(pressed, 1.0 if is_inside and pushes else 0.0)

    name = side.label
    return [
        Event(f"{name}: initial contact mode", sympy.Integer(0), 0, initial, at_start=True),
        Event(f"{name}: penetration rises above 0", pen, +1, enter, active=1 - inside),
        Event(f"{name}: penetration falls to 0", pen, -1, leave, active=inside),
        Event(f"{name}: contact force falls to 0", law, -1, let_go, active=pressed),
        Event(f"{name}: contact force rises above 0", law, +1, take_hold, active=inside * (1 - pressed)),
    ]


def _elastic(side: ContactSide, energy: sympy.Expr) -> sympy.Expr:
    """``energy`` [J] while the side pushes, else 0 (a contact's stored energy)."""
    return sympy.Piecewise((energy, side.pressed > sympy.Rational(1, 2)), (0, True))


class EndStop(Component):
    """Elastic, one-sided stops on the relative displacement x = s_b − s_a (seed eq. 42–43).

    Below x_min the stop pushes b up with F_min = Kb·(x_min − x) − Db·(1 − e^{−(x_min − x)/Pd})·v,
    above x_max it pushes b down with F_max = Kb·(x − x_max) + Db·(1 − e^{−(x − x_max)/Pd})·v
    (the damping sign at the upper stop chosen dissipative); each is clipped at zero, so
    f ≥ 0 below x_min and f ≤ 0 above x_max: a stop never pulls.

    Parameters
    ----------
    x_min [m]: lower limit
    x_max [m]: upper limit
    Kb [N/m]: contact stiffness
    Db [N*s/m]: contact damping
    Pd [m]: penetration for full damping

    Variables
    ---------
    x [m]: relative displacement s_b − s_a
    f [N]: contact force on flange_b (positive pushes b in +s)
    f_lower [N]: the lower stop's law while x < x_min (0 outside)
    f_upper [N]: the upper stop's law while x > x_max (0 outside), positive pushing b down

    Ports
    -----
    flange_a (Translational): reference body
    flange_b (Translational): body that meets the stops
    """

    def __init__(self, name, x_min=0.0, x_max=1.0, Kb=1e8, Db=1e5, Pd=1e-3):
        super().__init__(name)
        self.x_min = self.parameter("x_min", x_min, "m", "lower limit")
        self.x_max = self.parameter("x_max", x_max, "m", "upper limit")
        self.check_parameters({k: info.value for k, info in self.parameters.items()})
        self.Kb = self.parameter("Kb", Kb, "N/m", "contact stiffness", nonnegative=True)
        self.Db = self.parameter("Db", Db, "N*s/m", "contact damping", nonnegative=True)
        self.Pd = self.parameter("Pd", Pd, "m", "penetration for full damping", positive=True)
        self.flange_a = self.port("flange_a", Translational, "reference body")
        self.flange_b = self.port("flange_b", Translational, "body that meets the stops")
        self.x = self.variable("x", "m", "relative displacement s_b - s_a")
        self.f = self.variable("f", "N", "contact force on flange_b")
        # no velocity variable: it would alias a friction's relative velocity in parallel and
        # could take its place as the state, so the friction's exact re-stick (v := 0) was lost
        self.lower = ContactSide(
            "lower stop",
            self.x,
            None,
            self.x_min,
            -1,
            self.variable("f_lower", "N", "lower-stop law while x < x_min"),
            self.mode("lower_inside", 0.0, "1 while x < x_min"),
            self.mode("lower_pressed", 0.0, "1 while the lower stop pushes"),
        )
        self.upper = ContactSide(
            "upper stop",
            self.x,
            None,
            self.x_max,
            +1,
            self.variable("f_upper", "N", "upper-stop law while x > x_max"),
            self.mode("upper_inside", 0.0, "1 while x > x_max"),
            self.mode("upper_pressed", 0.0, "1 while the upper stop pushes"),
        )

    def check_parameters(self, values: dict[str, float]) -> None:
        """The limits in order, x_min < x_max [m] (also for a run's params=); ParameterError else."""
        if not values["x_min"] < values["x_max"]:
            raise ParameterError(
                f"{self.name}: lower limit x_min = {values['x_min']} m is not below the upper limit "
                f"x_max = {values['x_max']} m"
            )

    def stored_energy(self):
        """Elastic energy ½·Kb·penetration² of each stop while it pushes [J] (energy audit; a
        stop that lets go while still inside loses it: it counts as dissipated)."""
        return sum((_elastic(side, self.Kb * side.penetration**2 / 2) for side in (self.lower, self.upper)), 0)

    def equations(self):
        lower, upper = self.lower, self.upper
        v = der(self.flange_b.s) - der(self.flange_a.s)
        return [
            sympy.Eq(self.x, self.flange_b.s - self.flange_a.s),
            lower.law_equation(self.Kb * lower.penetration, self.Db, self.Pd, -v),
            upper.law_equation(self.Kb * upper.penetration, self.Db, self.Pd, v),
            sympy.Eq(self.f, lower.force() - upper.force()),
            sympy.Eq(self.flange_b.f, -self.f),
            sympy.Eq(self.flange_a.f, self.f),
        ]

    def events(self):
        return contact_events(self.lower) + contact_events(self.upper)


class Tyre(Component):
    """One-sided tyre between the ground (flange_a) and the axle (flange_b), with lift-off.

    Deflection δ = s_rel0 − (s_b − s_a) (positive when the axle is pressed towards the
    ground); the load is linear (k·δ) or a C² spline of a load–deflection table
    ``table=(deflections [m], loads [N])``, plus damping ramped in over ``ramp`` like an
    end-stop.  The force pushes the axle up and is clipped at zero: the ground never pulls.

    Parameters
    ----------
    k [N/m]: radial stiffness (linear law)
    d [N*s/m]: radial damping
    ramp [m]: deflection for full damping
    s_rel0 [m]: axle position relative to the ground at touch (δ = 0)

    Variables
    ---------
    x [m]: relative position s_b − s_a
    v [m/s]: relative velocity
    f [N]: ground force on the axle (≥ 0, pushes it in +s)
    f_law [N]: load + damping while deflected (0 otherwise)

    Ports
    -----
    flange_a (Translational): ground
    flange_b (Translational): axle
    """

    def __init__(self, name, k=2e6, d=2e3, ramp=5e-3, s_rel0=0.0, table=None):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "radial stiffness", nonnegative=True)
        self.d = self.parameter("d", d, "N*s/m", "radial damping", nonnegative=True)
        self.ramp = self.parameter("ramp", ramp, "m", "deflection for full damping", positive=True)
        self.s_rel0 = self.parameter("s_rel0", s_rel0, "m", "axle position at touch")
        self.table = table
        self.flange_a = self.port("flange_a", Translational, "ground")
        self.flange_b = self.port("flange_b", Translational, "axle")
        self.x = self.variable("x", "m", "relative position s_b - s_a")
        self.v = self.variable("v", "m/s", "relative velocity")
        self.f = self.variable("f", "N", "ground force on the axle")
        self.contact = ContactSide(
            "tyre",
            self.x,
            self.v,
            self.s_rel0,
            -1,
            self.variable("f_law", "N", "load + damping while deflected"),
            self.mode("inside", 0.0, "1 while the tyre is deflected"),
            self.mode("pressed", 0.0, "1 while the ground pushes"),
        )

    def load(self, deflection: sympy.Expr) -> sympy.Expr:
        """Spring load [N] at ``deflection`` [m]: k·δ, or the table's spline."""
        if self.table is None:
            return self.k * deflection
        deflections, loads = self.table
        return _table(deflections, loads, "N", f"{self.name}_load", arg=deflection, arg_unit="m")

    def stored_energy(self):
        """Elastic energy ½·k·δ² while the ground pushes [J] (energy audit; linear law only: a
        tabulated tyre books its whole work as dissipated until it lifts off)."""
        c = self.contact
        return None if self.table is not None else _elastic(c, self.k * c.penetration**2 / 2)

    def equations(self):
        c = self.contact
        return [
            sympy.Eq(self.x, self.flange_b.s - self.flange_a.s),
            sympy.Eq(self.v, der(self.flange_b.s) - der(self.flange_a.s)),
            c.law_equation(self.load(c.penetration), self.d, self.ramp, -self.v),
            sympy.Eq(self.f, c.force()),
            sympy.Eq(self.flange_b.f, -self.f),
            sympy.Eq(self.flange_a.f, self.f),
        ]

    def events(self):
        return contact_events(self.contact)
