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


def eliminate_aliases(residuals, variables, score, derivative_of):
    unknowns = set(variables) | set(derivative_of.values())
    """Remove alias equations.

    Parameters
    ----------
    residuals : list of (expr, tag)  — tag is carried along untouched.
    variables : set of non-derivative variable symbols.
    score : callable(symbol) -> sortable; the higher-scored variable is kept.
    derivative_of : dict var -> derivative symbol (for variables that are differentiated).

    Returns (kept residuals, substitution dict var -> expr, derivative substitution dict).
    """
    parent = {}   # var -> (parent var, sign)
    const = {}    # root var -> value expr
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
                continue  # redundant or contradictory: keep it for the balance check
            if ra in const and rb in const:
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
                continue
            const[ra] = k * sa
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
    kept = [(res, tag) for i, (res, tag) in enumerate(residuals) if i not in consumed]
    return kept, subst, dsubst
