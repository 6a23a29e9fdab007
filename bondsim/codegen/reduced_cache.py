"""The reduced structure in the code cache, keyed by a hash of the flat model.

A warm compile() of a model seen before skips the structural passes (alias
elimination, index reduction, BLT, tearing): the key is computed from the
flattened model — its equations, variables, modes, events and port variables,
with the source of the passes and of the code generator — and the entry holds
the ReducedModel (pickled, verified by its sha256 before it is read) and the key
of its generated code.  What belongs to the live component tree is not stored
but reconnected: the FlatModel itself, the events (their affects are Python
callables) and the implemented functions (tables, signals, opaque media), by
name.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import pickle
from typing import Any

import sympy

from ..flatten import FlatModel
from ..structure import ReducedModel
from . import cache

FORMAT = 2


def flat_key(flat: FlatModel) -> str:
    """sha256 over everything the structural passes read of ``flat``."""
    h = hashlib.sha256(f"bondsim-reduced-{FORMAT}-{cache.FORMAT}-{cache.sources_digest()}".encode())

    def add(*items: object) -> None:
        for item in items:
            h.update(cache.serial(item).encode() + b"\0")

    for eq in flat.equations:
        add(eq.lhs, eq.rhs, eq.origin)
    for v in flat.variables.values():
        add(v.name, v.symbol, v.state_priority)
    for p in flat.parameters.values():
        add(p.name, p.symbol)
    for m in flat.modes.values():
        add(m.name, m.symbol, m.values, m.initial)
    for ev in flat.events:
        add(ev.name, ev.indicator, ev.direction, ev.active, ev.origin, ev.at_start)
    for comp in flat.components.values():
        add(comp.path, sorted((p.name, p.domain.across, p.domain.through) for p in comp.ports.values()))
    return h.hexdigest()


def unevaluated(cls: type, args: tuple) -> sympy.Basic:
    """A sum, product, power, relation or applied function from its stored (canonical)
    arguments, without sympy's evaluation: what pickle rebuilds, equal to the expression
    that was stored."""
    return cls(*args, evaluate=False)


def unevaluated_sum(cls: type[sympy.Add] | type[sympy.Mul], args: tuple) -> sympy.Basic:
    """A sum or product from its stored arguments as sympy builds one from canonical
    arguments (``_from_args``: no sorting, no cache lookup)."""
    return cls._from_args(args)


# (applied functions include Piecewise, exp, Max ...: their arguments are their constructor's)
_UNEVALUATED = (sympy.Pow, sympy.core.relational.Relational, sympy.core.function.Application)


def unevaluated_logic(cls: type, args: tuple) -> sympy.Basic:
    """A conjunction, disjunction or negation from its stored (canonical) arguments."""
    return sympy.Basic.__new__(cls, *args)


class Pickler(pickle.Pickler):
    """Stores the flat model and implemented functions as references, resolved on loading."""

    def __init__(self, file: io.BytesIO, flat: FlatModel):
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.flat = flat

    def reducer_override(self, obj: object) -> Any:
        if isinstance(obj, (sympy.Add, sympy.Mul)):  # canonical already: rebuilt as they are
            return unevaluated_sum, (type(obj), obj.args)
        if isinstance(obj, _UNEVALUATED):
            return unevaluated, (type(obj), obj.args)
        if isinstance(obj, sympy.Basic) and type(obj) in (sympy.And, sympy.Or, sympy.Not):
            return unevaluated_logic, (type(obj), obj.args)
        return NotImplemented

    def persistent_id(self, obj: object) -> tuple | None:
        if obj is self.flat:
            return ("flat", "")
        if isinstance(obj, type) and issubclass(obj, sympy.Function) and hasattr(obj, "_imp_"):
            return ("function", obj.__name__)
        return None


class Unpickler(pickle.Unpickler):
    def __init__(self, data: bytes, flat: FlatModel):
        super().__init__(io.BytesIO(data))
        self.flat = flat
        self.table: dict | None = None

    def persistent_load(self, pid: tuple) -> object:
        kind, name = pid
        if kind == "flat":
            return self.flat
        if kind != "function":
            raise pickle.UnpicklingError(f"unknown reference {pid!r}")
        if self.table is None:
            self.table = _function_table(self.flat)
        return _find_function(self.table, name)


def _function_table(flat: FlatModel) -> dict:
    """{name: applied function} of the implemented functions in ``flat``."""
    exprs = [e for eq in flat.equations for e in (eq.lhs, eq.rhs)] + [ev.indicator for ev in flat.events]
    table: dict = {}
    for e in exprs:
        for f in sympy.sympify(e).atoms(sympy.Function):
            if hasattr(f, "_imp_"):
                table.setdefault(f.func.__name__, f)
    return table


def _find_function(table: dict, name: str, depth: int = 3) -> type:
    """The function class ``name``: in the table, or a partial derivative (of a
    derivative ...) of a function in it, as index reduction produced it."""
    frontier = list(table.values())
    for _ in range(depth + 1):
        if name in table:
            return table[name].func
        found = []
        for f in frontier:
            for i in range(1, len(f.args) + 1):
                try:
                    d = f.fdiff(i)
                except (TypeError, ValueError, IndexError, AttributeError, sympy.ArgumentIndexError):
                    continue
                for g in d.atoms(sympy.Function):
                    if hasattr(g, "_imp_") and g.func.__name__ not in table:
                        table[g.func.__name__] = g
                        found.append(g)
        frontier = found
    raise pickle.UnpicklingError(f"function {name!r} is not in this model")


def packed(reduced: ReducedModel, code_key: str) -> dict:
    """What an entry holds of ``reduced``: the structure without its events (they hold
    their affects, live callables; reconnected from the flat model), the events'
    rewritten indicators, and the key of the generated code."""
    structure = reduced.structure and dataclasses.replace(reduced.structure, events=[], start_rules=[])
    bare = dataclasses.replace(reduced, events=[], start_rules=[], structure=structure)
    return {"reduced": bare, "indicators": [e.indicator for e in reduced.events], "code_key": code_key}


def unpacked(state: dict, flat: FlatModel) -> ReducedModel:
    """The reduced model of an entry's ``state`` (see :func:`packed`), its events taken from ``flat``."""
    watched = [ev for ev in flat.events if not ev.at_start]
    events = [dataclasses.replace(ev, indicator=ind) for ev, ind in zip(watched, state["indicators"], strict=True)]
    start_rules = [ev for ev in flat.events if ev.at_start]
    stored = state["reduced"]
    structure = stored.structure and dataclasses.replace(stored.structure, events=events, start_rules=start_rules)
    return dataclasses.replace(stored, events=events, start_rules=start_rules, structure=structure)


def store(key: str, reduced: ReducedModel, code_key: str) -> None:
    """Keep ``reduced`` (and the key of its code) for the next compile of the same flat model."""
    if cache.cache_dir() is None:
        return
    out = io.BytesIO()
    try:
        Pickler(out, reduced.flat).dump(packed(reduced, code_key))
    except (pickle.PicklingError, TypeError, AttributeError):
        return  # something of the model cannot be stored: every compile runs the passes
    cache.write_entry(f"{key}.reduced", out.getvalue())


def load(key: str, flat: FlatModel) -> tuple[ReducedModel, str] | None:
    """(the reduced model of ``flat``, the key of its code) from the cache, or None.
    A damaged entry is discarded with a warning."""
    payload = cache.read_entry(f"{key}.reduced")
    if payload is None:
        return None
    try:
        state = Unpickler(payload, flat).load()
        return unpacked(state, flat), state["code_key"]
    except (pickle.UnpicklingError, EOFError, AttributeError, TypeError, ValueError, KeyError):
        return None
