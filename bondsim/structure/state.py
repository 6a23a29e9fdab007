"""The records the structural passes share.

``SystemStructure`` is what every pass of :mod:`bondsim.structure.pipeline`
reads and returns: the residual equations with their origins, the unknowns,
the integer incidence graph with its variable↔derivative and
equation↔differentiated-equation maps, the event-generating relations with the
values their modes can take, the eliminated aliases and, once the last passes
have run, the states, the final matching and the evaluation sequence.
``ReducedModel`` is the view of the final structure that code generation reads.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, overload

import sympy

from ..expressions import difference
from .relations import Relation

if TYPE_CHECKING:
    from ..component import Event
    from ..flatten import FlatModel

ModeValues = dict[sympy.Symbol, tuple[float, ...]]


@dataclass
class Assign:
    """``var := expr`` — an explicitly solved variable."""

    var: sympy.Symbol
    expr: sympy.Expr
    origin: str = ""


@dataclass
class TornBlock:
    """A nonlinear algebraic block: ``tears`` are numeric unknowns, ``assigns``
    are explicit given the tears, and ``residuals`` must vanish."""

    tears: list[sympy.Symbol]
    assigns: list[Assign] = field(default_factory=list)
    residuals: list[sympy.Expr] = field(default_factory=list)
    origins: list[str] = field(default_factory=list)


SequenceItem = Assign | TornBlock


def der_symbol(x: sympy.Symbol) -> sympy.Symbol:
    """The symbol that stands for der(x) in the structural passes and generated code."""
    return sympy.Symbol(f"der({x.name})", real=True)


class Descriptions(Sequence[str]):
    """The descriptions of a structure's equations (``"origin: lhs = rhs"``), printed
    when first read: only error messages read them, and printing every equation of a
    large model costs more than some of the passes.

    An entry is a text or the index of an equation of the flat model ``flat``.
    """

    def __init__(self, flat: FlatModel, entries: Iterable[str | int]) -> None:
        self.flat = flat
        self.entries: list[str | int] = list(entries)

    @classmethod
    def of_flat(cls, flat: FlatModel) -> Descriptions:
        return cls(flat, range(len(flat.equations)))

    @overload
    def __getitem__(self, i: int) -> str: ...
    @overload
    def __getitem__(self, i: slice) -> list[str]: ...
    def __getitem__(self, i: int | slice) -> str | list[str]:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self.entries)))]
        entry = self.entries[i]
        if isinstance(entry, int):
            eq = self.flat.equations[entry]
            entry = self.entries[i] = f"{eq.origin}: {eq}"
        return entry

    def __len__(self) -> int:
        return len(self.entries)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    __hash__ = None  # type: ignore[assignment]

    def append(self, text: str) -> None:
        self.entries.append(text)

    def pick(self, indices: Iterable[int]) -> Descriptions:
        """The descriptions of the equations ``indices``, in that order (none printed)."""
        return Descriptions(self.flat, [self.entries[i] for i in indices])

    def copy(self) -> Descriptions:
        return Descriptions(self.flat, self.entries)


@dataclass
class SystemStructure:
    """Equations and unknowns of a model on their way from flat to index 1.

    Equation ``i`` is the residual ``equations[i] = 0``; it came from component
    ``origins[i]`` and is named ``descriptions[i]`` in errors (an equation that
    index reduction appended reads ``d^k/dt^k of [...]``).  Unknown ``j`` is
    ``variables[j]``.  The integer part (``incidence`` and the four maps) exists
    from the balance pass on: ``incidence[i]`` holds the unknowns equation ``i``
    contains, ``var_der[j]`` is the index of der(unknown j) (``var_base`` the
    inverse) and ``eq_der[i]`` the index of d/dt of equation i (``eq_base`` the
    inverse); ``None`` where there is none.  ``matching`` maps equations to
    unknowns: after Pantelides onto highest derivatives, after dummy-derivative
    selection onto ``unknowns`` (the algebraic unknowns and the state
    derivatives of the index-1 system), which ``sequence`` computes in BLT order.
    ``conflicts`` maps an equation to the consumed alias equations it contradicts,
    ``substitution`` is the alias substitution (with derivatives) applied to the
    equations and indicators, ``mode_values`` the values each mode can take.
    """

    flat: FlatModel
    equations: list[sympy.Expr]
    origins: list[str]
    descriptions: Descriptions
    variables: list[sympy.Symbol]
    derivatives: dict[sympy.Symbol, sympy.Symbol] = field(default_factory=dict)
    relations: list[Relation] = field(default_factory=list)
    mode_values: ModeValues = field(default_factory=dict)
    events: list[Event] = field(default_factory=list)
    start_rules: list[Event] = field(default_factory=list)
    observables: dict[sympy.Symbol, sympy.Expr] = field(default_factory=dict)
    substitution: dict[sympy.Symbol, sympy.Expr] = field(default_factory=dict)
    conflicts: dict[int, list[str]] = field(default_factory=dict)
    incidence: list[set[int]] = field(default_factory=list)
    var_der: list[int | None] = field(default_factory=list)
    var_base: list[int | None] = field(default_factory=list)
    eq_der: list[int | None] = field(default_factory=list)
    eq_base: list[int | None] = field(default_factory=list)
    priority: list[int] = field(default_factory=list)
    n_original: int = 0
    dummies: set[int] = field(default_factory=set)
    states: list[int] = field(default_factory=list)
    unknowns: list[int] = field(default_factory=list)
    matching: dict[int, int] = field(default_factory=dict)
    sequence: list[SequenceItem] = field(default_factory=list)

    @classmethod
    def from_flat(cls, flat: FlatModel) -> SystemStructure:
        """The starting record: the flat equations as residuals, the flat variables as unknowns."""
        return cls(
            flat,
            [difference(eq.lhs, eq.rhs) for eq in flat.equations],
            [eq.origin for eq in flat.equations],
            Descriptions.of_flat(flat),
            [v.symbol for v in flat.variables.values()],
            events=[ev for ev in flat.events if not ev.at_start],
            start_rules=[ev for ev in flat.events if ev.at_start],
        )

    def family(self, j: int) -> int:
        """The undifferentiated unknown that unknown ``j`` is a derivative of (or ``j``)."""
        base = self.var_base[j]
        while base is not None:
            j, base = base, self.var_base[base]
        return j

    def order(self, i: int) -> int:
        """How many times equation ``i`` is a derivative of an original equation."""
        k, base = 0, self.eq_base[i]
        while base is not None:
            k, base = k + 1, self.eq_base[base]
        return k

    def original(self, i: int) -> int:
        """The original equation that equation ``i`` was differentiated from (or ``i``)."""
        base = self.eq_base[i]
        while base is not None:
            i, base = base, self.eq_base[base]
        return i

    def highest(self, j: int) -> bool:
        """True if no derivative of unknown ``j`` appears in the system."""
        return self.var_der[j] is None

    @property
    def differentiated(self) -> list[int]:
        """Original equations that index reduction differentiated."""
        return [i for i in range(self.n_original) if self.eq_der[i] is not None]


@dataclass
class ReducedModel:
    """The index-1 system ready for code generation.

    states: state symbols (flat variables); derivatives: state → derivative
    symbol; sequence: Assign/TornBlock in evaluation order (computes every
    algebraic variable and every state derivative); observables: eliminated
    variable → expression; relations: zero-crossings of event-generating
    relations; events: component-declared events (indicators rewritten);
    dummies: names of dummy derivatives chosen by index reduction;
    differentiated: equations that index reduction differentiated;
    structure: the final SystemStructure (BLT order, matching, equation
    origins, dummy derivatives as indices).
    """

    flat: FlatModel
    states: list[sympy.Symbol]
    derivatives: dict[sympy.Symbol, sympy.Symbol]
    sequence: list[SequenceItem]
    observables: dict[sympy.Symbol, sympy.Expr]
    relations: list[Relation]
    events: list[Event]
    dummies: list[str] = field(default_factory=list)
    differentiated: list[str] = field(default_factory=list)
    names: dict[str, str] = field(default_factory=dict)
    start_rules: list[Event] = field(default_factory=list)
    structure: SystemStructure | None = field(default=None, repr=False)

    @classmethod
    def from_structure(cls, s: SystemStructure) -> ReducedModel:
        """The code-generation view of a structure that has been through every pass."""
        return cls(
            s.flat,
            [s.variables[j] for j in s.states],
            {s.variables[j]: s.variables[d] for j in s.states if (d := s.var_der[j]) is not None},
            s.sequence,
            s.observables,
            s.relations,
            s.events,
            sorted(s.variables[j].name for j in s.dummies),
            [f"{s.origins[i]}: {s.equations[i]} = 0" for i in s.differentiated],
            start_rules=s.start_rules,
            structure=s,
        )

    @property
    def dummy_derivatives(self) -> list[sympy.Symbol]:
        """The derivative unknowns that dummy-derivative selection made algebraic."""
        if self.structure is None:
            return [sympy.Symbol(d, real=True) for d in self.dummies]
        return sorted((self.structure.variables[j] for j in self.structure.dummies), key=str)

    @property
    def tears(self) -> list[sympy.Symbol]:
        return [v for item in self.sequence if isinstance(item, TornBlock) for v in item.tears]

    @property
    def is_ode(self) -> bool:
        return not self.tears

    @property
    def algebraics(self) -> list[sympy.Symbol]:
        out: list[sympy.Symbol] = []
        for item in self.sequence:
            if isinstance(item, Assign):
                out.append(item.var)
            else:
                out.extend(item.tears + [a.var for a in item.assigns])
        return out
