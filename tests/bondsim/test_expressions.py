"""bondsim.expressions against sympy's own construction: the flattener's renaming of local
symbols against ``xreplace``, the residuals against ``lhs - rhs`` — the same expressions,
argument for argument, on the shipped struts (stick-slip friction, end-stops, orifices,
real-gas and reference equations of state) and on sums whose terms merge."""

from __future__ import annotations

import gc
import itertools

import pytest
import sympy
from bondsim.models import load_strut

import bondsim as bs
from bondsim.component import as_equation
from bondsim.expressions import contains, difference, negative, product, renamed, signed, substituted, total
from bondsim.flatten import flatten
from bondsim.structure.alias import eliminate_aliases
from bondsim.structure.pipeline import PASSES, run
from bondsim.symbols import der, t


def _local_to_flat(flat) -> dict:
    """Every component's local symbol → its flat symbol."""
    out = {}
    for path, comp in flat.components.items():
        for table, flat_table in ((comp.variables, flat.variables), (comp.parameters, flat.parameters)):
            for local, info in table.items():
                out[info.symbol] = flat_table[f"{path}.{local}" if path else local].symbol
        for local, mode in comp.modes.items():
            out[mode.symbol] = flat.modes[f"{path}.{local}" if path else local].symbol
    return out


@pytest.mark.parametrize(("name", "eos"), [("naval_two_stage", "pr"), ("seed_two_stage", "span")])
def test_flat_equations_are_the_components_equations_xreplaced(name, eos):
    system = bs.System("rig")
    system.add(load_strut(name, eos=eos))
    flat = flatten(system)
    mapping = _local_to_flat(flat)
    checked = 0
    for path, comp in flat.components.items():
        mine = [eq for eq in flat.equations if eq.origin == (path or "rig")]
        reference = [as_equation(item) for item in comp.equations()]
        assert len(mine) == len(reference)
        for got, ref in zip(mine, reference, strict=True):
            for side, ref_side in ((got.lhs, ref.lhs), (got.rhs, ref.rhs)):
                assert sympy.srepr(side) == sympy.srepr(ref_side.xreplace(mapping))
                checked += 1
    assert checked > 100


def test_renaming_reorders_sums_and_products_as_sympy_does():
    a, b = sympy.Dummy("z", real=True), sympy.Dummy("y", real=True)
    x, y = sympy.Symbol("a.x", real=True), sympy.Symbol("b.y", real=True)  # the order of the names flips
    expr = 3 * a * b**2 - 2 * der(a) + sympy.exp(b) / a + t
    flat = {a: x, b: y}
    dx = sympy.Symbol("der(a.x)", real=True)

    def replace(e):
        return dx if isinstance(e, der) else flat.get(e)

    got = renamed(expr, replace)
    want = expr.xreplace({der(a): dx}).xreplace(flat)
    assert sympy.srepr(got) == sympy.srepr(want)
    assert got.args == want.args


@pytest.mark.parametrize(("name", "eos"), [("naval_two_stage", "pr"), ("seed_two_stage", "span")])
def test_residuals_are_sympys_differences(name, eos):
    system = bs.System("rig")
    system.add(load_strut(name, eos=eos))
    for eq in flatten(system).equations:
        assert sympy.srepr(difference(eq.lhs, eq.rhs)) == sympy.srepr(eq.lhs - eq.rhs)


def test_difference_of_sides_whose_terms_merge_or_cancel():
    x, y, k = sympy.symbols("x y k", real=True)
    cases = [
        (x, x),
        (2 * x + y, x),
        (x + 3, y + 1),
        (k * x * y, -k * x * y + 1),
        (sympy.Rational(1, 2) * x, 0.5 * x),
        (x - y, -y),
        (sympy.Integer(0), x + y),
        (x * y + sympy.exp(x), 2.5 - sympy.exp(x)),
        (-x, sympy.oo),
    ]
    for lhs, rhs in cases:
        assert sympy.srepr(difference(lhs, rhs)) == sympy.srepr(lhs - rhs), (lhs, rhs)


def test_products_and_sums_as_sympy_builds_them():
    x, y, z, k = sympy.symbols("x y z k", real=True)
    pieces = [x, y, 2 * x, -y, x * y, x**2, 1 / x, sympy.exp(x), sympy.exp(y), x + y, 2 * (x + y)]
    pieces += [sympy.Integer(3), sympy.Rational(1, 2), sympy.Float(2.5), sympy.sqrt(2), sympy.sin(x)]
    pieces += [k * sympy.sin(x), -x * y * z, sympy.Integer(-1), sympy.Integer(1), sympy.Integer(0), sympy.Abs(x)]
    for a, b in itertools.product(pieces, repeat=2):
        assert sympy.srepr(product(a, b)) == sympy.srepr(a * b), (a, b)
        assert sympy.srepr(total(a, b)) == sympy.srepr(a + b), (a, b)
        assert sympy.srepr(negative(a + b)) == sympy.srepr(-(a + b)), (a, b)
    for a, b, c in itertools.product(pieces[:11], repeat=3):
        assert sympy.srepr(product(a, b, c)) == sympy.srepr(sympy.Mul(a, b, c)), (a, b, c)
        assert sympy.srepr(total(a, b, c)) == sympy.srepr(sympy.Add(a, b, c)), (a, b, c)


@pytest.mark.parametrize(("name", "eos"), [("naval_two_stage", "pr"), ("seed_two_stage", "span")])
def test_alias_substitution_is_sympys_xreplace(name, eos):
    """The alias pass's substitution (a variable by ±another or by a value: terms may merge)
    of every residual and indicator of the shipped struts, against xreplace."""
    system = bs.System("rig")
    system.add(load_strut(name, eos=eos))
    before = run(flatten(system), PASSES[:2])
    full = eliminate_aliases(before).substitution
    assert len(full) > 20
    memo: dict = {}
    exprs = before.equations + [ev.indicator for ev in before.events] + [r.indicator for r in before.relations]
    for expr in exprs:
        assert sympy.srepr(substituted(expr, full, memo)) == sympy.srepr(expr.xreplace(full))


@pytest.mark.parametrize(("name", "eos"), [("naval_two_stage", "pr"), ("seed_two_stage", "span")])
def test_contains_is_sympys_has(name, eos):
    """contains() against has() for classes and atoms, on every residual of the shipped struts."""
    system = bs.System("rig")
    system.add(load_strut(name, eos=eos))
    s = run(flatten(system), PASSES[:1])
    x = s.variables[0]
    queries = [
        (sympy.Piecewise, sympy.Abs, sympy.Max),
        (sympy.exp,),
        (t,),
        (x,),
        (sympy.zoo, sympy.nan),
        (sympy.Pow, x),
    ]
    found = dict.fromkeys(range(len(queries)), 0)
    for expr in s.equations + [sympy.Piecewise((x, x > 0), (sympy.nan, True)), sympy.zoo * x, sympy.sin(3 * t) * x]:
        for k, query in enumerate(queries):
            assert contains(expr, *query) == expr.has(*query), (expr, query)
            found[k] += contains(expr, *query)
    assert all(found.values())  # every query is true somewhere


def test_substitution_whose_terms_merge_or_cancel():
    x, y, z, k = sympy.symbols("x y z k", real=True)
    exprs = [x + y, x - y, 2 * x * y + k, x * y / z, sympy.exp(x + y) * k, -x * y * z + 3, (x - y) ** 2, x + y + z]
    for mapping in ({y: x}, {y: -x}, {y: sympy.Integer(0)}, {y: 2 * x, z: sympy.Integer(1)}, {x: k, y: -k}):
        for expr in exprs:
            assert sympy.srepr(substituted(expr, mapping)) == sympy.srepr(expr.xreplace(mapping)), (expr, mapping)
    for sign in (1, -1):
        for expr in [*exprs, x, sympy.Integer(2)]:
            assert sympy.srepr(signed(sign, expr)) == sympy.srepr(sign * expr)


def test_renaming_and_differentiating_leave_no_cyclic_garbage():
    """A renaming and a derivative free their memos by reference counting (compile() pauses
    the cyclic collector: garbage in cycles stayed until its next run, 286k objects for a
    1000-mass chain)."""
    from bondsim.codegen.plan import cse, derivative

    x, y, k = sympy.symbols("x y k", real=True)
    a, b = sympy.symbols("a b", real=True)
    expr = k * (x - y) ** 2 + x * y * (x - y) ** 3  # (sum, product and power rules: no sympy.diff)
    gc.collect()
    enabled = gc.isenabled()
    gc.disable()
    try:
        out = renamed(expr, {x: a, y: b}.get)
        dx = derivative(out, a)
        temps, _ = cse([dx, out], "c")
        assert gc.collect() == 0
    finally:
        if enabled:
            gc.enable()
    assert out == expr.xreplace({x: a, y: b})  # (and they still compute what they did)
    assert sympy.simplify(dx - sympy.diff(out, a)) == 0
    assert temps
