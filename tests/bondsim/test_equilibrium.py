"""Static-equilibrium initialisation against hand calculations."""

import numpy as np
import pytest
from bondsim.components import Damper, Fixed, Force, Mass, Spring

import bondsim as bs


def _hanging_mass(F=0.0):
    sys = bs.System("hang")
    g, k, d = sys.add(Fixed("g")), sys.add(Spring("k", k=1000.0)), sys.add(Damper("d", d=10.0))
    m, f = sys.add(Mass("m", m=2.0, g=9.81)), sys.add(Force("f", F=F))
    sys.connect(g.flange, k.flange_a, d.flange_a)
    sys.connect(k.flange_b, d.flange_b, m.flange, f.flange)
    return sys.compile()


def test_mass_on_spring_starts_at_rest_at_the_static_deflection():
    res = _hanging_mass(F=5.0).simulate(1.0, equilibrium=True)
    x_static = (5.0 - 2.0 * 9.81) / 1000.0  # k x = F - m g
    assert res["m.s"][0] == pytest.approx(x_static, rel=1e-12)
    assert np.ptp(res["m.s"]) < 1e-12  # nothing moves afterwards
    assert res["m.v"][0] == pytest.approx(0.0, abs=1e-15)


def test_equilibrium_for_chosen_states_and_bad_choices():
    model = _hanging_mass()
    res = model.simulate(0.1, equilibrium=["m.s", "m.v"])
    assert res["m.s"][0] == pytest.approx(-2.0 * 9.81 / 1000.0, rel=1e-12)
    with pytest.raises(ValueError, match="not states"):
        model.simulate(0.1, equilibrium=["m.f"])
    # a position alone cannot be in equilibrium: der(s) = v does not depend on s
    with pytest.raises(bs.SimulationError, match="no static equilibrium"):
        model.simulate(0.1, equilibrium=["m.s"], initial={"m.v": 1.0})
