"""Study keys and the route each takes into a compiled model.

A design study names its inputs by the keys a user knows:

- a parameter file's dotted key (``primary.pressure``, ``orifice.area_compressed``);
- ``eos``: the equation of state of both gases (``ideal``, ``pr``, ``span``...);
- ``rig.<argument>``: an argument of the rig function (``rig.sink_speed``, ``rig.mass``).

The keys are not mapped onto the compiled model's flat parameter names by a table.
Instead a run builds its strut and rig system exactly as a direct call would (that
is where strut.py derives the gas mass from the precharge, the floating piston's
rest position from the two pressures, the static extension from the end-stop
stiffness) and reads every parameter value and start value off the component
tree (`model_values`).  Passed through ``simulate(params=..., initial=...)`` of a
model compiled once for the same structure, they reproduce the direct call.

That holds only where a key's value ends up in parameter values and start values.
A value baked into the equations as a number (today the oil properties, written
into the oil chamber's density law) changes the structure: `route` finds out by
building the system with the key nudged and comparing the flattened equations,
so such keys are rebuilt and compiled per value, never passed and ignored.  A
value that adds or removes a component or a mode (a friction set to zero, a
pneumatic area above the hydraulic one) changes the `structure` fingerprint.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from bondsim.component import Component
from bondsim.errors import ParameterError

from .params import SCHEMA, load_parameters, load_strut
from .rigs import drop_test, dynamic_test, quasi_static_test

EOS_KEY = "eos"
RIG_PREFIX = "rig."
RIGS: dict[str, Callable[..., Any]] = {
    "drop": drop_test,
    "dynamic": dynamic_test,
    "quasi_static": quasi_static_test,
}
PARAMETER, STRUCTURAL = "parameter", "structural"


def rig_function(rig: str) -> Callable[..., Any]:
    """The rig function for ``"drop"``, ``"dynamic"`` or ``"quasi_static"`` (also ``"quasi-static"``)."""
    name = rig.replace("-", "_")
    if name not in RIGS:
        raise ParameterError(f"unknown rig {rig!r}; choose one of {', '.join(RIGS)}")
    return RIGS[name]


def check_key(key: str, rig: str) -> None:
    """Raise ParameterError unless ``key`` is a numeric parameter-file key, ``eos`` or an argument of the rig."""
    if key == EOS_KEY:
        return
    if key.startswith(RIG_PREFIX):
        argument = key[len(RIG_PREFIX) :]
        signature = inspect.signature(rig_function(rig))
        allowed = [a for a in signature.parameters if a not in ("strut", "compiler")]
        if argument not in allowed:
            raise ParameterError(f"{key}: the {rig} rig has no argument {argument!r} (it takes {', '.join(allowed)})")
        return
    if key not in SCHEMA:
        close = [k for k in SCHEMA if k.rsplit(".", 1)[-1] == key.rsplit(".", 1)[-1]]
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError(f"unknown key {key!r}: not a parameter-file key, 'eos' or 'rig.<argument>'{hint}")
    if SCHEMA[key][1] == "str":
        raise ParameterError(f"{key} is text, not a number: it cannot be varied")


@dataclass(frozen=True)
class ModelValues:
    """What a built (uncompiled) system hands to a compiled model of the same structure.

    Variables
    ---------
    parameters [-]: flat parameter name -> value (in the parameter's own unit)
    starts [-]: flat variable name -> declared start value
    structure [-]: fingerprint of the declarations (with their bounds), modes and connections
    """

    parameters: dict[str, float]
    starts: dict[str, float]
    structure: tuple


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def model_values(root: Component) -> ModelValues:
    """Parameter values, start values and the structure fingerprint of a component tree,
    named as the flattener names them (``strut.primary.p0``)."""
    parameters: dict[str, float] = {}
    starts: dict[str, float] = {}
    structure: list[tuple] = []
    stack = [root]
    while stack:
        comp = stack.pop()
        prefix = comp.path
        parameters.update({_join(prefix, n): float(p.value) for n, p in comp.parameters.items()})
        starts.update({_join(prefix, n): float(v.start) for n, v in comp.variables.items() if v.start is not None})
        structure.append(
            (
                prefix,
                type(comp).__qualname__,
                tuple((n, p.min, p.max) for n, p in comp.parameters.items()),
                tuple((n, v.min, v.max) for n, v in comp.variables.items()),
                tuple((n, m.initial) for n, m in comp.modes.items()),
                tuple(comp.ports),
                tuple(tuple(p.path for p in conn) for conn in comp.connections),
            )
        )
        stack.extend(comp.children.values())
    return ModelValues(parameters, starts, tuple(sorted(structure)))


class _Built(Exception):
    """Raised by the capturing compiler to stop a rig once its system is assembled."""

    def __init__(self, system: Component):
        super().__init__("system built")
        self.system = system


def _capture(system: Component) -> Any:
    raise _Built(system)


def build_system(strut: str, rig: str, eos: str, overrides: dict, rig_args: dict) -> Component:
    """The rig's System for these inputs, assembled by the rig function itself but not compiled."""
    component = load_strut(strut, eos=eos, overrides=overrides)
    try:
        rig_function(rig)(component, **rig_args, compiler=_capture)
    except _Built as built:
        return built.system
    raise ParameterError(f"the {rig} rig did not hand its system to the compiler hook")


def _equation_text(system: Component) -> tuple:
    """Everything of the flattened system that generated code depends on, as text."""
    from bondsim.flatten import flatten

    flat = flatten(system)
    return (
        tuple(str(e) for e in flat.equations),
        tuple(str(e) for e in flat.initial_equations),
        tuple(str(ev.indicator) for ev in flat.events),
    )


def nudged(key: str, value: float) -> float:
    """A nearby value for probing a key (relative 1e-3; absolute 1e-3 from zero; downwards at a 0..1 bound)."""
    if value == 0.0:
        return 1e-3
    if SCHEMA.get(key, ("", ""))[1] == "0..1" and value * 1.001 > 1.0:
        return value * 0.999
    return value * 1.001


def _split(inputs: dict) -> tuple[dict, dict]:
    """(parameter-file overrides, rig arguments) of a dict of study keys."""
    strut_keys = {k: v for k, v in inputs.items() if not k.startswith(RIG_PREFIX)}
    rig_args = {k[len(RIG_PREFIX) :]: v for k, v in inputs.items() if k.startswith(RIG_PREFIX)}
    return strut_keys, rig_args


@lru_cache(maxsize=32)
def _reference_text(strut: str, rig: str, eos: str, base: tuple) -> tuple:
    return _equation_text(build_system(strut, rig, eos, *_split(dict(base))))


@lru_cache(maxsize=256)
def _route_cached(strut: str, rig: str, eos: str, key: str, base: tuple) -> str:
    strut_keys, rig_args = _split(dict(base))
    reference = _reference_text(strut, rig, eos, base)
    if key.startswith(RIG_PREFIX):
        argument = key[len(RIG_PREFIX) :]
        value = rig_args.get(argument, inspect.signature(rig_function(rig)).parameters[argument].default)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            return STRUCTURAL  # a table, a dict or an expression: rebuild for each value
        rig_args = {**rig_args, argument: nudged(key, float(value))}
    else:
        value = strut_keys[key] if key in strut_keys else _file_value(strut, key)
        strut_keys = {**strut_keys, key: nudged(key, float(value))}
    probe = _equation_text(build_system(strut, rig, eos, strut_keys, rig_args))
    return PARAMETER if probe == reference else STRUCTURAL


def _file_value(strut: str, key: str) -> float:
    node: Any = load_parameters(strut)
    for part in key.split("."):
        node = node[part]
    return float(node)


def route(strut: str, rig: str, eos: str, key: str, base: dict | None = None) -> str:
    """``"parameter"`` if a change of ``key`` reaches the compiled model as parameter and start
    values only, ``"structural"`` if it changes the equations (then each value is compiled).

    ``base``: the other inputs of the study (strut keys and ``rig.*`` keys) at which to probe.
    Probing builds and flattens the system twice (about a second); results are cached.
    """
    check_key(key, rig)
    if key == EOS_KEY:
        return STRUCTURAL
    return _route_cached(str(strut), rig.replace("-", "_"), str(eos), key, tuple(sorted((base or {}).items())))
