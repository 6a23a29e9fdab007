"""The Velocity source: its position is a state that integrates the prescribed velocity, so it follows a
stroke history s(t) to the solver's tolerance, and a volume its flange sweeps is an affine function of the
states (an oil mass tracked by mass is then kept to round-off, where a Position source's is kept only to
the tolerance)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components import Fixed, OilChamber, Position, Spring, Velocity
from bondsim.components.media import HydraulicOil
from scipy.interpolate import CubicSpline

import bondsim as bs
from bondsim import ParameterError

K = 2e4  # N/m
SMOOTH = 0.05 + 0.1 * (bs.t - sympy.sin(2 * sympy.pi * bs.t) / (2 * sympy.pi))  # m, with s(0) = 0.05


def spring_rig(drive):
    """A spring (k = K, unstretched length 0) between the ground and the drive: its force is K·s."""
    system = bs.System("velocity_rig")
    ground, spring = system.add(Fixed("ground")), system.add(Spring("spring", k=K))
    system.add(drive)
    system.connect(ground.flange, spring.flange_a)
    system.connect(spring.flange_b, drive.flange)
    return system.compile().simulate(1.0, output=21, rtol=1e-9, atol=1e-12)


def test_tracking_an_expression_follows_it_from_its_start_value():
    res = spring_rig(Velocity.tracking("drive", SMOOTH))
    expected = [float(SMOOTH.subs(bs.t, tt)) for tt in res.t]
    assert res["drive.s"][0] == pytest.approx(0.05, rel=1e-15)
    np.testing.assert_allclose(res["drive.s"], expected, rtol=1e-7)  # integrated at rtol 1e-9
    # the source holds the spring: F = k·s (the spring pulls the flange back)
    np.testing.assert_allclose(res["drive.F"], K * np.asarray(expected), rtol=1e-7)
    np.testing.assert_allclose(res["drive.v_ref"], [0.1 * (1 - np.cos(2 * np.pi * tt)) for tt in res.t], atol=1e-12)


def test_tracking_a_table_follows_its_natural_spline():
    times, values = np.linspace(0.0, 1.0, 6), np.array([0.02, 0.03, 0.05, 0.04, 0.06, 0.07])
    res = spring_rig(Velocity.tracking("drive", (times, values)))
    spline = CubicSpline(times, values, bc_type="natural")
    np.testing.assert_allclose(res["drive.s"], spline(res.t), rtol=1e-7)


def test_tracking_a_number_holds_that_position():
    res = spring_rig(Velocity.tracking("drive", 0.03))
    np.testing.assert_allclose(res["drive.s"], 0.03, rtol=1e-12)
    np.testing.assert_allclose(res["drive.F"], K * 0.03, rtol=1e-9)


def test_a_callable_history_is_refused_by_name():
    with pytest.raises(ParameterError, match=r"drive: a Python callable .* Position"):
        Velocity.tracking("drive", np.sin)


def squeezed_oil_mass(drive) -> np.ndarray:
    """The oil mass of a closed 1 L chamber (wall area 1e-3 m²) whose wall the drive moves by SMOOTH − 0.05."""
    system = bs.System("squeeze")
    oil = HydraulicOil(expansion=1e-12)
    chamber = system.add(OilChamber("oil", oil, V0=1e-3, area=1e-3, p_start=1e6, T_start=293.15, state="mass"))
    ground = system.add(Fixed("ground", s0=0.05))
    system.add(drive)
    system.connect(chamber.housing, ground.flange)
    system.connect(chamber.wall, drive.flange)
    res = system.compile().simulate(1.0, rtol=1e-6, atol=1e-9, output=11, solver="cvode")
    assert res["oil.V"][-1] == pytest.approx(0.9e-3, rel=1e-5)  # the wall moved 0.1 m into the chamber
    return res["oil.m"]


def test_a_volume_swept_by_a_velocity_source_keeps_its_oil_mass_to_round_off():
    """m = V_ref·q + ρ_ref·V(s): with s a state, an affine function of the states whose rate is the (zero)
    port flow; with s(t) prescribed, q integrates −ρ_ref·dV/dt as a source, to the solver's tolerance."""
    by_velocity = squeezed_oil_mass(Velocity.tracking("drive", SMOOTH))
    assert np.max(np.abs(by_velocity / by_velocity[0] - 1)) <= 8 * np.finfo(float).eps
    by_position = squeezed_oil_mass(Position("drive", s=SMOOTH))
    assert np.max(np.abs(by_position / by_position[0] - 1)) > 1e3 * np.finfo(float).eps  # what the state buys
