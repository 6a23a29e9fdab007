"""Alias elimination: equations ``a = b``, ``a = -b`` and ``a = k`` (k free of
variables) are removed before anything else; the eliminated variable becomes an
observable.  Works with a signed union-find, so it is linear in model size.
"""

from __future__ import annotations

import sympy

from ..symbols import t


def _alias_form(res, variables, unknowns):
    """Classify a residual: ('pair', a, b, sign) for a - sign*b, ('const', a, k), or None."""
    if isinstance(res, sympy.Add) and len(res.args) == 2:
        terms = []
        for term in res.args:
            coeff, rest = term.as_coeff_Mul()
            if rest in variables and coeff in (1, -1):
                terms.append((rest, int(coeff)))
            else:
                terms.append(None)
        if terms[0] and terms[1]:
            (a, ca), (b, cb) = terms
            return ("pair", a, b, -ca * cb)  # ca*a + cb*b = 0 → a = -cb/ca b
        for i in (0, 1):
            other = res.args[1 - i]
            if terms[i] and not (other.free_symbols & unknowns) and not other.has(t):
                a, ca = terms[i]
                return ("const", a, -other / ca)
    elif res in variables:
        return ("const", res, sympy.Integer(0))
    elif isinstance(res, sympy.Mul):
        coeff, rest = res.as_coeff_Mul()
        if rest in variables and coeff != 0:
            return ("const", rest, sympy.Integer(0))
    return None


def eliminate_aliases(residuals, variables, score, derivative_of, conflicts=None):
    """Remove alias equations.

    Parameters
    ----------
    residuals : list of (expr, tag)  — tag is carried along untouched.
    variables : set of non-derivative variable symbols.
    score : callable(symbol) -> sortable; the higher-scored variable is kept.
    derivative_of : dict var -> derivative symbol (for variables that are differentiated).

    conflicts : optional dict, filled with {position in kept: [tags of consumed equations]}
        for kept equations that contradict (or duplicate) alias equations already
        consumed, e.g. two ``Fixed`` grounds at different s0 joined by a connection:
        the connection is kept (it becomes ``s0_a = s0_b``) and the two consumed
        ``flange.s = s0`` equations are reported with it, so a StructureError can
        name every equation of the conflict and not just the connection.

    Returns (kept residuals, substitution dict var -> expr, derivative substitution dict).
    """
    unknowns = set(variables) | set(derivative_of.values())
    parent = {}  # var -> (parent var, sign)
    const = {}  # root var -> value expr
    const_eq = {}  # root var -> index of the equation that fixed its value
    related = {}  # index of a kept conflicting equation -> indices of consumed equations
    consumed = set()

    def find(v):
        sign = 1
        path = []
        while v in parent:
            path.append(v)
            p, s = parent[v]
            sign *= s
            v = p
        # path compression
        acc = sign
        for node in path:
            p, s = parent[node]
            parent[node] = (v, acc)
            acc *= s
        return v, sign

    for i, (res, _tag) in enumerate(residuals):
        form = _alias_form(res, variables, unknowns)
        if form is None:
            continue
        if form[0] == "pair":
            _, a, b, sign = form
            ra, sa = find(a)
            rb, sb = find(b)
            if ra == rb:
                if ra in const:
                    related[i] = [const_eq[ra]]
                continue  # redundant or contradictory: keep it for the balance check
            if ra in const and rb in const:
                related[i] = [const_eq[ra], const_eq[rb]]
                continue
            # a = sign*b → ra*sa = sign*rb*sb → ra = sign*sa*sb * rb
            rel = sign * sa * sb
            keep, drop = (ra, rb) if score(ra) >= score(rb) else (rb, ra)
            if drop in const:
                keep, drop = drop, keep
            parent[drop] = (keep, rel)
            consumed.add(i)
        else:
            _, a, k = form
            ra, sa = find(a)
            if ra in const:
                related[i] = [const_eq[ra]]
                continue
            const[ra] = k * sa
            const_eq[ra] = i
            consumed.add(i)

    subst, dsubst = {}, {}
    for v in list(variables):
        r, s = find(v)
        if r in const:
            subst[v] = s * const[r]
            if v in derivative_of:
                dsubst[derivative_of[v]] = sympy.Integer(0)
        elif r != v:
            subst[v] = s * r
            if v in derivative_of:
                dsubst[derivative_of[v]] = ("der", r, s)
    # a kept equation all of whose unknowns have fixed values is a conflict too
    # (e.g. a Position source s = sin(t) on a flange held by a Fixed)
    for i, (res, _tag) in enumerate(residuals):
        if i in consumed or i in related:
            continue
        vs = res.free_symbols & unknowns
        if vs and vs <= variables and all(find(v)[0] in const for v in vs):
            related[i] = sorted({const_eq[find(v)[0]] for v in vs})
    kept_idx = [i for i in range(len(residuals)) if i not in consumed]
    kept = [residuals[i] for i in kept_idx]
    if conflicts is not None:
        for pos, i in enumerate(kept_idx):
            if i in related:
                conflicts[pos] = [residuals[j][1] for j in related[i]]
    return kept, subst, dsubst
