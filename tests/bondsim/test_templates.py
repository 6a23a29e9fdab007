"""Equation templates in the flattener: a class that declares ``template_equations`` has
its equations built once and renamed per instance.  Checked against each instance's own
equations renamed by xreplace, including a class that declares it wrongly (caught on the
second instance) and a subclass (which does not inherit the declaration)."""

from __future__ import annotations

import sympy
from bondsim.components import Fixed, Mass, Spring

import bondsim as bs
from bondsim import Component, Equation, Translational
from bondsim.component import as_equation
from bondsim.flatten import flatten


def _own_equations_renamed(flat) -> dict[str, list[str]]:
    """Every component's own equations in flat symbols (xreplace), by origin, as srepr."""
    out: dict[str, list[str]] = {}
    for path, comp in flat.components.items():
        if not path:
            continue
        mapping = {info.symbol: flat.variables[f"{path}.{name}"].symbol for name, info in comp.variables.items()}
        mapping |= {info.symbol: flat.parameters[f"{path}.{name}"].symbol for name, info in comp.parameters.items()}
        out[path] = [
            sympy.srepr(side.xreplace(mapping))
            for eq in map(as_equation, comp.equations())
            for side in (eq.lhs, eq.rhs)
        ]
    return out


def _flat_by_origin(flat) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for eq in flat.equations:
        if eq.origin != "connection":
            out.setdefault(eq.origin, []).extend([sympy.srepr(eq.lhs), sympy.srepr(eq.rhs)])
    return out


def _chain(system: bs.System, elements: list[Component]) -> bs.System:
    prev = system.add(Fixed("ground", s0=0.25)).flange
    for k, element in enumerate(elements):
        system.add(element)
        mass = system.add(Mass(f"m{k}", m=1.0 + k, g=9.81 * (k % 2)))
        system.connect(prev, element.flange_a)
        system.connect(element.flange_b, mass.flange)
        prev = mass.flange
    return system


def test_templated_chain_has_each_components_own_equations():
    assert Spring.__dict__["template_equations"] and Mass.__dict__["template_equations"]
    flat = flatten(_chain(bs.System("chain"), [Spring(f"k{k}", k=10.0 * (k + 1), s_rel0=0.1 * k) for k in range(5)]))
    assert _flat_by_origin(flat) == _own_equations_renamed(flat)


class _Preloaded(Component):
    """Spring whose preload force is baked in as a number: declares template equations wrongly.

    Parameters
    ----------
    k [N/m]: stiffness

    Variables
    ---------
    f [N]: force on flange_b

    Ports
    -----
    flange_a (Translational): flange a
    flange_b (Translational): flange b
    """

    template_equations = True  # (wrong: the equations hold the constructor's preload)

    def __init__(self, name: str, k: float, preload: float):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "stiffness")
        self.preload = preload
        self.f = self.variable("f", "N", "force on flange_b")
        self.flange_a = self.port("flange_a", Translational)
        self.flange_b = self.port("flange_b", Translational)

    def equations(self) -> list:
        stretch = self.flange_b.s - self.flange_a.s
        return [
            Equation(self.f, self.k * stretch + self.preload, "preloaded spring"),
            Equation(self.flange_b.f, self.f, "force on flange b"),
            Equation(self.flange_a.f, -self.f, "force on flange a"),
        ]


def test_wrongly_declared_template_is_caught_on_the_second_instance():
    elements = [_Preloaded(f"p{k}", k=100.0, preload=5.0 * (k + 1)) for k in range(3)]
    flat = flatten(_chain(bs.System("preloaded"), elements))
    assert _flat_by_origin(flat) == _own_equations_renamed(flat)
    preloads = [eq.rhs for eq in flat.equations if eq.label == "preloaded spring"]
    assert [sorted(float(a) for a in r.args if a.is_Number) for r in preloads] == [[5.0], [10.0], [15.0]]


class _ScaledMass(Mass):
    """Mass whose inertia is scaled by a constructor number (a subclass: no template declared).

    Parameters
    ----------
    m [kg]: mass (> 0)
    g [m/s^2]: gravitational acceleration, acting along −s

    States
    ------
    s [m]: position
    v [m/s]: velocity

    Ports
    -----
    flange (Translational): the body itself
    """

    def __init__(self, name: str, scale: float):
        super().__init__(name)
        self.scale = scale

    def equations(self) -> list:
        eqs = super().equations()
        eqs[-1] = Equation(self.scale * eqs[-1].lhs, self.scale * eqs[-1].rhs, "scaled Newton")
        return eqs


def test_subclass_does_not_inherit_the_template():
    """Instances 1 and 2 agree (a check on the second instance would pass); the third differs."""
    system = bs.System("scaled")
    ground = system.add(Fixed("ground"))
    previous = ground.flange
    for k, scale in enumerate((2.0, 2.0, 3.0)):
        spring, mass = system.add(Spring(f"k{k}", k=1e3)), system.add(_ScaledMass(f"m{k}", scale))
        system.connect(previous, spring.flange_a)
        system.connect(spring.flange_b, mass.flange)
        previous = mass.flange
    flat = flatten(system)
    assert _flat_by_origin(flat) == _own_equations_renamed(flat)
    newton = [eq for eq in flat.equations if eq.label == "scaled Newton"]
    assert [float(eq.lhs.args[0]) for eq in newton] == [2.0, 2.0, 3.0]
