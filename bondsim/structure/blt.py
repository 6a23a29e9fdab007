"""Block-lower-triangular ordering, tearing, and per-block symbolic solving.

The matched equation–variable graph is sorted into strongly connected
components (Tarjan via networkx).  Each block is solved with sympy if it is
linear in its unknowns and small; otherwise it is torn: tear variables become
unknowns of the numeric solver, the rest of the block is solved explicitly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import sympy

MAX_SYMBOLIC_LINEAR_BLOCK = 4
_MODE_VALUES: dict = {}  # mode symbol -> the values it can take (set per blt() call)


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

    tears: list
    assigns: list = field(default_factory=list)
    residuals: list = field(default_factory=list)
    origins: list = field(default_factory=list)


def _linear_solution(expr, var):
    coeff = sympy.diff(expr, var)
    if coeff == 0 or coeff.has(var):
        return None
    rest = expr.subs(var, 0)
    if rest.has(sympy.zoo, sympy.nan):
        return None
    return -rest / coeff


def blt(exprs, origins, unknowns, e2v, mode_values=None):
    """Evaluation sequence of Assign and TornBlock items.

    exprs: residual expressions; unknowns: list of symbols; e2v: equation index →
    unknown index (a perfect matching).
    """
    global _MODE_VALUES
    _MODE_VALUES = dict(mode_values or {})
    unknown_set = {u: j for j, u in enumerate(unknowns)}
    v2e = {v: e for e, v in e2v.items()}
    inc = [{unknown_set[s] for s in e.free_symbols if s in unknown_set} for e in exprs]
    dg = nx.DiGraph()
    dg.add_nodes_from(range(len(exprs)))
    for i, vs in enumerate(inc):
        for j in sorted(vs):  # sorted: the order must not depend on hash seeds (code cache keys)
            if v2e[j] != i:
                dg.add_edge(v2e[j], i)
    sequence = []
    cond = nx.condensation(dg)
    for c in _ordered(cond):
        block = sorted(cond.nodes[c]["members"])
        sequence.extend(_solve_block(block, exprs, origins, unknowns, e2v, inc))
    return sequence


def _ordered(cond):
    """Topological order of the condensed graph, ties broken by equation index."""
    return nx.lexicographical_topological_sort(cond, key=lambda c: min(cond.nodes[c]["members"]))


def _solve_block(block, exprs, origins, unknowns, e2v, inc):
    if len(block) == 1:
        i = block[0]
        var = unknowns[e2v[i]]
        sol = _linear_solution(exprs[i], var)
        if sol is not None:
            return [Assign(var, sol, origins[i])]
        return [TornBlock([var], [], [exprs[i]], [origins[i]])]
    vars_ = [unknowns[e2v[i]] for i in block]
    linear = all(not sympy.diff(exprs[i], v).has(*vars_) for i in block for v in vars_ if v in exprs[i].free_symbols)
    if linear:
        split = _mode_split(block, exprs, origins, unknowns, e2v, inc, vars_)
        if split is not None:
            return split
    if linear and len(block) <= MAX_SYMBOLIC_LINEAR_BLOCK:
        solved = _solve_linear([exprs[i] for i in block], vars_)
        if solved is not None:
            return [Assign(v, x, origins[i]) for v, x, i in zip(vars_, solved, block, strict=False)]
    torn = _tear(block, exprs, origins, unknowns, e2v, inc)
    if linear and len(torn.tears) <= MAX_SYMBOLIC_LINEAR_BLOCK:
        # linear block: eliminate the explicit part, solve the small tear system symbolically
        inner = {}
        for a in torn.assigns:
            inner[a.var] = a.expr.xreplace(inner)
        solved = _solve_linear([r.xreplace(inner) for r in torn.residuals], torn.tears)
        if solved is not None:
            return [Assign(v, x, o) for v, x, o in zip(torn.tears, solved, torn.origins, strict=False)] + torn.assigns
    return [torn]


def _mode_split(block, exprs, origins, unknowns, e2v, inc, vars_):
    """A linear block whose coefficients depend on discrete modes (stick/slip)
    is solved once per mode combination and the solutions joined by Piecewise,
    so no mode ever divides by a coefficient that vanishes in another mode."""
    import itertools

    coeff_modes = sorted(
        {m for i in block for v in vars_ for m in _MODE_VALUES if sympy.diff(exprs[i], v).has(m)}, key=str
    )
    if not coeff_modes:
        return None
    cases = []
    for combo in itertools.product(*(_MODE_VALUES[m] for m in coeff_modes)):
        sub = dict(zip(coeff_modes, combo, strict=False))
        case_exprs = list(exprs)
        for i in block:
            case_exprs[i] = exprs[i].xreplace(sub)
        items = _solve_block(block, case_exprs, origins, unknowns, e2v, inc)
        if any(isinstance(it, TornBlock) for it in items):
            return None
        explicit = {}
        for a in items:
            explicit[a.var] = a.expr.xreplace(explicit)
        cond = sympy.And(*[sympy.Lt((m - val) ** 2, sympy.Rational(1, 4)) for m, val in sub.items()])
        cases.append((cond, explicit))
    out = []
    for v, i in zip(vars_, block, strict=False):
        pieces = [(explicit[v], cond) for cond, explicit in cases[:-1]] + [(cases[-1][1][v], True)]
        out.append(Assign(v, sympy.Piecewise(*pieces), origins[i]))
    return out


def _solve_linear(residuals, vars_):
    """Symbolic solution of residuals linear in vars_, or None if singular."""
    jac = sympy.Matrix([[sympy.diff(r, v) for v in vars_] for r in residuals])
    rest = sympy.Matrix([r.xreplace({v: 0 for v in vars_}) for r in residuals])
    if jac.det() == 0:
        return None
    return list(jac.LUsolve(-rest))


def _tear(block, exprs, origins, unknowns, e2v, inc):
    """Greedy tearing: tear the most-connected variable, order the rest, recurse."""
    torn = TornBlock([])
    members = set(block)
    block_vars = {e2v[i] for i in block}
    degree = {j: sum(1 for i in block if j in inc[i]) for j in block_vars}
    tear_var = max(sorted(block_vars), key=lambda j: degree[j])
    v2e = {e2v[i]: i for i in block}
    res_eq = v2e[tear_var]
    torn.tears.append(unknowns[tear_var])
    torn.residuals.append(exprs[res_eq])
    torn.origins.append(origins[res_eq])
    rest = sorted(members - {res_eq})
    dg = nx.DiGraph()
    dg.add_nodes_from(rest)
    for i in rest:
        for j in sorted(inc[i]):
            if j in block_vars and j != tear_var and v2e[j] != i:
                dg.add_edge(v2e[j], i)
    cond = nx.condensation(dg)
    for c in _ordered(cond):
        sub = sorted(cond.nodes[c]["members"])
        for item in _solve_block(sub, exprs, origins, unknowns, e2v, inc):
            if isinstance(item, Assign):
                torn.assigns.append(item)
            else:  # nested nonlinear part: its tears join this block's
                torn.assigns.extend(item.assigns)
                torn.tears.extend(item.tears)
                torn.residuals.extend(item.residuals)
                torn.origins.extend(item.origins)
    return torn
