"""Structural simplification: FlatModel → ReducedModel.

Passes, in order: event-generating relations → derivative symbols → alias
elimination → balance check and matching → Pantelides index reduction with
dummy derivatives → BLT with tearing and per-block solving.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy

from ..errors import StructureError
from ..flatten import FlatModel
from ..symbols import der, t
from .alias import eliminate_aliases
from .blt import Assign, TornBlock, blt
from .index import DAEGraph, dummy_derivatives, pantelides
from .matching import dulmage_mendelsohn, maximum_matching
from .relations import Relation, RelationTable

__all__ = ["ReducedModel", "reduce", "Assign", "TornBlock", "Relation"]


@dataclass
class ReducedModel:
    """The index-1 system ready for code generation.

    states: state symbols (flat variables); derivatives: state → derivative
    symbol; sequence: Assign/TornBlock in evaluation order (computes every
    algebraic variable and every state derivative); observables: eliminated
    variable → expression; relations: zero-crossings of event-generating
    relations; events: component-declared events (indicators rewritten);
    dummies: names of dummy derivatives chosen by index reduction;
    differentiated: equations that index reduction differentiated.
    """

    flat: FlatModel
    states: list
    derivatives: dict
    sequence: list
    observables: dict
    relations: list
    events: list
    dummies: list = field(default_factory=list)
    differentiated: list = field(default_factory=list)
    names: dict = field(default_factory=dict)
    start_rules: list = field(default_factory=list)

    @property
    def tears(self):
        return [v for item in self.sequence if isinstance(item, TornBlock) for v in item.tears]

    @property
    def is_ode(self):
        return not self.tears

    @property
    def algebraics(self):
        out = []
        for item in self.sequence:
            if isinstance(item, Assign):
                out.append(item.var)
            else:
                out.extend(item.tears + [a.var for a in item.assigns])
        return out


def _score(flat: FlatModel, differentiated):
    port_vars = set()
    for comp in flat.components.values():
        for p in comp.ports.values():
            prefix = f"{comp.path}.{p.name}" if comp.path else p.name
            port_vars |= {f"{prefix}.{p.domain.across}", f"{prefix}.{p.domain.through}"}
    by_sym = flat.by_symbol

    def score(sym):
        info = by_sym[sym]
        return (
            sym in differentiated,
            info.state_priority,
            info.name not in port_vars,
            -info.name.count("."),
            info.name,
        )

    return score


def reduce(flat: FlatModel) -> ReducedModel:
    """Entry point: structural simplification of a flat model."""
    var_syms = [v.symbol for v in flat.variables.values()]
    var_set = set(var_syms)
    # 1. relations → modes
    table = RelationTable(var_set)
    residuals = [(table.replace(eq.residual, eq.origin), eq) for eq in flat.equations]
    # 2. der(x) → symbols
    dsym = {}

    def der_symbol(x):
        if x not in dsym:
            dsym[x] = sympy.Symbol(f"der({x.name})", real=True)
        return dsym[x]

    def replace_der(expr):
        if not expr.has(der):
            return expr
        return expr.replace(
            lambda e: isinstance(e, der), lambda e: der_symbol(e.args[0]) if e.args[0] in var_set else _bad_der(e, flat)
        )

    residuals = [(replace_der(r), eq) for r, eq in residuals]
    # 3. aliases
    conflicts = {}
    kept, subst, dsubst = eliminate_aliases(residuals, var_set, _score(flat, set(dsym)), dsym, conflicts)
    for dx, rule in dsubst.items():
        if isinstance(rule, tuple):
            _, root, sign = rule
            dsubst[dx] = sign * der_symbol(root)
    full = {**subst, **dsubst}
    kept = [(r.xreplace(full), eq) for r, eq in kept]
    observables = {v: e for v, e in subst.items()}
    for _ in range(3):  # resolve chains of observables defined by other observables
        observables = {v: e.xreplace(full) for v, e in observables.items()}
    # 4. variables remaining
    remaining = [s for s in var_syms if s not in subst]
    pairs = [(x, dsym[x]) for x in remaining if x in dsym and dsym[x] not in dsubst]
    unknown_syms = remaining + [dx for _, dx in pairs]
    by_sym = flat.by_symbol
    prio = [by_sym[s].state_priority if s in by_sym else 0 for s in unknown_syms]
    exprs = [r for r, _ in kept]
    origins = [eq.origin for _, eq in kept]
    labels = [f"{eq.origin}: {eq}" for _, eq in kept]
    # consumed alias equations that a kept equation contradicts (named with it in errors)
    related = {k: [f"{eq.origin}: {eq}" for eq in eqs] for k, eqs in conflicts.items()}
    g = DAEGraph(exprs, origins, unknown_syms, pairs, prio)
    _balance_check(g, labels, len(remaining), related)
    # 5. index reduction
    n0 = len(g.exprs)
    pantelides(g)
    dummies = dummy_derivatives(g) if len(g.exprs) > n0 else set()
    states = [j for j in range(len(g.syms)) if g.var_der[j] is not None and g.var_der[j] not in dummies]
    state_set = set(states)
    unknowns = [j for j in range(len(g.syms)) if j not in state_set]
    cand = set(unknowns)
    e2v, v2e = maximum_matching(g.eq_vars, len(g.syms), cand)
    if len(e2v) != len(g.exprs) or len(unknowns) != len(g.exprs):
        over_e, _, _, under_v = dulmage_mendelsohn(g.eq_vars, len(g.syms), e2v, v2e, cand)
        raise StructureError(
            "after index reduction the system is structurally singular",
            [_label(g, i, labels) for i in sorted(over_e)],
            [g.syms[j].name for j in sorted(under_v)],
        )
    # 6. BLT
    local = {j: k for k, j in enumerate(unknowns)}
    mode_values = {r.mode: (0.0, 1.0) for r in table.relations}
    mode_values.update({m.symbol: m.values for m in flat.modes.values()})
    seq = blt(g.exprs, g.origins, [g.syms[j] for j in unknowns], {e: local[v] for e, v in e2v.items()}, mode_values)
    # state symbols whose derivative is a dummy are plain algebraics; keep derivatives map
    derivatives = {g.syms[j]: g.syms[g.var_der[j]] for j in states}
    # derivative observables: der(x) for eliminated x are expressible by the others
    events = []
    start_rules = [ev for ev in flat.events if ev.at_start]
    for ev in flat.events:
        if ev.at_start:
            continue
        ind = replace_der(table.replace(ev.indicator, ev.origin)).xreplace(full)
        events.append(type(ev)(ev.name, ind, ev.direction, ev.affect, ev.active, ev.origin, ev.at_start))
    # relation indicators were collected from the flat equations: express them, like the
    # equations, in derivative symbols and the variables left after alias elimination
    # (otherwise an eliminated alias such as ``ground.flange.s`` reaches code generation)
    for rel in table.relations:
        rel.indicator = replace_der(rel.indicator).xreplace(full)
    differentiated = [f"{g.origins[i]}: {g.exprs[i]} = 0" for i in range(n0) if g.eq_der[i] is not None]
    return ReducedModel(
        flat,
        [g.syms[j] for j in states],
        derivatives,
        seq,
        observables,
        table.relations,
        events,
        sorted(g.syms[j].name for j in dummies),
        differentiated,
        start_rules=start_rules,
    )


def _label(g, i, labels):
    if i < len(labels):
        return labels[i]
    base, k = i, 0
    while g.eq_base[base] is not None:
        base, k = g.eq_base[base], k + 1
    return f"d^{k}/dt^{k} of [{labels[base]}]"


def _bad_der(e, flat):
    raise StructureError(f"der() applied to {e.args[0]}, which is not a model variable")


def _balance_check(g: DAEGraph, labels, n_vars, related=None):
    """Equations vs variable families; names the culprits Dulmage–Mendelsohn style."""
    fam_eq_vars = [{g.family(j) for j in vs} for vs in g.eq_vars]
    n = len(g.syms)
    e2v, v2e = maximum_matching(fam_eq_vars, n)
    bases = {j for j in range(n) if g.var_base[j] is None}
    if len(e2v) == len(g.exprs) == len(bases):
        return
    over_e, _, under_e, under_v = dulmage_mendelsohn(fam_eq_vars, n, e2v, v2e, bases)
    n_eq = len(g.exprs)
    if n_eq > len(bases) or (over_e and not under_v):
        kind = f"over-determined ({n_eq} equations, {len(bases)} variables)"
    elif n_eq < len(bases) or (under_v and not over_e):
        kind = f"under-determined ({n_eq} equations, {len(bases)} variables)"
    else:
        kind = "structurally singular"
    eqs = [labels[i] for i in sorted(over_e)]
    for i in sorted(over_e):  # alias equations consumed earlier that this one contradicts
        eqs += [lab for lab in (related or {}).get(i, []) if lab not in eqs]
    vars_ = [g.syms[j].name for j in sorted(under_v)]
    msg = f"the model is {kind}"
    if eqs:
        msg += "; conflicting equations: " + "; ".join(eqs[:20])
    if vars_:
        msg += "; variables no equation determines: " + ", ".join(vars_[:20])
    raise StructureError(msg, eqs, vars_)
