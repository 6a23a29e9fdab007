"""Typed errors: structure, units, connections, parameters, simulation ranges.  Each must
name the exact equations, components, ports, parameters or variables at fault."""

from __future__ import annotations

import math

import pytest
import sympy
from bondsim.components.mechanical import Fixed, Mass, Spring
from bondsim.components.sources import Force, Position

import bondsim as bs


class Slack(bs.Component):
    """A flange with no constitutive law: its force is determined by nothing."""

    def __init__(self, name):
        super().__init__(name)
        self.flange = self.port("flange", bs.Translational)


class HalfDefined(bs.Component):
    """Two variables, one equation."""

    def __init__(self, name):
        super().__init__(name)
        self.x = self.variable("x", "m")
        self.y = self.variable("y", "m")

    def equations(self):
        return [sympy.Eq(self.y, 2 * self.x)]


# 6. under- and over-determined ---------------------------------------------------------------
def test_underdetermined_free_force_is_named():
    sys = bs.System("u")
    body = sys.add(Mass("body"))
    slack = sys.add(Slack("slack"))
    sys.connect(body.flange, slack.flange)
    with pytest.raises(bs.StructureError, match="under-determined") as exc:
        sys.compile()
    assert "slack.flange.f" in exc.value.variables
    # the equations of the under-determined part are named too: nothing fixes the mass's force
    assert sorted(exc.value.equations) == [
        "body: body.m*der(body.v) = body.flange.f - body.g*body.m",
        "body: der(body.s) = body.v",
    ]


def test_underdetermined_component_variables_are_named():
    sys = bs.System("u2")
    sys.add(HalfDefined("half"))
    body = sys.add(Mass("body"))
    ground = sys.add(Fixed("ground"))
    spring = sys.add(Spring("spring"))
    sys.connect(ground.flange, spring.flange_a)
    sys.connect(spring.flange_b, body.flange)
    with pytest.raises(bs.StructureError, match="under-determined") as exc:
        sys.compile()
    assert sorted(exc.value.variables) == ["half.x", "half.y"]  # nothing from the healthy part


def test_two_fixed_at_different_positions_are_named():
    sys = bs.System("o")
    body = sys.add(Mass("body"))
    ga, gb = sys.add(Fixed("ga", s0=0.0)), sys.add(Fixed("gb", s0=1.0))
    sys.connect(ga.flange, gb.flange, body.flange)
    with pytest.raises(bs.StructureError) as exc:
        sys.compile()
    eqs = exc.value.equations
    assert "ga: ga.flange.s = ga.s0" in eqs
    assert "gb: gb.flange.s = gb.s0" in eqs
    assert any(e.startswith("connection:") for e in eqs)
    assert len(eqs) == 3
    # only the sum of the two ground forces is known
    assert set(exc.value.variables) <= {"ga.flange.f", "gb.flange.f"} and exc.value.variables
    assert "ga" in str(exc.value) and "gb" in str(exc.value)


def test_two_position_sources_on_one_mass_are_named():
    sys = bs.System("o2")
    body = sys.add(Mass("body"))
    pa = sys.add(Position("pa", s=0.1 * sympy.sin(bs.t)))
    pb = sys.add(Position("pb", s=0.2 * sympy.sin(bs.t)))
    sys.connect(pa.flange, pb.flange, body.flange)
    with pytest.raises(bs.StructureError) as exc:
        sys.compile()
    assert sorted(exc.value.equations) == ["pa: pa.s_ref = 0.1*sin(t)", "pb: pb.s_ref = 0.2*sin(t)"]
    assert sorted(exc.value.variables) == ["pa.F", "pb.F"]


def test_position_source_on_fixed_flange_names_both():
    sys = bs.System("o3")
    ground = sys.add(Fixed("ground"))
    drive = sys.add(Position("drive", s=0.1 * sympy.sin(bs.t)))
    sys.connect(ground.flange, drive.flange)
    with pytest.raises(bs.StructureError) as exc:
        sys.compile()
    assert sorted(exc.value.equations) == ["drive: drive.s_ref = 0.1*sin(t)", "ground: ground.flange.s = ground.s0"]


# 7. units --------------------------------------------------------------------------------------
class BadUnits(bs.Component):
    def __init__(self, name):
        super().__init__(name)
        self.L = self.parameter("L", 1.0, "m", "a length")
        self.F = self.parameter("F", 1.0, "N", "a force")
        self.x = self.variable("x", "m")

    def equations(self):
        return [sympy.Eq(self.x, self.L + self.F)]


def test_unit_mismatch_names_equation_component_and_dimensions():
    sys = bs.System("units")
    sys.add(BadUnits("bad"))
    with pytest.raises(bs.UnitError) as exc:
        sys.compile()
    msg = str(exc.value)
    assert "of component bad" in msg
    assert "bad.x = bad.F + bad.L" in msg or "bad.x = bad.L + bad.F" in msg
    assert "M·L·T^-2" in msg and " L " in msg.replace(":", " ").replace("(", " ")
    sys.compile(check_units=False)  # structurally fine


# 8. connection across domains ------------------------------------------------------------------
class Reservoir(bs.Component):
    def __init__(self, name):
        super().__init__(name)
        self.p0 = self.parameter("p0", 1e5, "Pa")
        self.port = self.port("port", bs.Hydraulic)

    def equations(self):
        return [sympy.Eq(self.port.p, self.p0)]


def test_connecting_translational_to_hydraulic_names_both_ports():
    sys = bs.System("mixed")
    body = sys.add(Mass("body"))
    tank = sys.add(Reservoir("tank"))
    with pytest.raises(bs.ConnectionError) as exc:
        sys.connect(body.flange, tank.port)
    msg = str(exc.value)
    assert "body.flange" in msg and "tank.port" in msg
    assert "translational" in msg and "hydraulic" in msg


# 11. a variable driven out of its physical range -------------------------------------------------
class Chamber(bs.Component):
    """V = V0 − A·s with V ≥ 0; exerts no force."""

    def __init__(self, name, V0=1e-4, A=1e-2):
        super().__init__(name)
        self.V0 = self.parameter("V0", V0, "m^3", positive=True)
        self.A = self.parameter("A", A, "m^2", positive=True)
        self.V = self.variable("V", "m^3", "gas volume", min=0.0)
        self.flange = self.port("flange", bs.Translational)

    def equations(self):
        return [sympy.Eq(self.V, self.V0 - self.A * self.flange.s), sympy.Eq(self.flange.f, 0)]


def test_volume_driven_negative_by_position_source():
    sys = bs.System("crush")
    ch = sys.add(Chamber("chamber"))
    drive = sys.add(Position("drive", s=0.1 * bs.t))  # V = 0 at t = 0.1 s
    sys.connect(ch.flange, drive.flange)
    model = sys.compile()
    with pytest.raises(bs.SimulationError, match="chamber.V") as exc:
        model.simulate(0.2, output=201)
    assert exc.value.variables == ["chamber.V"]
    assert 0.1 - 1e-12 <= exc.value.time <= 0.101 + 1e-12  # first output point with V < 0
    model.simulate(0.09)  # fine before the chamber is crushed


def test_volume_driven_negative_by_force_on_mass():
    sys = bs.System("crush2")
    ch = sys.add(Chamber("chamber"))
    body = sys.add(Mass("body", m=1.0))
    push = sys.add(Force("push", F=1.0))
    sys.connect(ch.flange, body.flange, push.flange)
    model = sys.compile()
    with pytest.raises(bs.SimulationError) as exc:
        model.simulate(0.3, initial={"body.s": 0.0, "body.v": 0.0}, output=3001)
    assert exc.value.variables == ["chamber.V"]
    assert abs(exc.value.time - math.sqrt(0.02)) <= 2e-4  # s = t²/2 reaches V0/A = 0.01


# 12. parameters and initial values ---------------------------------------------------------------
def test_unknown_parameter_in_simulate(msd):
    model, _ = msd
    with pytest.raises(bs.ParameterError, match="'spring.kk'"):
        model.simulate(0.1, params={"spring.kk": 1.0})
    with pytest.raises(bs.ParameterError, match="spring.k"):  # suggests the close name
        model.simulate(0.1, params={"spring.k_": 1.0, "k": 2.0})


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf"), "heavy"])
def test_bad_mass_value_in_simulate(msd, value):
    model, _ = msd
    with pytest.raises(bs.ParameterError) as exc:
        model.simulate(0.1, initial={"body.s": 0.01}, params={"body.m": value})
    msg = str(exc.value)
    assert "parameter body.m " in msg or "parameter body.m=" in msg.replace(" = ", "=")
    assert "body.body" not in msg


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_bad_mass_value_at_construction(value):
    with pytest.raises(bs.ParameterError, match=r"parameter body\.m\b"):
        Mass("body", m=value)


def test_negative_stiffness_rejected(msd):
    model, _ = msd
    with pytest.raises(bs.ParameterError, match=r"spring\.k"):
        model.simulate(0.1, initial={"body.s": 0.01}, params={"spring.k": -5.0})


def test_initial_value_for_non_state(msd):
    model, _ = msd
    with pytest.raises(bs.ParameterError, match="spring.f"):
        model.simulate(0.1, initial={"spring.f": 1.0})
    with pytest.raises(bs.ParameterError, match="nonsense.x"):
        model.simulate(0.1, initial={"nonsense.x": 1.0})
    with pytest.raises(bs.ParameterError, match="ground.flange.s"):  # fixed by the model
        model.simulate(0.1, initial={"ground.flange.s": 1.0})
    # an alias of a state is accepted and mapped onto the state
    res = model.simulate(0.01, initial={"spring.flange_b.s": 0.01})
    assert res["body.s"][0] == 0.01


def test_missing_initial_value_names_state():
    sys = bs.System("nostart")
    body = sys.add(Mass("body"))
    drive = sys.add(Force("push", F=1.0))
    sys.connect(body.flange, drive.flange)
    model = sys.compile()
    res = model.simulate(1.0)  # Mass declares starts for s and v
    assert abs(res["body.s"][-1] - 0.5) < 1e-6
