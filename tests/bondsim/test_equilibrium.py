"""Static-equilibrium initialisation against hand calculations."""

import sys
from pathlib import Path

import numpy as np
import pytest
from bondsim.components import Damper, Fixed, Force, Mass, Spring

import bondsim as bs

sys.path.append(str(Path(__file__).resolve().parents[1]))  # tests/bondsim must not shadow bondsim
from implicit_models import SoftSpring  # noqa: E402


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


def test_equilibrium_of_a_torn_dae():
    sys = bs.System("soft_hang")
    ground, spring, body = sys.add(Fixed("g")), sys.add(SoftSpring("k")), sys.add(Mass("m", m=2.0, g=9.81))
    sys.connect(ground.flange, spring.flange_a)
    sys.connect(spring.flange_b, body.flange)
    model = sys.compile()
    assert model.layout.tears  # a DAE
    res = model.simulate(0.5, equilibrium=True, rtol=1e-10, atol=1e-13)
    f = -2.0 * 9.81  # the spring holds the weight: f = −m g on the mass
    x = (f + 10.0 * np.sin(f / 10.0) / 2) / 2e3
    assert res["m.s"][0] == pytest.approx(x, rel=1e-10)
    assert res["k.f"][0] == pytest.approx(f, rel=1e-10)
    assert np.ptp(res["m.s"]) < 1e-12


def _static_strut(load, overrides=None):
    from bondsim.models import load_strut

    strut = load_strut("naval_two_stage", overrides=overrides or {})
    sys = bs.System("static_strut")
    sys.add(strut)
    ground, rod = sys.add(Fixed("ground")), sys.add(Mass("rod", 50.0, s_start=strut.static_extension))
    push = sys.add(Force("load", F=load))
    sys.connect(ground.flange, strut.flange_a)
    sys.connect(push.flange, rod.flange, strut.flange_b)
    return sys.compile(), strut


@pytest.mark.parametrize("load", [100e3, 200e3])
def test_two_stage_strut_at_rest_under_a_static_load_without_friction(load):
    off = {f"friction.{part}.{law}": 0.0 for part in ("seals", "floating_piston") for law in ("stiction", "coulomb")}
    model, _ = _static_strut(load, off)
    res = model.simulate(0.5, equilibrium=True)
    area = 0.0100  # pneumatic area of naval_two_stage.toml [m^2]
    assert res["strut.primary.p"][0] * area == pytest.approx(load, rel=1e-9)  # the gas carries the load
    if load * 1.0 / area > 15.0e6:  # above the secondary precharge the floating piston has moved off its stop
        assert res["strut.secondary.p"][0] == pytest.approx(res["strut.primary.p"][0], rel=1e-9)
    assert 0.0 < res["rod.s"][0] < 0.44  # inside the stroke
    assert np.ptp(res["rod.s"]) < 1e-9  # and at rest
    assert res["strut.primary.T"][0] == pytest.approx(293.15, abs=1e-9)  # temperatures keep their start
    # the oil that left the lower chamber sits under the primary gas: the oil mass is that of the start
    # (to 3 %: the equilibrium conditions do not contain the conservation law; the solve follows the dynamics)
    start = model.simulate(1e-6, output=2)
    oil = res["strut.lower.rho"] * res["strut.lower.V"] + res["strut.lower.rho"] * res["strut.primary.V_liquid"]
    # (since strut physics v2 the primary chamber starts with its own oil, primary.oil_volume)
    oil0 = start["strut.lower.rho"][0] * (start["strut.lower.V"][0] + start["strut.primary.V_liquid"][0])
    assert oil[0] == pytest.approx(oil0, rel=0.03)


def test_two_stage_strut_with_seal_friction_rests_at_the_friction_free_equilibrium():
    """A stuck seal holds any force inside its stiction band, so friction alone leaves the rest
    position open; the one chosen is the friction-free equilibrium with the seal stuck holding
    zero force (a landing-gear engineer's static position): the gas carries the whole load.
    (100 kN: the floating piston stays on its seat, below the secondary precharge.)"""
    load = 100e3
    model, strut = _static_strut(load)
    stiction = strut.seals.parameters["F_S"].value
    assert stiction > 0.0  # the parameter file's seals do have friction
    res = model.simulate(0.5, equilibrium=True)
    area = 0.0100  # pneumatic area of naval_two_stage.toml [m^2]
    assert res["strut.primary.p"][0] * area == pytest.approx(load, rel=1e-9)  # p·A = load
    assert res["strut.seals.stuck"][0] == 1.0  # the seal sticks...
    assert abs(res["strut.seals.f"][0]) <= 1e-9 * load < stiction  # ...holding no force
    assert np.ptp(res["rod.s"]) < 1e-9 and not res.events  # and nothing moves
    off = {f"friction.{part}.{law}": 0.0 for part in ("seals", "floating_piston") for law in ("stiction", "coulomb")}
    free = _static_strut(load, off)[0].simulate(1e-3, equilibrium=True)
    assert res["rod.s"][0] == pytest.approx(free["rod.s"][0], abs=1e-9)  # the friction-free position
