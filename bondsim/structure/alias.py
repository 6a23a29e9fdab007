"""Alias elimination: equations ``a = b``, ``a = -b`` and ``a = k`` (k free of
variables) are removed before anything else; the eliminated variable becomes an
observable.  Works with a signed union-find, so it is linear in model size.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import sympy

from ..expressions import contains, signed, substituted
from ..symbols import t
from .state import der_symbol

if TYPE_CHECKING:
    from ..flatten import FlatModel
    from .state import SystemStructure

__all__ = ["eliminate_aliases"]

# ("pair", a, b, sign) for a - sign*b = 0; ("const", a, k) for a = k
AliasForm = tuple[Any, ...]


def _signed_variable(term: sympy.Expr, variables: set[sympy.Symbol]) -> tuple[sympy.Symbol, int] | None:
    coeff, rest = term.as_coeff_Mul()
    if rest in variables and coeff in (1, -1):
        return rest, int(coeff)
    return None


def _alias_form(res: sympy.Expr, variables: set[sympy.Symbol], unknowns: set[sympy.Symbol]) -> AliasForm | None:
    """Classify a residual: ('pair', a, b, sign) for a - sign*b, ('const', a, k), or None."""
    if isinstance(res, sympy.Add) and len(res.args) == 2:
        first, second = (_signed_variable(term, variables) for term in res.args)
        if first and second:
            (a, ca), (b, cb) = first, second
            return ("pair", a, b, -ca * cb)  # ca*a + cb*b = 0 → a = -cb/ca b
        for term, other in ((first, res.args[1]), (second, res.args[0])):
            if term and not (other.free_symbols & unknowns) and not contains(other, t):
                return ("const", term[0], -other / term[1])
    elif res in variables:
        return ("const", res, sympy.Integer(0))
    elif isinstance(res, sympy.Mul):
        coeff, rest = res.as_coeff_Mul()
        if rest in variables and coeff != 0:
            return ("const", rest, sympy.Integer(0))
    return None


class _AliasSets:
    """Signed union-find over variables, with a fixed value per set where one is known.

    ``related`` collects, for each equation kept because it contradicts (or
    duplicates) alias equations already consumed, the indices of those.
    """

    def __init__(self, score: Callable[[sympy.Symbol], Any], unknowns: set[sympy.Symbol]) -> None:
        self.score = score
        self.unknowns = unknowns  # variables and derivative symbols
        self.parent: dict[sympy.Symbol, tuple[sympy.Symbol, int]] = {}
        self.const: dict[sympy.Symbol, sympy.Expr] = {}  # root -> value
        self.const_eq: dict[sympy.Symbol, int] = {}  # root -> equation that fixed it
        self.related: dict[int, list[int]] = {}
        self.consumed: set[int] = set()

    def find(self, v: sympy.Symbol) -> tuple[sympy.Symbol, int]:
        """Root of v and the sign s with v = s·root (compresses the path)."""
        sign, path = 1, []
        while v in self.parent:
            path.append(v)
            v, s = self.parent[v]
            sign *= s
        acc = sign
        for node in path:  # point every node of the path at the root
            s = self.parent[node][1]
            self.parent[node] = (v, acc)
            acc *= s
        return v, sign

    def join(self, i: int, a: sympy.Symbol, b: sympy.Symbol, sign: int) -> None:
        """Equation i says a = sign·b."""
        (ra, sa), (rb, sb) = self.find(a), self.find(b)
        if ra == rb:  # redundant or contradictory: kept for the balance check
            if ra in self.const:
                self.related[i] = [self.const_eq[ra]]
            return
        if ra in self.const and rb in self.const:
            self.related[i] = [self.const_eq[ra], self.const_eq[rb]]
            return
        keep, drop = (ra, rb) if self.score(ra) >= self.score(rb) else (rb, ra)
        if drop in self.const:
            keep, drop = drop, keep
        self.parent[drop] = (keep, sign * sa * sb)  # ra·sa = sign·rb·sb
        self.consumed.add(i)

    def fix(self, i: int, a: sympy.Symbol, k: sympy.Expr) -> None:
        """Equation i says a = k."""
        ra, sa = self.find(a)
        if ra in self.const:
            self.related[i] = [self.const_eq[ra]]
            return
        self.const[ra], self.const_eq[ra] = signed(sa, k), i
        self.consumed.add(i)

    def value(self, v: sympy.Symbol) -> sympy.Expr | None:
        """What v is replaced by (None if v stays an unknown)."""
        r, s = self.find(v)
        if r in self.const:
            return signed(s, self.const[r])
        return signed(s, r) if r != v else None

    def mark_fixed_conflicts(self, residuals: list[sympy.Expr], variables: set[sympy.Symbol]) -> None:
        """A kept equation all of whose unknowns have fixed values is a conflict too
        (e.g. a Position source s = sin(t) on a flange held by a Fixed)."""
        for i, res in enumerate(residuals):
            if i in self.consumed or i in self.related:
                continue
            vs = res.free_symbols & self.unknowns
            if vs and vs <= variables and all(self.find(v)[0] in self.const for v in vs):
                self.related[i] = sorted({self.const_eq[self.find(v)[0]] for v in vs})


def _port_variables(flat: FlatModel) -> set[str]:
    names: set[str] = set()
    for comp in flat.components.values():
        for p in comp.ports.values():
            prefix = f"{comp.path}.{p.name}" if comp.path else p.name
            names |= {f"{prefix}.{p.domain.across}", f"{prefix}.{p.domain.through}"}
    return names


def _keep_score(flat: FlatModel, differentiated: Iterable[sympy.Symbol]) -> Callable[[sympy.Symbol], Hashable]:
    """The variable of an alias set that stays: differentiated, then higher state
    priority, then not a port variable, then the shallower name."""
    port_vars, by_sym, diff = _port_variables(flat), flat.by_symbol, set(differentiated)

    def score(sym: sympy.Symbol) -> Hashable:
        info = by_sym[sym]
        return (sym in diff, info.state_priority, info.name not in port_vars, -info.name.count("."), info.name)

    return score


def _collect(s: SystemStructure) -> _AliasSets:
    variables = set(s.variables)
    sets = _AliasSets(_keep_score(s.flat, s.derivatives), variables | set(s.derivatives.values()))
    for i, res in enumerate(s.equations):
        form = _alias_form(res, variables, sets.unknowns)
        if form is None:
            continue
        if form[0] == "pair":
            sets.join(i, *form[1:])
        else:
            sets.fix(i, *form[1:])
    sets.mark_fixed_conflicts(s.equations, variables)
    return sets


def _substitutions(s: SystemStructure, sets: _AliasSets) -> tuple[dict[Any, Any], dict[Any, Any], dict[Any, Any]]:
    """(var → expr, der(var) → expr, the derivative map after elimination)."""
    subst: dict[Any, Any] = {}
    dsubst: dict[Any, Any] = {}
    derivatives = dict(s.derivatives)
    for v in s.variables:
        value = sets.value(v)
        if value is None:
            continue
        subst[v] = value
        if v in s.derivatives:
            root, sign = sets.find(v)
            if root in sets.const:
                dsubst[s.derivatives[v]] = sympy.Integer(0)
            else:
                derivatives.setdefault(root, der_symbol(root))
                dsubst[s.derivatives[v]] = signed(sign, derivatives[root])
    return subst, dsubst, derivatives


def eliminate_aliases(s: SystemStructure) -> SystemStructure:
    """Pass 3: remove alias equations and substitute the eliminated variables.

    Of each alias set one variable stays (see ``_keep_score``); the others become
    ``observables`` (±kept variable, or a fixed value).  ``conflicts`` maps the
    position of a kept equation that contradicts (or duplicates) consumed alias
    equations to their descriptions — e.g. two ``Fixed`` grounds at different s0
    joined by a connection: the connection is kept (it becomes ``s0_a = s0_b``)
    and a StructureError names it together with both ``flange.s = s0``.
    """
    sets = _collect(s)
    subst, dsubst, derivatives = _substitutions(s, sets)
    full = {**subst, **dsubst}
    kept = [i for i in range(len(s.equations)) if i not in sets.consumed]
    conflicts = {pos: [s.descriptions[j] for j in sets.related[i]] for pos, i in enumerate(kept) if i in sets.related}
    variables = [v for v in s.variables if v not in subst]
    memo: dict = {}  # (one substitution: a shared subtree is rewritten once)
    return replace(
        s,
        equations=[substituted(s.equations[i], full, memo) for i in kept],
        origins=[s.origins[i] for i in kept],
        descriptions=s.descriptions.pick(kept),
        variables=variables,
        derivatives={x: dx for x, dx in derivatives.items() if x not in subst},
        events=[replace(ev, indicator=substituted(ev.indicator, full, memo)) for ev in s.events],
        relations=[replace(r, indicator=substituted(r.indicator, full, memo)) for r in s.relations],
        observables=subst,
        substitution=full,
        conflicts=conflicts,
    )
