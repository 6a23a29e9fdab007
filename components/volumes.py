"""Moving-wall volumes: the one law V = V0 − Σ direction·area·(wall.s − housing.s) that every
chamber (oil, gas, polytropic gas) uses, with its rate and its wall forces.

A wall moving in +s by ds with ``direction`` +1 compresses the chamber by area·ds; the fluid
at pressure p pushes that wall with direction·p·area (force on the wall, positive in +s
through the port convention: flange.f is the force on the component, so the wall port
carries +direction·p·area) and the housing back with the opposite force.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import sympy

from bondsim import Component, ParameterError, Translational, der
from bondsim.component import Port


@dataclass(frozen=True)
class WallSpec:
    """Declaration of one moving wall: area [m²], direction (+1: motion in +s compresses),
    s0 [m]: its initial position relative to the housing."""

    area: float
    direction: int = 1
    s0: float = 0.0

    @classmethod
    def of(cls, spec: WallSpec | tuple) -> WallSpec:
        """A WallSpec, or one from an ``(area, direction, s0)`` tuple."""
        return spec if isinstance(spec, WallSpec) else cls(*spec)


@dataclass(frozen=True)
class Wall:
    """One declared moving wall: its area parameter symbol, direction (±1), port and spec."""

    name: str
    area: sympy.Symbol
    direction: int
    port: Port
    spec: WallSpec


class MovingWalls:
    """The walls of one chamber and the housing they move relative to.

    ``walls`` maps a wall name to a WallSpec (or an ``(area, direction, s0)`` tuple); the wall
    named ``"wall"`` gets the parameter ``area``, others ``area_<name>``; each wall is a
    translational port of ``owner`` named like the wall.  With ``housing=False`` the walls
    move relative to s = 0 (no housing port).
    """

    def __init__(self, owner: Component, walls: Mapping[str, WallSpec | tuple], housing: bool = True):
        self.owner = owner
        self.walls: dict[str, Wall] = {}
        for name, raw in walls.items():
            spec = WallSpec.of(raw)
            pname = "area" if name == "wall" else f"area_{name}"
            symbol = owner.parameter(pname, spec.area, "m^2", f"area of the moving wall {name}", positive=True)
            direction = 1 if spec.direction >= 0 else -1
            port = owner.port(name, Translational, f"moving wall {name}")
            self.walls[name] = Wall(name, symbol, direction, port, spec)
        self.housing: Port | None = None
        if self.walls and housing:
            self.housing = owner.port("housing", Translational, "chamber body (walls move relative to it)")

    def __bool__(self) -> bool:
        return bool(self.walls)

    def __getitem__(self, name: str) -> Wall:
        return self.walls[name]

    def __contains__(self, name: str) -> bool:
        return name in self.walls

    def _relative(self, wall: Wall, of=lambda s: s) -> sympy.Expr:
        base = of(self.housing.s) if self.housing is not None else 0
        return of(wall.port.s) - base

    def volume(self, V0: sympy.Expr) -> sympy.Expr:
        """V0 − Σ direction·area·(wall.s − housing.s) [m³]."""
        return V0 - sum((w.direction * w.area * self._relative(w) for w in self.walls.values()), sympy.Integer(0))

    def rate(self) -> sympy.Expr:
        """dV/dt [m³/s] from the wall velocities."""
        return -sum((w.direction * w.area * self._relative(w, der) for w in self.walls.values()), sympy.Integer(0))

    def force_equations(self, p: sympy.Expr) -> list:
        """The fluid at pressure ``p`` [Pa] pushes each wall (and the housing back)."""
        eqs = [sympy.Eq(w.port.f, w.direction * p * w.area) for w in self.walls.values()]
        if self.housing is not None:
            total = sum((w.direction * p * w.area for w in self.walls.values()), sympy.Integer(0))
            eqs.append(sympy.Eq(self.housing.f, -total))
        return eqs

    def initial_volume(self, V0: float) -> float:
        """The volume [m³] at the walls' declared initial positions (refused unless > 0)."""
        value = float(V0) - sum(w.direction * float(w.spec.area) * float(w.spec.s0) for w in self.walls.values())
        if not value > 0:
            raise ParameterError(f"{self.owner.name}: initial volume {value} m^3 must be positive")
        return value
