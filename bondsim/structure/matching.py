"""Bipartite matching of equations to variables and the Dulmage–Mendelsohn
style diagnosis of over- and under-determined parts."""

from __future__ import annotations

from collections.abc import Callable, Iterable

__all__ = ["augment", "dulmage_mendelsohn", "maximum_matching"]


def augment(
    start: int,
    neighbours: Callable[[int], Iterable[int]],
    v2e: dict[int, int],
    e2v: dict[int, int] | None = None,
    seen: set[int] | None = None,
    visited_eqs: set[int] | None = None,
) -> bool:
    """Search an alternating path from the unmatched equation ``start``; if one
    ends at a free variable, flip it (update ``v2e`` and ``e2v``) and return True.

    ``neighbours(eq)`` gives the candidate variables in a fixed order; ``seen``
    collects the variables visited and ``visited_eqs`` the equations (Pantelides
    differentiates those when no path exists).  Iterative, so long chains of
    components do not hit the recursion limit.
    """
    seen = set() if seen is None else seen
    if visited_eqs is not None:
        visited_eqs.add(start)
    stack = [(start, iter(neighbours(start)))]
    path: list[tuple[int, int]] = []
    while stack:
        eq, it = stack[-1]
        for j in it:
            if j in seen:
                continue
            seen.add(j)
            path.append((eq, j))
            if j not in v2e:  # free variable: flip the path
                for e_, v_ in path:
                    v2e[v_] = e_
                    if e2v is not None:
                        e2v[e_] = v_
                return True
            nxt = v2e[j]
            if visited_eqs is not None:
                visited_eqs.add(nxt)
            stack.append((nxt, iter(neighbours(nxt))))
            break
        else:
            stack.pop()
            if path:
                path.pop()
    return False


def maximum_matching(
    eq_vars: list[set[int]], n_vars: int, candidates: set[int] | None = None
) -> tuple[dict[int, int], dict[int, int]]:
    """Maximum matching; returns (eq -> var dict, var -> eq dict).

    ``candidates`` restricts the variables each equation may be matched to.
    A greedy pass, then augmenting paths from each unmatched equation;
    everything iterates in index order, so the result does not depend on hash
    seeds (the code cache relies on reproducible structure).
    """
    adj = [sorted(vs if candidates is None else vs & candidates) for vs in eq_vars]
    e2v: dict[int, int] = {}
    v2e: dict[int, int] = {}
    for i, vs in enumerate(adj):  # greedy start: most equations match at once
        for j in vs:
            if j not in v2e:
                e2v[i], v2e[j] = j, i
                break
    for i in range(len(adj)):
        if i not in e2v:
            augment(i, adj.__getitem__, v2e, e2v)
    return e2v, v2e


def dulmage_mendelsohn(
    eq_vars: list[set[int]],
    n_vars: int,
    e2v: dict[int, int],
    v2e: dict[int, int],
    candidates: set[int] | None = None,
) -> tuple[set[int], set[int], set[int], set[int]]:
    """The Dulmage–Mendelsohn over- and under-determined parts of a maximum matching.

    Returns (over_eq, over_var, under_eq, under_var).  Over-determined: the
    equations reachable by alternating paths from an unmatched equation, and
    their variables.  Under-determined: the variables reachable by alternating
    paths from an unmatched variable, and the equations that contain them.
    """
    var_eqs: dict[int, set[int]] = {}
    for i, vs in enumerate(eq_vars):
        for j in vs if candidates is None else vs & candidates:
            var_eqs.setdefault(j, set()).add(i)
    over_eq: set[int] = set()
    over_var: set[int] = set()
    stack = [i for i in range(len(eq_vars)) if i not in e2v]
    while stack:
        i = stack.pop()
        if i in over_eq:
            continue
        over_eq.add(i)
        for j in eq_vars[i] if candidates is None else eq_vars[i] & candidates:
            over_var.add(j)
            if j in v2e:
                stack.append(v2e[j])
    pool = range(n_vars) if candidates is None else candidates
    under_var: set[int] = set()
    under_eq: set[int] = set()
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
