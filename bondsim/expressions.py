"""Canonical sympy expressions built without sympy's flattening, where it provably changes nothing.

sympy builds every sum and product through ``flatten``: it collects like terms and
factors, then sorts the arguments.  The passes of a large model build tens of thousands
of expressions whose terms cannot merge — a renamed equation, the residual of an
equation whose sides share no term — and there flattening only costs time.  These
functions give exactly the expression sympy would build (the same arguments in the same
order), and take sympy's own path whenever terms could merge.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import sympy

#: The order sympy's Add and Mul sort their arguments in.
CANONICAL_ORDER = functools.cmp_to_key(sympy.Basic.compare)

Replacement = Callable[[sympy.Basic], "sympy.Basic | None"]


def renamed(expr: sympy.Basic, replacement: Replacement, memo: dict | None = None) -> sympy.Basic:
    """``expr`` with every subtree for which ``replacement`` gives a value replaced by it.

    For a *renaming*: distinct subtrees (symbols, ``der(x)``) become distinct symbols, so
    no term can merge with another and no factor cancel.  A sum or product then needs
    only its arguments put back in sympy's canonical order (number first, then sorted as
    ``Add``/``Mul`` sort them); it is built without sympy's flattening, about half the
    cost of ``xreplace``.  Any other node is rebuilt by its constructor.  ``memo``
    (subtree → result) may be shared between the expressions of one renaming.
    """
    return _renamed_tree(expr, replacement, {} if memo is None else memo)


def _renamed_tree(e: sympy.Basic, replacement: Replacement, memo: dict) -> sympy.Basic:
    # (a module function, not a recursive closure: a closure that calls itself is a reference
    # cycle, which kept every renaming's memo alive until the cyclic garbage collector ran)
    out = memo.get(e)
    if out is not None:
        return out
    out = replacement(e)
    if out is None:
        out = _rebuilt(e, [_renamed_tree(a, replacement, memo) for a in e.args]) if e.args else e
    memo[e] = out
    return out


def contains(expr: sympy.Basic, *items: type | sympy.Basic) -> bool:
    """``expr.has(*items)`` for classes and atoms (symbols, numbers): whether a subtree
    of ``expr`` is an instance of one of the classes or equals one of the atoms.  One
    plain walk, without the cache lookup and generator traversal of sympy's ``has``
    (which were a fifth of the BLT pass of a large model)."""
    kinds = tuple(item for item in items if isinstance(item, type))
    atoms = [item for item in items if not isinstance(item, type)]
    stack = [expr]
    while stack:
        e = stack.pop()
        if kinds and isinstance(e, kinds):
            return True
        if e.args:
            stack.extend(e.args)
        elif any(e is a or e == a for a in atoms):
            return True
    return False


def substituted(expr: sympy.Basic, mapping: dict, memo: dict | None = None) -> sympy.Basic:
    """``expr.xreplace(mapping)``, the same expression, about twice as fast: a sum or product
    whose arguments changed is rebuilt by :func:`total` or :func:`product` (built directly
    where no terms merge, by sympy otherwise), any other node by its constructor.  Unlike a
    renaming, a substitution may make terms merge (``a + b`` with ``b -> a``).  ``memo``
    (subtree -> result) may be shared between the expressions of one substitution."""
    return _substituted_tree(expr, mapping, {} if memo is None else memo)


def _substituted_tree(e: sympy.Basic, mapping: dict, memo: dict) -> sympy.Basic:
    out = memo.get(e)
    if out is None:
        out = mapping.get(e)
        if out is None:
            out = _evaluated(e, [_substituted_tree(a, mapping, memo) for a in e.args]) if e.args else e
        memo[e] = out
    return out


def _evaluated(e: sympy.Basic, args: list[sympy.Basic]) -> sympy.Basic:
    if all(a is b for a, b in zip(args, e.args, strict=True)):
        return e
    kind = type(e)
    if kind is sympy.Add:
        return total(*args)
    if kind is sympy.Mul:
        return product(*args)
    return e.func(*args)


def signed(sign: int, expr: sympy.Expr) -> sympy.Expr:
    """``sign * expr`` for a sign of +1 or -1, as sympy gives it, without sympy's multiplication."""
    return expr if sign == 1 else negative(expr)


def _rebuilt(e: sympy.Basic, args: list[sympy.Basic]) -> sympy.Basic:
    if all(a is b for a, b in zip(args, e.args, strict=True)):
        return e
    kind = type(e)
    if kind is sympy.Add or kind is sympy.Mul:
        return reordered(kind, args)
    return e.func(*args)


def reordered(kind: type[sympy.Add] | type[sympy.Mul], args: list[sympy.Basic]) -> sympy.Basic:
    """The sum or product of ``args`` — the renamed arguments of one, none of which can
    merge with another — with its arguments in sympy's canonical order."""
    first = 1 if args[0].is_Number else 0
    args[first:] = sorted(args[first:], key=CANONICAL_ORDER)
    return kind._from_args(args)


def negated(term: sympy.Expr) -> sympy.Expr:
    """``-term`` for a term that is not a sum (a number, symbol, product, power, function)."""
    if term.is_Number:
        return -term
    if type(term) is sympy.Mul and term.args[0].is_Number:
        coeff, rest = -term.args[0], term.args[1:]
        if coeff == 1:
            return rest[0] if len(rest) == 1 else sympy.Mul._from_args(rest)
        return sympy.Mul._from_args((coeff, *rest))
    if not term.is_commutative or term.is_Add:
        return -term
    factors = term.args if type(term) is sympy.Mul else (term,)
    return sympy.Mul._from_args((sympy.S.NegativeOne, *factors))


def negative(expr: sympy.Expr) -> sympy.Expr:
    """``-expr`` as sympy gives it (a sum: each term negated, which merges none)."""
    if type(expr) is not sympy.Add:
        return negated(expr)
    direct = _direct_sum([negated(t) for t in expr.args])
    return -expr if direct is None else direct


def _terms(expr: sympy.Expr) -> tuple:
    return expr.args if type(expr) is sympy.Add else (expr,)


def _rest(term: sympy.Expr) -> tuple:
    """What a term is a multiple of (its factors without the number), as sympy's Add collects terms."""
    if type(term) is sympy.Mul:
        return term.args[1:] if term.args[0].is_Number else term.args
    return () if term.is_Number else (term,)


def _direct_sum(terms: list[sympy.Expr]) -> sympy.Expr | None:
    """The sum of ``terms`` (none a sum) when no two can merge, else None."""
    numbers = [t for t in terms if t.is_Number]
    keys = {_rest(t) for t in terms if not t.is_Number}
    plain = all(t.is_commutative and type(t) is not sympy.Order for t in terms)
    exact = all(n.is_finite and n != 0 for n in numbers)
    if len(keys) + len(numbers) != len(terms) or len(numbers) > 1 or not (plain and exact):
        return None
    ordered = numbers + sorted((t for t in terms if not t.is_Number), key=CANONICAL_ORDER)
    return ordered[0] if len(ordered) == 1 else sympy.Add._from_args(ordered)


def total(*terms: sympy.Expr) -> sympy.Expr:
    """The sum of ``terms`` as sympy gives it; built directly when no term is a multiple
    of another (and at most one is a number)."""
    if len(terms) == 1:
        return terms[0]  # (a sum of one term is that term, as sympy's Add gives it)
    parts = [a for t in terms for a in _terms(t) if a is not sympy.S.Zero]
    if not parts:
        return sympy.S.Zero
    direct = _direct_sum(parts)
    return sympy.Add(*terms) if direct is None else direct


def difference(lhs: sympy.Expr, rhs: sympy.Expr) -> sympy.Expr:
    """``lhs - rhs`` as sympy gives it; built directly from the terms when no term of one
    side is a multiple of a term of the other (and at most one side has a number)."""
    if rhs is sympy.S.Zero:
        return lhs
    if lhs is sympy.S.Zero:
        return -rhs
    direct = _direct_sum([*_terms(lhs), *(negated(t) for t in _terms(rhs))])
    return lhs - rhs if direct is None else direct


def _base(factor: sympy.Expr) -> sympy.Expr | None:
    """What sympy's Mul collects the factor under (None: a factor it may combine otherwise)."""
    if factor.is_Pow or isinstance(factor, sympy.exp):
        base = factor.as_base_exp()[0]
        return None if base.is_Number or base is sympy.E else base
    return factor if factor.is_Symbol or factor.is_Add or isinstance(factor, sympy.Function) else None


def product(*factors: sympy.Expr) -> sympy.Expr:
    """The product of ``factors`` as sympy gives it; built directly from the factors when
    no two share a base, at most one is a (finite, nonzero) number and no number would
    distribute over a sum."""
    parts = [a for f in factors for a in (f.args if type(f) is sympy.Mul else (f,))]
    numbers = [a for a in parts if a.is_Number]
    rest = [a for a in parts if not a.is_Number]
    bases = [_base(a) for a in rest]
    simple = len(numbers) <= 1 and all(n.is_finite and n != 0 and n != 1 for n in numbers)
    if not simple or None in bases or len(set(bases)) != len(bases) or not all(a.is_commutative for a in rest):
        return sympy.Mul(*factors)
    if not rest:
        return numbers[0] if numbers else sympy.S.One
    if len(rest) == 1 and not numbers:
        return rest[0]
    if numbers and len(rest) == 1 and rest[0].is_Add:
        return sympy.Mul(*factors)  # (a number times a sum distributes)
    return reordered(sympy.Mul, numbers + rest)
