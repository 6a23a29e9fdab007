"""Every library component's docstring documents exactly what it declares.

The docstring format (BRIEF / docs/custom-component.md): sections ``Parameters``,
``States``, ``Variables``, ``Modes`` (``name [unit]: text``) and ``Ports``
(``name (Domain): text``), each title underlined with dashes.  For each component
class of the modules in MODULES (instantiated with its default arguments, and with
the extra configurations in CONFIGURATIONS that declare optional parts):

* every declared parameter, variable (ports' variables aside), mode and port is
  documented, with the unit it is declared in (same dimension and scale) or its domain;
* nothing is documented that no configuration declares;
* a variable under States appears differentiated in the component's equations, one
  under Variables does not.
"""

from __future__ import annotations

import importlib
import inspect
import re

import pytest
from bondsim.components.hydraulic import MeteringPin
from bondsim.components.media import HydraulicOil

import bondsim as bs
from bondsim import Component, der, units

#: The library modules whose components are checked (add yours here).
MODULES = [
    "bondsim.components.interfaces",
    "bondsim.components.mechanical",
    "bondsim.components.friction",
    "bondsim.components.sources",
    "bondsim.components.thermal",
    "bondsim.components.hydraulic",
]

#: Constructor arguments besides the defaults that declare a component's optional parts.
CONFIGURATIONS = {
    "KarnoppFriction": [dict(free_range=(0.0, 0.1))],
    "Force": [dict(F=100.0 * bs.t)],
    "Position": [dict(s=0.01 * bs.t)],
    "Velocity": [dict(v=0.01, s_ref=0.01 * bs.t)],
    "OilChamber": [dict(area=1e-3), dict(area=1e-3, state="pressure")],
    "Orifice": [dict(pin=MeteringPin.linear(1e-4, 1e-5, 0.4), oil=HydraulicOil(), recoil_area=1e-5)],
}

SECTIONS = ("Parameters", "States", "Variables", "Modes", "Ports")
_ENTRY = re.compile(r"^(?P<name>\w+) (?:\[(?P<unit>[^\]]*)\]|\((?P<domain>\w+)\)): \S")


def components():
    found = []
    for module_name in MODULES:
        module = importlib.import_module(module_name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, Component) and cls.__module__ == module_name:
                found.append(cls)
    return found


def parse_docstring(cls) -> dict[str, dict[str, str]]:
    """Section title → {entry name: unit or domain} of a component's docstring."""
    lines = inspect.cleandoc(cls.__doc__ or "").splitlines()
    sections: dict[str, dict[str, str]] = {}
    current = None
    for i, line in enumerate(lines):
        underline = lines[i + 1] if i + 1 < len(lines) else ""
        if line in SECTIONS and underline.strip() and set(underline.strip()) == {"-"}:
            assert line not in sections, f"{cls.__name__}: section {line} twice"
            current = sections[line] = {}
            continue
        if current is None or not line.strip() or set(line.strip()) == {"-"} or line.startswith(" "):
            continue  # prose before the sections, the underline, a continuation line
        match = _ENTRY.match(line)
        assert match, f"{cls.__name__}: {line!r} is not 'name [unit]: text' or 'name (Domain): text'"
        assert match["name"] not in current, f"{cls.__name__}: {match['name']} documented twice"
        current[match["name"]] = match["unit"] if match["unit"] is not None else match["domain"]
    return sections


def declared(comp: Component) -> dict[str, dict[str, str]]:
    """What a component instance declares, by docstring section."""
    differentiated = set()
    for eq in comp.equations():
        expr = eq.lhs - eq.rhs if hasattr(eq, "lhs") else eq
        differentiated |= {d.args[0] for d in expr.atoms(der)}
    own = {n: v for n, v in comp.variables.items() if "." not in n}  # ports' variables are the ports'
    out = {
        "Parameters": {n: p.unit for n, p in comp.parameters.items()},
        "States": {n: v.unit for n, v in own.items() if v.symbol in differentiated},
        "Variables": {n: v.unit for n, v in own.items() if v.symbol not in differentiated},
        "Modes": {n: "1" for n in comp.modes},
        "Ports": {n: p.domain.name for n, p in comp.ports.items()},
    }
    return {k: v for k, v in out.items() if v}


def same_unit(a: str, b: str) -> bool:
    ua, ub = units.parse(a), units.parse(b)
    return ua.dimension == ub.dimension and ua.scale == ub.scale


@pytest.mark.parametrize("cls", components(), ids=lambda c: c.__name__)
def test_docstring_matches_declarations(cls):
    documented = parse_docstring(cls)
    seen: dict[str, set[str]] = {s: set() for s in SECTIONS}
    for kwargs in [{}, *CONFIGURATIONS.get(cls.__name__, [])]:
        for section, entries in declared(cls("c", **kwargs)).items():
            for name, unit in entries.items():
                doc = documented.get(section, {})
                assert name in doc, f"{cls.__name__}({kwargs}): {name} is not documented under {section}"
                if section == "Ports":
                    assert doc[name].lower() == unit, f"{cls.__name__}.{name}: domain {doc[name]} vs {unit}"
                else:
                    assert same_unit(doc[name], unit), f"{cls.__name__}.{name}: documented [{doc[name]}], is [{unit}]"
                seen[section].add(name)
    for section, doc in documented.items():
        extra = set(doc) - seen[section]
        assert not extra, f"{cls.__name__}: documents {sorted(extra)} under {section}, which no configuration declares"


def test_every_module_has_components():
    names = {cls.__module__ for cls in components()}
    assert names == set(MODULES)


def test_parser_rejects_an_undocumented_declaration():
    """The check can fail: a component that declares more than its docstring says."""

    class Leaky(Component):
        """A thing.

        Parameters
        ----------
        a [m]: documented
        """

        def __init__(self, name):
            super().__init__(name)
            self.parameter("a", 1.0, "m")
            self.parameter("b", 1.0, "m")

    assert "b" not in parse_docstring(Leaky).get("Parameters", {})
    assert "b" in declared(Leaky("x"))["Parameters"]
    assert not same_unit("mm", "m") and same_unit("N*s/m", "N·s/m")
