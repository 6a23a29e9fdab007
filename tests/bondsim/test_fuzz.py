"""Property: random networks from every domain, with random solvers, parameters and initial
values (invalid ones included), either simulate to a finite result or fail with a typed bondsim
error — never another exception, never a NaN. ``BONDSIM_FUZZ_EXAMPLES`` sets the example count
(default 60); benchmarks/fuzz.py runs 10,000 and prints the outcome counts."""

from __future__ import annotations

import os
import random
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.append(str(Path(__file__).resolve().parents[1]))  # tests/bondsim must not shadow bondsim
import fuzz_networks  # noqa: E402

EXAMPLES = int(os.environ.get("BONDSIM_FUZZ_EXAMPLES", "60"))


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(st.randoms(use_true_random=False))
def test_random_networks_fail_only_with_typed_errors(rng):
    outcome, detail = fuzz_networks.run(fuzz_networks.random_case(rng), rng)
    assert outcome in ("ok", "typed"), detail


@settings(max_examples=max(EXAMPLES // 3, 1), deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(st.randoms(use_true_random=False))
def test_random_networks_started_at_equilibrium_fail_only_with_typed_errors(rng):
    """The same networks with ``equilibrium=True``: a static equilibrium, or a typed error."""
    outcome, detail = fuzz_networks.run(fuzz_networks.random_case(rng), rng, equilibrium=True)
    assert outcome in ("ok", "typed"), detail


def test_fuzz_seed_134_a_nonsense_gas_temperature_is_named_as_a_parameter_error():
    """Seed 134 gives a GasChamber an initial temperature of 0.0039 K against its T = T0: once an
    unclear 'cannot make the algebraic unknowns consistent' SimulationError."""
    assert fuzz_networks.example(134) == ("typed", "ParameterError")


def test_fuzz_seed_1706_a_non_finite_jacobian_under_scipy_radau_is_a_simulation_error():
    """Seed 1706 (stop, friction and two prescribed positions on scipy-radau): a Jacobian holding
    NaN/Inf at the start made scipy's LU raise a bare ValueError."""
    assert fuzz_networks.example(1706) == ("typed", "SimulationError")


def test_fuzz_seed_694_an_equilibrium_search_that_ran_away_is_refused(monkeypatch):
    """Seed 694 with equilibrium=True (friction, a mass and a closed oil chamber on scipy-lsoda) came back
    "ok" from a search that ran away to where every rate passes a test scaled by the state: m0.s = -2.2e31 m,
    the oil mass 8.6e29 kg (0.33 kg at the start). With the oil by (p, T) it is a typed error naming the
    runaway state.  By mass (the default) the oil mass is conserved by construction, the search keeps it and
    finds the equilibrium that exists: nothing but the oil pushes the 2.9 kg mass (g = 0, the friction at rest
    holds zero force), so the oil rests at p = 0 with its start mass."""
    from bondsim.components import hydraulic

    monkeypatch.setattr(hydraulic, "OIL_STATE", "pressure")
    record = fuzz_networks.outcome(694, equilibrium=True)
    assert record["error"] == "SimulationError" and "ran away (m0.s = " in record["message"], record
    monkeypatch.setattr(hydraulic, "OIL_STATE", "mass")
    assert fuzz_networks.outcome(694, equilibrium=True)["outcome"] == "ok"
    case = fuzz_networks.random_case(random.Random(694))
    model = case.system.compile()
    start, rest = model.simulate(0.01, **case.options), model.simulate(0.01, **case.options, equilibrium=True)
    assert start["oil0.p"][0] > 1e5  # Pa: the chamber starts charged
    assert abs(rest["oil0.p"][0]) <= 1e-3  # Pa
    assert rest["oil0.m"][0] == pytest.approx(start["oil0.m"][0], rel=1e-12)
