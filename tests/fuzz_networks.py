"""Random networks of library components from every domain, for fuzzing.

``random_case(rng)`` draws a System (mechanical, gas, oil, orifice, thermal, sources, friction
and stop components, ports joined at random within each domain), the options of one simulation
(solver, parameter overrides, initial values — some of them invalid on purpose) and returns a
:class:`Case`. ``run(case)`` compiles and simulates it and classifies the outcome:

* ``"ok"`` — a result whose every series is finite;
* ``"typed"`` — a :class:`bondsim.BondsimError` (the input or the model was bad, and said so);
* ``"nan"`` — a result holding NaN or Inf (a defect: never silent);
* ``"untyped"`` — any other exception (a defect).

Used by tests/bondsim/test_fuzz.py (``BONDSIM_FUZZ_EXAMPLES`` examples, default 60) and by
benchmarks/fuzz.py (10,000 examples, outcome counts).
"""

from __future__ import annotations

import random
import traceback
from dataclasses import dataclass, field

import numpy as np
import sympy
from bondsim.components import (
    Damper,
    EndStop,
    Fixed,
    FixedTemperature,
    Force,
    GasChamber,
    HeatCapacitor,
    HeatTransfer,
    KarnoppFriction,
    Mass,
    OilChamber,
    Orifice,
    PolytropicGasChamber,
    Position,
    RigidLink,
    Spring,
)

import bondsim as bs

SOLVERS = ("auto", "cvode", "ida", "scipy-radau", "scipy-bdf", "scipy-lsoda")
BAD_VALUES = (float("nan"), float("inf"), -1.0, 0.0, "abc", None)


def _scale(rng: random.Random, nominal: float) -> float:
    return nominal * 10 ** rng.uniform(-0.5, 0.5)


def _mechanical(rng: random.Random, name: str):
    kind = rng.choice(("mass", "spring", "damper", "fixed", "force", "position", "link", "stop", "friction"))
    makers = {
        "mass": lambda: Mass(name, m=_scale(rng, 1.0), g=rng.choice((0.0, 9.81)), s_start=rng.uniform(-0.01, 0.01)),
        "spring": lambda: Spring(name, k=_scale(rng, 1e3)),
        "damper": lambda: Damper(name, d=_scale(rng, 10.0)),
        "fixed": lambda: Fixed(name, s0=rng.uniform(-0.01, 0.01)),
        "force": lambda: Force(name, F=rng.uniform(-10, 10)),
        "position": lambda: Position(name, s=0.01 * sympy.sin(rng.uniform(1, 10) * bs.t)),
        "link": lambda: RigidLink(name, length=rng.uniform(0, 0.1)),
        "stop": lambda: EndStop(name, x_min=-0.01, x_max=rng.uniform(-0.02, 0.02), Kb=_scale(rng, 1e5), Db=10.0),
        "friction": lambda: KarnoppFriction(name, F_S=_scale(rng, 5.0), F_C=_scale(rng, 3.0), F_V=rng.uniform(0, 1)),
    }
    return makers[kind]()


def _fluid(rng: random.Random, name: str):
    kind = rng.choice(("oil", "orifice", "gas", "polytropic"))
    area = rng.choice((None, _scale(rng, 1e-3)))
    makers = {
        "oil": lambda: OilChamber(name, V0=_scale(rng, 1e-3), area=area, p_start=_scale(rng, 1e6)),
        "orifice": lambda: Orifice(name, Cd=rng.uniform(0.5, 1.0)),
        "gas": lambda: GasChamber(
            name,
            eos=rng.choice(("ideal", "vdw", "rks", "pr")),
            V0=_scale(rng, 1e-3),
            p0=_scale(rng, 1e6),
            area=area,
            liquid=rng.random() < 0.3,
        ),
        "polytropic": lambda: PolytropicGasChamber(
            name, V0=_scale(rng, 1e-3), p0=_scale(rng, 1e6), area=_scale(rng, 1e-3)
        ),
    }
    return makers[kind]()


def _thermal(rng: random.Random, name: str):
    kind = rng.choice(("wall", "transfer", "capacitor"))
    makers = {
        "wall": lambda: FixedTemperature(name, T=_scale(rng, 300.0)),
        "transfer": lambda: HeatTransfer(name, G=_scale(rng, 10.0)),
        "capacitor": lambda: HeatCapacitor(name, C=_scale(rng, 1e3), T_start=_scale(rng, 300.0)),
    }
    return makers[kind]()


@dataclass
class Case:
    """One fuzz example: the system (or the error its construction raised) and the run options."""

    system: bs.System | None
    options: dict = field(default_factory=dict)
    build_error: BaseException | None = None
    description: list[str] = field(default_factory=list)


def _components(rng: random.Random, system: bs.System, case: Case) -> None:
    for k in range(rng.randint(1, 7)):
        family = rng.choices((_mechanical, _fluid, _thermal), weights=(5, 3, 2))[0]
        component = family(rng, f"c{k}")
        system.add(component)
        case.description.append(type(component).__name__)


def _connect(rng: random.Random, system: bs.System) -> None:
    by_domain: dict = {}
    for child in system.children.values():
        for port in child.ports.values():
            by_domain.setdefault(port.domain, []).append(port)
    for ports in by_domain.values():
        nodes: dict[int, list] = {}
        for port in ports:
            node = rng.randint(-1, 3)  # -1: left unconnected
            if node >= 0:
                nodes.setdefault(node, []).append(port)
        for members in nodes.values():
            if len(members) >= 2:
                system.connect(*members)


def _options(rng: random.Random) -> dict:
    options: dict = {"solver": rng.choice(SOLVERS), "output": 11, "max_num_steps": 20000}
    if rng.random() < 0.1:
        options["rtol"] = rng.choice((-1e-6, 0.0, 1e-4))
    return options


def _tree(rng: random.Random, system: bs.System, case: Case) -> None:
    """A physically plausible network: a mechanical tree on the ground with a mass at every new
    node, chambers whose walls ride on it, orifices between chambers, heat paths to walls."""
    ground = system.add(Fixed("ground")).flange
    nodes = [ground]
    two_ports = ("spring", "damper", "stop", "friction", "link")
    for k in range(rng.randint(1, 4)):
        element = _two_port(rng, rng.choice(two_ports), f"e{k}")
        mass = system.add(
            Mass(f"m{k}", m=_scale(rng, 1.0), g=rng.choice((0.0, 9.81)), s_start=rng.uniform(-1e-3, 1e-3))
        )
        system.add(element)
        system.connect(rng.choice(nodes), element.flange_a)
        system.connect(element.flange_b, mass.flange)
        nodes.append(mass.flange)
        case.description += [type(element).__name__, "Mass"]
    if rng.random() < 0.4:
        system.connect(rng.choice(nodes[1:]), system.add(Force("push", F=rng.uniform(-50, 50))).flange)
    _chambers(rng, system, case, nodes)


def _two_port(rng: random.Random, kind: str, name: str):
    return {
        "spring": lambda: Spring(name, k=_scale(rng, 1e3)),
        "damper": lambda: Damper(name, d=_scale(rng, 10.0)),
        "stop": lambda: EndStop(name, x_min=-0.01, x_max=0.01, Kb=_scale(rng, 1e5), Db=10.0),
        "friction": lambda: KarnoppFriction(name, F_S=_scale(rng, 5.0), F_C=_scale(rng, 2.0), F_V=rng.uniform(0, 1)),
        "link": lambda: RigidLink(name, length=rng.uniform(0, 0.1)),
    }[kind]()


def _chambers(rng: random.Random, system: bs.System, case: Case, nodes: list) -> None:
    fluid = []
    for k in range(rng.randint(0, 2)):
        if rng.random() < 0.5:
            chamber = OilChamber(f"oil{k}", V0=_scale(rng, 1e-3), area=_scale(rng, 1e-4), p_start=_scale(rng, 1e6))
        else:
            eos = rng.choice(("ideal", "vdw", "rks", "pr"))
            chamber = GasChamber(
                f"gas{k}",
                eos=eos,
                V0=_scale(rng, 1e-3),
                p0=_scale(rng, 1e6),
                area=_scale(rng, 1e-4),
                liquid=rng.random() < 0.5,
            )
        system.add(chamber)
        system.connect(rng.choice(nodes[1:]), chamber.wall)
        system.connect(nodes[0], chamber.housing)
        fluid.append(chamber)
        case.description.append(type(chamber).__name__)
        if rng.random() < 0.5:
            wall, link = system.add(FixedTemperature(f"wall{k}", T=_scale(rng, 300))), system.add(HeatTransfer(f"h{k}"))
            system.connect(chamber.heat, link.port_a)
            system.connect(link.port_b, wall.port)
    liquid = [c for c in fluid if "liquid" in c.ports or "port_a" in c.ports]
    if len(liquid) == 2:
        orifice = system.add(Orifice("orifice", Cd=rng.uniform(0.5, 0.9)))
        ends = [c.ports.get("port_a") or c.ports["liquid"] for c in liquid]
        system.connect(ends[0], orifice.port_a)
        system.connect(orifice.port_b, ends[1])
        case.description.append("Orifice")


def random_case(rng: random.Random) -> Case:
    """Draw one network — a plausible tree (60 %) or random wiring (40 %) — and its options."""
    case = Case(None, _options(rng))
    try:
        system = bs.System("fuzz")
        if rng.random() < 0.6:
            _tree(rng, system, case)
        else:
            _components(rng, system, case)
            _connect(rng, system)
        case.system = system
    except bs.BondsimError as exc:  # a component refused its (random) arguments
        case.build_error = exc
    return case


def _perturb(rng: random.Random, model, options: dict) -> dict:
    """Random parameter overrides and initial values, some invalid."""
    options = dict(options)
    names = list(model.parameters)
    if names and rng.random() < 0.5:
        name = rng.choice(names)
        value = model.parameters[name]
        options["params"] = {name: rng.choice(BAD_VALUES) if rng.random() < 0.2 else value * rng.uniform(0.5, 2.0)}
    if model.states and rng.random() < 0.5:
        name = rng.choice(model.states)
        options["initial"] = {name: rng.choice(BAD_VALUES) if rng.random() < 0.2 else rng.uniform(-0.01, 0.01)}
    return options


def _finite(res) -> bool:
    return all(np.all(np.isfinite(np.asarray(res[name], dtype=float))) for name in res.names)


def _first_line(exc: BaseException, limit: int = 300) -> str:
    line = str(exc).partition("\n")[0]
    return line if len(line) <= limit else line[: limit - 3] + "..."


def classify(case: Case, rng: random.Random, t_end: float = 0.01, equilibrium: bool = False) -> dict:
    """Compile and simulate one case (with ``equilibrium``: starting from static equilibrium): its
    record — ``outcome``, ``error`` (the exception's type name), ``message`` (the first line of its
    message) and ``detail`` (what a defect report needs)."""
    if case.build_error is not None:
        exc = case.build_error
        return {"outcome": "typed", "error": type(exc).__name__, "message": _first_line(exc), "detail": ""}
    try:
        model = case.system.compile()
        options = _perturb(rng, model, case.options)
        res = model.simulate(t_end, **options, **({"equilibrium": True} if equilibrium else {}))
    except bs.BondsimError as exc:
        return {"outcome": "typed", "error": type(exc).__name__, "message": _first_line(exc), "detail": ""}
    except Exception as exc:  # noqa: BLE001 - the point of fuzzing: anything else is a defect
        detail = f"{type(exc).__name__}: {exc} | {case.description}\n{traceback.format_exc(limit=3)}"
        return {"outcome": "untyped", "error": type(exc).__name__, "message": _first_line(exc), "detail": detail}
    if not _finite(res):
        bad = [name for name in res.names if not np.all(np.isfinite(np.asarray(res[name], dtype=float)))]
        message = f"non-finite {', '.join(bad[:5])}"
        return {"outcome": "nan", "error": "", "message": message, "detail": f"{case.description} {case.options}"}
    return {"outcome": "ok", "error": "", "message": "", "detail": ""}


def run(case: Case, rng: random.Random, t_end: float = 0.01, equilibrium: bool = False) -> tuple[str, str]:
    """Compile and simulate one case: (outcome, detail), the error's type name as the detail of a
    typed outcome."""
    record = classify(case, rng, t_end, equilibrium)
    return record["outcome"], record["error"] if record["outcome"] == "typed" else record["detail"]


def outcome(seed: int, equilibrium: bool = False) -> dict:
    """The record (see :func:`classify`) of the fuzz example with this seed (reproducible)."""
    rng = random.Random(seed)
    return classify(random_case(rng), rng, equilibrium=equilibrium)


def example(seed: int) -> tuple[str, str]:
    """Outcome of the fuzz example with this seed (reproducible): (outcome, detail)."""
    rng = random.Random(seed)
    return run(random_case(rng), rng)


if __name__ == "__main__":
    import sys

    print(outcome(int(sys.argv[1])))
