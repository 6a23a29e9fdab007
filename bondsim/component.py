"""Components, ports, and hierarchical composition.

A component declares parameters, variables and ports in ``__init__`` and
returns its equations from ``equations()``.  Symbols are local and unique
(sympy Dummies) until the flattener gives them their dotted, namespaced names
(``strut.primary.gas.p``).  A component may contain subcomponents and
connections; a ``System`` is simply the top-level component.
"""

from __future__ import annotations

import copy
import dataclasses
import html
import keyword
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import sympy

from . import units
from .domains import Domain
from .errors import ConnectionError, EquationError, ParameterError, UnitError, did_you_mean
from .symbols import ParamInfo, VarInfo

ComponentT = TypeVar("ComponentT", bound="Component")  # add() returns what it was given

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _check_name(name: object, what: str) -> str:
    if not isinstance(name, str) or not _NAME.match(name) or keyword.iskeyword(name):
        raise ParameterError(f"{what} name {name!r} must be a Python identifier")
    return name


@dataclass
class Equation:
    """One equation ``lhs = rhs`` with its provenance.

    Both sides are numbers or sympy expressions.  The unit check derives each side's
    dimension from its symbols; ``rhs_unit`` declares the right side's unit instead, for a
    right side whose unit an API fixes rather than its symbols (a medium property with
    baked numeric constants: ``Equation(p, eos_p, rhs_unit="Pa")``), and the left side is
    checked against it.  ``check_units=False`` skips the check (a legacy exemption).
    """

    lhs: sympy.Expr
    rhs: sympy.Expr
    label: str = ""
    check_units: bool = True
    origin: str = ""
    rhs_unit: str | None = None

    def __post_init__(self) -> None:
        self.lhs, self.rhs = (
            _side(side, which, self.label) for side, which in ((self.lhs, "left"), (self.rhs, "right"))
        )
        if self.rhs_unit is not None:
            units.parse(self.rhs_unit)  # an unknown unit fails here, where the equation is written

    @property
    def residual(self) -> sympy.Expr:
        return self.lhs - self.rhs

    def xreplace(self, mapping: dict) -> Equation:
        return dataclasses.replace(self, lhs=self.lhs.xreplace(mapping), rhs=self.rhs.xreplace(mapping))

    def __str__(self) -> str:
        return f"{self.lhs} = {self.rhs}"


def _side(value: object, which: str, label: str) -> sympy.Expr:
    """A number or sympy expression as a sympy expression; EquationError for anything else."""
    try:
        expr = sympy.sympify(value, strict=True)
    except (sympy.SympifyError, TypeError, ValueError):
        expr = None
    if not isinstance(expr, sympy.Expr):
        where = f" of equation {label!r}" if label else ""
        raise EquationError(
            f"the {which} side{where} must be a number or a sympy expression, got {type(value).__name__} {value!r}"
        )
    return expr


def as_equation(item: object, origin: str = "") -> Equation:
    """``item`` (an Equation, a sympy.Eq, or an expression meaning ``expr = 0``) as an Equation with its origin."""
    if isinstance(item, Equation):
        if item.origin:
            return item
        out = copy.copy(item)  # (not dataclasses.replace: the sides were checked when item was made)
        out.origin = origin
        return out
    if isinstance(item, sympy.Equality):
        return Equation(item.lhs, item.rhs, origin=origin)
    if isinstance(item, sympy.Expr):
        return Equation(item, sympy.Integer(0), origin=origin)
    raise EquationError(
        f"{origin}: an equation must be a sympy.Eq, a sympy expression or an Equation, "
        f"got {type(item).__name__} {item!r}"
    )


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


def _si_bound(bound: float | None, unit: str, where: str) -> float | None:
    return None if bound is None else float(units.to_si(bound, unit, where))


class Port:
    """A connection point of one physical domain.

    Attributes are the domain's across and through variables by their domain
    names, e.g. ``flange.s`` and ``flange.f`` for translational ports.
    """

    def __init__(self, owner: Component, name: str, domain: Domain, description: str = ""):
        self.owner, self.name, self.domain, self.description = owner, name, domain, description
        self.across = owner.variable(
            f"{name}.{domain.across}", domain.across_unit, f"{domain.across_description} at {name}"
        )
        self.through = owner.variable(
            f"{name}.{domain.through}", domain.through_unit, f"{domain.through_description} at {name}"
        )
        setattr(self, domain.across, self.across)
        setattr(self, domain.through, self.through)

    def __getattr__(self, name: str) -> sympy.Symbol:
        # only reached for a missing attribute: the domain's variables are set in __init__
        if name.startswith("__") or "domain" not in self.__dict__:
            raise AttributeError(name)
        names = (self.domain.across, self.domain.through)
        raise AttributeError(
            f"{self.domain.name} port {self.name!r} has no variable {name!r}"
            + did_you_mean(name, names)
            + f" (it has {names[0]!r} and {names[1]!r})"
        )

    @property
    def path(self) -> str:
        return f"{self.owner.path}.{self.name}" if self.owner.path else self.name

    def __repr__(self) -> str:
        return f"<{self.domain.name} port {self.path}>"


class Component:
    """Base class of every model component.

    Subclasses call ``parameter``, ``variable``, ``port`` and ``add`` in
    ``__init__`` and override ``equations`` (and optionally ``events``,
    ``initial_equations``).

    ``template_equations = True`` on a class (set on the class itself; a subclass
    does not inherit it) says that its ``equations`` and ``initial_equations`` depend
    only on the symbols it declares, never on parameter values or other constructor
    arguments: the flattener then builds them once per class and renames them for
    every further instance with the same declared names (checked on the second).
    """

    template_equations = False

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
    def parameter(
        self,
        name: str,
        value: object,
        unit: str,
        description: str = "",
        *,
        min: float | None = None,
        max: float | None = None,
        positive: bool = False,
        nonnegative: bool = False,
    ) -> sympy.Symbol:
        """Declare a parameter and return its symbol.  ``positive`` means > 0.

        ``value`` is a number in ``unit`` or a pint Quantity.  A non-coherent unit
        (``"kN/mm"``, ``"bar"``, ``"L"``) is converted: the parameter holds the SI value
        in the coherent SI unit (10 kN/mm becomes 1e7 N/m), and so do ``min``/``max``.
        """
        _check_name(name, "parameter")
        self._check_new(name)
        where = f"{self.name}.{name}"
        si = self._unit(unit, where).si
        info = ParamInfo(name, 0.0, si, description, min=_si_bound(min, unit, where), max=_si_bound(max, unit, where))
        if positive:
            info.min, info.min_inclusive = 0.0, False
        elif nonnegative:
            info.min = 0.0
        info.value = info.check(units.to_si(value, unit, where), self.name)
        info.symbol = sympy.Dummy(name, real=True)
        self.parameters[name] = info
        return info.symbol

    def variable(
        self,
        name: str,
        unit: str,
        description: str = "",
        *,
        start: object = None,
        min: float | None = None,
        max: float | None = None,
        positive: bool = False,
        state_priority: int = 0,
        nominal: float | None = None,
    ) -> sympy.Symbol:
        """Declare a variable (an unknown function of time) and return its symbol.

        ``unit`` must be SI-coherent (``"m"``, ``"Pa"``, not ``"mm"``, ``"bar"``): the symbol
        stands for the SI value in the equations and in results, so a scaled unit is refused
        with a UnitError.  ``start`` (a number in ``unit`` or a pint Quantity) is the initial
        value or guess; it is validated here, under the name ``<name>_start``: finite, within
        ``min``/``max``, and > 0 with ``positive=True`` (which also sets the bound ``min = 0``).
        ``nominal`` (> 0, in ``unit``): the variable's error scale; as a state its absolute tolerance
        is rtol·nominal instead of the run's atol (bondsim.solve.segment.SolverOptions).
        """
        self._check_new(name)
        where = f"{self.name}.{name}"
        parsed = self._unit(unit, where)
        if not parsed.coherent:
            raise UnitError(
                f"{where}: variable unit {unit!r} is not SI-coherent (1 {unit} = {parsed.scale:g} {parsed.si}); "
                f"declare the variable in {parsed.si}: variables hold SI values in equations and results"
            )
        if positive:
            min = 0.0 if min is None else min
        if start is not None:
            start = self.check_start(name, units.to_si(start, unit, where), unit, min=min, max=max, positive=positive)
        if nominal is not None:
            nominal = ParamInfo(f"{name}_nominal", 0.0, unit, min=0.0, min_inclusive=False).check(nominal, self.name)
        info = VarInfo(name, unit, description, start, min, max, state_priority, nominal=nominal)
        info.symbol = sympy.Dummy(name.replace(".", "_"), real=True)
        self.variables[name] = info
        return info.symbol

    def check_start(
        self,
        name: str,
        value: object,
        unit: str,
        *,
        min: float | None = None,
        max: float | None = None,
        positive: bool = False,
    ) -> float:
        """Validated start value of variable ``name``; ParameterError naming ``<component>.<name>_start``."""
        rule = ParamInfo(f"{name}_start", 0.0, unit, f"start value of {name}", min=min, max=max)
        if positive and (min is None or min <= 0.0):
            rule.min, rule.min_inclusive = 0.0, False
        return rule.check(value, self.name)

    def _check_new(self, name: str) -> None:
        if name in self.variables or name in self.parameters:
            raise ParameterError(f"{self.name}: duplicate declaration {name!r}")

    @staticmethod
    def _unit(unit: str, where: str) -> units.Unit:
        try:
            return units.parse(unit)
        except UnitError as exc:
            raise UnitError(f"{where}: {exc}") from None

    def mode(
        self, name: str, initial: float, description: str = "", values: tuple[float, ...] = (0.0, 1.0)
    ) -> sympy.Symbol:
        """Declare a discrete mode variable switched by this component's events;
        ``values`` lists the values it can take."""
        m = Mode(name, float(initial), description, sympy.Dummy(name, real=True), tuple(values))
        self.modes[name] = m
        return m.symbol

    def port(self, name: str, domain: Domain, description: str = "") -> Port:
        _check_name(name, "port")
        p = Port(self, name, domain, description)
        self.ports[name] = p
        return p

    def add(self, child: ComponentT) -> ComponentT:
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

    def connect(self, *ports: Port | str) -> None:
        """Connect two or more ports into one connection set.

        A port is a Port object or its path relative to this component (``"spring.flange_a"``).
        """
        if len(ports) < 2:
            raise ConnectionError("connect() needs at least two ports")
        resolved: list[Port] = []
        for item in ports:
            p = self.find_port(item) if isinstance(item, str) else item
            if not isinstance(p, Port):
                raise ConnectionError(f"connect(): {p!r} is not a port")
            if p.owner is not self and p.owner.parent is not self:
                raise ConnectionError(
                    f"port {p.path} is neither a port of {self.name!r} nor of one of its direct subcomponents"
                )
            resolved.append(p)
        first = resolved[0]
        for p in resolved[1:]:
            if p.domain is not first.domain:
                raise ConnectionError(
                    f"cannot connect {first.path} ({first.domain.name}) to {p.path} ({p.domain.name})"
                )
        self.connections.append(tuple(resolved))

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

    def find(self, path: str) -> Component:
        """The subcomponent at a dotted path (``"strut.primary"``); ConnectionError with a hint if none."""
        comp: Component = self
        for part in path.split("."):
            if part not in comp.children:
                owner = comp.path or comp.name
                raise ConnectionError(
                    f"{owner!r} has no component {part!r}" + did_you_mean(part, comp.children)
                    if comp.children
                    else f"{owner!r} has no subcomponents (looking for {part!r})"
                )
            comp = comp.children[part]
        return comp

    def find_port(self, path: str) -> Port:
        """The port at a dotted path: ``"flange"`` (own port) or ``"spring.flange_a"``; hints if unknown."""
        head, _, port = path.rpartition(".")
        comp = self.find(head) if head else self
        if port not in comp.ports:
            owner = comp.path or comp.name
            raise ConnectionError(f"component {owner!r} has no port {port!r}" + did_you_mean(port, comp.ports))
        return comp.ports[port]

    def __getitem__(self, name: str) -> sympy.Symbol:
        """Symbol of a local parameter or variable by name."""
        if name in self.parameters:
            return self.parameters[name].symbol
        if name in self.variables:
            return self.variables[name].symbol
        raise KeyError(
            f"{self.name} has no parameter or variable {name!r}"
            + did_you_mean(name, [*self.parameters, *self.variables])
        )

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.path or self.name}>"

    def _repr_html_(self) -> str:
        """Notebook view: the component tree with each component's class and ports."""
        return f"<div><b>{html.escape(type(self).__name__)} {html.escape(self.name)}</b>{self._html_tree()}</div>"

    def _html_tree(self) -> str:
        items = []
        for child in self.children.values():
            ports = ", ".join(f"{p.name} ({p.domain.name})" for p in child.ports.values())
            label = f"<code>{html.escape(child.name)}</code> {html.escape(type(child).__name__)}"
            items.append(f"<li>{label} — {html.escape(ports)}{child._html_tree()}</li>")
        return f"<ul>{''.join(items)}</ul>" if items else ""
