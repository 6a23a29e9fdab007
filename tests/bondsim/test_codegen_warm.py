"""A warm compile (reduced structure and generated code from the code cache)
gives bit-identical results to the cold compile of the same model, events,
modes and implemented functions (an Input signal) included; a changed model
misses the cache."""

from __future__ import annotations

import numpy as np
import sympy
from bondsim.components import EndStop, Fixed, Force, KarnoppFriction, Mass

import bondsim as bs
from bondsim.codegen import Backend


def _block_on_stop(F=800.0):
    """Stick–slip block against an end stop, pushed by a force that is partly an Input signal."""
    sys = bs.System("block_stop")
    body, ground = sys.add(Mass("body", m=10.0)), sys.add(Fixed("ground"))
    fric = sys.add(KarnoppFriction("fric", F_S=500.0, F_C=300.0, V_S=0.05))
    stop = sys.add(EndStop("stop", -1.0, 0.05, 1e6, 1e3))
    push = sys.add(Force("push", F=F * sympy.sin(3 * bs.t)))
    extra = sys.add(Force("extra", F=bs.Input("load", "N")))
    sys.connect(ground.flange, fric.flange_a, stop.flange_a)
    sys.connect(fric.flange_b, stop.flange_b, body.flange, push.flange, extra.flange)
    return sys


def _run(model):
    return model.simulate(3.0, inputs={"load": lambda t: 50.0 * t}, rtol=1e-9, atol=1e-12, output=61)


def test_warm_compile_is_bit_identical_to_the_cold_one(tmp_path, monkeypatch):
    monkeypatch.setenv("BONDSIM_CACHE", str(tmp_path / "cache"))
    cold = _block_on_stop().compile()
    assert cold.structure_from_cache is False and cold.code.from_cache is False
    res_cold = _run(cold)
    warm = _block_on_stop().compile()
    assert warm.structure_from_cache is True and warm.code.from_cache is True
    assert warm.states == cold.states and warm.algebraics == cold.algebraics
    assert warm.code.source == cold.code.source
    res_warm = _run(warm)
    assert [(e.name, e.time) for e in res_warm.events] == [(e.name, e.time) for e in res_cold.events]
    assert len(res_cold.events) >= 3  # stick, slip and stop events were exercised
    for name in ("body.s", "body.v", "fric.f", "stop.f"):
        assert np.array_equal(res_warm[name], res_cold[name]), name


def test_a_changed_model_misses_the_structure_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("BONDSIM_CACHE", str(tmp_path / "cache"))
    _block_on_stop().compile()
    other = _block_on_stop(F=sympy.Integer(900)).compile()  # another force law: other equations
    assert other.structure_from_cache is False
    same_structure = _block_on_stop().compile()
    assert same_structure.structure_from_cache is True


def test_python_and_native_code_are_one_kind_of_backend(tmp_path, monkeypatch):
    monkeypatch.setenv("BONDSIM_CACHE", str(tmp_path / "cache"))
    model = _block_on_stop().compile()
    backends = [model.code.python] + ([model.code.native] if model.code.native is not None else [])
    y, p, z = model.initial_vector({}), model._p, model.initial_mode_vector()
    rates = []
    for backend in backends:
        assert isinstance(backend, Backend)
        out = np.zeros(len(y))
        backend.bind(p, z)["rhs"](0.0, y, out)
        backend.raise_pending()
        rates.append(out)
        assert backend.values(0.0, y, p, z)["body.s"] == y[model.states.index("body.s")]
    for other in rates[1:]:
        assert np.allclose(other, rates[0], rtol=1e-12, atol=0)
