"""Index reduction: Pantelides' algorithm and dummy-derivative state selection.

Works on an integer incidence structure; sympy is only used to differentiate
the individual equations that Pantelides marks.
"""

from __future__ import annotations

import sympy

from ..errors import StructureError
from ..symbols import t
from .matching import augment, maximum_matching


class DAEGraph:
    """Equations and variables (with derivative chains) as integers.

    ``var_der[j]`` is the index of der(var j) or None; ``var_base`` the inverse.
    ``eq_der[i]`` is the index of the differentiated equation i or None.
    """

    def __init__(self, exprs, origins, var_syms, der_pairs, priority):
        self.exprs = list(exprs)
        self.origins = list(origins)
        self.syms = list(var_syms)
        self.index = {s: j for j, s in enumerate(self.syms)}
        self.var_der = [None] * len(self.syms)
        self.var_base = [None] * len(self.syms)
        self.priority = list(priority)
        for x, dx in der_pairs:
            self.var_der[self.index[x]] = self.index[dx]
            self.var_base[self.index[dx]] = self.index[x]
        self.eq_vars = [self._incidence(e) for e in self.exprs]
        self.eq_der = [None] * len(self.exprs)
        self.eq_base = [None] * len(self.exprs)

    def _incidence(self, expr):
        return {self.index[s] for s in expr.free_symbols if s in self.index}

    def family(self, j):
        while self.var_base[j] is not None:
            j = self.var_base[j]
        return j

    def order(self, i):
        k = 0
        while self.eq_base[i] is not None:
            i, k = self.eq_base[i], k + 1
        return k

    def der_var(self, j):
        if self.var_der[j] is None:
            sym = sympy.Symbol(f"der({self.syms[j].name})", real=True)
            new = len(self.syms)
            self.syms.append(sym)
            self.index[sym] = new
            self.var_der.append(None)
            self.var_base.append(j)
            self.priority.append(self.priority[j])
            self.var_der[j] = new
        return self.var_der[j]

    def differentiate(self, i):
        """Append d/dt of equation i (total derivative); returns its index."""
        if self.eq_der[i] is not None:
            return self.eq_der[i]
        expr = self.exprs[i]
        total = sympy.diff(expr, t)
        for j in sorted(self.eq_vars[i]):
            d = sympy.diff(expr, self.syms[j])
            if d != 0:
                total += d * self.syms[self.der_var(j)]
        new = len(self.exprs)
        self.exprs.append(total)
        self.origins.append(self.origins[i])
        self.eq_vars.append(self._incidence(total))
        self.eq_der.append(None)
        self.eq_base.append(i)
        self.eq_der[i] = new
        return new


def pantelides(g: DAEGraph, max_rounds=50):
    """Differentiate equations until every equation can be matched to a
    highest-derivative variable (Pantelides 1988).  Returns the matching."""
    highest = lambda j: g.var_der[j] is None  # noqa: E731
    cand = {j for j in range(len(g.syms)) if highest(j)}
    e2v, v2e = maximum_matching(g.eq_vars, len(g.syms), cand)
    assign = dict(v2e)  # var -> eq

    def augment_from(i, colour_e, colour_v):
        # alternating paths through highest derivatives only (Pantelides 1988)
        return augment(
            i, lambda eq: [j for j in sorted(g.eq_vars[eq]) if highest(j)], assign, seen=colour_v, visited_eqs=colour_e
        )

    n_original = len(g.exprs)
    matched_eqs = set(assign.values())
    for k in range(n_original):
        if k in matched_eqs:
            continue
        i = k
        for _round in range(max_rounds):
            ce, cv = set(), set()
            if augment_from(i, ce, cv):
                break
            if not g.eq_vars[i]:
                raise StructureError(
                    f"equation '{g.exprs[i]} = 0' of {g.origins[i]} cannot be assigned a variable "
                    "(structurally singular)",
                    [f"{g.origins[i]}: {g.exprs[i]} = 0"],
                    [],
                )
            for j in cv:
                g.der_var(j)
            for l in ce:
                g.differentiate(l)
            for j in cv:
                assign[g.var_der[j]] = g.eq_der[assign[j]]
            i = g.eq_der[i]
        else:
            raise StructureError(
                f"index reduction did not converge after {max_rounds} differentiations of "
                f"'{g.exprs[k]} = 0' ({g.origins[k]})",
                [f"{g.origins[k]}: {g.exprs[k]} = 0"],
                [],
            )
    return {e: v for v, e in assign.items()}


def dummy_derivatives(g: DAEGraph) -> set[int]:
    """Mattsson–Söderlind dummy-derivative selection, structurally.

    Returns the set of derivative variables that become algebraic (dummies).
    Among candidates, lower ``state_priority`` is made dummy first, so the
    preferred variables stay states.
    """
    dummies = set()
    rows = [i for i in range(len(g.exprs)) if g.eq_der[i] is None and g.eq_base[i] is not None]
    while rows:
        cols = set()
        for i in rows:
            cols |= {j for j in g.eq_vars[i] if g.var_der[j] is None or g.var_der[j] in dummies}
        cols = {j for j in cols if g.var_base[j] is not None and j not in dummies}
        # prefer low-priority columns: match in order of increasing priority
        ordered = sorted(cols, key=lambda j: (g.priority[j], -j))
        chosen = _greedy_match(g, rows, ordered)
        dummies |= set(chosen.values())
        rows = [g.eq_base[i] for i in rows if g.eq_base[g.eq_base[i]] is not None]
        # the next level's candidates are one derivative lower than the chosen ones
    return dummies


def _greedy_match(g, rows, ordered_cols):
    """Maximum matching of rows to columns that prefers early columns."""
    rank = {j: r for r, j in enumerate(ordered_cols)}
    match_v = {}

    def try_row(i, seen):
        for j in sorted((j for j in g.eq_vars[i] if j in rank), key=rank.get):
            if j in seen:
                continue
            seen.add(j)
            if j not in match_v or try_row(match_v[j], seen):
                match_v[j] = i
                return True
        return False

    for i in rows:
        try_row(i, set())
    return {i: j for j, i in match_v.items()}
