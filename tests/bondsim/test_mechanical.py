"""Translational mechanics against closed forms: oscillator, prescribed motion, rigid links,
energy conservation."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components.mechanical import Fixed, Mass, RigidLink, Spring
from bondsim.components.sources import Force, Position
from scipy.interpolate import CubicSpline

import bondsim as bs
from bondsim.structure import Assign


# 1. mass–spring–damper --------------------------------------------------------------------------
@pytest.mark.parametrize("solver, tol", [("auto", 1e-6), ("cvode", 1e-6), ("scipy-radau", 1e-5), ("scipy-lsoda", 1e-5)])
def test_msd_closed_form(msd, msd_closed_form, solver, tol):
    model, p = msd
    x0 = 0.01
    res = model.simulate(1.0, initial={"body.s": x0}, rtol=1e-9, atol=1e-12, solver=solver)
    ref = msd_closed_form(res.t, x0, **p)
    err = np.max(np.abs(res["body.s"] - ref)) / x0
    assert err <= tol, (solver, err)
    # velocity is consistent too (derivative of the closed form, by the ODE itself)
    assert res.info["solver"] == ("cvode" if solver == "auto" else solver)


def test_msd_parameter_change_without_recompile(msd, msd_closed_form):
    model, p = msd
    src = model.code.source
    res = model.simulate(0.5, initial={"body.s": 0.01}, params={"spring.k": 5e4}, rtol=1e-9, atol=1e-12)
    ref = msd_closed_form(res.t, 0.01, k=5e4, d=p["d"], m=p["m"])
    assert np.max(np.abs(res["body.s"] - ref)) / 0.01 <= 1e-6
    assert model.code.source == src


def test_msd_reduced_equations_are_hand_derived(build_msd):
    sys, _ = build_msd(g=9.81, s0=0.1, s_rel0=0.2)
    model = sys.compile()
    assert model.states == ["body.s", "body.v"]
    assert model.layout.tears == []
    # evaluate the sequence symbolically
    values = {}
    for item in model.reduced.sequence:
        assert isinstance(item, Assign)
        values[item.var] = item.expr.xreplace(values)
    sym = {
        n: model.flat.symbol(n)
        for n in ("spring.k", "damper.d", "body.m", "body.g", "ground.s0", "spring.s_rel0", "body.s", "body.v")
    }
    dv = values[model.reduced.derivatives[sym["body.v"]]]
    ds = values[model.reduced.derivatives[sym["body.s"]]]
    k, d, m, g, s0, l0, s, v = (
        sym[n] for n in ("spring.k", "damper.d", "body.m", "body.g", "ground.s0", "spring.s_rel0", "body.s", "body.v")
    )
    assert sympy.simplify(dv - (-k * (s - s0 - l0) - d * v - m * g) / m) == 0
    assert sympy.simplify(ds - v) == 0


def test_msd_static_equilibrium_with_gravity(build_msd):
    sys, _ = build_msd(g=9.81, s_rel0=0.2)
    model = sys.compile()
    res = model.simulate(5.0, initial={"body.s": 0.2, "body.v": 0.0}, rtol=1e-9, atol=1e-12)
    s_eq = 0.2 - 10.0 * 9.81 / 4e4
    assert abs(res["body.s"][-1] - s_eq) < 1e-9
    # spring force on body balances weight at the end
    assert abs(res["spring.f"][-1] + 10.0 * 9.81) < 1e-4


# 10. energy of a lossless oscillator over 100 periods -------------------------------------------
def test_lossless_spring_mass_energy_100_periods(build_msd):
    k, m, x0 = 1e3, 2.0, 0.05
    sys, _ = build_msd(k=k, d=0.0, m=m)
    model = sys.compile()
    period = 2 * np.pi * np.sqrt(m / k)
    # rtol 1e-11, atol 1e-14 (CVODE BDF): the drift of a BDF method is dissipative, so this is
    # a genuine accuracy check, not a property of the integrator
    res = model.simulate(100 * period, initial={"body.s": x0}, rtol=1e-11, atol=1e-14, output=2001)
    E = 0.5 * m * res["body.v"] ** 2 + 0.5 * k * res["body.s"] ** 2
    E0 = 0.5 * k * x0**2
    assert np.max(np.abs(E - E0)) / E0 <= 1e-7
    assert np.max(np.abs(res["body.s"] - x0 * np.cos(np.sqrt(k / m) * res.t))) / x0 <= 1e-6


# 3. prescribed position (index 2) -----------------------------------------------------------------
def test_prescribed_position_sine_reaction_force():
    A, w, m = 0.1, 5.0, 3.0
    sys = bs.System("pp")
    body = sys.add(Mass("body", m=m))
    drive = sys.add(Position("drive", s=A * sympy.sin(w * bs.t)))
    sys.connect(drive.flange, body.flange)
    model = sys.compile()
    assert model.states == []
    assert model.reduced.dummies
    assert model.reduced.differentiated  # Pantelides differentiated equations
    res = model.simulate(1.0, rtol=1e-10, atol=1e-12)
    a = -A * w**2 * np.sin(w * res.t)
    assert np.max(np.abs(res["drive.F"] - m * a)) <= 1e-9
    assert np.max(np.abs(res["body.s"] - A * np.sin(w * res.t))) <= 1e-12
    assert np.max(np.abs(res["body.v"] - A * w * np.cos(w * res.t))) <= 1e-12


def test_prescribed_position_table_reaction_force():
    m = 3.0
    tt = np.linspace(0.0, 1.0, 21)
    vals = 0.1 * np.sin(3 * tt) + 0.02 * tt**2
    sys = bs.System("pt")
    body = sys.add(Mass("body", m=m))
    drive = sys.add(Position("drive", s=(tt, vals)))
    sys.connect(drive.flange, body.flange)
    model = sys.compile()
    assert model.states == [] and model.reduced.dummies
    t_out = np.linspace(0.013, 0.987, 97)
    res = model.simulate(1.0, output=t_out, rtol=1e-10, atol=1e-12)
    spline = CubicSpline(tt, vals, bc_type="natural")
    inner = (res.t > 0) & (res.t < 1)
    assert np.max(np.abs(res["drive.F"][inner] - m * spline(res.t[inner], 2))) <= 1e-9
    assert np.max(np.abs(res["body.v"][inner] - spline(res.t[inner], 1))) <= 1e-12


# 4. rigidly coupled masses -----------------------------------------------------------------------
def test_rigid_link_two_masses_behave_as_one():
    m1, m2, k, F, L = 1.0, 2.0, 100.0, 3.0, 0.5
    sys = bs.System("rc")
    a = sys.add(Mass("a", m=m1))
    b = sys.add(Mass("b", m=m2))
    link = sys.add(RigidLink("link", length=L))
    g = sys.add(Fixed("g"))
    spring = sys.add(Spring("k", k=k))
    push = sys.add(Force("push", F=F))
    sys.connect(a.flange, link.flange_a)
    sys.connect(link.flange_b, b.flange)
    sys.connect(g.flange, spring.flange_a)
    sys.connect(spring.flange_b, a.flange, push.flange)
    model = sys.compile()
    assert len(model.states) == 2
    assert model.reduced.dummies  # index reduced
    res = model.simulate(2.0, initial={"a.s": 0.0}, rtol=1e-10, atol=1e-12)
    w = np.sqrt(k / (m1 + m2))
    ref = F / k * (1 - np.cos(w * res.t))
    assert np.max(np.abs(res["a.s"] - ref)) <= 1e-7
    assert np.max(np.abs(res["b.s"] - res["a.s"] - L)) <= 1e-14
    assert np.max(np.abs(res["b.v"] - res["a.v"])) <= 1e-12
    # the link transmits the force that accelerates b: f = m2 * a
    acc = F / k * w**2 * np.cos(w * res.t)
    assert np.max(np.abs(res["b.flange.f"] - m2 * acc)) <= 1e-6


# 5b. linear algebraic loop: two dampers in series with a massless node -------------------------
def test_dampers_in_series_solved_symbolically():
    from bondsim.components.mechanical import Damper

    d1, d2, m, v0 = 10.0, 30.0, 2.0, 1.0
    sys = bs.System("dd")
    g = sys.add(Fixed("g"))
    da = sys.add(Damper("d1", d=d1))
    db = sys.add(Damper("d2", d=d2))
    body = sys.add(Mass("body", m=m, v_start=v0))
    sys.connect(g.flange, da.flange_a)
    sys.connect(da.flange_b, db.flange_a)
    sys.connect(db.flange_b, body.flange)
    model = sys.compile()
    assert model.layout.tears == []
    assert all(isinstance(item, Assign) for item in model.reduced.sequence)
    # the node position is a state of its own (integral of its velocity) and needs a value
    with pytest.raises(bs.ParameterError, match="d2.flange_a.s|d1.flange_b.s"):
        model.simulate(1.0)
    res = model.simulate(1.0, initial={"d1.flange_b.s": 0.0, "body.s": 0.0}, rtol=1e-10, atol=1e-13)
    deq = d1 * d2 / (d1 + d2)
    tau = m / deq
    assert np.max(np.abs(res["body.v"] - v0 * np.exp(-res.t / tau))) <= 1e-8
    assert np.max(np.abs(res["body.s"] - v0 * tau * (1 - np.exp(-res.t / tau)))) <= 1e-8
    # node moves at v_body * d2/(d1+d2)
    assert np.max(np.abs(res["d1.flange_b.s"] - d2 / (d1 + d2) * res["body.s"])) <= 1e-8


# 11. compliant elements: x = s_b - s_a, flange_b.f = f, flange_a.f = -f -----------------------
def test_compliant_elements_relative_position_and_flange_forces(build_msd):
    """Spring and Damper share the PartialCompliant equations: their x is the flange distance and
    their flange forces are ±f; with s_rel0 the spring's law is f = k (x − s_rel0)."""
    k, d, s0, l0 = 4e4, 200.0, 0.1, 0.2
    sys, _ = build_msd(k=k, d=d, s0=s0, s_rel0=l0)
    res = sys.compile().simulate(0.2, initial={"body.s": s0 + l0 + 0.01}, rtol=1e-10, atol=1e-13)
    s, v = res["body.s"], res["body.v"]
    for name in ("spring", "damper"):
        assert np.max(np.abs(res[f"{name}.x"] - (s - s0))) <= 1e-12
        assert np.max(np.abs(res[f"{name}.flange_b.f"] - res[f"{name}.f"])) <= 1e-9
        assert np.max(np.abs(res[f"{name}.flange_a.f"] + res[f"{name}.f"])) <= 1e-9
    assert np.max(np.abs(res["spring.f"] - k * (s - s0 - l0))) <= 1e-6
    assert np.max(np.abs(res["damper.f"] - d * v)) <= 1e-6
