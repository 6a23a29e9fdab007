"""The per-simulate shortcuts (issue 11, goal 5) against the paths they replace: the table filled
in one C loop per piece against the library's values instant by instant, the matching memo
against a fresh matching, the one-pass table check against the exact search, the energy
totals against the audit's DataFrame and against the closed form of a damped oscillator."""

from __future__ import annotations

import math

import numpy as np
import pytest

import bondsim as bs
from bondsim.solve import assemble, native_cvode
from bondsim.solve.matching import InitialEquations, prepared

K, M, X0 = 4e4, 10.0, 0.01  # N/m, kg, m


@pytest.fixture
def damped(build_msd) -> bs.CompiledModel:
    system, _ = build_msd(k=K, d=40.0, m=M, name="damped")
    return system.compile(energy=True)


def test_values_rows_match_the_library_instant_by_instant(damped):
    """One C call over many instants fills each row as the library's own values function does."""
    native = damped.code.native
    if native is None or native_cvode.cvode_driver() is None:
        pytest.skip("needs the compiled library and the C CVODE driver")
    p, z = damped.parameter_vector({}), damped.initial_mode_vector()
    t = np.linspace(0.0, 0.1, 7)
    y = np.random.default_rng(1).normal(size=(len(t), len(damped.layout.y)))
    out = np.full((len(t), len(native.output_names) + 3), -1.0)
    assert native_cvode.values_rows(native, t, y, p, z, out)  # (one vector of modes for every row)
    for k in range(len(t)):
        expected = native.values(float(t[k]), y[k], p, z)
        assert out[k, : len(native.output_names)].tolist() == list(expected.values())
    assert (out[:, len(native.output_names) :] == -1.0).all()  # (the columns after the values are left alone)


def test_instant_values_read_the_same_numbers_as_the_library(damped):
    """The view on the library's output array: Hooke's law at the start, every variable by name."""
    y, z, p = damped.initial_vector({"body.s": X0}), damped.initial_mode_vector(), damped.parameter_vector({})
    values = assemble.scalar_values(damped, p, 0.0, y, z)
    assert values["body.s"] == X0 and values["spring.f"] == pytest.approx(K * X0, rel=1e-12)  # stretched: tension
    assert {"body.s", "body.v", "spring.f", "damper.f"} <= set(values)
    assert all(isinstance(values[name], float) for name in values)


def test_the_matching_memo_keeps_each_set_of_given_states_apart(build_msd):
    """Memoised per set of given states: the answers equal a fresh matching for each set, in any order."""
    from bondsim.models import drop_test, load_strut

    res = drop_test(load_strut("naval_two_stage", eos="ideal"), duration=1e-3, output=3)
    memo, given_sets = prepared(res.model), [set(), {"strut.primary.T"}, {"strut.primary.T", "body.v"}, set()]
    for given in given_sets:
        assert memo.match(given) == InitialEquations(res.model).match(given)
    freed_all, _ = memo.match(set())
    freed_t, _ = memo.match({"strut.primary.T"})
    assert "strut.primary.T" in freed_all and "strut.primary.T" not in freed_t


def test_the_table_check_finds_what_the_exact_search_finds(damped):
    """The one-pass check passes a good table (also one whose sum overflows), and a NaN or a bound
    violation is still reported at its first index."""
    res = damped.simulate(0.05, initial={"body.s": X0}, output=11)
    run = type("Run", (), {"model": damped})()
    names = list(res.names)
    columns = np.array([res[n] for n in names])
    assert assemble.first_violation(run, names, columns) is None
    huge = columns.copy()
    huge[names.index("body.s"), :2] = 1e308  # finite, but the sum overflows
    assert assemble.first_violation(run, names, huge) is None
    bad = columns.copy()
    bad[names.index("spring.f"), 4] = np.nan
    assert assemble.first_violation(run, names, bad) == ("spring.f", 4, "finite")


def test_energy_totals_equal_the_table_and_the_closed_form(damped):
    """energy_totals (no DataFrame) gives the audit table's numbers exactly; the damper's
    dissipation is the oscillator's lost energy ½kx0² − E(t) of the closed-form solution."""
    t_end = 0.2
    res = damped.simulate(t_end, initial={"body.s": X0}, output=201, rtol=1e-9, atol=1e-12)
    for until in (None, 0.07):
        table, totals = res.energy(until=until), res.energy_totals(until=until)
        assert list(totals) == list(table.index)
        for name, row in totals.items():
            assert row == {c: float(table.loc[name, c]) for c in ("supplied", "stored", "dissipated")}
    zeta, omega = 40.0 / (2 * math.sqrt(K * M)), math.sqrt(K / M)
    wd = omega * math.sqrt(1 - zeta**2)
    decay, root = math.exp(-zeta * omega * t_end), math.sqrt(1 - zeta**2)
    x = X0 * decay * (math.cos(wd * t_end) + zeta / root * math.sin(wd * t_end))
    v = -X0 * omega / root * decay * math.sin(wd * t_end)
    lost = 0.5 * K * X0**2 - (0.5 * K * x**2 + 0.5 * M * v**2)
    assert res.energy_totals()["damper"]["dissipated"] == pytest.approx(lost, rel=1e-5)
    with pytest.raises(bs.ParameterError, match="before the first output time"):
        res.energy_totals(until=-1.0)


R_N2 = 8.314462618 / 0.0280134  # J/(kg K): the ideal-gas nitrogen of the shipped struts


@pytest.fixture(scope="module")
def strut_drop():
    """The naval strut's drop model (ideal gas) and its touchdown velocities."""
    from bondsim.models import drop_test, load_strut

    res = drop_test(load_strut("naval_two_stage", eos="ideal"), duration=2e-3, output=5)
    touchdown = {name: float(res[name][0]) for name in res.model.states if name.endswith(".v")}
    return res.model, touchdown


def _same_run(a: bs.Result, b: bs.Result) -> bool:
    same = a.t.tobytes() == b.t.tobytes() and a.names == b.names
    same = same and all(a[n].tobytes() == b[n].tobytes() for n in a.names)
    return same and [(e.time, e.name) for e in a.events] == [(e.time, e.name) for e in b.events]


def _gas_mass(res: bs.Result, chamber: str, p0: float, T0: float) -> float:
    """The ideal gas law by hand at the start: m = p0 V / (R T0)."""
    return p0 * float(res[f"strut.{chamber}.V"][0]) / (R_N2 * T0)


def test_a_remembered_start_gives_the_run_a_solved_start_gives(strut_drop, monkeypatch):
    """The consistent start remembered per model: a repeated run starts from it and equals, bit for
    bit, the run that solves its start again (memo off); the start holds the initial equations
    p = p0, T = T0 of both gas chambers by the ideal gas law."""
    from bondsim.solve import run as solve_run

    model, touchdown = strut_drop
    kwargs = {"initial": touchdown, "output": 5, "rtol": 1e-6, "atol": 1e-9}
    first = model.simulate(2e-3, **kwargs)
    with monkeypatch.context() as patch:  # (the repeated run must not solve its start)
        patch.setattr(solve_run.Run, "consistent_start", lambda *args: pytest.fail("start solved again"))
        again = model.simulate(2e-3, **kwargs)
    monkeypatch.setattr(solve_run, "MAX_STARTS", 0)
    solved = model.simulate(2e-3, **kwargs)
    assert _same_run(first, again) and _same_run(first, solved)
    par = first.info["params"]
    for chamber in ("primary", "secondary"):
        p0, T0 = par[f"strut.{chamber}.p0"], par[f"strut.{chamber}.T0"]
        assert first[f"strut.{chamber}.m"][0] == pytest.approx(_gas_mass(first, chamber, p0, T0), rel=1e-12)
        assert first[f"strut.{chamber}.p"][0] == pytest.approx(p0, rel=1e-12)


def test_the_start_memo_tells_its_inputs_apart(strut_drop):
    """A changed parameter or initial value starts from its own consistent start (the gas mass of
    the new pre-charge pressure, the given velocity), and a bad value is refused on every run."""
    model, touchdown = strut_drop
    base = model.simulate(2e-3, initial=touchdown, output=5)
    p0 = 1.1 * base.info["params"]["strut.primary.p0"]
    T0 = base.info["params"]["strut.primary.T0"]
    for _ in range(2):
        charged = model.simulate(2e-3, initial=touchdown, output=5, params={"strut.primary.p0": p0})
        assert charged["strut.primary.m"][0] == pytest.approx(_gas_mass(charged, "primary", p0, T0), rel=1e-12)
        assert charged["strut.primary.m"][0] > base["strut.primary.m"][0]
    slower = {**touchdown, "body.v": 0.5 * touchdown["body.v"]}
    assert model.simulate(2e-3, initial=slower, output=5)["body.v"][0] == slower["body.v"]
    for _ in range(2):
        with pytest.raises(bs.ParameterError, match="strut.primary.T"):
            model.simulate(2e-3, initial={**touchdown, "strut.primary.T": -5.0}, output=5)


def test_options_are_parsed_once_yet_checked_by_value_and_type(damped):
    """The options memo: a flag given as 1 is refused after True was accepted; output times changed
    in place after a run are the next run's times; a remembered record is shared and frozen."""
    from dataclasses import FrozenInstanceError

    from bondsim.solve.options import parse

    times = np.linspace(0.0, 0.01, 5)
    first = damped.simulate(0.01, initial={"body.s": X0}, output=times, quadrature_error_control=True)
    with pytest.raises(bs.ParameterError, match="quadrature_error_control"):
        damped.simulate(0.01, initial={"body.s": X0}, output=times, quadrature_error_control=1)
    times[1:-1] = [0.001, 0.002, 0.003]
    later = damped.simulate(0.01, initial={"body.s": X0}, output=times, quadrature_error_control=True)
    assert first.t.tolist() == [0.0, 0.0025, 0.005, 0.0075, 0.01]
    assert later.t.tolist() == [0.0, 0.001, 0.002, 0.003, 0.01]
    record = parse(damped, 0.01, {"output": times})
    assert parse(damped, 0.01, {"output": times.copy()}) is record and not record.times.flags.writeable
    with pytest.raises(FrozenInstanceError):
        record.max_events = 3  # type: ignore[misc]


def test_a_result_made_from_the_table_reads_its_rows_by_name(damped):
    """The Result keeps its run's table: each series is its row (Hooke's law in every row: the
    spring force is k times the stretch), channels add to it, and it lists names in table order."""
    res = damped.simulate(0.02, initial={"body.s": X0}, output=9)
    table = bs.result.SeriesTable(list(res.names), np.array([res[n] for n in res.names]))
    copy = bs.Result(res.t, table)
    assert copy.names == res.names and all(np.array_equal(copy[n], res[n]) for n in res.names)
    assert copy["spring.f"] == pytest.approx(K * copy["body.s"], rel=1e-12)
    copy.add_channel("stretch", copy["body.s"], "m")
    assert "stretch" in copy and copy.names[-1] == "stretch" and len(copy) == len(res) + 1
    with pytest.raises(ValueError, match="names for"):
        bs.result.SeriesTable(["a"], np.zeros((2, 3)))


def test_a_model_that_calls_python_solves_its_start_in_every_run():
    """An Input signal (or any Python function the model calls) may answer differently from one run
    to the next, so such a model's start is never remembered; the load still takes effect (s = F t²/2m)."""
    from bondsim.components import Force, Mass

    from bondsim.solve import run as solve_run

    system = bs.System("pushed")
    mass, force = system.add(Mass("m", m=2.0)), system.add(Force("f", F=bs.Input("load", "N")))
    system.connect(mass.flange, force.flange)
    model = system.compile()
    for load in (None, 4.0):
        res = model.simulate(1.0, inputs={} if load is None else {"load": load}, rtol=1e-10, atol=1e-12)
        assert res["m.s"][-1] == pytest.approx(0.0 if load is None else load / (2 * 2.0), abs=1e-12, rel=1e-8)
    assert model not in solve_run._starts


def test_the_sides_from_an_array_equal_the_sides_by_name_and_the_gas_law(strut_drop):
    """The initial equations' sides from an instant's values picked out of an array (the Newton
    solve's path: the values passed first, time and parameters after) are the sides evaluated
    by name, bit for bit, and hold p = m R T / V of the ideal gas (by hand) at the start."""
    from bondsim.solve.assemble import InstantReader

    model, touchdown = strut_drop
    y, z, p = model.initial_vector(touchdown), model.initial_mode_vector(), model.parameter_vector({})
    eqs, reader = prepared(model), InstantReader(model, p, z)
    by_name = eqs.side_table(0.0, reader(0.0, y), p).ravel().tolist()
    from_array = eqs.side_function(0.0, p, reader.index)(reader.bound(0.0, y)())
    assert from_array == by_name
    values = reader(0.0, y)
    k = next(k for k in range(len(eqs.equations)) if str(eqs.equations[k].lhs) == "strut.primary.p")
    by_hand = values["strut.primary.m"] * R_N2 * values["strut.primary.T"] / values["strut.primary.V"]
    assert by_name[2 * k] == pytest.approx(by_hand, rel=1e-12)
    assert by_name[2 * k + 1] == model.parameter_values()["strut.primary.p0"]


@pytest.fixture(scope="module")
def ode_strut_drop():
    """The naval strut's drop model (ideal gas) as an ODE, with the gas chamber's oil fill tracked by (p, T)
    (hydraulic.LIQUID_STATE; by mass its pressure is a torn unknown), and its touchdown velocities."""
    from bondsim.components import hydraulic
    from bondsim.models import drop_test, load_strut

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(hydraulic, "LIQUID_STATE", "pressure")
        res = drop_test(load_strut("naval_two_stage", eos="ideal"), duration=2e-3, output=5)
    assert not res.model.layout.tears
    touchdown = {name: float(res[name][0]) for name in res.model.states if name.endswith(".v")}
    return res.model, touchdown


def test_a_start_the_initial_equations_leave_unchanged_skips_the_last_modes_pass(ode_strut_drop, monkeypatch):
    """Where the initial equations move no state (every state given at a consistent start) and the model
    has no torn unknown, the modes are not computed a third time, and the run is the solved run bit for
    bit; the gas masses given hold the ideal gas law at p0 and T0."""
    from bondsim.solve import run as solve_run

    model, touchdown = ode_strut_drop
    monkeypatch.setattr(solve_run, "MAX_STARTS", 0)
    solved = model.simulate(2e-3, initial=touchdown, output=5)
    given = {name: float(solved[name][0]) for name in model.states}
    passes = []
    modes = solve_run.initial_modes
    monkeypatch.setattr(solve_run, "initial_modes", lambda *args: passes.append(1) or modes(*args))
    again = model.simulate(2e-3, initial=given, output=5)
    assert len(passes) == 2  # (before and after the start rules; none after the initial equations)
    assert _same_run(solved, again)
    par = again.info["params"]
    for chamber in ("primary", "secondary"):
        p0, T0 = par[f"strut.{chamber}.p0"], par[f"strut.{chamber}.T0"]
        assert given[f"strut.{chamber}.m"] == pytest.approx(_gas_mass(again, chamber, p0, T0), rel=1e-12)


def test_mode_free_values_are_those_no_mode_changes(strut_drop):
    """``CompiledModel.mode_free``: the stop's stroke (a difference of positions) is mode-free, its
    contact force, switched by the modes, is not; no mode-free value changes when any one mode flips."""
    from bondsim.solve.assemble import InstantReader

    model, touchdown = strut_drop
    free = model.mode_free
    assert {"strut.stops.x", "body.s", "body.v"} <= free
    assert "strut.stops.f" not in free and "strut.stops.lower_law" not in free
    y, p = model.initial_vector(touchdown), model.parameter_vector({})
    z = model.initial_mode_vector()
    reference, moved = InstantReader(model, p, z)(0.0, y), set()
    for k in range(len(z)):  # (each mode flipped alone: no mode-free value changes)
        flipped = z.copy()
        flipped[k] = 1.0 - flipped[k] if flipped[k] in (0.0, 1.0) else -flipped[k]
        now = InstantReader(model, p, flipped)(0.0, y)
        changed = {name for name in now if now[name] != reference[name]}  # (NaN never equal: changed)
        assert not changed & free, (model.mode_names[k], changed & free)
        moved |= changed
    assert "strut.stops.E_stored" in moved  # (the stop's stored energy follows its pressed mode)


def test_an_affect_reads_mode_free_values_without_evaluating_again(strut_drop, monkeypatch):
    """After an affect sets a mode, reading a mode-free value does not evaluate the model again, a
    value that depends on the mode does; the run equals, bit for bit, one that evaluates after every
    mode set (mode_free empty)."""
    from bondsim.solve import events
    from bondsim.solve import run as solve_run

    model, touchdown = strut_drop
    monkeypatch.setattr(solve_run, "MAX_STARTS", 0)
    evaluations = []

    class Counting(events.InstantReader):
        def instant(self, t, y):
            values = super().instant(t, y)
            return lambda: evaluations.append(1) or values()

    with monkeypatch.context() as patch:
        patch.setattr(events, "InstantReader", Counting)
        run = solve_run.Run(model, 2e-3, {"initial": touchdown})
        ctx = events.EventContext(run, 0.0, model.initial_vector(touchdown), model.initial_mode_vector())
        x, force = (model.flat.variables[f"strut.stops.{name}"].symbol for name in ("x", "f"))
        before = ctx[x], ctx[force]
        ctx.set_mode(model.layout.modes[model.mode_position["strut.stops.lower_inside"]], 1.0)
        assert ctx[x] == before[0] and len(evaluations) == 1  # (mode-free: no evaluation)
        ctx[force]
        assert len(evaluations) == 2  # (moded: evaluated again)
    fast = model.simulate(2e-3, initial=touchdown, output=5)
    monkeypatch.setattr(model, "mode_free", frozenset())
    assert _same_run(fast, model.simulate(2e-3, initial=touchdown, output=5))
