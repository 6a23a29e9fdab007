"""The evaluation plan: what the generated functions compute, in no particular language.

A :class:`Plan` holds the reduced model's evaluation sequence as statements
``target = expression`` (common subexpressions already extracted), the
forward-mode Jacobian along that sequence, the event indicators and every
model variable.  :meth:`Plan.functions` lays out the four generated functions
— right-hand side (or residual), Jacobian, indicators, values — as one list of
:class:`FunctionSpec`; the Python and C printers only format that list, so the
layout of the solver vectors is written once.  Parameters and modes are
arguments of every function: changing one never regenerates code.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import sympy

from ..expressions import product, reordered, total
from ..structure import Assign, ReducedModel, TornBlock
from ..symbols import t

Statement = tuple[sympy.Symbol, sympy.Basic]


@dataclass
class Layout:
    """Positions of every symbol in the solver vectors y = (states, tears), p and z."""

    states: list
    tears: list
    params: list
    modes: list

    @property
    def y(self) -> list:
        return self.states + self.tears


@dataclass
class FunctionSpec:
    """One generated function ``name(t, <inputs>, out)``.

    ``inputs``: (vector name, symbol prefix, length) of each vector argument, in
    argument order; its entries are unpacked as ``<prefix><k>``.  ``body``: the
    statements, in order.  ``results``: ``out[k] = results[k]``.
    """

    name: str
    inputs: list[tuple[str, str, int]]
    body: list[Statement]
    results: list[sympy.Basic]


@dataclass
class Pattern:
    """The Jacobian's non-zeros in compressed-column order, every diagonal entry included."""

    colptr: list[int]
    rowind: list[int]
    entries: list[tuple[int, int]] = field(default_factory=list)  # (row, column) of each value


def flat_assigns(sequence: Iterable[Assign | TornBlock]) -> Iterator[Assign]:
    """Every explicit assignment of an evaluation sequence, torn blocks' ones included."""
    for item in sequence:
        if isinstance(item, TornBlock):
            yield from item.assigns
        else:
            yield item


def print_names(layout: Layout, sequence: list) -> dict:
    """Printed name of every symbol the generated code reads or assigns."""
    names = {t: "t"}
    for prefix, group in (("y", layout.y), ("p", layout.params), ("z", layout.modes)):
        for k, s in enumerate(group):
            names[s] = f"{prefix}{k}"
    w = 0
    for a in flat_assigns(sequence):
        if a.var not in names:
            names[a.var] = f"w{w}"
            w += 1
    return names


def _extractable(e: sympy.Basic) -> bool:
    return isinstance(e, sympy.Expr) and bool(e.args) and not e.is_Number


def cse(exprs: list, prefix: str) -> tuple[list[Statement], list]:
    """Common subexpressions of ``exprs``: (statements ``prefix<k> = sub``, reduced exprs).

    Identical subtrees that occur more than once become temporaries, in one
    pass over the (hash-consed) trees: linear in their size, where sympy's
    ``cse`` searches for common sub-products and grows much faster.
    """
    counts: dict = {}

    def visit(e: sympy.Basic) -> None:
        stack = [e]
        while stack:
            node = stack.pop()
            if not node.args:
                continue
            seen = counts.get(node)
            counts[node] = 1 if seen is None else seen + 1
            if seen is None:
                stack.extend(node.args)

    for e in exprs:
        visit(e)
    if all(c == 1 for c in counts.values()):
        return [], list(exprs)
    statements: list[Statement] = []
    memo: dict = {}
    reduced = [_with_temporaries(e, counts, prefix, statements, memo) for e in exprs]
    return statements, reduced


def _with_temporaries(
    e: sympy.Basic, counts: dict, prefix: str, statements: list[Statement], memo: dict
) -> sympy.Basic:
    """``e`` with each subtree that ``counts`` saw more than once replaced by a temporary
    (its statement appended to ``statements``, inner ones first).  (A module function, not
    a recursive closure: that would be a reference cycle, freed only by the cyclic collector.)"""
    done = memo.get(e)
    if done is not None:
        return done
    if not e.args:
        return e
    new = _with_args(e, [_with_temporaries(a, counts, prefix, statements, memo) for a in e.args])
    if counts.get(e, 0) > 1 and _extractable(e):
        sym = sympy.Symbol(f"{prefix}{len(statements)}")
        statements.append((sym, new))
        new = sym
    memo[e] = new
    return new


def _with_args(e: sympy.Basic, args: list) -> sympy.Basic:
    """``e`` with some subtrees replaced by temporaries (distinct subtrees by distinct
    symbols: no terms or factors merge, a sum or product is only put in order again)."""
    if all(a is b for a, b in zip(args, e.args, strict=True)):
        return e
    if type(e) is sympy.Add or type(e) is sympy.Mul:
        return reordered(type(e), args)
    return e.func(*args, evaluate=False) if isinstance(e, sympy.Piecewise) else e.func(*args)


def derivative(expr: sympy.Basic, s: sympy.Symbol) -> sympy.Basic:
    """d expr / d s, by the sum, product, power and branch rules where they apply
    (sympy's ``diff`` for anything else): the rows of a large model are
    differentiated without building ``Derivative`` objects, each shared subtree
    once, and a Piecewise keeps its conditions as they are (sympy re-evaluates
    them, which is costly)."""
    return _Derivative(s)(expr)


class _Derivative:
    """d/ds of expressions, each shared subtree once.  (An object, not a recursive
    closure: a closure that calls itself is a reference cycle, which kept every
    derivative's memo alive until the cyclic garbage collector ran.)"""

    __slots__ = ("memo", "s")

    def __init__(self, s: sympy.Symbol) -> None:
        self.s = s
        self.memo: dict[sympy.Basic, sympy.Basic] = {}

    def __call__(self, e: sympy.Basic) -> sympy.Basic:
        done = self.memo.get(e)
        if done is None:
            done = self.memo[e] = _rule(e, self.s, self)
        return done


_ZERO, _ONE = sympy.Integer(0), sympy.Integer(1)


def _rule(e: sympy.Basic, s: sympy.Symbol, d: Callable[[sympy.Basic], sympy.Basic]) -> sympy.Basic:
    if not e.args:
        return _ONE if e == s else _ZERO
    if isinstance(e, sympy.Piecewise):
        branches = [(d(v), c) for v, c in e.args]
        return _ZERO if all(b == 0 for b, _ in branches) else sympy.Piecewise(*branches, evaluate=False)
    if not (e.is_Add or e.is_Mul or e.is_Pow):
        return sympy.diff(e, s) if e.has(s) else _ZERO
    ds = [d(a) for a in e.args]
    if all(x == 0 for x in ds):
        return _ZERO
    if e.is_Add:
        return total(*[x for x in ds if x != 0])
    if e.is_Mul:
        args, terms = e.args, []
        for i, x in enumerate(ds):
            if x != 0:
                terms.append(product(*args[:i], *args[i + 1 :]) if x == 1 else product(*args[:i], x, *args[i + 1 :]))
        return total(*terms)
    base, n = e.args
    if ds[1] == 0:
        return sympy.Mul(n, sympy.Pow(base, n - 1), ds[0])
    return sympy.diff(e, s)


def _gradient(expr: sympy.Basic, grad: dict) -> dict:
    """{column: d expr / d y_column} through the gradients ``grad`` of its symbols."""
    terms: dict = {}
    # in name order, not set order (which follows the process's hash seed): the columns' order
    # decides how cse groups products, so it must not change between processes
    for s in sorted(expr.free_symbols, key=lambda x: x.name):
        if s in grad:
            ds = derivative(expr, s)
            if ds == 0:
                continue
            for k, gk in grad[s].items():
                terms.setdefault(k, []).append(ds if gk == 1 else product(ds, gk))
    out = {k: total(*ts) for k, ts in terms.items()}
    return {k: e for k, e in out.items() if e != 0}


class Plan:
    """What the generated functions compute, independent of the target language.

    ``names``: printed name of each solver-vector entry and assigned variable;
    ``statements``: per assigned variable, its cse temporaries and assignment;
    ``rows``: the Jacobian rows {column: expression}; ``indicators``: (value,
    activity guard or None); ``outputs``: every flat variable by name.
    """

    def __init__(self, reduced: ReducedModel, layout: Layout):
        self.layout = layout
        self.names = print_names(layout, reduced.sequence)
        self.assigns = list(flat_assigns(reduced.sequence))
        self._depends = {a.var: a.expr.free_symbols for a in self.assigns}
        self.n_states = len(layout.states)
        self.residuals = [r for item in reduced.sequence if isinstance(item, TornBlock) for r in item.residuals]
        self.derivs = [reduced.derivatives[s] for s in layout.states]
        self.statements = {}
        for i, a in enumerate(self.assigns):
            temps, (value,) = cse([a.expr], f"c{i}_")
            self.statements[a.var] = [*temps, (sympy.Symbol(self.names[a.var]), value)]
        self.indicators = [(r.indicator, None) for r in reduced.relations] + [
            (e.indicator, e.active) for e in reduced.events
        ]
        self.outputs = _outputs(reduced, self.names)
        self._jacobian: tuple[list[dict], list[Statement]] | None = None
        self._first: FunctionSpec | None = None
        self._functions: list[FunctionSpec] | None = None
        self._pattern: Pattern | None = None

    @property
    def rows(self) -> list[dict]:
        """The Jacobian rows {column: expression} (computed when first read)."""
        return self._gradients()[0]

    @property
    def grad_steps(self) -> list[Statement]:
        """The statements that compute the gradients of the sequence (computed when first read)."""
        return self._gradients()[1]

    def _gradients(self) -> tuple[list[dict], list[Statement]]:
        """(rows, gradient steps), computed once, when first needed: the C compiler can
        meanwhile compile what needs only the sequence (see :meth:`first`)."""
        if self._jacobian is None:
            grad, steps = self._forward_gradients(self.needed(self.derivs + self.residuals))
            rows = [grad[d] if d in grad else _gradient(sympy.sympify(d), grad) for d in self.derivs]
            self._jacobian = (rows + [_gradient(r, grad) for r in self.residuals], steps)
        return self._jacobian

    def _forward_gradients(self, keep: set) -> tuple[dict, list[Statement]]:
        """Gradients {symbol: {column: symbol}} of the assigned variables in ``keep``
        along the sequence, and the statements that compute them."""
        grad: dict = {s: {k: sympy.Integer(1)} for k, s in enumerate(self.layout.y)}
        steps: list[Statement] = []
        for i, a in enumerate(self.assigns):
            if a.var not in keep:
                continue
            grad[a.var] = {}
            entries = _gradient(a.expr, grad)
            temps, values = cse(list(entries.values()), f"d{i}_")
            steps += temps
            for k, e in zip(entries, values, strict=True):
                if not e.args:  # a number or a symbol: used as it is, no statement
                    grad[a.var][k] = e
                    continue
                sym = sympy.Symbol(f"g_{self.names[a.var]}_{k}")
                steps.append((sym, e))
                grad[a.var][k] = sym
        return grad, steps

    def needed(self, exprs: Iterable) -> set:
        """Assigned variables the given expressions depend on (transitively)."""
        need: set = set()
        stack = [s for e in exprs for s in sympy.sympify(e).free_symbols]
        while stack:
            sym = stack.pop()
            if sym in self._depends and sym not in need:
                need.add(sym)
                stack.extend(self._depends[sym])
        return need

    def body(self, targets: Iterable | None = None) -> list[Statement]:
        """Statements of the sequence, pruned to what ``targets`` need (all if None)."""
        keep = None if targets is None else self.needed(targets)
        return [st for a in self.assigns if keep is None or a.var in keep for st in self.statements[a.var]]

    def _gradient_body(self, jac: list) -> list[Statement]:
        """Statements of the sequence that the gradient steps and the Jacobian values ``jac`` read."""
        defined = {target for target, _ in self.grad_steps}
        reads = {s for _, e in self.grad_steps for s in e.free_symbols} | {s for e in jac for s in e.free_symbols}
        return self.body(reads - defined)

    def pattern(self) -> Pattern:
        """The Jacobian's pattern in compressed-column form, every diagonal entry
        included (the solver's iteration matrix is I − γJ); computed once."""
        if self._pattern is None:
            self._pattern = self._compressed_columns()
        return self._pattern

    def _compressed_columns(self) -> Pattern:
        n = len(self.layout.y)
        entries = {(i, k) for i, row in enumerate(self.rows) for k in row} | {(i, i) for i in range(n)}
        order = sorted(entries, key=lambda ik: (ik[1], ik[0]))
        colptr = [0] * (n + 1)
        for _, k in order:
            colptr[k + 1] += 1
        for k in range(n):
            colptr[k + 1] += colptr[k]
        return Pattern(colptr, [i for i, _ in order], order)

    def _inputs(self, derivatives: bool = False) -> list[tuple[str, str, int]]:
        lay = self.layout
        out = [("y", "y", len(lay.y))]
        if derivatives:
            out.append(("yp", "yp", self.n_states))
        return out + [("p", "p", len(lay.params)), ("z", "z", len(lay.modes))]

    def functions(self) -> list[FunctionSpec]:
        """The generated functions: rhs (ODE) or residual (DAE), jacobian (values in
        the order of :meth:`pattern`), indicators and values (every output)."""
        if self._functions is None:
            self._functions = self._layout_functions()
        return self._functions

    def first(self) -> FunctionSpec:
        """rhs (ODE) or residual (DAE), the first of :meth:`functions`: it needs the
        sequence only, not the Jacobian's gradients."""
        if self._first is None:
            f = [sympy.sympify(d) for d in self.derivs]
            body = self.body(self.derivs + self.residuals)
            if self.layout.tears:
                yp = [sympy.Symbol(f"yp{k}") for k in range(self.n_states)]
                results = [yp[k] - d for k, d in enumerate(f)] + list(self.residuals)
                self._first = FunctionSpec("residual", self._inputs(True), body, results)
            else:
                self._first = FunctionSpec("rhs", self._inputs(), body, f)
        return self._first

    def _layout_functions(self) -> list[FunctionSpec]:
        first = self.first()
        jac = [sympy.sympify(self.rows[i].get(k, 0)) for i, k in self.pattern().entries]
        # only the part of the sequence the gradients read (none for a model linear in y)
        jacobian = FunctionSpec("jacobian", self._inputs(), self._gradient_body(jac) + self.grad_steps, jac)
        guarded = [g if a is None else sympy.Piecewise((g, sympy.Ne(a, 0)), (1.0, True)) for g, a in self.indicators]
        indicators = FunctionSpec("indicators", self._inputs(), self.body(guarded), guarded)
        temps, values = cse([sympy.sympify(e) for e in self.outputs.values()], "o")
        values_fn = FunctionSpec("values", self._inputs(), self.body() + temps, values)
        return [first, jacobian, indicators, values_fn]


def _outputs(reduced: ReducedModel, names: dict) -> dict:
    """Every flat variable by name (a solver entry, an assigned variable or an
    observable), and the state derivatives that are assigned."""
    outputs = {}
    for v in reduced.flat.variables.values():
        if v.symbol in names:
            outputs[v.name] = v.symbol
        elif v.symbol in reduced.observables:
            outputs[v.name] = reduced.observables[v.symbol]
    for state, d in reduced.derivatives.items():
        if d in names:
            outputs[f"der({state.name})"] = d
    return outputs
