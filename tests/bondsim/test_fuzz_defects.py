"""Regressions for defects the fuzzer (benchmarks/fuzz.py) found, each on a small explicit model."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.components import Fixed, GasChamber, HeatTransfer, Mass, Spring

import bondsim as bs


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
