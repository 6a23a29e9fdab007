"""Regressions for defects the fuzzer (benchmarks/fuzz.py) found, each on a small explicit model."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components import Fixed, GasChamber, HeatTransfer, Mass, Spring

import bondsim as bs
from bondsim.solve import scipy as scipy_backend
from bondsim.solve.segment import SegmentTask, SolverOptions


def _free_chamber(eos: str) -> bs.System:
    """A real-gas chamber between two free masses: the wall and the housing both move, so the
    velocity derivatives, dV/dt, dv/dt and dT/dt form one linear 4 x 4 block whose coefficients
    hold the whole equation of state."""
    system = bs.System("free_chamber")
    gas = system.add(GasChamber("gas", eos=eos, V0=1e-3, p0=2e6, area=1e-3))
    wall, body = system.add(Mass("wall", m=1.0, g=0.0)), system.add(Mass("body", m=3.0, g=0.0))
    link = system.add(HeatTransfer("link", G=5.0))
    system.connect(gas.wall, wall.flange)
    system.connect(gas.housing, body.flange)
    system.connect(gas.heat, link.port_a)
    return system


@pytest.mark.parametrize("eos", ["rks", "pr"])
def test_linear_block_with_real_gas_coefficients_compiles_and_conserves_momentum(eos):
    """Found as a compile that ran for minutes (sympy's symbolic determinant of the block); the
    block's regularity is now judged numerically.  Only the gas acts on the two masses, with
    equal and opposite forces, so their total momentum stays zero."""
    res = _free_chamber(eos).compile().simulate(0.01, output=21)
    momentum = 1.0 * res["wall.v"] + 3.0 * res["body.v"]
    assert np.max(np.abs(res["wall.v"])) > 1.0  # 2 MPa on 10 cm² accelerates the wall
    assert np.max(np.abs(momentum)) < 1e-6 * np.max(np.abs(res["wall.v"]))


def test_chamber_with_a_free_housing_compiles_and_fails_typed():
    """Found as a compile that ran for minutes (fuzz seed 2): a real-gas chamber whose housing
    is connected to nothing.  Nothing balances the gas force on the massless housing, so the
    model cannot start; that must be a typed error, reached in seconds."""
    system = bs.System("free_housing")
    gas = system.add(GasChamber("gas", eos="rks", V0=2.5e-3, p0=2.3e6, area=1.1e-3))
    wall, link = system.add(Mass("wall", m=0.5, g=0.0)), system.add(HeatTransfer("link", G=5.0))
    system.connect(gas.wall, wall.flange)
    system.connect(gas.heat, link.port_a)
    model = system.compile()
    with pytest.raises(bs.BondsimError):
        model.simulate(0.01, initial={"gas.housing.s": 0.0})


def _oscillator() -> bs.System:
    system = bs.System("msd")
    ground, spring = system.add(Fixed("ground")), system.add(Spring("spring", k=4e4))
    body = system.add(Mass("body", m=1.0, g=0.0))
    system.connect(ground.flange, spring.flange_a)
    system.connect(spring.flange_b, body.flange)
    return system


@pytest.mark.parametrize("solver", ["cvode", "ida", "scipy-radau", "scipy-bdf", "scipy-lsoda"])
def test_max_num_steps_is_honoured_by_every_backend(solver):
    """Found as runs of minutes on short simulations: scipy has no step limit of its own.  A
    200 rad/s oscillator over 10 s (about 320 periods) needs thousands of steps between the
    two output times; with max_num_steps = 5 every backend must give up with a typed error."""
    model = _oscillator().compile()
    with pytest.raises(bs.SimulationError):
        model.simulate(10.0, initial={"body.s": 0.01}, output=2, max_num_steps=5, solver=solver)
    res = model.simulate(0.05, initial={"body.s": 0.01}, output=6, solver=solver)
    np.testing.assert_allclose(res["body.s"], 0.01 * np.cos(200.0 * res.t), atol=2e-5)


@pytest.mark.parametrize("key", ["rtol", "atol"])
@pytest.mark.parametrize("value", [0.0, -1e-6, float("nan")])
def test_non_positive_tolerance_is_a_parameter_error(key, value):
    """Found as a hang (rtol = 0 asks for an exact solution): refused before the run, by name."""
    model = _oscillator().compile()
    with pytest.raises(bs.ParameterError, match=key):
        model.simulate(0.01, initial={"body.s": 0.01}, **{key: value})


def _body_on_friction_and_stop() -> bs.CompiledModel:
    from bondsim.components import EndStop, KarnoppFriction

    system = bs.System("friction_stop")
    ground, body = system.add(Fixed("ground")), system.add(Mass("body", m=1.0, g=9.81))
    friction = system.add(KarnoppFriction("seal", F_S=10.0, F_C=3.0))
    stop = system.add(EndStop("stop", x_min=-0.01, x_max=0.01, Kb=1e5, Db=10.0))
    system.connect(ground.flange, friction.flange_a, stop.flange_a)
    system.connect(friction.flange_b, stop.flange_b, body.flange)
    return system.compile()


@pytest.mark.parametrize(
    ("params", "named"),
    [
        ({"seal.F_S": 0.0}, r"seal: Coulomb force F_C = 3.0 N exceeds stiction F_S = 0.0 N"),
        ({"seal.F_C": 20.0}, r"seal: Coulomb force F_C = 20.0 N exceeds stiction F_S = 10.0 N"),
        ({"stop.x_min": 0.02}, r"stop: lower limit x_min = 0.02 m is not below the upper limit x_max = 0.01 m"),
    ],
)
def test_params_that_break_a_relation_between_parameters_are_refused_by_name(params, named):
    """Found as a run of 52 s ending in 'more than 20000 events by t = 9.3e-06 s' (fuzz seed
    8500: params={"e3.F_S": 0.0} under F_C = 3 N, a friction that breaks away at zero force and
    sticks again at once).  The constructors refuse F_C > F_S and x_min >= x_max; params= must
    too, before the run.  The same model runs with values that keep the relations."""
    model = _body_on_friction_and_stop()
    with pytest.raises(bs.ParameterError, match=named):
        model.simulate(0.01, params=params)
    res = model.simulate(0.01, params={"seal.F_S": 12.0, "stop.x_min": -0.02}, output=3)
    assert res["body.s"][-1] == 0.0  # the weight (9.81 N) stays inside the stiction band (12 N)


class _Runaway(bs.Component):
    """A quantity that only grows, ever faster: der(x) = a + b·x², with no rest point.

    Parameters
    ----------
    a [1/s]: growth rate at x = 0
    b [1/s]: quadratic growth coefficient

    States
    ------
    x [1]: the growing quantity
    """

    def __init__(self, name: str, a: float, b: float):
        super().__init__(name)
        self.a = self.parameter("a", a, "1/s", "growth rate at x = 0")
        self.b = self.parameter("b", b, "1/s", "quadratic growth coefficient")
        self.x = self.variable("x", "1", "the growing quantity", start=0.0)

    def equations(self):
        return [sympy.Eq(bs.der(self.x), self.a + self.b * self.x**2)]


def test_equilibrium_of_a_rate_without_a_root_is_a_typed_error_even_when_the_rates_overflow():
    # a + b x² > 0 for every x: no rest point.  The first pseudo-time step from x = 0 lands where the
    # rate overflows; the continuation must refuse that step, not carry on with no rates (fuzz seeds
    # 591, 703: a numpy object-dtype UFuncTypeError inside np.linalg.solve).
    system = bs.System("runaway")
    system.add(_Runaway("r", a=1e297, b=1e300))
    with pytest.raises(bs.SimulationError, match=r"no static equilibrium found for \['r.x'\]"):
        system.compile().simulate(0.01, equilibrium=True)


def _step_event_task(solver_y0: float) -> SegmentTask:
    """dy/dt = 1 from a tiny y0, and an indicator that is +1 at the start state exactly and −1 at any
    other: it crosses zero in the first step, where the dense output at the step's start (BDF's and
    LSODA's interpolant through the step ends) differs from y0 by round-off."""

    def rhs(t, y, out):
        out[0] = 1.0

    def jacobian(t, y, jj):
        jj[0, 0] = 0.0

    def indicators(t, y, g):
        g[0] = 1.0 if y[0] == solver_y0 else -1.0

    fns = {"rhs": rhs, "jacobian": jacobian, "indicators": indicators}
    return SegmentTask(
        0.0, np.array([solver_y0]), np.array([1.0]), fns, 1, [0], SolverOptions(), np.zeros(0), np.zeros(0)
    )


@pytest.mark.parametrize("solver", ["scipy-radau", "scipy-bdf", "scipy-lsoda"])
def test_scipy_brackets_a_crossing_on_the_indicator_values_of_the_step_ends(solver):
    # fuzz seeds 421, 510, 565, 606, 694, 800: a part at rest on a contact leaves an indicator at
    # round-off from zero, and scipy's brentq met the opposite sign on the dense output: a bare
    # "ValueError: f(a) and f(b) must have different signs".
    seg = scipy_backend.integrate(_step_event_task(1e-20), solver)
    assert seg.fired == [(0, -1)]  # from + (the start state) to −
    assert 0.0 < seg.t_event < 1e-12  # located within the first step, at the start
