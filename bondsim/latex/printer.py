"""sympy's LaTeX printer with bondsim's names, readable numbers and readable mode logic.

- every symbol prints through a :class:`~bondsim.latex.names.LatexNamer`; ``der(x)`` as a dot;
- integral floats become integers before printing (``1.0·m`` → ``m``, ``−1.0·d`` → ``−d``) and
  the others print rounded to :data:`~bondsim.latex.names.SIGNIFICANT_DIGITS` digits;
- a ``Piecewise`` prints as ``cases`` with the condition in logic (∧, ∨, ¬) over named states.

Mode conditions arrive in two encodings from the structural passes, and both are recognised:
an event-generating relation replaced by its mode, ``z_k > 1/2`` (``bondsim.structure.relations``),
prints as the relation itself (``x < x_min``); a mode-split block's case of a discrete mode m
taking value c, ``(m − c)² < 1/4`` (``bondsim.structure.blt``), prints as the named state (``stuck``,
``¬ engaged``, ``direction = −1``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import sympy
from sympy.core.function import UndefinedFunction
from sympy.core.relational import Relational
from sympy.logic.boolalg import BooleanFunction, simplify_logic
from sympy.printing.latex import LatexPrinter

from ..symbols import der
from .names import LatexNamer, escape_mathrm, float_latex, split_der

__all__ = ["ModeState", "Printer", "make_printer", "model_namer", "model_parts", "piecewise_pieces", "tidy"]

_HALF, _QUARTER = sympy.Rational(1, 2), sympy.Rational(1, 4)
#: simplify a condition's logic only up to this many distinct atoms (simplify_logic is exponential)
_MAX_LOGIC_ATOMS = 6


def tidy(expr: Any) -> Any:
    """``expr`` with every integral Float below 10⁶ replaced by its Integer (sympy then folds ``1·x``
    to ``x``); larger ones stay floats, printed as ``m × 10^e``."""
    if not isinstance(expr, sympy.Basic):
        return expr
    floats = {f: sympy.Integer(int(f)) for f in expr.atoms(sympy.Float) if float(f).is_integer() and abs(f) < 1e6}
    return expr.xreplace(floats) if floats else expr


def piecewise_pieces(expr: sympy.Piecewise) -> list[tuple[Any, Any]]:
    """(value, condition) pairs, a Piecewise in the last ("otherwise") branch spliced in."""
    pieces = list(expr.args)
    while pieces and pieces[-1][1] is sympy.true and isinstance(pieces[-1][0], sympy.Piecewise):
        pieces = pieces[:-1] + list(pieces[-1][0].args)
    return pieces


class ModeState:
    """One atom of a condition: the relation ``indicator > 0`` (or ``≥``) of an event-generating
    relation, a discrete mode taking one of its values, or a plain relation.  ``bound`` (and
    ``negated_bound``) of a plain relation with a numeric side: (expression, "lower"/"upper",
    value, strict), so that ``x ≥ 1 ∧ x > 0`` prints as ``x ≥ 1``."""

    def __init__(self, tex: str, negated_tex: str):
        self.tex, self.negated_tex = tex, negated_tex
        self.bound: tuple | None = None
        self.negated_bound: tuple | None = None


def _bound(rel: Any) -> tuple | None:
    if not rel.rhs.is_number:
        return None
    if isinstance(rel, (sympy.StrictGreaterThan, sympy.GreaterThan)):
        return rel.lhs, "lower", float(rel.rhs), isinstance(rel, sympy.StrictGreaterThan)
    if isinstance(rel, (sympy.StrictLessThan, sympy.LessThan)):
        return rel.lhs, "upper", float(rel.rhs), isinstance(rel, sympy.StrictLessThan)
    return None


def _operand_bound(a: Any, states: Mapping[sympy.Symbol, ModeState]) -> tuple | None:
    negated = isinstance(a, sympy.Not)
    state = states.get(a.args[0] if negated else a)
    if state is None:
        return None
    return state.negated_bound if negated else state.bound


def operands(expr: Any, states: Mapping[sympy.Symbol, ModeState]) -> list:
    """The operands of an ∧ (∨) in print order, without bounds another operand implies (is
    implied by) on the same expression: ``x ≥ 1 ∧ x > 0`` keeps ``x ≥ 1``."""
    conjunction = isinstance(expr, sympy.And)
    best: dict[tuple, tuple[tuple, Any]] = {}
    for a in expr.args:
        bound = _operand_bound(a, states)
        if bound is None:
            continue
        target, kind, value, strict = bound
        rank = (value if kind == "lower" else -value, strict)  # how restrictive the bound is
        if (target, kind) not in best or (rank > best[target, kind][0]) == conjunction:
            best[target, kind] = (rank, a)
    kept = {a for _, a in best.values()}
    args = [a for a in expr.args if _operand_bound(a, states) is None or a in kept]
    return sorted(args, key=sympy.default_sort_key)


class Printer(LatexPrinter):
    """LaTeX of bondsim expressions.

    ``namer``: LaTeX of every flat name; ``relations``: mode symbol → its Relation
    (``indicator``, ``strict``); ``mode_values``: discrete mode symbol → the values it takes;
    ``parameters``: flat parameter names (a relation is written with its varying side first).
    """

    def __init__(
        self,
        namer: LatexNamer,
        relations: Iterable[Any] = (),
        mode_values: Mapping[sympy.Symbol, tuple] | None = None,
        parameters: Iterable[str] = (),
        **settings: Any,
    ):
        super().__init__(settings)
        self.namer = namer
        self.parameters = set(parameters)
        self.relations = {r.mode: r for r in relations}
        self.mode_values = dict(mode_values or {})

    # -- atoms ---------------------------------------------------------------------------------
    def _print(self, expr: Any, **kwargs: Any) -> str:
        if isinstance(expr, der):  # before der._latex, which would put the dot over the subscript
            return self._print_der(expr, kwargs.get("exp"))
        return super()._print(expr, **kwargs)

    def _print_Symbol(self, expr: sympy.Symbol, style: str = "plain") -> str:
        return self.namer.name(expr.name)

    _print_Dummy = _print_Symbol

    def _print_Float(self, expr: sympy.Float) -> str:
        return float_latex(float(expr))

    def _print_der(self, expr: der, exp: str | None = None) -> str:
        inner, n = expr, 0
        while isinstance(inner, der):
            inner, n = inner.args[0], n + 1
        if isinstance(inner, sympy.Symbol):
            tex = self.namer.name(LatexNamer.der_name(inner.name, n))
        elif n > 1:
            tex = rf"\frac{{d^{{{n}}}}}{{dt^{{{n}}}}}\left({self._print(inner)}\right)"
        else:
            tex = rf"\frac{{d}}{{dt}}\left({self._print(inner)}\right)"
        return rf"\left({tex}\right)^{{{exp}}}" if exp is not None else tex

    def _print_Function(self, expr: Any, exp: str | None = None) -> str:
        func = expr.func
        if not (hasattr(func, "bondsim_unit") or hasattr(func, "_imp_") or isinstance(func, UndefinedFunction)):
            return super()._print_Function(expr, exp)
        name, n = func.__name__, 0
        if hasattr(func, "bondsim_unit"):  # a bondsim signal: _d / _dd suffixes are its derivatives
            while name.endswith(("_d", "_dd")) and len(name) > 3:
                k = 2 if name.endswith("_dd") else 1
                name, n = name[: -(k + 1)], n + k
        primes = "'" * n if n <= 3 else f"^{{({n})}}"
        args = ", ".join(self._print(a) for a in expr.args)
        tex = rf"\mathrm{{{escape_mathrm(name)}}}{primes}\left({args}\right)"
        return rf"\left({tex}\right)^{{{exp}}}" if exp is not None else tex

    # -- logic -----------------------------------------------------------------------------------
    def _print_Piecewise(self, expr: sympy.Piecewise) -> str:
        rows = [rf"{self._print(v)} & {self.condition(c)}" for v, c in piecewise_pieces(expr)]
        return r"\begin{cases} " + r" \\ ".join(rows) + r" \end{cases}"

    def condition(self, cond: Any) -> str:
        """``\\text{if } …`` of a Piecewise condition, or ``\\text{otherwise}``."""
        if cond is sympy.true:
            return r"\text{otherwise}"
        return r"\text{if } " + self.logic(cond)

    def logic(self, cond: Any) -> str:
        """A Boolean condition over relations and modes as ∧/∨/¬ of named states."""
        simple, states = self._simplified(cond)
        return self._print_logic(simple, states)

    def logic_parts(self, cond: Any) -> tuple[list[str], str]:
        """The top-level operands of a condition and their operator (``\\wedge`` or ``\\vee``)."""
        simple, states = self._simplified(cond)
        if not isinstance(simple, (sympy.And, sympy.Or)):
            return [self._print_logic(simple, states)], ""
        kind = type(simple).__name__
        parts = [self._print_logic(a, states, kind) for a in operands(simple, states)]
        return parts, r"\wedge" if kind == "And" else r"\vee"

    def _simplified(self, cond: Any) -> tuple[Any, dict]:
        """The condition over named-state symbols, its logic simplified."""
        states: dict[sympy.Symbol, ModeState] = {}
        replaced = cond.xreplace(self._atom_map(cond, states))
        if len(states) <= _MAX_LOGIC_ATOMS:
            replaced = simplify_logic(replaced)
        return replaced, states

    def _atom_map(self, cond: Any, states: dict) -> dict:
        """Relational atom → Boolean symbol (or its negation) of a named state."""
        keys: dict[tuple, sympy.Symbol] = {}
        mapping = {}
        for rel in sorted(cond.atoms(Relational), key=sympy.default_sort_key):
            key, negated, state = self._classify(rel)
            if key not in keys:
                keys[key] = sympy.Symbol(f"_state{len(keys)}")
                states[keys[key]] = state
            mapping[rel] = sympy.Not(keys[key]) if negated else keys[key]
        return mapping

    def _classify(self, rel: Relational) -> tuple[tuple, bool, ModeState]:
        """(key, negated, state) of one relational atom; ``key`` is shared by a state and its negation."""
        lhs, rhs = rel.lhs, rel.rhs
        if lhs in self.relations and rhs == _HALF:  # z_k > 1/2: the relation holds
            negated = isinstance(rel, (sympy.LessThan, sympy.StrictLessThan))
            return ("relation", lhs), negated, self._relation_state(self.relations[lhs])
        mode_value = self._mode_value(rel)
        if mode_value is not None:
            mode, value = mode_value
            values = self.mode_values.get(mode, (0.0, 1.0))
            if len(values) == 2:  # two-valued: one state and its negation
                return ("mode", mode), value == values[0], self._two_valued_state(mode, values)
            tex = rf"{self._print(mode)} = {self._print(tidy(sympy.Float(value)))}"
            return ("mode", mode, value), False, ModeState(tex, rf"{self._print(mode)} \neq {value:g}")
        negation = rel.negated
        state = ModeState(LatexPrinter._print(self, rel), LatexPrinter._print(self, negation))
        state.bound, state.negated_bound = _bound(rel), _bound(negation)
        return ("relational", rel), False, state

    def _mode_value(self, rel: Relational) -> tuple[sympy.Symbol, float] | None:
        """(m, c) when ``rel`` is ``(m − c)² < 1/4``, the mode-split encoding of ``m = c``."""
        if not (isinstance(rel, sympy.StrictLessThan) and rel.rhs == _QUARTER):
            return None
        base, exponent = rel.lhs.as_base_exp()
        modes = [m for m in base.free_symbols if m in self.mode_values]
        if exponent != 2 or len(modes) != 1:
            return None
        mode = modes[0]
        offset = sympy.expand(base - mode)
        if not offset.is_number:
            return None
        return mode, float(-offset)

    def _two_valued_state(self, mode: sympy.Symbol, values: tuple) -> ModeState:
        name = self._print(mode)
        lo, hi = values
        if (lo, hi) == (0.0, 1.0):  # a Boolean mode: its name is the state ("stuck", "engaged")
            return ModeState(name, rf"\neg\,{name}")
        lo_tex, hi_tex = (self._print(tidy(sympy.Float(v))) for v in (lo, hi))
        return ModeState(f"{name} = {hi_tex}", f"{name} = {lo_tex}")

    def _relation_state(self, relation: Any) -> ModeState:
        """``indicator > 0`` written with the variable side on the left: ``x > x_max``, ``x < x_min``."""
        terms = sympy.Add.make_args(tidy(relation.indicator))
        pos = sympy.Add(*[a for a in terms if not a.could_extract_minus_sign()])
        neg = -sympy.Add(*[a for a in terms if a.could_extract_minus_sign()])
        varying = {s for s in pos.free_symbols if s.name not in self.parameters}
        gt, ge, lt, le = (">", r"\geq", "<", r"\leq")
        if not varying and neg != 0:  # x_min − x > 0  →  x < x_min
            a, b = self._print(neg), self._print(pos)
            return ModeState(f"{a} {lt if relation.strict else le} {b}", f"{a} {ge if relation.strict else gt} {b}")
        a, b = self._print(pos), self._print(neg)
        return ModeState(f"{a} {gt if relation.strict else ge} {b}", f"{a} {le if relation.strict else lt} {b}")

    def relation_tex(self, relation: Any) -> str:
        """The relation of an event-generating mode, as the reader would write it."""
        return self._relation_state(relation).tex

    def _print_logic(self, expr: Any, states: Mapping[sympy.Symbol, ModeState], outer: str = "") -> str:
        if expr is sympy.true or expr is sympy.false:
            return rf"\text{{{'always' if expr is sympy.true else 'never'}}}"
        if isinstance(expr, sympy.Symbol):
            return states[expr].tex
        if isinstance(expr, sympy.Not) and isinstance(expr.args[0], sympy.Symbol):
            return states[expr.args[0]].negated_tex
        if isinstance(expr, (sympy.And, sympy.Or)):
            op = r" \wedge " if isinstance(expr, sympy.And) else r" \vee "
            kind = type(expr).__name__
            args = operands(expr, states)
            if len(args) == 1:
                return self._print_logic(args[0], states, outer)
            parts = [self._print_logic(a, states, kind) for a in args]
            tex = op.join(parts)
            return rf"\left({tex}\right)" if outer and outer != kind else tex
        if isinstance(expr, BooleanFunction):  # ITE, Xor, ... left unsimplified: spell out via NNF
            return self._print_logic(expr.to_nnf(), states, outer)
        return self._print(expr)


# ---------------------------------------------------------------------------------------------
# model access


def model_parts(model: Any) -> tuple[Any, Any]:
    """(flat, reduced or None) from a CompiledModel, ReducedModel or FlatModel."""
    reduced = getattr(model, "reduced", None)
    if reduced is None and hasattr(model, "sequence") and hasattr(model, "flat"):
        reduced = model
    flat = getattr(model, "flat", None) or (reduced.flat if reduced is not None else None)
    if flat is None and hasattr(model, "equations") and hasattr(model, "variables"):
        flat = model
    if flat is None:
        raise TypeError(f"to_latex() needs a CompiledModel, ReducedModel or FlatModel, got {type(model).__name__}")
    return flat, reduced


def _port_names(flat: Any) -> set[str]:
    out = set()
    for comp in flat.components.values():
        for p in comp.ports.values():
            prefix = f"{comp.path}.{p.name}" if comp.path else p.name
            out |= {f"{prefix}.{p.domain.across}", f"{prefix}.{p.domain.through}"}
    return out


def _reduced_exprs(reduced: Any) -> list:
    from ..structure import TornBlock

    exprs: list = []
    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            exprs += list(item.tears) + [a.var for a in item.assigns] + [a.expr for a in item.assigns]
            exprs += list(item.residuals)
        else:
            exprs += [item.var, item.expr]
    exprs += list(reduced.observables) + list(reduced.observables.values())
    exprs += list(reduced.states) + list(reduced.derivatives.values())
    exprs += [r.indicator for r in reduced.relations] + [e.indicator for e in reduced.events]
    exprs += [sympy.Symbol(d) for d in reduced.dummies]
    return exprs


def _der_orders(exprs: list) -> dict[str, int]:
    orders: dict[str, int] = {}
    for e in exprs:
        if not isinstance(e, sympy.Basic):
            continue
        for s in e.free_symbols:
            base, n = split_der(s.name)
            if n:
                orders[base] = max(orders.get(base, 0), n)
        for d in e.atoms(der):
            inner, n = d, 0
            while isinstance(inner, der):
                inner, n = inner.args[0], n + 1
            if isinstance(inner, sympy.Symbol):
                orders[inner.name] = max(orders.get(inner.name, 0), n)
    return orders


def model_namer(flat: Any, reduced: Any) -> LatexNamer:
    """The namer of every flat name (and derivative) of a model."""
    exprs = [x for eq in list(flat.equations) + list(flat.initial_equations) for x in (eq.lhs, eq.rhs)]
    exprs += [ev.indicator for ev in flat.events]
    if reduced is not None:
        exprs += _reduced_exprs(reduced)
    names = list(flat.variables) + list(flat.parameters) + list(flat.modes)
    return LatexNamer(names, _port_names(flat), _der_orders(exprs))


def make_printer(flat: Any, reduced: Any) -> Printer:
    """The printer of one model: its names, its relations and the values of its modes."""
    relations = list(reduced.relations) if reduced is not None else []
    mode_values = {r.mode: (0.0, 1.0) for r in relations}
    mode_values.update({m.symbol: tuple(m.values) for m in flat.modes.values()})
    return Printer(model_namer(flat, reduced), relations, mode_values, parameters=flat.parameters)
