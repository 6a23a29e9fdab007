"""Native (C) code against the generated Python code of the same model: the
same numbers for rhs, Jacobian and indicators (opaque Span EOS functions and
event relations included), Python call-backs for functions without a symbolic
body, errors of such call-backs raised rather than turned into numbers, and
the fallback to Python when no compiler is there."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components import EndStop, Fixed, Force, GasChamber, KarnoppFriction, Mass, Position, Spring
from bondsim.components.media import SpanNitrogen

import bondsim as bs
import bondsim.codegen.build as native
import bondsim.codegen.c as c_module
from bondsim.codegen.c import c_source
from bondsim.codegen.plan import Plan
from bondsim.solve.native_cvode import cvode_driver

pytestmark = pytest.mark.skipif(native.compiler() is None, reason="no C compiler (or cffi) on this machine")


def _span_spring():
    """Span nitrogen chamber squeezed by a prescribed piston: opaque EOS functions in C."""
    sys = bs.System("span_spring")
    gas = sys.add(GasChamber("gas", eos=SpanNitrogen(), V0=1e-3, p0=10e6, T0=293.15, area=1e-3))
    ground, piston = sys.add(Fixed("ground")), sys.add(Position("piston", s=0.5 * sympy.sin(bs.t)))
    sys.connect(gas.housing, ground.flange)
    sys.connect(gas.wall, piston.flange)
    return sys.compile()


def _block_on_stop():
    """Stick–slip block against an end stop: relations and guarded events in C."""
    sys = bs.System("block_stop")
    body, ground = sys.add(Mass("body", m=10.0)), sys.add(Fixed("ground"))
    fric = sys.add(KarnoppFriction("fric", F_S=500.0, F_C=300.0, V_S=0.05))
    stop = sys.add(EndStop("stop", -1.0, 0.05, 1e6, 1e3))
    push = sys.add(Force("push", F=800.0 * sympy.sin(3 * bs.t)))
    sys.connect(ground.flange, fric.flange_a, stop.flange_a)
    sys.connect(fric.flange_b, stop.flange_b, body.flange, push.flange)
    return sys.compile()


def _compare(model, states, t=0.3):
    """max relative difference of native and Python rhs, Jacobian, indicators and all variables."""
    code, p, z = model.code, model._p, model.initial_mode_vector()
    n, ni = len(model.layout.y), model.n_indicators
    fns = code.native.bind(p, z)
    worst = 0.0
    for y in states:
        pairs = []
        a, b = np.zeros(n), np.zeros(n)
        code.rhs(t, y, p, z, a)
        fns["rhs"](t, y, b)
        pairs.append((a, b))
        ja, jb = np.zeros((n, n)), np.zeros((n, n))
        code.jacobian(t, y, p, z, ja)
        fns["jacobian"](t, y, jb)
        pairs.append((ja.ravel(), jb.ravel()))
        ga, gb = np.zeros(ni), np.zeros(ni)
        code.indicators(t, y, p, z, ga)
        fns["indicators"](t, y, gb)
        pairs.append((ga, gb))
        va, vb = code.values(t, y, p, z), code.native.values(t, y, p, z)
        assert list(va) == list(vb)  # every variable, in the same order
        pairs.append((np.array([float(va[k]) for k in va]), np.array([vb[k] for k in vb])))
        for u, v in pairs:
            assert np.array_equal(np.isfinite(u), np.isfinite(v))
            fin = np.isfinite(u)
            assert np.array_equal(u[~fin], v[~fin])  # the same infinities
            scale = np.maximum(np.abs(u[fin]), 1e-300)
            worst = max(worst, float(np.max(np.abs(u[fin] - v[fin]) / scale, initial=0.0)))
    return worst


@pytest.mark.parametrize("build", [_span_spring, _block_on_stop])
def test_native_code_equals_python_code(build):
    model = build()
    assert model.code.native is not None
    rng = np.random.default_rng(7)
    y0 = model.initial_vector({})
    states = [y0 * (1 + 0.05 * rng.standard_normal(len(y0))) + 0.01 * rng.standard_normal(len(y0)) for _ in range(8)]
    worst = _compare(model, states)
    assert worst <= 1e-11, worst  # rounding only (measured about 1e-14 .. 3e-12)


def test_shared_sequence_of_a_large_model_equals_python_code(monkeypatch):
    """The C of a model above the optimiser's size limit whose rhs needs every assignment
    computes its sequence once, in a function that rhs and values call (forced here on a
    small model by a zero limit)."""
    monkeypatch.setenv("BONDSIM_CACHE", "off")  # (a cached library would not be the shared form)
    monkeypatch.setattr(native, "OPTIMISE_LINES", 0)
    model = _pushed_chain("pushed_chain")
    assert model.code.native is not None
    units = c_source(Plan(model.reduced, model.layout))
    assert "bondsim_sequence(t, y, p, z, w);" in units[0].text
    rng = np.random.default_rng(11)
    y0 = model.initial_vector({})
    states = [y0 * (1 + 0.05 * rng.standard_normal(len(y0))) + 0.01 * rng.standard_normal(len(y0)) for _ in range(8)]
    assert _compare(model, states) <= 1e-11


def _pushed_chain(name):
    """Three springs and masses under a sinusoidal push (every assignment feeds the rhs)."""
    sys = bs.System(name)
    prev = sys.add(Fixed("ground")).flange
    for i in range(3):
        spring, mass = sys.add(Spring(f"k{i}", k=1e4 * (i + 1))), sys.add(Mass(f"m{i}", m=1.0 + i, g=9.81))
        sys.connect(prev, spring.flange_a)
        sys.connect(spring.flange_b, mass.flange)
        prev = mass.flange
    sys.connect(prev, sys.add(Force("push", F=800.0 * sympy.sin(3 * bs.t))).flange)
    return sys.compile()


def test_sequence_in_pieces_gives_the_same_bits(monkeypatch):
    """A large model's sequence printed as several functions (one statement each, forced by
    SEQUENCE_PIECE = 1) computes the same bits as the same statements in one function, and
    agrees with the generated Python code."""
    monkeypatch.setenv("BONDSIM_CACHE", "off")
    monkeypatch.setattr(native, "OPTIMISE_LINES", 0)
    monkeypatch.setattr(c_module, "SEQUENCE_PIECE", 10**9)
    whole = _pushed_chain("whole_sequence")
    assert "bondsim_sequence_1(" not in c_source(Plan(whole.reduced, whole.layout))[0].text
    monkeypatch.setattr(c_module, "SEQUENCE_PIECE", 1)
    split = _pushed_chain("split_sequence")
    text = c_source(Plan(split.reduced, split.layout))[0].text
    n_assigns = len(Plan(split.reduced, split.layout).assigns)
    assert n_assigns > 5 and f"bondsim_sequence_{n_assigns - 1}(t, y, p, z, w);" in text  # one per assignment
    rng = np.random.default_rng(3)
    y0 = split.initial_vector({})
    states = [y0 * (1 + 0.05 * rng.standard_normal(len(y0))) + 0.01 * rng.standard_normal(len(y0)) for _ in range(4)]
    for y in states:
        outs = []
        for model in (whole, split):
            fns, out = model.code.native.bind(model._p, model.initial_mode_vector()), np.zeros(len(y0))
            fns["rhs"](0.3, y, out)
            outs.append((out, model.code.native.values(0.3, y, model._p, model.initial_mode_vector())))
        assert np.array_equal(outs[0][0], outs[1][0])
        assert outs[0][1] == outs[1][1]
    assert _compare(split, states) <= 1e-11


def test_table_stores_of_a_large_model_equal_python_code(monkeypatch):
    """Above TABLE_MIN stores, the C of a large model writes copies of array entries and
    numbers from static tables (forced here on a small model by zero limits): the
    same values as the generated Python code's statements."""
    monkeypatch.setenv("BONDSIM_CACHE", "off")
    monkeypatch.setattr(native, "OPTIMISE_LINES", 0)
    monkeypatch.setattr(c_module, "TABLE_MIN", 1)
    sys = bs.System("tabled_chain")
    prev = sys.add(Fixed("ground", s0=0.1)).flange
    for i in range(3):
        spring, mass = sys.add(Spring(f"k{i}", k=1e4 * (i + 1), s_rel0=0.2)), sys.add(Mass(f"m{i}", m=1.0 + i, g=9.81))
        sys.connect(prev, spring.flange_a)
        sys.connect(spring.flange_b, mass.flange)
        prev = mass.flange
    sys.connect(prev, sys.add(Force("push", F=800.0 * sympy.sin(3 * bs.t))).flange)
    model = sys.compile()
    units = c_source(Plan(model.reduced, model.layout))
    text = "\n".join(u.text for u in units)
    for read in (
        "w[to[k]] = y[from[k]]",
        "out[to[k]] = w[from[k]]",
        "out[to[k]] = -w[from[k]]",
        "out[to[k]] = value[k]",
    ):
        assert read in text  # input copies in the sequence; copies, negated copies and numbers in results
    assert not any(u.hot for u in units if "bondsim_sequence(t" in u.text)  # above the limit: -O0
    rng = np.random.default_rng(5)
    y0 = model.initial_vector({})
    states = [y0 * (1 + 0.05 * rng.standard_normal(len(y0))) + 0.01 * rng.standard_normal(len(y0)) for _ in range(8)]
    assert _compare(model, states) == 0.0  # copies and numbers: the same bits


def test_native_and_python_simulations_agree():
    model = _block_on_stop()
    res_c = model.simulate(4.0, rtol=1e-10, atol=1e-12, output=81)
    lib, model.code.native = model.code.native, None
    try:
        res_py = model.simulate(4.0, rtol=1e-10, atol=1e-12, output=81)
    finally:
        model.code.native = lib
    assert [e.name for e in res_c.events] == [e.name for e in res_py.events]
    assert np.allclose([e.time for e in res_c.events], [e.time for e in res_py.events], rtol=0, atol=1e-8)
    assert np.allclose(res_c["body.s"], res_py["body.s"], rtol=1e-7, atol=1e-10)


def _pushed(name):
    sys = bs.System(name)
    m, f = sys.add(Mass("m", m=2.0)), sys.add(Force("f", F=bs.Input("load", "N")))
    sys.connect(m.flange, f.flange)
    return sys.compile()


def test_function_without_symbolic_body_is_called_back():
    model = _pushed("pushed_native")
    assert model.code.native.callback_names  # the Input signal is evaluated in Python
    res = model.simulate(1.0, inputs={"load": lambda t: 6.0 * t}, rtol=1e-10, atol=1e-12)
    assert res["m.s"][-1] == pytest.approx(1.0 / 2.0, rel=1e-7)  # s = F' t³/(6m)


def test_error_in_a_called_back_function_is_raised():
    model = _pushed("pushed_error")

    def broken(t):
        raise TypeError("load curve not defined here")

    with pytest.raises(TypeError, match="load curve not defined"):
        model.simulate(1.0, inputs={"load": broken})


def test_without_a_compiler_the_python_code_runs(monkeypatch):
    monkeypatch.setattr(native, "compiler", lambda: None)
    model = _pushed("pushed_python_only")
    assert model.code.native is None
    res = model.simulate(1.0, inputs={"load": 4.0}, rtol=1e-10, atol=1e-12)
    assert res["m.s"][-1] == pytest.approx(1.0, rel=1e-8)  # s = F t²/(2m)


def test_cvode_segments_run_in_the_c_driver():
    # with SUNDIALS from scikit-sundae and a compiler, every CVODE segment runs in C
    if cvode_driver() is None:
        pytest.skip("SUNDIALS libraries of scikit-sundae not found")
    model = _pushed("pushed_driver")
    res = model.simulate(1.0, inputs={"load": 4.0}, rtol=1e-10, atol=1e-12)
    assert res["m.s"][-1] == pytest.approx(1.0, rel=1e-8)
    assert res.info["stats"]["c_segments"] > 0 and res.info["stats"]["nsteps"] > 0


def _chain(n):
    from bondsim.components import Spring

    sys = bs.System(f"chain_{n}")
    prev = sys.add(Fixed("ground")).flange
    for i in range(n):
        k, m = sys.add(Spring(f"k{i}", k=1e4)), sys.add(Mass(f"m{i}", m=1.0))
        sys.connect(prev, k.flange_a)
        sys.connect(k.flange_b, m.flange)
        prev = m.flange
    return sys.compile()


def test_sparse_and_dense_linear_solvers_agree_and_conserve_energy():
    if cvode_driver() is None:
        pytest.skip("SUNDIALS libraries of scikit-sundae not found")
    model = _chain(30)  # 60 states: "auto" factors sparse
    kw = dict(initial={"m0.s": 0.01}, rtol=1e-10, atol=1e-13, output=51)
    dense = model.simulate(0.2, linear_solver="dense", **kw)
    sparse = model.simulate(0.2, linear_solver="sparse", **kw)
    for i in (0, 10, 29):
        assert np.allclose(sparse[f"m{i}.s"], dense[f"m{i}.s"], rtol=0, atol=1e-9)
    # independent check: the undamped chain keeps its energy — at the start the first mass
    # stretches spring 0 and compresses spring 1 by 0.01 m each: 2·½k·0.01² = 1 J
    energy = sum(0.5 * sparse[f"m{i}.v"] ** 2 for i in range(30))
    energy = energy + sum(0.5 * 1e4 * sparse[f"k{i}.f"] ** 2 / 1e8 for i in range(30))
    assert np.allclose(energy, 2 * 0.5 * 1e4 * 0.01**2, rtol=1e-6)  # measured 5e-8


def test_unknown_linear_solver_is_rejected():
    with pytest.raises(ValueError, match="unknown linear_solver 'klu'"):
        _chain(2).simulate(0.1, linear_solver="klu")
