"""Classical bond-graph elements on a generic power bond.

A bond carries an effort e and a flow f; its power is e·f. Every element port is a
bond port with the across variable ``e`` and the through variable ``f``: connecting two
bond ports equates their efforts and makes their flows sum to zero, so a plain bond is a
connection of two ports and the flow of a port is positive *into* its element, as for
every bondsim port. ``orientation`` says where the half-arrow of each port's bond points:
"in" (power flows into the element when e·f > 0) or "out" (a source delivers power).

Elements: Se, Sf (and the modulated MSe, MSf), C, I, R (linear, or nonlinear from an
expression of the energy variable or the flow), TF and MTF, GY, ZeroJunction and
OneJunction. Each element takes a ``bond`` argument (a :class:`BondDomain`) that fixes the
units of effort and flow, so a mechanical bond graph is unit-checked like any model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import sympy

from bondsim.components.sources import prescribed, value_equation

from ..component import Component, Equation, Port
from ..domains import Domain
from ..symbols import der


@dataclass(frozen=True)
class BondDomain:
    """Units of a power bond: effort, flow and the derived quantities of its elements."""

    name: str
    effort: str
    flow: str
    displacement: str  # ∫f dt, the energy variable of a C
    momentum: str  # ∫e dt, the energy variable of an I
    compliance: str  # displacement per effort
    inertance: str  # momentum per flow
    resistance: str  # effort per flow
    domain: Domain = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        # one Domain instance per bond kind: connect() compares domains by identity
        port_domain = Domain(f"bond ({self.name})", "e", self.effort, "effort", "f", self.flow, "flow into the element")
        object.__setattr__(self, "domain", port_domain)


# generic: a dimensionless displacement q, so flow is 1/s, momentum s, inertance s², resistance s
GENERIC = BondDomain("generic", "1", "1/s", "1", "s", "1", "s^2", "s")
MECHANICAL = BondDomain("mechanical", "N", "m/s", "m", "N*s", "m/N", "kg", "N*s/m")
HYDRAULIC = BondDomain("hydraulic", "Pa", "m^3/s", "m^3", "Pa*s", "m^3/Pa", "Pa*s^2/m^3", "Pa*s/m^3")
THERMAL = BondDomain("thermal", "K", "W", "J", "K*s", "J/K", "K*s/W", "K/W")


def labelled(lhs: sympy.Expr, rhs, label: str, check_units: bool = True) -> Equation:
    """An equation with its description (printed in the LaTeX export)."""
    return Equation(lhs, sympy.sympify(rhs), label=label, check_units=check_units)


def constitutive(lhs: sympy.Expr, law: Callable | None, argument: sympy.Expr, linear: sympy.Expr) -> Equation:
    """lhs = law(argument), or the linear law; a user's law holds literal coefficients without
    units, so (as for a source's time expression) its equation is not dimension-checked."""
    if law is None:
        return labelled(lhs, linear, "constitutive law")
    return labelled(lhs, law(argument), "constitutive law (nonlinear)", check_units=False)


class BondElement(Component):
    """Base of every bond-graph element: its bond ports and their power orientation."""

    kind = ""  # "Se", "Sf", "C", "I", "R", "TF", "GY", "0", "1"

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.orientation: dict[str, str] = {}

    def bond_port(self, name: str, bond: BondDomain, orientation: str, description: str = ""):
        """Declare a bond port whose half-arrow points ``orientation`` ("in" or "out")."""
        self.orientation[name] = orientation
        port = self.port(name, bond.domain, description)
        setattr(self, name, port)
        return port


class _OnePort(BondElement):
    def __init__(self, name: str, bond: BondDomain, orientation: str) -> None:
        super().__init__(name)
        self.bond = bond
        self.p = self.bond_port("p", bond, orientation, "the element's bond")


class Se(_OnePort):
    """Effort source: imposes e = E on its bond.

    Parameters
    ----------
    E [effort]: imposed effort (a number; an expression of t or of model variables makes an MSe)

    Ports
    -----
    p (bond): power out of the source
    """

    kind = "Se"

    def __init__(self, name: str, E=0.0, bond: BondDomain = GENERIC) -> None:
        super().__init__(name, bond, "out")
        self.E = prescribed(self, E, "E", bond.effort, "imposed effort")

    def equations(self) -> list:
        return [value_equation(self.p.e, self.E, "imposed effort")]


class Sf(_OnePort):
    """Flow source: delivers the flow F into its bond.

    Parameters
    ----------
    F [flow]: delivered flow (a number; an expression makes an MSf)

    Ports
    -----
    p (bond): power out of the source
    """

    kind = "Sf"

    def __init__(self, name: str, F=0.0, bond: BondDomain = GENERIC) -> None:
        super().__init__(name, bond, "out")
        self.F = prescribed(self, F, "F", bond.flow, "delivered flow")

    def equations(self) -> list:
        return [value_equation(-self.p.f, self.F, "imposed flow")]


MSe, MSf = Se, Sf  # a modulated source is a source whose value is an expression


class C(_OnePort):
    """Capacitor (compliance): stores q = ∫f dt; e = q/C, or e = law(q) for a nonlinear C.

    Parameters
    ----------
    C [compliance]: compliance (unused when ``law`` is given)

    States
    ------
    q [displacement]: stored displacement (charge, volume, deflection)

    Ports
    -----
    p (bond): power into the element
    """

    kind = "C"

    def __init__(self, name: str, C: float = 1.0, q_start: float = 0.0, bond: BondDomain = GENERIC, law=None):
        super().__init__(name, bond, "in")
        self.C = self.parameter("C", C, bond.compliance, "compliance", positive=True)
        self.q = self.variable("q", bond.displacement, "stored displacement", start=float(q_start), state_priority=2)
        self.law: Callable | None = law

    def equations(self) -> list:
        return [
            labelled(der(self.q), self.p.f, "displacement balance"),
            constitutive(self.p.e, self.law, self.q, self.q / self.C),
        ]


class I(_OnePort):  # noqa: E742 - the bond-graph name of an inertance
    """Inertance: stores the momentum p = ∫e dt; f = p/I, or f = law(p) for a nonlinear I.

    Parameters
    ----------
    I [inertance]: inertance (mass, inductance)

    States
    ------
    momentum [momentum]: stored momentum (flux linkage, pressure momentum)

    Ports
    -----
    p (bond): power into the element
    """

    kind = "I"

    def __init__(self, name: str, I: float = 1.0, p_start: float = 0.0, bond: BondDomain = GENERIC, law=None):  # noqa: E741
        super().__init__(name, bond, "in")
        self.I = self.parameter("I", I, bond.inertance, "inertance", positive=True)
        self.momentum = self.variable(
            "momentum", bond.momentum, "stored momentum", start=float(p_start), state_priority=2
        )
        self.law: Callable | None = law

    def equations(self) -> list:
        return [
            labelled(der(self.momentum), self.p.e, "momentum balance"),
            constitutive(self.p.f, self.law, self.momentum, self.momentum / self.I),
        ]


class R(_OnePort):
    """Resistor: e = R·f, or e = law(f) for a nonlinear R; dissipates e·f ≥ 0.

    Parameters
    ----------
    R [resistance]: resistance (unused when ``law`` is given)

    Ports
    -----
    p (bond): power into the element
    """

    kind = "R"

    def __init__(self, name: str, R: float = 1.0, bond: BondDomain = GENERIC, law=None) -> None:
        super().__init__(name, bond, "in")
        self.R = self.parameter("R", R, bond.resistance, "resistance", nonnegative=True)
        self.law: Callable | None = law

    def equations(self) -> list:
        return [constitutive(self.p.e, self.law, self.p.f, self.R * self.p.f)]


class _TwoPort(BondElement):
    def __init__(self, name: str, bond_1: BondDomain, bond_2: BondDomain) -> None:
        super().__init__(name)
        self.p1 = self.bond_port("p1", bond_1, "in", "power in")
        self.p2 = self.bond_port("p2", bond_2, "out", "power out")
        self.bond_1, self.bond_2 = bond_1, bond_2

    def _modulus(self, value, unit: str):
        if isinstance(value, int | float) and not isinstance(value, bool):
            return self.parameter("ratio", value, unit, "modulus")
        return value  # an expression of model variables: a modulated element


class TF(_TwoPort):
    """Transformer: e1 = n·e2 and f2 = n·f1 (power conserving); a modulus expression makes an MTF.

    Parameters
    ----------
    ratio [e1/e2]: modulus n

    Ports
    -----
    p1 (bond): power in
    p2 (bond): power out
    """

    kind = "TF"

    def __init__(self, name: str, ratio=1.0, bond_1: BondDomain = GENERIC, bond_2: BondDomain | None = None):
        super().__init__(name, bond_1, bond_2 or bond_1)
        unit = f"({self.bond_1.effort})/({self.bond_2.effort})"
        self.ratio = self._modulus(ratio, "1" if self.bond_1 is self.bond_2 else unit)

    def equations(self) -> list:
        n = self.ratio
        return [labelled(self.p1.e, n * self.p2.e, "effort ratio"), labelled(-self.p2.f, n * self.p1.f, "flow ratio")]


MTF = TF


class GY(_TwoPort):
    """Gyrator: e1 = r·f2 and e2 = r·f1 (power conserving).

    Parameters
    ----------
    ratio [e1/f2]: gyrator modulus r

    Ports
    -----
    p1 (bond): power in
    p2 (bond): power out
    """

    kind = "GY"

    def __init__(self, name: str, ratio=1.0, bond_1: BondDomain = GENERIC, bond_2: BondDomain | None = None):
        super().__init__(name, bond_1, bond_2 or bond_1)
        self.ratio = self._modulus(ratio, f"({self.bond_1.effort})/({self.bond_2.flow})")

    def equations(self) -> list:
        r = self.ratio
        return [
            labelled(self.p1.e, r * -self.p2.f, "gyrator law 1"),
            labelled(self.p2.e, r * self.p1.f, "gyrator law 2"),
        ]


class _Junction(BondElement):
    def __init__(self, name: str, inputs: int = 1, outputs: int = 2, bond: BondDomain = GENERIC) -> None:
        super().__init__(name)
        if inputs + outputs < 2:
            from ..errors import ParameterError

            raise ParameterError(f"{name}: a junction needs at least two bonds, got {inputs} in + {outputs} out")
        self.bond = bond
        ins = [self.bond_port(f"in{k + 1}", bond, "in", "bond into the junction") for k in range(inputs)]
        outs = [self.bond_port(f"out{k + 1}", bond, "out", "bond out of the junction") for k in range(outputs)]
        self.signed = [(1, p) for p in ins] + [(-1, p) for p in outs]  # +1: power in along the bond

    def __getattr__(self, name: str) -> Port:
        """The junction's ports by name: ``junction.in1``, ``junction.out2``."""
        ports = self.__dict__.get("ports", {})
        if name in ports:
            return ports[name]
        raise AttributeError(f"{type(self).__name__} {self.__dict__.get('name')!r} has no port {name!r}")


class ZeroJunction(_Junction):
    """0-junction: one common effort; the flows into it sum to zero.

    Ports
    -----
    in1, in2, ... (bond): bonds pointing into the junction
    out1, out2, ... (bond): bonds pointing out of it
    """

    kind = "0"

    def equations(self) -> list:
        first = self.signed[0][1]
        same = [labelled(p.e, first.e, "common effort") for _, p in self.signed[1:]]
        return same + [labelled(sum(p.f for _, p in self.signed), 0, "flow balance")]


class OneJunction(_Junction):
    """1-junction: one common flow along the bonds; the efforts sum to zero (in minus out).

    Ports
    -----
    in1, in2, ... (bond): bonds pointing into the junction
    out1, out2, ... (bond): bonds pointing out of it
    """

    kind = "1"

    def equations(self) -> list:
        s0, first = self.signed[0]
        same = [labelled(s * p.f, s0 * first.f, "common flow") for s, p in self.signed[1:]]
        return same + [labelled(sum(s * p.e for s, p in self.signed), 0, "effort balance")]
