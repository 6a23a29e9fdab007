"""The options of ``simulate()``, validated into one record (bad values are ParameterErrors)."""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import ParameterError, did_you_mean
from . import native_cvode
from .segment import SolverOptions

SOLVERS = ("auto", "cvode", "ida", "scipy-radau", "scipy-bdf", "scipy-lsoda")
LINEAR_SOLVERS = ("auto", "dense", "sparse")
#: From this many solver unknowns on, CVODE (in C) factors the Jacobian as a sparse matrix
#: (benchmarks/sparse_chain.py: SuperLU_MT, one thread, against the dense LU).
SPARSE_STATES = 60
DEFAULT_POINTS = 501


@dataclass(frozen=True)
class RunOptions:
    """solver: one of SOLVERS (resolved: never "auto"); t_start, t_end [s]; times: the
    output times [s] (> t_start, increasing; t_end is added; read-only); max_events;
    equilibrium: False, True or a list of state names; solver: the backend options;
    fallback: the backend a segment is run again with where ``solver`` fails on it ("ida" where
    "auto" chose CVODE for a torn DAE, else None).
    (Frozen: the runs of one model with the same options share one record.)"""

    solver: str
    t_start: float
    t_end: float
    times: np.ndarray
    max_events: int
    equilibrium: Any
    solver_options: SolverOptions
    fallback: str | None = None


def _flag(kwargs: dict, name: str) -> bool:
    value = kwargs.get(name, False)
    if not isinstance(value, bool):
        raise ParameterError(f"{name}= must be True or False, got {value!r}")
    return value


def quadrature_positions(model: Any) -> tuple[int, ...]:
    """Positions in y of the energy audit's states (bondsim.energy): integrals of the model's
    powers that feed nothing back, so by default (as SUNDIALS' quadratures) the solver's error
    control leaves them out and the trajectory is the one without the audit;
    ``quadrature_error_control=True`` puts them in (CVodeSetQuadErrCon), for a tighter balance."""
    audit = getattr(model, "energy_audit", None)
    if audit is None:
        return ()
    found = _quadratures.get(model)
    if found is None or found[0] is not audit:  # (looked up once per model and audit)
        names = {name for c in audit.components for name in (c.work, c.dissipated) if name is not None}
        found = (audit, tuple(k for k, symbol in enumerate(model.layout.y) if symbol.name in names))
        _quadratures[model] = found
    return found[1]


def nominal_positions(model: Any) -> tuple[tuple[int, float], ...]:
    """(position in y, nominal) of the model's states and unknowns whose variables declare a
    nominal magnitude (SolverOptions.nominals: their absolute tolerance is rtol·nominal)."""
    found = _nominals.get(model)
    if found is None:
        variables = model.flat.variables
        found = tuple(
            (k, float(info.nominal))
            for k, symbol in enumerate(model.layout.y)
            if (info := variables.get(symbol.name)) is not None and info.nominal is not None
        )
        _nominals[model] = found
    return found


#: model -> the nominals of its y (nominal_positions)
_nominals: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


#: model -> (its energy audit, the positions of the audit's states in the model's y)
_quadratures: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def mapping(value: Any, what: str) -> dict:
    """A dict from ``initial=``, ``params=`` or ``inputs=`` (None: empty)."""
    if value is None:
        return {}
    if type(value) is not dict and not isinstance(value, Mapping):
        raise ParameterError(f"{what}= must be a mapping {{name: value}}, got {type(value).__name__}")
    return dict(value)


def _number(value: Any, what: str, low: float | None = None, strict: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(x) or (low is not None and (x <= low if strict else x < low)):
        bound = f" {'>' if strict else '>='} {low}" if low is not None else ""
        raise ParameterError(f"{what} must be a finite number{bound}, got {value!r}")
    return x


@lru_cache(maxsize=256)
def _grid(t_start: float, t_end: float, points: int) -> np.ndarray:
    """Evenly spaced output times (read-only: shared by the runs that ask for the same grid)."""
    grid = np.linspace(t_start, t_end, points)
    grid.flags.writeable = False
    return grid


def _times(output: Any, t_start: float, t_end: float) -> np.ndarray:
    if output is None or np.isscalar(output):
        points = DEFAULT_POINTS if output is None else _number(output, "output (number of points)", 2)
        if points != int(points):
            raise ParameterError(f"output = {output!r}: give a whole number of points or an array of times")
        return _grid(t_start, t_end, int(points))
    try:
        times = np.array(output, dtype=float)  # (a copy: the caller may change its array later)
    except (TypeError, ValueError):
        raise ParameterError("output times must be numbers [s]") from None
    if times.ndim != 1 or not np.all(np.isfinite(times)):
        raise ParameterError("output times must be a 1-D array of finite times [s]")
    if np.any(np.diff(times) <= 0):
        k = int(np.argmax(np.diff(times) <= 0))
        raise ParameterError(f"output times must increase strictly: {times[k]} is followed by {times[k + 1]}")
    if len(times) and (times[0] < t_start or times[-1] > t_end):
        raise ParameterError(f"output times must lie in [t_start, t_end] = [{t_start}, {t_end}] s")
    times.flags.writeable = False
    return times


#: every option CompiledModel.simulate takes: any other keyword is refused, never ignored
OPTIONS = (
    "initial",
    "start",
    "params",
    "inputs",
    "rtol",
    "atol",
    "solver",
    "output",
    "t_start",
    "max_events",
    "max_step",
    "max_num_steps",
    "max_order",
    "equilibrium",
    "linear_solver",
    "quadrature_error_control",
)


#: the per-run values of simulate(), not part of RunOptions (validated by the Run)
PER_RUN = frozenset({"initial", "start", "params", "inputs"})
#: model -> {options key: (the model's energy audit, RunOptions)}: a sweep or a fit simulates one
#: model many times with the same options (forgotten with the model)
_parsed: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
MAX_PARSED = 64  # distinct option sets remembered per model


def options_key(t_end: Any, kwargs: dict) -> tuple | None:
    """A hashable key of the options that RunOptions depends on, with each value's type (True
    and 1 are different options); None where a value other than an output array is unhashable."""
    items: list[tuple] = [("t_end", type(t_end), t_end)]
    for name, value in kwargs.items():
        if name in PER_RUN:
            continue
        if type(value) is np.ndarray:  # output times: by content (the caller may reuse its array)
            value = (value.dtype.str, value.shape, value.tobytes())
        items.append((name, type(value), value))
    key = tuple(sorted(items, key=lambda item: item[0]))
    try:
        hash(key)
    except TypeError:
        return None
    return key


def parse(model: Any, t_end: Any, kwargs: dict) -> RunOptions:
    """Validate the options of one simulation of ``model``: once per distinct set of options and
    energy audit of the model (the record is frozen, its output times read-only)."""
    key = options_key(t_end, kwargs)
    audit = getattr(model, "energy_audit", None)
    known = _parsed.get(model)
    found = None if key is None or known is None else known.get(key)
    if found is not None and found[0] is audit:
        return found[1]
    options = validate(model, t_end, kwargs)
    if key is not None:
        known = _parsed.setdefault(model, {})
        if len(known) >= MAX_PARSED:
            known.clear()
        known[key] = (audit, options)
    return options


def validate(model: Any, t_end: Any, kwargs: dict) -> RunOptions:
    """The options of one simulation of ``model``, validated (ParameterError naming a bad one)."""
    for name in kwargs:
        if name not in OPTIONS:
            raise ParameterError(f"simulate() has no option {name!r}" + did_you_mean(name, OPTIONS))
    solver, linear = kwargs.get("solver", "auto"), kwargs.get("linear_solver", "auto")
    if solver not in SOLVERS:
        raise ParameterError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if linear not in LINEAR_SOLVERS:
        raise ParameterError(f"unknown linear_solver {linear!r}; choose 'auto', 'dense' or 'sparse'")
    t_start = _number(kwargs.get("t_start", 0.0), "t_start [s]")
    t_end = _number(t_end, "t_end [s]")
    if not t_end > t_start:
        raise ParameterError(f"t_end = {t_end} must be finite and greater than t_start = {t_start}")
    order = kwargs.get("max_order")
    options = SolverOptions(
        rtol=_number(kwargs.get("rtol", 1e-6), "rtol", 0.0, strict=True),
        atol=_number(kwargs.get("atol", 1e-9), "atol", 0.0, strict=True),
        max_step=_number(kwargs.get("max_step", 0.0), "max_step [s]", 0.0),
        max_num_steps=int(_number(kwargs.get("max_num_steps", 100000), "max_num_steps", 1)),
        max_order=None if not order else int(_number(order, "max_order", 1)),
        sparse=linear == "sparse" or (linear == "auto" and len(model.layout.y) >= SPARSE_STATES),
        quadratures=() if _flag(kwargs, "quadrature_error_control") else quadrature_positions(model),
        nominals=nominal_positions(model),
    )
    fallback = None
    if solver == "auto":  # (a torn DAE runs in C CVODE where it can: 1.2-5x faster than IDA, which calls Python)
        solver = "cvode" if not model.layout.tears or native_cvode.runs_in_c(model) else "ida"
        # the state-space form's inner Newton can fail where the DAE itself is well posed (stiff oil with
        # air: CVODE's corrector fails at the first step), which IDA, solving states and tears together, runs
        fallback = "ida" if model.layout.tears and solver == "cvode" else None
    return RunOptions(
        solver,
        t_start,
        t_end,
        _times(kwargs.get("output"), t_start, t_end),
        int(_number(kwargs.get("max_events", 20000), "max_events", 0)),
        kwargs.get("equilibrium", False),
        options,
        fallback,
    )
