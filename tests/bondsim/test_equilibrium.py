"""Static-equilibrium initialisation against hand calculations."""

import sys
from pathlib import Path

import numpy as np
import pytest
from bondsim.components import Damper, Fixed, Force, Mass, Spring, hydraulic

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
    oil += res["strut.recoil.rho"] * res["strut.recoil.V"]  # (the recoil chamber's, which the stroke enlarged)
    # (since strut physics v2 the primary chamber starts with its own oil, primary.oil_volume)
    oil0 = start["strut.lower.rho"][0] * (start["strut.lower.V"][0] + start["strut.primary.V_liquid"][0])
    oil0 += start["strut.recoil.rho"][0] * start["strut.recoil.V"][0]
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


def _two_oil_chambers(push):
    """A piston (10 cm²) on an oil chamber (1 L) joined by an orifice to a closed one (2 L)."""
    from bondsim.components import OilChamber, Orifice
    from bondsim.components.media import HydraulicOil

    oil = HydraulicOil(bulk_modulus=1.5e9)
    system = bs.System("two_chambers")
    ground, piston = system.add(Fixed("ground")), system.add(Mass("piston", m=1.0, g=0.0))
    a = system.add(OilChamber("a", oil, V0=1e-3, area=1e-3, p_start=1e6))
    b = system.add(OilChamber("b", oil, V0=2e-3, p_start=1e6))
    orifice, force = system.add(Orifice("orifice", Cd=0.7)), system.add(Force("push", F=push))
    system.connect(ground.flange, a.housing)
    system.connect(a.wall, piston.flange, force.flange)
    system.connect(a.port_a, orifice.port_a)
    system.connect(orifice.port_b, b.port_a)
    return system.compile(), oil


def test_equilibrium_keeps_the_oil_mass_of_a_closed_network():
    """At rest no oil flows, so the two pressures are equal whatever the piston's position: rest
    alone leaves a family of equilibria.  The oil mass of the network picks the one the model
    reaches: isothermal compression at constant bulk modulus, rho = rho0·exp(Δp/β), so the oil
    volume shrinks by the factor exp(−Δp/β) and the piston moves by V_total·(1 − e^(−Δp/β))/A."""
    model, oil = _two_oil_chambers(push=2e3)
    res = model.simulate(0.01, equilibrium=True)
    start = model.simulate(1e-6, output=2)
    assert res["a.p"][0] == pytest.approx(2e6, rel=1e-12)  # p·A = F
    assert res["b.p"][0] == pytest.approx(2e6, rel=1e-12)  # no flow: equal pressures
    stroke = 3e-3 * -np.expm1(-(2e6 - 1e6) / oil.beta_T) / 1e-3
    assert res["piston.s"][0] == pytest.approx(stroke, rel=1e-9)
    mass = res["a.m"] + res["b.m"]
    assert mass[0] == pytest.approx(start["a.m"][0] + start["b.m"][0], rel=1e-12)
    assert np.ptp(res["piston.s"]) < 1e-12


def _friction_off():
    return {f"friction.{part}.{law}": 0.0 for part in ("seals", "floating_piston") for law in ("stiction", "coulomb")}


def _tyred_strut(load, overrides=None):
    """The static strut rig with the load on a wheel above a tyre whose force solves an implicit
    law (SoftSpring): a torn DAE."""
    from bondsim.models import load_strut

    strut = load_strut("naval_two_stage", overrides=overrides or {})
    system = bs.System("static_strut_dae")
    system.add(strut)
    ground, rod = system.add(Fixed("ground")), system.add(Mass("rod", 50.0, s_start=strut.static_extension))
    wheel = system.add(Mass("wheel", 20.0, s_start=strut.static_extension))
    tyre, push = system.add(SoftSpring("tyre", k=1e6, F0=1e5)), system.add(Force("load", F=load))
    system.connect(ground.flange, strut.flange_a)
    system.connect(rod.flange, strut.flange_b, tyre.flange_a)
    system.connect(tyre.flange_b, wheel.flange, push.flange)
    return system.compile(), strut


@pytest.mark.parametrize("rig", ["ode", "dae"])
def test_two_stage_strut_with_friction_at_200kN_rests_off_its_piston_seat_at_the_friction_free_equilibrium(rig):
    """200 kN: the primary pressure (20 MPa) exceeds the secondary precharge (15 MPa), so the
    floating piston lifts off its seat.  The friction-free equilibrium (rest, with the oil mass of
    the start) places rod and piston; there both seals stick holding no force, the piston's seal
    engaged (the piston is off its stops).  ``dae``: the load through a tyre with a torn force."""
    load, area, travel = 200e3, 0.0100, 0.20  # [N], pneumatic area and piston travel [m^2, m]
    build = _static_strut if rig == "ode" else _tyred_strut
    model, strut = build(load)
    # the strut's own torn unknown: the primary chamber's pressure where its oil fill is tracked by mass
    own = ["strut.primary.p"] if hydraulic.LIQUID_STATE == "mass" else []
    assert sorted(s.name for s in model.layout.tears) == sorted(own + (["tyre.f"] if rig == "dae" else []))
    res = model.simulate(0.5, equilibrium=True)
    p1, p2 = res["strut.primary.p"][0], res["strut.secondary.p"][0]
    assert p1 * area == pytest.approx(load, rel=1e-9)  # p·A = load
    assert p2 == pytest.approx(p1, rel=1e-9)  # the piston balanced between the gases...
    assert 0.0 < res["strut.piston_stops.x"][0] < travel  # ...off its stops
    for seal in ("seals", "piston_friction"):
        assert res[f"strut.{seal}.stuck"][0] == 1.0  # stuck...
        assert abs(res[f"strut.{seal}.f"][0]) <= 1e-9 * load  # ...holding no force
    assert res["strut.piston_friction.engaged"][0] == 1.0
    assert not res.events  # nothing moves
    for position in ("rod.s", "strut.floating_piston.s"):
        assert np.ptp(res[position]) < 1e-9
    free = build(load, _friction_off())[0].simulate(1e-3, equilibrium=True)
    for position in ("rod.s", "strut.floating_piston.s"):
        assert res[position][0] == pytest.approx(free[position][0], abs=1e-9)  # the friction-off equilibrium
    start = model.simulate(1e-6, output=2)
    oil = res["strut.lower.m"] + res["strut.primary.m_liquid"] + res["strut.recoil.m"]  # (with the recoil chamber's)
    oil0 = start["strut.lower.m"][0] + start["strut.primary.m_liquid"][0] + start["strut.recoil.m"][0]
    assert oil[0] == pytest.approx(oil0, rel=1e-9)
    if rig == "dae":
        assert res["tyre.f"][0] == pytest.approx(load, rel=1e-9)


@pytest.mark.parametrize("state", ["pressure", "mass"])
def test_a_closed_oil_chamber_alone_is_already_at_rest(state):
    """Nothing can move (its pressure's, or its mass's, rate is zero whatever the state), so nothing
    is solved for and it stays at its start.  (Fuzzing equilibrium=True found the conserved-mass
    search failing on a solve with no unknowns.)  By mass the start pressure is the oil law's
    inverse at the start mass: p_start to its round-off."""
    from bondsim.components import OilChamber

    system = bs.System("closed_oil")
    system.add(OilChamber("c", V0=1e-3, p_start=2e6, state=state))
    res = system.compile().simulate(0.01, equilibrium=True)
    if state == "pressure":
        assert res["c.p"][0] == 2e6
    assert res["c.p"][0] == pytest.approx(2e6, rel=1e-13) and np.ptp(res["c.p"]) == 0.0
    assert np.ptp(res["c.m"]) == 0.0
