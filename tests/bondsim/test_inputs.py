"""Input signals: set per simulation without recompiling, against closed forms."""

import numpy as np
import pytest
from bondsim.components import Force, Mass, Position

import bondsim as bs


def _pushed_mass():
    sys = bs.System("pushed")
    m, f = sys.add(Mass("m", m=2.0)), sys.add(Force("f", F=bs.Input("load", "N")))
    sys.connect(m.flange, f.flange)
    return sys.compile()


def test_force_input_changes_per_simulation_without_recompiling():
    model = _pushed_mass()
    assert model.inputs == ["load"]
    source = model.code.source
    res = model.simulate(1.0, inputs={"load": 4.0}, rtol=1e-10, atol=1e-12)
    assert res["m.s"][-1] == pytest.approx(0.5 * 2.0 * 1.0**2, rel=1e-8)  # s = F t²/(2m)
    res = model.simulate(1.0, inputs={"load": lambda t: 6.0 * t}, rtol=1e-10, atol=1e-12)
    assert res["m.s"][-1] == pytest.approx(1.0 * 1.0**3 / 2.0, rel=1e-7)  # s = F' t³/(6m)
    res = model.simulate(1.0, rtol=1e-10, atol=1e-12)  # default: 0
    assert res["m.s"][-1] == pytest.approx(0.0, abs=1e-12)
    assert model.code.source == source


def test_position_input_table_is_differentiated_for_the_reaction_force():
    sys = bs.System("driven")
    m, p = sys.add(Mass("m", m=3.0)), sys.add(Position("drive", s=bs.Input("stroke", "m")))
    sys.connect(m.flange, p.flange)
    model = sys.compile()
    tt = np.linspace(0.0, 1.0, 41)
    res = model.simulate(0.9, inputs={"stroke": (tt, 0.2 * tt**2)}, rtol=1e-10, atol=1e-12)
    from scipy.interpolate import CubicSpline  # the documented table law: a natural C² spline

    accel = CubicSpline(tt, 0.2 * tt**2, bc_type="natural").derivative(2)(res.t)
    assert np.allclose(res["drive.F"], 3.0 * accel, rtol=1e-9, atol=1e-9)  # F = m·s''
    assert res.at(0.5, "drive.F") == pytest.approx(3.0 * 0.4, rel=1e-3)  # the interior is the parabola


def test_unknown_input_is_rejected():
    with pytest.raises(bs.ParameterError, match="unknown input 'lod'"):
        _pushed_mass().simulate(0.1, inputs={"lod": 1.0})
