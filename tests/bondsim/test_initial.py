"""Initial equations (issue 10, item 3) and derived parameters through them (item 2):
each initial equation frees one state not given in initial=, solved with the
algebraic consistency at the start."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components import Damper, Fixed, Force, Mass, Spring
from scipy.optimize import brentq

import bondsim as bs
from bondsim import der


class Decay(bs.Component):
    """dx/dt = −x/tau, started by the initial equation x = x0.

    Parameters
    ----------
    tau [s]: time constant
    x0 [m]: initial value

    States
    ------
    x [m]: decaying quantity
    """

    def __init__(self, name, tau=0.5, x0=2.0):
        super().__init__(name)
        self.tau = self.parameter("tau", tau, "s", "time constant", positive=True)
        self.x0 = self.parameter("x0", x0, "m", "initial value")
        self.x = self.variable("x", "m", "decaying quantity", start=0.0)

    def equations(self):
        return [sympy.Eq(der(self.x), -self.x / self.tau)]

    def initial_equations(self):
        return [sympy.Eq(self.x, self.x0)]


class Reservoir(bs.Component):
    """A state (a mass m) fixed at the start by a derived quantity: the level h = m/(rho A)
    starts at h0 (as a gas chamber's mass is fixed by p = p0).

    Parameters
    ----------
    rho [kg/m^3]: density
    A [m^2]: cross-section
    h0 [m]: initial level
    q [kg/s]: inflow

    States
    ------
    m [kg]: mass

    Variables
    ---------
    h [m]: level
    """

    def __init__(self, name, rho=1000.0, A=0.5, h0=1.0, q=2.0):
        super().__init__(name)
        self.rho = self.parameter("rho", rho, "kg/m^3", "density", positive=True)
        self.A = self.parameter("A", A, "m^2", "cross-section", positive=True)
        self.h0 = self.parameter("h0", h0, "m", "initial level")
        self.q = self.parameter("q", q, "kg/s", "inflow")
        self.m = self.variable("m", "kg", "mass", start=1.0)  # a guess: the initial equation fixes it
        self.h = self.variable("h", "m", "level")

    def equations(self):
        return [sympy.Eq(der(self.m), self.q), sympy.Eq(self.h, self.m / (self.rho * self.A))]

    def initial_equations(self):
        return [sympy.Eq(self.h, self.h0)]


class RestingMass(Mass):
    """A mass asked to start at rest: der(s) = 0 and der(v) = 0 (Modelica's steady-state start)."""

    def initial_equations(self):
        return [sympy.Eq(der(self.s), 0), sympy.Eq(der(self.v), 0)]


class BalancedMass(Mass):
    """A mass asked to start unaccelerated: der(v) = 0."""

    def initial_equations(self):
        return [sympy.Eq(der(self.v), 0)]


def _hanging(mass):
    sys = bs.System("hang")
    ground, spring, damper = sys.add(Fixed("g")), sys.add(Spring("k", k=1000.0)), sys.add(Damper("d", d=10.0))
    body, push = sys.add(mass), sys.add(Force("f", F=5.0))
    sys.connect(ground.flange, spring.flange_a, damper.flange_a)
    sys.connect(spring.flange_b, damper.flange_b, body.flange, push.flange)
    return sys.compile()


def _decay():
    sys = bs.System("decay")
    sys.add(Decay("c"))
    return sys.compile()


def test_initial_equation_x_equals_2_starts_x_at_2():
    res = _decay().simulate(1.0, rtol=1e-10, atol=1e-12)
    assert res["c.x"][0] == pytest.approx(2.0, rel=1e-12)
    assert res["c.x"][-1] == pytest.approx(2.0 * np.exp(-1.0 / 0.5), rel=1e-8)


def test_parameter_of_an_initial_equation_takes_effect_without_recompiling():
    model = _decay()
    source = model.code.source
    res = model.simulate(1.0, params={"c.x0": -3.5}, rtol=1e-10, atol=1e-12)
    assert res["c.x"][0] == pytest.approx(-3.5, rel=1e-12)
    assert model.code.source == source


def test_derived_state_follows_its_parameter():
    sys = bs.System("tank")
    sys.add(Reservoir("tank"))
    model = sys.compile()
    res = model.simulate(2.0)
    assert res["tank.m"][0] == pytest.approx(1000.0 * 0.5 * 1.0, rel=1e-10)  # m = rho A h0
    res = model.simulate(2.0, params={"tank.h0": 0.3, "tank.A": 2.0})
    assert res["tank.m"][0] == pytest.approx(1000.0 * 2.0 * 0.3, rel=1e-10)
    assert res["tank.h"][-1] == pytest.approx(0.3 + 2.0 * 2.0 / (1000.0 * 2.0), rel=1e-8)


def test_conflict_with_an_initial_value_names_both():
    model = _decay()
    with pytest.raises(bs.ParameterError, match=r"x = c\.x0.*c\.x.*3\.0|c\.x.*3\.0.*x = c\.x0") as exc:
        model.simulate(1.0, initial={"c.x": 3.0})
    assert "c.x" in str(exc.value) and "initial" in str(exc.value)
    # the same value is no conflict
    res = model.simulate(1.0, initial={"c.x": 2.0})
    assert res["c.x"][0] == 2.0


def test_der_zero_starts_a_mass_spring_at_rest_in_equilibrium():
    res = _hanging(RestingMass("m", m=2.0, g=9.81)).simulate(1.0, rtol=1e-10, atol=1e-13)
    x_static = (5.0 - 2.0 * 9.81) / 1000.0  # k x = F − m g
    assert res["m.s"][0] == pytest.approx(x_static, rel=1e-10)
    assert abs(res["m.v"][0]) <= 1e-12
    assert np.ptp(res["m.s"]) <= 1e-10  # at rest: nothing moves


def test_initial_equation_with_a_given_velocity_frees_the_position():
    res = _hanging(BalancedMass("m", m=2.0, g=9.81)).simulate(0.1, initial={"m.v": 0.2})
    # m a = F − k s − d v − m g = 0 at the start with v = 0.2
    assert res["m.s"][0] == pytest.approx((5.0 - 10.0 * 0.2 - 2.0 * 9.81) / 1000.0, rel=1e-10)
    assert res["m.v"][0] == 0.2
    assert res["der(m.v)"][0] == pytest.approx(0.0, abs=1e-9)


class ImplicitStart(bs.Component):
    """x + exp(x) = 2 (torn) and dq/dt = x, with the initial equation q = 3 x·tau."""

    def __init__(self, name):
        super().__init__(name)
        self.tau = self.parameter("tau", 1.0, "s", "time scale")
        self.x = self.variable("x", "1", "implicit unknown")
        self.q = self.variable("q", "s", "integral of x", start=0.0)

    def equations(self):
        return [sympy.Eq(self.x + sympy.exp(self.x), 2), sympy.Eq(der(self.q), self.x)]

    def initial_equations(self):
        return [sympy.Eq(self.q, 3 * self.x * self.tau)]


def test_initial_equation_on_a_torn_dae_is_solved_with_the_torn_unknowns():
    sys = bs.System("implicit_start")
    sys.add(ImplicitStart("c"))
    model = sys.compile()
    assert model.layout.tears
    x0 = brentq(lambda x: x + np.exp(x) - 2, -5, 5, xtol=1e-15)
    for solver in ("ida", "cvode"):
        res = model.simulate(1.0, solver=solver, rtol=1e-10, atol=1e-12)
        assert res["c.q"][0] == pytest.approx(3 * x0, rel=1e-10)
        assert res["c.q"][-1] == pytest.approx(4 * x0, rel=1e-8)  # q = 3 x0 + x0 t
