"""Bipartite matching of equations to variables and the Dulmage–Mendelsohn
style diagnosis of over- and under-determined parts."""
from __future__ import annotations

import networkx as nx
from networkx.algorithms import bipartite


def maximum_matching(eq_vars: list[set[int]], n_vars: int, candidates=None):
    """Maximum matching; returns (eq -> var dict, var -> eq dict).

    ``candidates`` restricts the variables each equation may be matched to.
    """
    g = nx.Graph()
    eqs = [("e", i) for i in range(len(eq_vars))]
    g.add_nodes_from(eqs, bipartite=0)
    g.add_nodes_from((("v", j) for j in range(n_vars)), bipartite=1)
    for i, vs in enumerate(eq_vars):
        for j in (vs if candidates is None else vs & candidates):
            g.add_edge(("e", i), ("v", j))
    m = bipartite.hopcroft_karp_matching(g, top_nodes=eqs)
    e2v = {k[1]: v[1] for k, v in m.items() if k[0] == "e"}
    v2e = {v: k for k, v in e2v.items()}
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
