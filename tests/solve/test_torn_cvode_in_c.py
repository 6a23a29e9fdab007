"""Torn DAEs integrated by CVODE in C (bondsim/cvode_driver.c): the torn unknowns solved by Newton's
method inside every evaluation, the Jacobian the Schur complement.  Checked against the Python path
(bondsim.solve.torn.TornODE around the same compiled library: the same algorithm, so the same numbers
to rounding), against closed forms of implicit loops whose roots are known, and at events."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import sympy
from scipy.optimize import brentq

import bondsim as bs
import bondsim.codegen.build as native
from bondsim import der
from bondsim.solve import native_cvode
from bondsim.solve.torn import NEWTON_TOLERANCE

sys.path.append(str(Path(__file__).resolve().parents[1]))  # tests/bondsim must not shadow bondsim
from implicit_models import dropped_on  # noqa: E402

pytestmark = pytest.mark.skipif(
    native.compiler() is None or native_cvode.cvode_driver() is None, reason="C CVODE driver unavailable"
)
TOL = {"rtol": 1e-9, "atol": 1e-12}


class ImplicitDecay(bs.Component):
    """x' = −r·(a + b) with a, b solving a coupled implicit loop whose root is a = b = x/2:
    (a + eᵃ) + (b + eᵇ)/2 = 3/2·(x/2 + e^(x/2)), (a + eᵃ)/2 − (b + eᵇ) = −1/2·(x/2 + e^(x/2)).
    Neither equation can be solved for a or b, so both are torn unknowns (a 2×2 Newton block),
    and x = x0·e^(−r·t).

    Parameters
    ----------
    r [1/s]: decay rate

    States
    ------
    x [1]: decaying state

    Variables
    ---------
    a [1]: first torn unknown
    b [1]: second torn unknown
    """

    def __init__(self, name: str, r: float = 2.0, x0: float = 1.5):
        super().__init__(name)
        self.r = self.parameter("r", r, "1/s", "decay rate")
        self.x = self.variable("x", "1", "decaying state", start=x0)
        self.a = self.variable("a", "1", "first torn unknown", start=0.1)
        self.b = self.variable("b", "1", "second torn unknown", start=-0.1)

    def equations(self) -> list:
        big_a, big_b = self.a + sympy.exp(self.a), self.b + sympy.exp(self.b)
        half = self.x / 2 + sympy.exp(self.x / 2)
        return [
            sympy.Eq(big_a + big_b / 2, sympy.Rational(3, 2) * half),
            sympy.Eq(big_a / 2 - big_b, -half / 2),
            sympy.Eq(der(self.x), -self.r * (self.a + self.b)),
        ]


class ImplicitLinearSpring(bs.Component):
    """A linear spring f = k·x whose force is found implicitly: u + eᵘ = k·x/F0 + e^(k·x/F0), f = F0·u.

    Parameters
    ----------
    k [N/m]: stiffness
    F0 [N]: force scale

    Variables
    ---------
    u [1]: force over F0 (torn unknown)

    Ports
    -----
    flange_a (Translational): fixed end
    flange_b (Translational): moving end
    """

    def __init__(self, name: str, k: float = 400.0, F0: float = 10.0):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "stiffness")
        self.F0 = self.parameter("F0", F0, "N", "force scale")
        self.flange_a = self.port("flange_a", bs.Translational)
        self.flange_b = self.port("flange_b", bs.Translational)
        self.u = self.variable("u", "1", "force over F0")

    def equations(self) -> list:
        stretch = self.k * (self.flange_b.s - self.flange_a.s) / self.F0
        return [
            sympy.Eq(self.u + sympy.exp(self.u), stretch + sympy.exp(stretch)),
            sympy.Eq(self.flange_b.f, self.F0 * self.u),
            sympy.Eq(self.flange_a.f, -self.F0 * self.u),
        ]


def _decay() -> bs.CompiledModel:
    sys = bs.System("torn_c_decay")
    sys.add(ImplicitDecay("c"))
    return sys.compile()


def _bouncing() -> bs.CompiledModel:
    """A mass on the implicit spring under gravity, released at 0.05 m onto a stop at 0."""
    return dropped_on(ImplicitLinearSpring("spring"), "torn_c_bounce")


def _in_python(model: bs.CompiledModel, monkeypatch: pytest.MonkeyPatch, *args, **kwargs) -> bs.Result:
    """The same run with the C driver unavailable: TornODE in Python around the same compiled library."""
    with monkeypatch.context() as m:
        m.setattr(native_cvode, "cvode_driver", lambda: None)
        res = model.simulate(*args, **kwargs)
    assert "c_segments" not in res.info["stats"]
    return res


def test_a_coupled_implicit_loop_follows_its_closed_form_in_c():
    model = _decay()
    assert len(model.layout.tears) == 2  # the 2×2 Newton block
    res = model.simulate(1.0, solver="cvode", output=101, **TOL)
    assert res.info["stats"]["c_segments"] == 1
    x = 1.5 * np.exp(-2.0 * res.t)
    assert np.max(np.abs(res["c.x"] - x)) <= 1e-8 * 1.5
    # the torn unknowns at every output: the root of the loop, to Newton's tolerance
    assert np.max(np.abs(res["c.a"] - res["c.x"] / 2)) <= 1e3 * NEWTON_TOLERANCE
    assert np.max(np.abs(res["c.b"] - res["c.x"] / 2)) <= 1e3 * NEWTON_TOLERANCE


def test_c_and_python_torn_paths_agree_to_rounding(monkeypatch):
    model = _decay()
    res_c = model.simulate(1.0, solver="cvode", output=101, **TOL)
    res_py = _in_python(model, monkeypatch, 1.0, solver="cvode", output=101, **TOL)
    for name in ("c.x", "c.a", "c.b"):
        assert np.allclose(res_c[name], res_py[name], rtol=1e-10, atol=0), name
    for count in ("nfev", "njev"):  # the same CVODE calls: the same integration
        assert res_c.info["stats"][count] == res_py.info["stats"][count], count


def test_events_with_torn_unknowns_in_c_match_the_closed_form_and_the_python_path(monkeypatch):
    model = _bouncing()
    assert [s.name for s in model.layout.tears] == ["spring.u"]
    kw = dict(solver="cvode", output=201, **TOL)
    res_c = model.simulate(0.4, **kw)
    assert res_c.info["stats"]["c_segments"] == len(res_c.events) + 1
    # free oscillation m·s'' = −k·s − m·g until the stop: s = s_eq + (s0 − s_eq)·cos(ω t)
    k, m, g, s0 = 400.0, 1.0, 9.81, 0.05
    s_eq, omega = -m * g / k, np.sqrt(k / m)
    t_hit = np.arccos(-s_eq / (s0 - s_eq)) / omega
    assert len(res_c.events) >= 2 and res_c.events[0].time == pytest.approx(t_hit, abs=1e-9)
    before = res_c.t < t_hit
    exact = s_eq + (s0 - s_eq) * np.cos(omega * res_c.t[before])
    assert np.max(np.abs(res_c["body.s"][before] - exact)) <= 1e-7 * (s0 - s_eq)  # measured 3e-8 at rtol 1e-9
    # the torn unknown at every output and at the events' instants: f = k·x
    assert np.allclose(10.0 * res_c["spring.u"], k * res_c["body.s"], rtol=1e-11, atol=1e-11)
    res_py = _in_python(model, monkeypatch, 0.4, **kw)
    assert [e.name for e in res_c.events] == [e.name for e in res_py.events]
    assert np.allclose([e.time for e in res_c.events], [e.time for e in res_py.events], rtol=1e-10, atol=0)
    assert len(res_c.t) == len(res_py.t)
    for name in ("body.s", "body.v", "spring.u", "stop.f"):
        scale = np.max(np.abs(res_py[name]))
        assert np.max(np.abs(res_c[name] - res_py[name])) <= 1e-10 * scale, name


class VanishingRoot(bs.Component):
    """eʷ − w = 2 + x with x' = −1, x(0) = 0: the torn unknown w has a root while 2 + x ≥ 1 (the minimum
    of eʷ − w, at w = 0), i.e. until t = 1 s, and none after.

    Parameters
    ----------
    rate [1/s]: fall rate of x

    States
    ------
    x [1]: falling level

    Variables
    ---------
    w [1]: torn unknown
    """

    def __init__(self, name: str):
        super().__init__(name)
        self.rate = self.parameter("rate", 1.0, "1/s", "fall rate of x")
        self.x = self.variable("x", "1", "falling level", start=0.0)
        self.w = self.variable("w", "1", "torn unknown", start=1.0)

    def equations(self) -> list:
        return [sympy.Eq(sympy.exp(self.w) - self.w, 2 + self.x), sympy.Eq(der(self.x), -self.rate)]


def test_a_loop_without_root_stops_cvode_with_a_simulation_error_where_the_root_vanishes():
    """Past t = 1 s Newton cannot converge: each trial step is a recoverable failure (CVODE cuts the
    step) until CVODE gives up; nothing past the root's end is accepted as a NaN."""
    sys = bs.System("torn_c_vanishing")
    sys.add(VanishingRoot("c"))
    model = sys.compile()
    assert [s.name for s in model.layout.tears] == ["c.w"]
    with pytest.raises(bs.SimulationError) as caught:
        model.simulate(2.0, solver="cvode", output=201, **TOL)
    assert 0.9 <= caught.value.time <= 1.0 + 1e-3
    partial = caught.value.result
    assert partial.t[-1] <= 1.0 + 1e-3 and np.all(np.isfinite(partial["c.w"]))
    # the root of eʷ − w = 2 + x on the branch w > 0 the start picked, where it exists
    root = np.array([brentq(lambda w, c=2 + x: np.exp(w) - w - c, 0.0, 5.0, xtol=1e-14) for x in partial["c.x"]])
    early = partial.t <= 0.9
    assert np.max(np.abs(partial["c.w"][early] - root[early])) <= 1e-9
