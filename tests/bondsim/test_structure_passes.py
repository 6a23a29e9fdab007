"""Each structural pass on its own, on textbook cases.  The passes are called
directly, in the order ``bondsim.structure.pipeline.PASSES`` lists them."""

from __future__ import annotations

import math

import pytest
import sympy
from bondsim.components.contact import EndStop
from bondsim.components.mechanical import Fixed, Mass, Spring

import bondsim as bs
from bondsim import der
from bondsim.flatten import flatten
from bondsim.structure import pipeline, reduce
from bondsim.structure.alias import eliminate_aliases
from bondsim.structure.balance import check_balance
from bondsim.structure.blt import sort_and_tear
from bondsim.structure.dummy import select_dummy_derivatives
from bondsim.structure.index import pantelides
from bondsim.structure.matching import dulmage_mendelsohn, maximum_matching
from bondsim.structure.state import Assign, SystemStructure, TornBlock


class Equations(bs.Component):
    """A component given by its equations, for structural tests.

    Variables
    ---------
    (each name in ``variables``) [1]: an unknown
    """

    def __init__(self, name, variables, build, parameters=None, priority=None):
        super().__init__(name)
        self.sym = {v: self.variable(v, "1", state_priority=(priority or {}).get(v, 0)) for v in variables}
        for p, value in (parameters or {}).items():
            self.sym[p] = self.parameter(p, value, "1")
        self._build = build

    def equations(self):
        return self._build(self.sym)


def structure_before(stage, variables, build, **kw) -> SystemStructure:
    """Component 'c' flattened and run through the passes that come before ``stage``."""
    system = bs.System("s")
    system.add(Equations("c", variables, build, **kw))
    return pipeline.run(flatten(system), pipeline.PASSES[: pipeline.PASSES.index(stage)])


def var(s: SystemStructure, name: str) -> int:
    return [v.name for v in s.variables].index(name)


def eq(s: SystemStructure, description: str) -> int:
    return s.descriptions.index(description)


# Pantelides and dummy derivatives on the Cartesian pendulum (index 3) ------------------------
def pendulum(c):
    x, y, u, v, lam, L, g = (c[k] for k in ("x", "y", "u", "v", "lam", "L", "g"))
    return [
        sympy.Eq(der(x), u),
        sympy.Eq(der(y), v),
        sympy.Eq(der(u), -lam * x),
        sympy.Eq(der(v), -lam * y - g),
        sympy.Eq(x**2 + y**2, L**2),
    ]


KINEMATIC_X, KINEMATIC_Y = "c: der(c.x) = c.u", "c: der(c.y) = c.v"
DYNAMIC_X, DYNAMIC_Y = "c: der(c.u) = -c.lam*c.x", "c: der(c.v) = -c.g - c.lam*c.y"
CONSTRAINT = "c: c.x**2 + c.y**2 = c.L**2"


@pytest.fixture(scope="module")
def pendulum_reduced() -> SystemStructure:
    s = structure_before(pantelides, ["x", "y", "u", "v", "lam"], pendulum, parameters={"L": 1.0, "g": 9.81})
    assert s.n_original == len(s.equations) == 5  # balanced: five equations, five families
    return pantelides(s)


def test_pendulum_differentiates_the_constraint_twice_and_the_kinematics_once(pendulum_reduced):
    s = pendulum_reduced
    orders = {s.descriptions[i]: 0 for i in range(s.n_original)}
    for i in range(len(s.equations)):
        base = s.descriptions[s.original(i)]
        orders[base] = max(orders[base], s.order(i))
    # index 3: the position constraint needs two differentiations to contain lam's partner der²(x, y),
    # the kinematic equations once (to relate der²(x) to der(u)); the dynamics never
    assert orders == {KINEMATIC_X: 1, KINEMATIC_Y: 1, DYNAMIC_X: 0, DYNAMIC_Y: 0, CONSTRAINT: 2}
    assert [s.descriptions[i] for i in s.differentiated] == [KINEMATIC_X, KINEMATIC_Y, CONSTRAINT]
    assert len(s.equations) == 9 and s.descriptions[-1] == f"d^2/dt^2 of [{CONSTRAINT}]"


def test_pendulum_matching(pendulum_reduced):
    """By hand, with candidates in index order (x y u v lam der(x) der(y) der(u) der(v)): the greedy
    start gives der(x)=u → der(x), der(y)=v → der(y), the x dynamics → lam (lam precedes der(u)),
    the y dynamics → der(v), the constraint unmatched.  Its derivative finds no augmenting path
    (der(x), der(y) are taken by the kinematics), so the constraint and both kinematic equations
    are differentiated and the assignment moves up: d/dt kinematics → der²(x), der²(y).  From
    d²/dt² of the constraint the path der²(x) → d/dt(der(x) = u) → der(u) (free) flips."""
    s = pendulum_reduced
    got = {s.descriptions[e]: s.variables[v].name for e, v in s.matching.items()}
    assert got == {
        DYNAMIC_X: "c.lam",
        DYNAMIC_Y: "der(c.v)",
        f"d^1/dt^1 of [{KINEMATIC_X}]": "der(c.u)",
        f"d^1/dt^1 of [{KINEMATIC_Y}]": "der(der(c.y))",
        f"d^2/dt^2 of [{CONSTRAINT}]": "der(der(c.x))",
    }
    for e, v in s.matching.items():  # a perfect matching onto highest derivatives
        assert s.highest(v) and v in s.incidence[e] and s.eq_der[e] is None
    assert len(set(s.matching.values())) == len(s.matching) == sum(1 for d in s.eq_der if d is None)


def test_pendulum_dummy_derivatives_leave_one_position_and_one_velocity(pendulum_reduced):
    s = select_dummy_derivatives(pendulum_reduced)
    states = sorted(s.variables[j].name for j in s.states)
    # two states (2 degrees of freedom of the first-order system): a coordinate and its velocity
    assert len(states) == 2 and states in (["c.u", "c.x"], ["c.v", "c.y"])
    # one dummy per differentiated equation: 3 at the top level, 1 below (d/dt of the constraint)
    assert len(s.dummies) == 4
    assert all(s.var_base[j] is not None for j in s.dummies)  # only derivatives become dummies
    # the index-1 system: every equation matched to a distinct algebraic unknown or state derivative
    assert len(s.matching) == len(s.equations) == len(s.unknowns)
    assert set(s.matching.values()) == set(s.unknowns)
    assert all(v in s.incidence[e] for e, v in s.matching.items())
    reduced = reduce(s.flat)
    assert sorted(x.name for x in reduced.states) == states
    assert (
        sorted(d.name for d in reduced.dummy_derivatives)
        == reduced.dummies
        == sorted(s.variables[j].name for j in s.dummies)
    )


# Dulmage–Mendelsohn ----------------------------------------------------------------------------
def test_dulmage_mendelsohn_over_determined():
    # e0: x0 = 1, e1: x0 = 2, e2: x0 + x1 = 0 — x0 twice determined, x1 well determined by e2
    incidence = [{0}, {0}, {0, 1}]
    e2v, v2e = maximum_matching(incidence, 2)
    assert len(e2v) == 2
    over_e, over_v, under_e, under_v = dulmage_mendelsohn(incidence, 2, e2v, v2e)
    assert (over_e, over_v, under_e, under_v) == ({0, 1}, {0}, set(), set())
    # the decomposition does not depend on which maximum matching is used
    other = ({1: 0, 2: 1}, {0: 1, 1: 2})
    assert dulmage_mendelsohn(incidence, 2, *other) == (over_e, over_v, under_e, under_v)


def test_dulmage_mendelsohn_under_determined():
    # e0: x0 + x1 = 0, e1: x1 + x2 = 0 (three unknowns, two equations), e2: x3 = 1 (well determined)
    incidence = [{0, 1}, {1, 2}, {3}]
    e2v, v2e = maximum_matching(incidence, 4)
    assert len(e2v) == 3
    over_e, over_v, under_e, under_v = dulmage_mendelsohn(incidence, 4, e2v, v2e)
    assert (over_e, over_v, under_e, under_v) == (set(), set(), {0, 1}, {0, 1, 2})
    other = ({0: 1, 1: 2, 2: 3}, {1: 0, 2: 1, 3: 2})  # x0 left free instead of x2
    assert dulmage_mendelsohn(incidence, 4, *other) == (over_e, over_v, under_e, under_v)


def test_balance_names_the_under_determined_part():
    def build(c):
        x, y, z, w = (c[k] for k in "xyzw")
        return [sympy.Eq(x + y, sympy.sin(z)), sympy.Eq(y * z, 3), sympy.Eq(w, 2 * sympy.cos(w) - 1)]

    s = structure_before(check_balance, ["x", "y", "z", "w"], build)
    with pytest.raises(bs.StructureError, match="under-determined") as exc:
        check_balance(s)
    assert sorted(exc.value.variables) == ["c.x", "c.y", "c.z"]
    assert sorted(exc.value.equations) == ["c: c.x + c.y = sin(c.z)", "c: c.y*c.z = 3"]


def test_balance_names_the_over_determined_part():
    def build(c):
        x, y = c["x"], c["y"]
        return [sympy.Eq(x**2, 2), sympy.Eq(sympy.exp(x), 3), sympy.Eq(x + y**3, 0)]

    s = structure_before(check_balance, ["x", "y"], build)
    with pytest.raises(bs.StructureError, match="over-determined") as exc:
        check_balance(s)
    assert sorted(exc.value.equations) == ["c: c.x**2 = 2", "c: exp(c.x) = 3"]
    assert exc.value.variables == []


# alias elimination -------------------------------------------------------------------------------
def aliases(c):
    a, b, cc, d, e, y, z, w, k = (c[n] for n in ("a", "b", "c", "d", "e", "y", "z", "w", "k"))
    return [
        sympy.Eq(a, b),  # a = b
        sympy.Eq(b, -cc),  # b = -c
        sympy.Eq(cc + d, 0),  # c = -d
        sympy.Eq(d, e),  # d = e
        sympy.Eq(der(e), -k * a),  # the one dynamic equation of the chain
        sympy.Eq(y, a + e * z),
        sympy.Eq(z, -w),  # z = -w
        sympy.Eq(w, 3 * k),  # w = 3k: the set {z, w} has a fixed value
    ]


def test_alias_chain_with_negations():
    variables = ["a", "b", "c", "d", "e", "y", "z", "w"]
    s0 = structure_before(eliminate_aliases, variables, aliases, parameters={"k": 2.0})
    s = eliminate_aliases(s0)
    sym = {v.name: v for v in s0.variables}
    a, b, c, d, e, z, w = (sym[f"c.{n}"] for n in "abcdezw")
    k = s0.flat.symbol("c.k")
    # e is kept: it is the differentiated member of the chain; the signs multiply along the chain
    assert [v.name for v in s.variables] == ["c.e", "c.y"]
    assert s.observables == {a: e, b: e, c: -e, d: e, z: -3 * k, w: 3 * k}
    # independent check: every consumed alias equation holds identically after substitution
    for original, description in zip(s0.equations, s0.descriptions, strict=True):
        if description not in s.descriptions:
            assert sympy.expand(original.xreplace(s.observables)) == 0, description
    assert s.equations == [der_sym(e) + k * e, sym["c.y"] - e + 3 * k * e]


def test_alias_of_a_differentiated_variable_substitutes_its_derivative():
    def build(c):
        x, xm, v, w = c["x"], c["xm"], c["v"], c["w"]
        return [sympy.Eq(xm, -x), sympy.Eq(der(xm), v), sympy.Eq(der(v), -xm), sympy.Eq(w, der(x))]

    s0 = structure_before(eliminate_aliases, ["x", "xm", "v", "w"], build, priority={"x": 1})
    s = eliminate_aliases(s0)
    x, xm, v, w = (s0.flat.symbol(f"c.{n}") for n in ("x", "xm", "v", "w"))
    # x and xm are both differentiated; x has the higher state priority and stays
    assert s.observables == {xm: -x}
    assert s.substitution[der_sym(xm)] == -der_sym(x)
    assert s.derivatives == {x: der_sym(x), v: der_sym(v)}
    assert s.equations == [-der_sym(x) - v, der_sym(v) - x, w - der_sym(x)]


def der_sym(x):
    return sympy.Symbol(f"der({x.name})", real=True)


# BLT -------------------------------------------------------------------------------------------
def triangular(c):
    a, b, cc, d, p = (c[n] for n in ("a", "b", "c", "d", "p"))
    return [  # listed out of order on purpose
        sympy.Eq(d**3 + d, b),  # 3: nonlinear in d, needs b
        sympy.Eq(b + cc, a),  # 2: a 2×2 linear block in (b, c), needs a
        sympy.Eq(a, p * sympy.cos(bs.t)),  # 1: explicit (time-dependent, so not an alias)
        sympy.Eq(b - cc, 1),  # 2
    ]


def test_blt_of_a_block_triangular_system():
    s = sort_and_tear(structure_before(sort_and_tear, ["a", "b", "c", "d"], triangular, parameters={"p": 1.5}))
    a, b, c, d = (s.flat.symbol(f"c.{n}") for n in "abcd")
    p = s.flat.symbol("c.p")
    kinds = [(type(item).__name__, item.var if isinstance(item, Assign) else tuple(item.tears)) for item in s.sequence]
    # blocks in dependency order: {a}, then {b, c} (solved together), then the torn {d}
    assert [k for k, _ in kinds] == ["Assign", "Assign", "Assign", "TornBlock"]
    assert kinds[0][1] == a and {kinds[1][1], kinds[2][1]} == {b, c} and kinds[3][1] == (d,)
    solved = {item.var: item.expr for item in s.sequence if isinstance(item, Assign)}
    # by hand: a = p cos t, b = (a + 1)/2, c = (a − 1)/2
    assert sympy.simplify(solved[a] - p * sympy.cos(bs.t)) == 0
    assert sympy.simplify(solved[b] - (a + 1) / 2) == 0 and sympy.simplify(solved[c] - (a - 1) / 2) == 0
    torn = s.sequence[3]
    assert isinstance(torn, TornBlock) and sympy.expand(torn.residuals[0] - (d**3 + d - b)) == 0


# the massless node between a spring and an end stop (issue 10, item 5) --------------------------
def stop_chain(node_mass=None):
    system = bs.System("chain")
    ground, spring = system.add(Fixed("ground")), system.add(Spring("spring", k=1e4))
    stop, body = system.add(EndStop("stop", x_min=-0.1, x_max=0.1)), system.add(Mass("body", m=1.0))
    system.connect(ground.flange, spring.flange_a)
    if node_mass is None:
        system.connect(spring.flange_b, stop.flange_a)
    else:
        node = system.add(Mass("node", m=node_mass))
        system.connect(spring.flange_b, node.flange, stop.flange_a)
    system.connect(stop.flange_b, body.flange)
    return system


def test_stop_without_mass_at_its_node_is_a_structure_error_naming_the_mode():
    with pytest.raises(bs.StructureError) as exc:
        reduce(flatten(stop_chain()))
    assert exc.value.variables == ["der(stop.flange_a.s)"]
    # the stop's own equations (its contact-force block since the one-sided EndStop), and only those
    assert exc.value.equations and all(eq.startswith("stop: ") for eq in exc.value.equations)
    msg = str(exc.value)
    # the one-sided EndStop switches by declared contact modes, not by relations, so the message names
    # the equation block and the variable (the relation texts it quoted before no longer exist)
    assert "stop" in msg and "der(stop.flange_a.s)" in msg and "divides by zero in some mode" in msg


def test_stop_with_a_mass_at_its_node_compiles_and_moves_freely_while_open():
    system = stop_chain(node_mass=0.5)
    reduced = reduce(flatten(system))
    assert not any(item.expr.has(sympy.zoo, sympy.nan) for item in reduced.sequence if isinstance(item, Assign))
    model = system.compile()
    t_end, v0, s0 = 0.05, 1.0, 0.01
    res = model.simulate(t_end, initial={"node.s": s0, "body.v": v0}, output=[0.0, t_end])
    # the stop stays open (|x| ≤ 0.06 < 0.1): the body coasts, the node oscillates on the spring alone
    omega = (1e4 / 0.5) ** 0.5
    assert res["body.s"][-1] == pytest.approx(v0 * t_end, rel=1e-6)
    assert res["node.s"][-1] == pytest.approx(s0 * math.cos(omega * t_end), rel=1e-4)


# relations, derivative symbols, and the pipeline as a whole --------------------------------------
def test_relations_become_modes_numbered_in_order():
    def build(c):
        x, y, z = c["x"], c["y"], c["z"]
        return [
            sympy.Eq(y, sympy.Piecewise((x, x > 1), (0, True))),
            sympy.Eq(z, sympy.Abs(x - 2)),  # rewritten as a Piecewise on x - 2 >= 0
            sympy.Eq(der(x), 1),
        ]

    s = pipeline.PASSES[0](structure_before(pipeline.PASSES[0], ["x", "y", "z"], build))
    x = s.flat.symbol("c.x")
    assert [(r.mode.name, r.indicator, r.strict) for r in s.relations] == [
        ("__rel0", x - 1, True),
        ("__rel1", x - 2, False),
    ]
    assert s.mode_values == {r.mode: (0.0, 1.0) for r in s.relations}
    for residual in s.equations[:2]:  # conditions now test modes, not the variable
        conds = [c for pw in residual.atoms(sympy.Piecewise) for _, c in pw.args]
        assert all(c == True or c.free_symbols <= {r.mode for r in s.relations} for c in conds)  # noqa: E712


def test_der_of_a_parameter_is_a_structure_error():
    def build(c):
        return [sympy.Eq(c["x"], der(c["k"]))]

    s = structure_before(pipeline.PASSES[1], ["x"], build, parameters={"k": 1.0})
    with pytest.raises(bs.StructureError, match="c.k, which is not a model variable"):
        pipeline.PASSES[1](s)


def test_passes_leave_their_input_unchanged_and_reduce_runs_them_all():
    s = structure_before(pantelides, ["x", "y", "u", "v", "lam"], pendulum, parameters={"L": 1.0, "g": 9.81})
    before = (list(s.equations), list(s.variables), [set(v) for v in s.incidence], list(s.eq_der))
    after = pantelides(s)
    assert (s.equations, s.variables, s.incidence, s.eq_der) == before and len(after.equations) > len(s.equations)
    final = pipeline.run(s.flat)
    reduced = reduce(s.flat)
    assert reduced.structure is not None and reduced.structure.sequence == final.sequence
    assert reduced.states == [final.variables[j] for j in final.states]
