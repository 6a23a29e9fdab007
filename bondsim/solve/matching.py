"""Initial equations prepared for the initial solve: residual functions and the
structural matching that decides which state each equation fixes.

An initial equation is written in the model's variables, ``der()`` of states
(or of their aliases) and parameters.  It depends structurally on the states its
variables are computed from (through the evaluation sequence and the torn
blocks).  Each equation frees one state not given in ``initial=``: a maximum
matching of equations to those states, preferring, in this order, a state of
the component that wrote the equation, a state the equation names directly, and
a state declared without a start value.  A component that fixes a derived
quantity (a gas chamber's mass from p = p0) therefore writes one initial
equation per state it means to fix (p = p0 and T = T0).
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import networkx as nx
import numpy as np
import sympy

from ..errors import StructureError
from ..structure import TornBlock
from ..symbols import der, t

_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_lock = threading.Lock()


def prepared(model: Any) -> InitialEquations:
    """The model's initial equations, prepared once per compiled model."""
    with _lock:
        if model not in _cache:
            _cache[model] = InitialEquations(model)
        return _cache[model]


def state_dependencies(reduced: Any) -> dict:
    """symbol → frozenset of the state symbols its value is computed from."""
    deps: dict = {s: frozenset([s]) for s in reduced.states}

    def of(symbols: Iterable) -> frozenset:
        return frozenset().union(*(deps.get(s, frozenset()) for s in symbols))

    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            exprs = [a.expr for a in item.assigns] + list(item.residuals)
            block = of(s for e in exprs for s in e.free_symbols)
            for v in list(item.tears) + [a.var for a in item.assigns]:
                deps[v] = block
        else:
            deps[item.var] = of(item.expr.free_symbols)
    for v, e in reduced.observables.items():
        deps[v] = of(e.free_symbols)
    return deps


class InitialEquations:
    """Residual functions, dependencies and matching of a model's initial equations."""

    def __init__(self, model: Any):
        reduced, flat = model.reduced, model.flat
        self.equations = list(flat.initial_equations)
        states = list(reduced.states)
        self.no_start = {s.name for s in states if getattr(flat.variables.get(s.name), "start", 0.0) is None}
        owner = {s.name: s.name.rsplit(".", 1)[0] if "." in s.name else "" for s in states}
        deps = state_dependencies(reduced)
        self.sources, self.depends, self.weights = [], [], []
        sides = []
        for eq in self.equations:
            lhs, rhs = (self._evaluable(model, e, eq) for e in (eq.lhs, eq.rhs))
            sides += [lhs, rhs]
            symbols = (lhs - rhs).free_symbols
            self.sources.append(self._sources(model, symbols))
            depends = {s.name for sym in symbols for s in deps.get(sym, ())}
            direct = {sym.name for sym in symbols if sym in deps and sym in set(states)}
            self.depends.append(depends)
            self.weights.append(
                {n: 4 * (owner[n] == eq.origin) + 2 * (n in direct) + (n in self.no_start) + 1 for n in depends}
            )
        self.candidates = frozenset().union(*self.depends)  # the states any equation could free
        # every side of every equation in one function of the symbols they use, [lhs0, rhs0, lhs1, ...]
        # (arguments: an instant's values first, then t and the parameters, so that a call at fixed t
        # and p passes the values picked from an array as one list)
        symbols = set().union(*(side.free_symbols for side in sides))
        sources = self._sources(model, symbols)
        order = sorted(range(len(sources)), key=lambda k: sources[k][0] != "v")  # (stable: by name within)
        by_name = sorted(symbols, key=lambda s: s.name)
        self._arguments = [sources[k] for k in order]
        self._sides = sympy.lambdify([by_name[k] for k in order], sides, modules="math")
        self._matchings: dict[frozenset[str], tuple] = {}  # given candidates -> (freed, unmatched)

    @staticmethod
    def _evaluable(model: Any, expr: Any, eq: Any) -> Any:
        """The expression in evaluable symbols: observables substituted, der() of a
        state replaced by the state's derivative."""
        reduced = model.reduced
        by_name = {v.name: v.symbol for v in model.flat.variables.values()}
        expr = sympy.sympify(expr).xreplace(reduced.observables)

        def derivative(arg: Any) -> Any:
            arg = arg.xreplace(reduced.observables)
            total = sympy.Integer(0)
            for sym in arg.free_symbols & set(by_name.values()):
                if sym not in reduced.derivatives:
                    raise StructureError(
                        f"initial equation {eq} ({eq.origin}): der({sym.name}) cannot be evaluated, "
                        f"{sym.name} is not a state of the reduced model; states are {model.states}",
                        [str(eq)],
                        [sym.name],
                    )
                total += sympy.diff(arg, sym) * reduced.derivatives[sym]
            return total

        return expr.replace(lambda e: isinstance(e, der), lambda e: derivative(e.args[0]))

    @staticmethod
    def _sources(model: Any, symbols: set) -> list[tuple[str, Any]]:
        """Where the value of each symbol (sorted by name) comes from: ("t", None), ("p", position
        in the parameter vector) or ("v", the variable's name among an instant's values)."""
        sources: list[tuple[str, Any]] = []
        for s in sorted(symbols, key=lambda s: s.name):
            if s == t:
                sources.append(("t", None))
            elif s in model.param_index:
                sources.append(("p", model.param_index[s]))
            else:
                sources.append(("v", s.name))
        return sources

    def side_table(self, t_now: float, values: Mapping[str, float], p: Any) -> np.ndarray:
        """(lhs, rhs) of every initial equation at one instant as rows of an array (``values``:
        every variable by name)."""
        args = [t_now if kind == "t" else p[key] if kind == "p" else values[key] for kind, key in self._arguments]
        return np.fromiter(self._sides(*args), dtype=float, count=2 * len(self.equations)).reshape(-1, 2)

    def side_function(self, t_now: float, p: Any, index: Mapping[str, int]) -> Callable[[np.ndarray], list]:
        """The sides of every initial equation, [lhs0, rhs0, lhs1, ...], at a fixed time and
        parameter vector as a function of an instant's values as an array (``index``: variable
        name -> position in it)."""
        fixed = [t_now if kind == "t" else p[key] for kind, key in self._arguments if kind != "v"]
        positions = np.array([index[key] for kind, key in self._arguments if kind == "v"], dtype=np.intp)
        evaluate = self._sides

        def sides(values: np.ndarray) -> list:
            return evaluate(*values[positions].tolist(), *fixed)  # (as Python floats)

        return sides

    def all_sides(self, t_now: float, values: Mapping[str, float], p: Any) -> list[tuple[float, float]]:
        """(lhs, rhs) of every initial equation at one instant (``values``: every variable by name)."""
        return [(float(lhs), float(rhs)) for lhs, rhs in self.side_table(t_now, values, p).tolist()]

    def label(self, k: int) -> str:
        eq = self.equations[k]
        return f"'{eq}' ({eq.origin})" if eq.origin else f"'{eq}'"

    def match(self, given: set[str]) -> tuple[list[str], list[int]]:
        """(the states the equations free, aligned with the matched equations;
        the indices of equations left without a free state).  The matching depends only on
        which of the candidate states are given, so it is computed once per such set (a sweep
        or a drop test from touchdown starts every run from the same given states)."""
        key = frozenset(self.candidates.intersection(given))
        found = self._matchings.get(key)
        if found is None:
            found = self._matchings[key] = self._match(key)
        freed, unmatched = found
        return list(freed), list(unmatched)

    def _match(self, given: frozenset[str]) -> tuple[tuple[str, ...], tuple[int, ...]]:
        graph = nx.Graph()
        for k, weights in enumerate(self.weights):
            graph.add_node(("eq", k))
            for name, w in weights.items():
                if name not in given:
                    graph.add_edge(("eq", k), ("state", name), weight=w)
        pairs = nx.max_weight_matching(graph, maxcardinality=True)
        freed = {}
        for a, b in pairs:
            eq, st = (a, b) if a[0] == "eq" else (b, a)
            freed[eq[1]] = st[1]
        unmatched = tuple(k for k in range(len(self.equations)) if k not in freed)
        return tuple(freed[k] for k in sorted(freed)), unmatched
