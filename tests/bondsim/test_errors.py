"""Typed errors: structure, units, connections, parameters, simulation ranges.  Each must
name the exact equations, components, ports, parameters or variables at fault."""

from __future__ import annotations

import math

import numpy as np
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


# 13. simulate() options and solver failures (issue 10, items 4 and 5) ----------------------------
class Blow(bs.Component):
    """dx/dt = c x² from x = 1: x = 1/(1 − c t) blows up at t = 1/c."""

    def __init__(self, name):
        super().__init__(name)
        self.c = self.parameter("c", 1.0, "1/s", "rate")
        self.x = self.variable("x", "1", "blows up", start=1.0)

    def equations(self):
        return [sympy.Eq(bs.der(self.x), self.c * self.x**2)]


class Root(bs.Component):
    """x falls at 1/s from 2; y = sqrt(x − 1) is real until t = 1 s only."""

    def __init__(self, name):
        super().__init__(name)
        self.r = self.parameter("r", 1.0, "1/s", "rate")
        self.x = self.variable("x", "1", "falls", start=2.0)
        self.y = self.variable("y", "1", "root")

    def equations(self):
        return [sympy.Eq(bs.der(self.x), -self.r), sympy.Eq(self.y, sympy.sqrt(self.x - 1))]


def _single(component):
    sys = bs.System(f"single_{component.name}")
    sys.add(component)
    return sys.compile()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"initial": {"body.s": "abc"}}, r"initial value of body\.s must be a number"),
        ({"initial": {"body.s": float("nan")}}, r"body\.s must be finite"),
        ({"rtol": -1e-6}, "rtol"),
        ({"atol": 0.0}, "atol"),
        ({"params": [("spring.k", 1.0)]}, "params= must be a mapping"),
        ({"initial": [0.01]}, "initial= must be a mapping"),
        ({"inputs": "load"}, "inputs= must be a mapping"),
        ({"output": [0.0, 0.05, 0.02]}, "increase strictly"),
        ({"output": [0.0, 0.05, 0.2]}, r"output times must lie in \[t_start, t_end\]"),
        ({"output": 2.5}, "whole number"),
        ({"solver": "euler"}, "unknown solver 'euler'"),
        ({"linear_solver": "klu"}, "unknown linear_solver"),
        ({"max_step": -1.0}, "max_step"),
        ({"equilibrium": "body.s"}, "equilibrium= must be True or a list"),
    ],
)
def test_bad_simulate_options_are_parameter_errors(msd, kwargs, match):
    model, _ = msd
    with pytest.raises(bs.ParameterError, match=match):
        model.simulate(0.1, **kwargs)


def test_bad_end_time_is_a_parameter_error(msd):
    model, _ = msd
    for t_end in (0.0, -1.0, float("inf"), "soon"):
        with pytest.raises(bs.ParameterError, match="t_end"):
            model.simulate(t_end)


def test_unknown_names_get_difflib_hints(msd):
    model, _ = msd
    with pytest.raises(bs.ParameterError, match=r"'spring\.kk'; did you mean spring\.k\b"):
        model.simulate(0.1, params={"spring.kk": 1.0})
    with pytest.raises(bs.ParameterError, match=r"did you mean body\.s"):
        model.simulate(0.1, initial={"body.ss": 1.0})


def test_non_finite_observable_is_named_with_its_first_time():
    model = _single(Root("r"))
    with pytest.raises(bs.SimulationError, match=r"r\.y") as exc:
        model.simulate(2.0, output=201)
    err = exc.value
    assert err.variables == ["r.y"]
    assert err.time == pytest.approx(1.01, abs=1e-12)  # the first output time with x < 1
    # the partial result ends at the last good time, and holds no NaN
    assert err.result is not None and err.result.t[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.isfinite(err.result["r.y"]))
    assert err.result["r.y"][-1] == pytest.approx(0.0, abs=1e-6)  # sqrt(2 − 1 − 1)
    assert err.stats["nfev"] > 0


@pytest.mark.parametrize("solver", ["cvode", "ida", "scipy-bdf"])
def test_solver_failure_carries_partial_result_and_stats_and_stays_quiet(capfd, solver):
    model = _single(Blow("b"))
    with pytest.raises(bs.SimulationError) as exc:
        model.simulate(2.0, solver=solver, output=201, rtol=1e-10, atol=1e-12)
    err = exc.value
    assert 0.98 <= err.time < 1.0  # x = 1/(1 − t) blows up at t = 1 (scipy: its last output time)
    res = err.result
    assert res.t[-1] < 1.0 and len(res.t) >= 100
    early = res.t <= 0.9
    assert np.allclose(res["b.x"][early], 1.0 / (1.0 - res.t[early]), rtol=1e-4)  # the part it did is right
    assert err.stats.get("nfev", 0) > 0
    out, errtext = capfd.readouterr()
    assert out == ""  # SUNDIALS' messages never reach stdout ...
    assert "WARNING" not in errtext  # ... nor flood stderr: the error carries them
    if solver != "scipy-bdf":
        assert f"{solver.upper()} failed at t = 0.99" in str(err)


def _gas_on_a_piston(connect_housing: bool):
    from bondsim.components import GasChamber

    sys = bs.System("rig")
    gas = sys.add(GasChamber("gas", area=0.01, V0=1e-3))
    piston, ground = sys.add(Mass("piston", m=1.0)), sys.add(Fixed("ground"))
    sys.connect(gas.wall, piston.flange)
    if connect_housing:
        sys.connect(ground.flange, gas.housing)
    return sys.compile()


def test_an_unconnected_chamber_housing_is_a_structure_error_naming_the_port():
    with pytest.raises(bs.StructureError, match=r"gas\.housing \(translational port of gas\) is not connected") as err:
        _gas_on_a_piston(connect_housing=False).simulate(0.01)
    assert err.value.variables == ["gas.housing.s"]
    # connected to the ground it runs: the gas spring holds the piston at V0 (no load, at rest)
    res = _gas_on_a_piston(connect_housing=True).simulate(0.01)
    assert res["gas.p"][0] == pytest.approx(1e6, rel=1e-12)


def test_a_nonsense_initial_gas_temperature_is_a_parameter_error_naming_chamber_and_value():
    """Fuzz seed 134: initial T = 0.0039 K against the chamber's T = T0 (293.15 K) used to end in
    'cannot make the algebraic unknowns consistent'; the cause, the given value, is named."""
    model = _gas_on_a_piston(connect_housing=True)
    with pytest.raises(bs.ParameterError, match=r"'gas\.T = gas\.T0' \(gas\) conflicts with initial=.*0\.00387"):
        model.simulate(0.01, initial={"gas.T": 0.003875727375963159})
    res = model.simulate(0.01, params={"gas.T0": 250.0})  # what to use instead: the precharge temperature
    assert res["gas.T"][0] == pytest.approx(250.0, rel=1e-12)


def test_an_initial_value_outside_its_declared_range_names_component_and_value():
    from bondsim.components import GasChamber

    sys = bs.System("rig")
    gas = sys.add(GasChamber("gas", eos="span", area=0.01, V0=1e-3))
    piston, ground = sys.add(Mass("piston", m=1.0)), sys.add(Fixed("ground"))
    sys.connect(gas.wall, piston.flange)
    sys.connect(ground.flange, gas.housing)
    with pytest.raises(bs.ParameterError, match=r"initial value of gas\.T = 20 K \(gas: gas temperature\) is outside"):
        sys.compile().simulate(0.01, initial={"gas.T": 20.0})  # Span N2 is valid from 63.151 K


def test_a_start_that_cannot_be_consistent_names_the_unconnected_wall():
    """Fuzz seed 593: a lone polytropic chamber, its wall unconnected, so the wall's force balance
    asks for zero pressure and no gas volume gives it; the error names the loose wall."""
    from bondsim.components import PolytropicGasChamber

    sys = bs.System("lone")
    sys.add(PolytropicGasChamber("c0", V0=1e-3, p0=1e6, n=1.3, area=1e-3))
    loose = r"not connected, so nothing acts on them: c0\.wall \(c0\.wall\.f = 0\)"
    with pytest.raises(bs.SimulationError, match=loose):
        sys.compile().simulate(0.01, solver="ida")
