"""A simulation run owns its parameters, modes and inputs: the compiled model is not
changed, so one model can be simulated from several threads at once."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from bondsim.components import Damper, Fixed, Force, Mass, Spring

import bondsim as bs


def _msd():
    sys = bs.System("run_msd")
    ground, spring = sys.add(Fixed("ground")), sys.add(Spring("spring", k=4e4))
    damper, body = sys.add(Damper("damper", d=200.0)), sys.add(Mass("body", m=10.0))
    push = sys.add(Force("push", F=bs.Input("load", "N")))
    sys.connect(ground.flange, spring.flange_a, damper.flange_a)
    sys.connect(spring.flange_b, damper.flange_b, body.flange, push.flange)
    return sys.compile()


RUNS = [
    {"params": {"spring.k": 5e4}, "inputs": {"load": 100.0}},
    {"params": {"spring.k": 1e3, "body.m": 2.0}, "inputs": {"load": lambda t: 50.0 * np.sin(30 * t)}},
    {"params": {"damper.d": 5.0}, "inputs": {"load": ([0.0, 0.5, 1.0], [0.0, 80.0, 0.0])}},
]


def _simulate(model, kwargs):
    return model.simulate(1.0, initial={"body.s": 0.01}, rtol=1e-9, atol=1e-12, **kwargs)


def test_simulate_leaves_the_model_unchanged():
    model = _msd()
    before = model.parameter_values()
    res = _simulate(model, RUNS[0])
    assert res.info["params"]["spring.k"] == 5e4
    assert model.parameter_values() == before  # the defaults, untouched
    # the static deflection under the load: F / k
    res = model.simulate(5.0, params={"spring.k": 5e4}, inputs={"load": 100.0}, initial={"body.s": 0.0})
    assert res["body.s"][-1] == pytest.approx(100.0 / 5e4, rel=1e-6)
    res = model.simulate(5.0, initial={"body.s": 0.0})  # default load 0, default k
    assert abs(res["body.s"][-1]) <= 1e-12


def test_threads_give_the_results_of_sequential_runs():
    model = _msd()
    sequential = [_simulate(model, kwargs) for kwargs in RUNS]
    results: dict = {}
    errors: list = []

    def work(k):
        try:
            for _ in range(3):
                results.setdefault(k, []).append(_simulate(model, RUNS[k]))
        except Exception as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(len(RUNS))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    for k, ref in enumerate(sequential):
        for res in results[k]:
            assert np.array_equal(res.t, ref.t)
            for name in ("body.s", "body.v", "push.F"):
                assert np.array_equal(res[name], ref[name]), (k, name)
    # and the runs differ from each other, so the comparison can fail
    assert not np.allclose(sequential[0]["body.s"], sequential[1]["body.s"])
