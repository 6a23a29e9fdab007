"""Event-generating relations: a bouncing ball on an elastic contact."""

from __future__ import annotations

import numpy as np
import sympy
from bondsim.components.mechanical import Mass

import bondsim as bs
from bondsim import der


class Contact(bs.Component):
    """Elastic (optionally damped) ground contact below s0: pushes up when s < s0."""

    def __init__(self, name, k=1e5, c=0.0, s0=0.0):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "contact stiffness", positive=True)
        self.c = self.parameter("c", c, "N*s/m", "contact damping", nonnegative=True)
        self.s0 = self.parameter("s0", s0, "m", "ground level")
        self.flange = self.port("flange", bs.Translational)

    def equations(self):
        s = self.flange.s
        push = sympy.Piecewise((self.k * (self.s0 - s) - self.c * der(s), s < self.s0), (0, True))
        return [sympy.Eq(self.flange.f, -push)]  # flange.f: force on the contact


def _ball(k=1e5, c=0.0, m=1.0, h=1.0):
    sys = bs.System("ball")
    ball = sys.add(Mass("ball", m=m, g=9.81, s_start=h))
    ground = sys.add(Contact("ground", k=k, c=c))
    sys.connect(ball.flange, ground.flange)
    return sys.compile()


def test_first_touchdown_time():
    h, g = 1.0, 9.81
    model = _ball(h=h)
    assert model.n_indicators == 1 and model.states == ["ball.s", "ball.v"]
    res = model.simulate(0.6, rtol=1e-11, atol=1e-13)
    t_hit = np.sqrt(2 * h / g)
    assert len(res.events) >= 1
    ev = res.events[0]
    assert ev.kind == "relation" and ev.origin == "ground"
    assert abs(ev.time - t_hit) <= 1e-8
    # event instants appear twice in res.t (left and right limits)
    for e in res.events:
        assert np.count_nonzero(res.t == e.time) == 2
    # at touchdown the ball has the free-fall speed
    i = np.flatnonzero(res.t == ev.time)[0]
    assert abs(res["ball.v"][i] + np.sqrt(2 * g * h)) <= 1e-7
    assert abs(res["ball.s"][i]) <= 1e-9


def test_lossless_bounces_conserve_energy():
    k, m, h, g = 1e5, 1.0, 1.0, 9.81
    model = _ball(k=k, m=m, h=h)
    res = model.simulate(3.7, rtol=1e-11, atol=1e-13, output=5001)
    s, v = res["ball.s"], res["ball.v"]
    E = 0.5 * m * v**2 + m * g * s + np.where(s < 0, 0.5 * k * s**2, 0.0)
    E0 = m * g * h
    assert len(res.events) >= 8  # four bounces: touchdown and lift-off each
    assert np.max(np.abs(E - E0)) / E0 <= 1e-7
    # each flight returns to the drop height (lossless)
    assert abs(np.max(s[res.t > 1.0]) - h) <= 1e-6
    # touchdown instants are periodic: free fall down and up, plus the contact phase, in which
    # x = s0 − s obeys m x'' = m g − k x: x = x_eq − x_eq cos(w τ) + (v0/w) sin(w τ) from x = 0
    # with x' = v0; it leaves again (x = 0) after τ = 2 (π − atan2(v0/w, x_eq)) / w
    w, v0, x_eq = np.sqrt(k / m), np.sqrt(2 * g * h), m * g / k
    t_contact = 2 * (np.pi - np.arctan2(v0 / w, x_eq)) / w
    period = 2 * np.sqrt(2 * h / g) + t_contact
    down = [e.time for e in res.events if "rises" in e.name]  # s0 − s rises through 0: touchdown
    up = [e.time for e in res.events if "falls" in e.name]
    assert np.allclose(np.diff(down), period, rtol=0, atol=1e-7)
    assert np.allclose(np.array(up) - np.array(down), t_contact, rtol=0, atol=1e-8)


def test_damped_contact_loses_energy_monotonically():
    model = _ball(k=1e5, c=50.0)
    res = model.simulate(2.0, rtol=1e-9, atol=1e-12)
    s, v = res["ball.s"], res["ball.v"]
    E = 0.5 * v**2 + 9.81 * s + np.where(s < 0, 0.5 * 1e5 * s**2, 0.0)
    assert np.all(np.diff(E) <= 1e-6)
    assert E[-1] < 0.9 * E[0]
