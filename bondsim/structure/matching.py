"""Bipartite matching of equations to variables and the Dulmage–Mendelsohn
style diagnosis of over- and under-determined parts."""
from __future__ import annotations



def maximum_matching(eq_vars: list[set[int]], n_vars: int, candidates=None):
    """Maximum matching; returns (eq -> var dict, var -> eq dict).

    ``candidates`` restricts the variables each equation may be matched to.
    A greedy pass, then augmenting paths (iterative DFS) from each unmatched
    equation; everything iterates in index order, so the result does not
    depend on hash seeds (the code cache relies on reproducible structure).
    """
    adj = [sorted(vs if candidates is None else vs & candidates) for vs in eq_vars]
    e2v, v2e = {}, {}
    for i, vs in enumerate(adj):  # greedy start: most equations match at once
        for j in vs:
            if j not in v2e:
                e2v[i], v2e[j] = j, i
                break
    for i in range(len(adj)):
        if i in e2v:
            continue
        seen = set()
        stack = [(i, iter(adj[i]))]
        path = []  # (equation, variable) pairs along the alternating path
        while stack:
            eq, it = stack[-1]
            advanced = False
            for j in it:
                if j in seen:
                    continue
                seen.add(j)
                path.append((eq, j))
                if j not in v2e:  # free variable: flip the path
                    for e_, v_ in path:
                        e2v[e_], v2e[v_] = v_, e_
                    stack = []
                    advanced = True
                    break
                nxt = v2e[j]
                stack.append((nxt, iter(adj[nxt])))
                advanced = True
                break
            if not advanced:
                stack.pop()
                if path:
                    path.pop()
    return e2v, v2e


def dulmage_mendelsohn(eq_vars, n_vars, e2v, v2e, candidates=None):
    """Over-determined equations and under-determined variables.

    Over-determined: equations reachable by alternating paths from an unmatched
    equation.  Under-determined: variables reachable from an unmatched variable.
    """
    var_eqs = {}
    for i, vs in enumerate(eq_vars):
        for j in (vs if candidates is None else vs & candidates):
            var_eqs.setdefault(j, set()).add(i)
    over_eq, over_var = set(), set()
    stack = [i for i in range(len(eq_vars)) if i not in e2v]
    while stack:
        i = stack.pop()
        if i in over_eq:
            continue
        over_eq.add(i)
        for j in (eq_vars[i] if candidates is None else eq_vars[i] & candidates):
            over_var.add(j)
            if j in v2e:
                stack.append(v2e[j])
    pool = range(n_vars) if candidates is None else candidates
    under_var, under_eq = set(), set()
    stack = [j for j in pool if j not in v2e]
    while stack:
        j = stack.pop()
        if j in under_var:
            continue
        under_var.add(j)
        for i in var_eqs.get(j, ()):
            under_eq.add(i)
            if i in e2v:
                stack.append(e2v[i])
    return over_eq, over_var, under_eq, under_var
