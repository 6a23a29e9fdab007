"""Components, ports, and hierarchical composition.

A component declares parameters, variables and ports in ``__init__`` and
returns its equations from ``equations()``.  Symbols are local and unique
(sympy Dummies) until the flattener gives them their dotted, namespaced names
(``strut.primary.gas.p``).  A component may contain subcomponents and
connections; a ``System`` is simply the top-level component.
"""

from __future__ import annotations

import keyword
import re
from collections.abc import Callable
from dataclasses import dataclass, field

import sympy

from .domains import Domain
from .errors import ConnectionError, ParameterError
from .symbols import ParamInfo, VarInfo

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _check_name(name, what):
    if not isinstance(name, str) or not _NAME.match(name) or keyword.iskeyword(name):
        raise ParameterError(f"{what} name {name!r} must be a Python identifier")
    return name


@dataclass
class Equation:
    """One equation ``lhs = rhs`` with its provenance.

    ``check_units=False`` marks equations whose dimension is fixed by an API
    rather than by symbols (medium property functions with baked constants).
    """

    lhs: sympy.Expr
    rhs: sympy.Expr
    label: str = ""
    check_units: bool = True
    origin: str = ""

    @property
    def residual(self):
        return self.lhs - self.rhs

    def xreplace(self, mapping):
        return Equation(
            self.lhs.xreplace(mapping), self.rhs.xreplace(mapping), self.label, self.check_units, self.origin
        )

    def __str__(self):
        return f"{self.lhs} = {self.rhs}"


def as_equation(item, origin="") -> Equation:
    if isinstance(item, Equation):
        return item if item.origin else Equation(item.lhs, item.rhs, item.label, item.check_units, origin)
    if isinstance(item, sympy.Equality):
        return Equation(item.lhs, item.rhs, origin=origin)
    if isinstance(item, sympy.Expr):
        return Equation(item, sympy.Integer(0), origin=origin)
    raise TypeError(f"{origin}: an equation must be sympy.Eq, a sympy expression or Equation, got {item!r}")


@dataclass
class Mode:
    """A discrete variable (0/1 or small integer) switched by events."""

    name: str
    initial: float
    description: str = ""
    symbol: sympy.Symbol | None = field(default=None, repr=False)
    values: tuple = (0.0, 1.0)


@dataclass
class Event:
    """A zero-crossing event declared by a component.

    ``indicator`` crosses zero at the event; ``direction`` +1 (rising), -1
    (falling) or 0 (both).  ``affect(ctx)`` runs at the located event: it reads
    values with ``ctx[symbol]`` and may set modes with ``ctx.set_mode(symbol,
    value)`` or reset states with ``ctx.set_state(symbol, value)``.
    ``active`` (an expression of modes, optional) must be nonzero for the
    event to be watched.  ``at_start=True`` makes it an initial-mode rule: its
    affect runs once before integration (indicator unused).
    """

    name: str
    indicator: sympy.Expr
    direction: int = 0
    affect: Callable | None = None
    active: sympy.Expr | None = None
    origin: str = ""
    at_start: bool = False  # run the affect once at the start instead (consistent initial modes)


class Port:
    """A connection point of one physical domain.

    Attributes are the domain's across and through variables by their domain
    names, e.g. ``flange.s`` and ``flange.f`` for translational ports.
    """

    def __init__(self, owner: Component, name: str, domain: Domain, description=""):
        self.owner, self.name, self.domain, self.description = owner, name, domain, description
        self.across = owner.variable(
            f"{name}.{domain.across}", domain.across_unit, f"{domain.across_description} at {name}"
        )
        self.through = owner.variable(
            f"{name}.{domain.through}", domain.through_unit, f"{domain.through_description} at {name}"
        )
        setattr(self, domain.across, self.across)
        setattr(self, domain.through, self.through)

    @property
    def path(self):
        return f"{self.owner.path}.{self.name}" if self.owner.path else self.name

    def __repr__(self):
        return f"<{self.domain.name} port {self.path}>"


class Component:
    """Base class of every model component.

    Subclasses call ``parameter``, ``variable``, ``port`` and ``add`` in
    ``__init__`` and override ``equations`` (and optionally ``events``,
    ``initial_equations``).
    """

    def __init__(self, name: str):
        self.name = _check_name(name, "component")
        self.parent: Component | None = None
        self.parameters: dict[str, ParamInfo] = {}
        self.variables: dict[str, VarInfo] = {}
        self.modes: dict[str, Mode] = {}
        self.ports: dict[str, Port] = {}
        self.children: dict[str, Component] = {}
        self.connections: list[tuple[Port, ...]] = []

    # -- declarations -----------------------------------------------------
    def parameter(self, name, value, unit, description="", *, min=None, max=None, positive=False, nonnegative=False):
        """Declare a parameter and return its symbol.  ``positive`` means > 0."""
        _check_name(name, "parameter")
        if name in self.parameters or name in self.variables:
            raise ParameterError(f"{self.name}: duplicate declaration {name!r}")
        info = ParamInfo(name, 0.0, unit, description, min=min, max=max)
        if positive:
            info.min, info.min_inclusive = 0.0, False
        elif nonnegative:
            info.min = 0.0
        info.value = info.check(value, self.name)
        info.symbol = sympy.Dummy(name, real=True)
        self.parameters[name] = info
        return info.symbol

    def variable(self, name, unit, description="", *, start=None, min=None, max=None, state_priority=0):
        """Declare a variable (an unknown function of time) and return its symbol."""
        if name in self.variables or name in self.parameters:
            raise ParameterError(f"{self.name}: duplicate declaration {name!r}")
        info = VarInfo(name, unit, description, start, min, max, state_priority)
        info.symbol = sympy.Dummy(name.replace(".", "_"), real=True)
        self.variables[name] = info
        return info.symbol

    def mode(self, name, initial, description="", values=(0.0, 1.0)):
        """Declare a discrete mode variable switched by this component's events;
        ``values`` lists the values it can take."""
        m = Mode(name, float(initial), description, sympy.Dummy(name, real=True), tuple(values))
        self.modes[name] = m
        return m.symbol

    def port(self, name, domain: Domain, description=""):
        _check_name(name, "port")
        p = Port(self, name, domain, description)
        self.ports[name] = p
        return p

    def add(self, child: Component) -> Component:
        """Add a subcomponent; returns it."""
        if not isinstance(child, Component):
            raise ConnectionError(f"{self.name}: can only add components, got {child!r}")
        if child.name in self.children:
            raise ConnectionError(f"{self.path or self.name}: a component named {child.name!r} already exists")
        if child.parent is not None:
            raise ConnectionError(f"component {child.name!r} already belongs to {child.parent.name!r}")
        child.parent = self
        self.children[child.name] = child
        return child

    def connect(self, *ports: Port):
        """Connect two or more ports into one connection set."""
        if len(ports) < 2:
            raise ConnectionError("connect() needs at least two ports")
        for p in ports:
            if not isinstance(p, Port):
                raise ConnectionError(f"connect(): {p!r} is not a port")
            if p.owner is not self and p.owner.parent is not self:
                raise ConnectionError(
                    f"port {p.path} is neither a port of {self.name!r} nor of one of its direct subcomponents"
                )
        first = ports[0]
        for p in ports[1:]:
            if p.domain is not first.domain:
                raise ConnectionError(
                    f"cannot connect {first.path} ({first.domain.name}) to {p.path} ({p.domain.name})"
                )
        self.connections.append(tuple(ports))

    # -- behaviour (override) ---------------------------------------------
    def equations(self) -> list:
        return []

    def initial_equations(self) -> list:
        return []

    def events(self) -> list:
        return []

    # -- helpers ------------------------------------------------------------
    @property
    def path(self) -> str:
        if self.parent is None:
            return ""
        up = self.parent.path
        return f"{up}.{self.name}" if up else self.name

    def __getitem__(self, name):
        """Symbol of a local parameter or variable by name."""
        if name in self.parameters:
            return self.parameters[name].symbol
        if name in self.variables:
            return self.variables[name].symbol
        raise KeyError(f"{self.name} has no parameter or variable {name!r}")

    def __repr__(self):
        return f"<{type(self).__name__} {self.path or self.name}>"
