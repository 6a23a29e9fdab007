"""Property: random networks of library components either compile and simulate, or fail
with a typed bondsim error — never anything else."""

from __future__ import annotations

import sympy
from bondsim.components.mechanical import Damper, Fixed, Mass, RigidLink, Spring
from bondsim.components.sources import Force, Position
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bondsim as bs

KINDS = ("Mass", "Spring", "Damper", "Fixed", "Force", "Position", "RigidLink")


def _make(kind, name, draw_value):
    if kind == "Mass":
        return Mass(name, m=draw_value, g=9.81 * (draw_value > 1.0))
    if kind == "Spring":
        return Spring(name, k=100.0 * draw_value)
    if kind == "Damper":
        return Damper(name, d=10.0 * draw_value)
    if kind == "Fixed":
        return Fixed(name, s0=draw_value - 1.0)
    if kind == "Force":
        return Force(name, F=draw_value)
    if kind == "Position":
        return Position(name, s=0.01 * draw_value * sympy.sin(3 * bs.t))
    return RigidLink(name, length=draw_value)


network = st.lists(st.tuples(st.sampled_from(KINDS), st.floats(0.5, 2.0)), min_size=1, max_size=6).flatmap(
    lambda comps: st.tuples(
        st.just(comps),
        # each port goes to one of a few nodes, or stays unconnected (-1)
        st.lists(st.integers(-1, 3), min_size=2 * len(comps), max_size=2 * len(comps)),
        st.booleans(),
    )
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(network)
def test_random_networks_fail_only_with_typed_errors(case):
    comps, node_of, give_initial = case
    sys = bs.System("fuzz")
    ports = []
    for k, (kind, value) in enumerate(comps):
        c = sys.add(_make(kind, f"{kind.lower()}{k}", value))
        ports += list(c.ports.values())
    nodes = {}
    for p, n in zip(ports, node_of, strict=False):
        if n >= 0:
            nodes.setdefault(n, []).append(p)
    for members in nodes.values():
        if len(members) >= 2:
            sys.connect(*members)
    try:
        model = sys.compile()
    except bs.BondsimError:
        return
    initial = {s: 0.0 for s in model.states} if give_initial else {}
    try:
        res = model.simulate(0.05, initial=initial, output=11)
    except (bs.SimulationError, bs.ParameterError):
        return
    assert len(res.t) >= 11
