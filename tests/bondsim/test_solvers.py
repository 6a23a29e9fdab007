"""Every solver on every model kind (issue 10, item 1): plain ODE, ODE with events, torn
DAE, DAE with events, index-reduced prescribed motion.  Each agrees with the default
solver, and the plain ODE and the torn DAE with their closed forms / references."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import sympy
from bondsim.components import Damper, EndStop, Fixed, Mass, Position, Spring
from scipy.optimize import brentq

import bondsim as bs
from bondsim.structure import TornBlock

sys.path.append(str(Path(__file__).resolve().parents[1]))  # tests/bondsim must not shadow bondsim
from implicit_models import Implicit, SoftSpring, dropped_on  # noqa: E402

SOLVERS = ["auto", "cvode", "ida", "scipy-radau", "scipy-bdf", "scipy-lsoda"]
TOL = {"rtol": 1e-9, "atol": 1e-12}


def plain_ode():
    sys = bs.System("msd")
    ground, spring = sys.add(Fixed("ground")), sys.add(Spring("spring", k=400.0))
    damper, body = sys.add(Damper("damper", d=4.0)), sys.add(Mass("body", m=1.0))
    sys.connect(ground.flange, spring.flange_a, damper.flange_a)
    sys.connect(spring.flange_b, damper.flange_b, body.flange)
    return sys.compile(), {"initial": {"body.s": 0.01}}, 1.0


def ode_with_events():
    sys = bs.System("drop")
    ground, body = sys.add(Fixed("ground")), sys.add(Mass("body", m=1.0, g=9.81, s_start=0.2))
    stop = sys.add(EndStop("stop", x_min=0.0, x_max=10.0, Kb=1e4, Db=20.0, Pd=1e-3))
    sys.connect(ground.flange, stop.flange_a)
    sys.connect(stop.flange_b, body.flange)
    return sys.compile(), {}, 0.5


def torn_dae():
    sys = bs.System("implicit")
    sys.add(Implicit("c"))
    return sys.compile(), {}, 1.0


def dae_with_events():
    return dropped_on(SoftSpring("spring"), "soft_drop"), {"initial": {"body.s": 0.05}}, 0.4


def prescribed_motion():
    sys = bs.System("shaker")
    drive = sys.add(Position("drive", s=0.01 * sympy.sin(20 * bs.t)))
    base, body = sys.add(Mass("base", m=2.0)), sys.add(Mass("body", m=1.0))
    spring, damper = sys.add(Spring("spring", k=900.0)), sys.add(Damper("damper", d=3.0))
    sys.connect(drive.flange, base.flange, spring.flange_a, damper.flange_a)
    sys.connect(spring.flange_b, damper.flange_b, body.flange)
    return sys.compile(), {}, 0.6


KINDS = {
    "plain ODE": (plain_ode, ["body.s", "body.v"]),
    "ODE with events": (ode_with_events, ["body.s", "body.v", "stop.f"]),
    "torn DAE": (torn_dae, ["c.x", "c.q"]),
    "DAE with events": (dae_with_events, ["body.s", "spring.f", "stop.f"]),
    "prescribed motion": (prescribed_motion, ["body.s", "drive.F"]),
}
_cache: dict = {}


def _reference(kind):
    if kind not in _cache:
        build, _ = KINDS[kind]
        model, kwargs, t_end = build()
        _cache[kind] = (model, kwargs, t_end, model.simulate(t_end, output=201, **kwargs, **TOL))
    return _cache[kind]


def test_the_model_kinds_are_what_they_claim():
    def tears(kind):
        return any(isinstance(i, TornBlock) for i in _reference(kind)[0].reduced.sequence)

    assert not tears("plain ODE") and not tears("ODE with events") and tears("torn DAE")
    assert tears("DAE with events") and _reference("DAE with events")[0].n_indicators > 0
    assert _reference("ODE with events")[0].n_indicators > 0 and len(_reference("ODE with events")[3].events) >= 2
    assert len(_reference("DAE with events")[3].events) >= 2
    assert _reference("prescribed motion")[0].reduced.differentiated  # index reduction ran


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("kind", list(KINDS))
def test_every_solver_agrees_with_the_default(kind, solver):
    model, kwargs, t_end, ref = _reference(kind)
    res = model.simulate(t_end, output=201, solver=solver, **kwargs, **TOL)
    assert res.info["solver"] == (ref.info["solver"] if solver == "auto" else solver)
    # every event, by name and time: at separation from the one-sided stop the contact-force law
    # (∝ penetration) and the penetration share one zero; every solver must resolve it the same way
    assert [e.name for e in res.events] == [e.name for e in ref.events]
    assert np.allclose([e.time for e in res.events], [e.time for e in ref.events], rtol=0, atol=1e-6)
    for name in KINDS[kind][1]:
        # on the output grid (event instants excluded: they differ by the location tolerance)
        grid = np.linspace(0.0, t_end, 201)
        a, b = res[name][np.isin(res.t, grid)], ref[name][np.isin(ref.t, grid)]
        assert len(a) == len(b) == len(grid)
        scale = max(np.max(np.abs(b)), 1e-12)
        assert np.max(np.abs(a - b)) <= 1e-5 * scale, name


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("kind", ["ODE with events", "DAE with events"])
def test_a_stop_out_of_contact_carries_no_force_law(kind, solver):
    """Between bounces (x > x_min) the stop is out of contact: its law is not evaluated (it would
    overflow far from contact) and the body flies freely, for every solver.  A separation whose
    penetration zero went unreported left the stop "inside" in free flight."""
    model, kwargs, t_end, _ = _reference(kind)
    res = model.simulate(t_end, output=201, solver=solver, **kwargs, **TOL)
    flying = res["stop.x"] > 1e-6
    assert np.count_nonzero(flying[res.t > res.events[0].time]) > 20  # it does rebound
    assert np.all(res["stop.f_lower"][flying] == 0.0) and np.all(res["stop.f"][flying] == 0.0)


@pytest.mark.parametrize("solver", SOLVERS)
def test_plain_ode_matches_the_closed_form(solver):
    model, kwargs, t_end, _ = _reference("plain ODE")
    res = model.simulate(t_end, output=201, solver=solver, **kwargs, **TOL)
    m, k, d, x0 = 1.0, 400.0, 4.0, 0.01
    zeta_w, wd = d / (2 * m), np.sqrt(k / m - (d / (2 * m)) ** 2)
    exact = x0 * np.exp(-zeta_w * res.t) * (np.cos(wd * res.t) + zeta_w / wd * np.sin(wd * res.t))
    assert np.max(np.abs(res["body.s"] - exact)) <= 1e-7 * x0


@pytest.mark.parametrize("solver", SOLVERS)
def test_torn_dae_matches_the_root_of_its_equation(solver):
    model, kwargs, t_end, _ = _reference("torn DAE")
    res = model.simulate(t_end, output=101, solver=solver, **TOL)

    def root(tt):
        return brentq(lambda x: x + np.exp(x) - 2 - np.sin(3.0 * tt), -10, 10, xtol=1e-15, rtol=1e-15)

    assert np.max(np.abs(res["c.x"] - np.array([root(tt) for tt in res.t]))) <= 1e-8


@pytest.mark.parametrize("solver", SOLVERS)
def test_falling_mass_touches_the_stop_at_the_free_fall_time(solver):
    model, kwargs, t_end, _ = _reference("ODE with events")
    res = model.simulate(t_end, output=201, solver=solver, **TOL)
    assert res.events[0].time == pytest.approx(np.sqrt(2 * 0.2 / 9.81), abs=1e-8)


def test_sparse_factorisation_runs_on_one_thread():
    """SuperLU_MT's bundled OpenBLAS/OpenMP oversubscribed a busy machine (issue 10, item 12):
    once the C driver is loaded they run one thread (benchmarks/sparse_chain.py measures it)."""
    from threadpoolctl import ThreadpoolController

    from bondsim.solve.native_cvode import cvode_driver

    if cvode_driver() is None:
        pytest.skip("C CVODE driver unavailable")
    bundled = [c for c in ThreadpoolController().lib_controllers if "scikit_sundae" in c.filepath]
    assert bundled and all(c.num_threads == 1 for c in bundled)
    model, kwargs, t_end, ref = _reference("plain ODE")
    sparse = model.simulate(t_end, output=201, linear_solver="sparse", **kwargs, **TOL)
    assert np.allclose(sparse["body.s"], ref["body.s"], rtol=0, atol=1e-9)
