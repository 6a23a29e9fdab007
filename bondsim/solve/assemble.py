"""Results: the segments of a run as one table of every variable, checked.

Every value of every variable (states, algebraics, observables, derivatives)
must be finite and inside its declared bounds; the first one that is not stops
the run with a SimulationError naming the variable and the time, carrying the
Result up to the last good time.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import cffi
import numpy as np

from ..errors import SimulationError
from ..result import EventRecord, Result, SeriesTable
from . import native_cvode

_FFI = cffi.FFI()  # only to pass numpy buffers to the compiled library (C types are shared by every FFI)


class InstantValues(Mapping):
    """Every variable at one instant by name, over the compiled library's output array: the
    initial solve and the event affects read a few of the model's hundreds of variables, many
    times per run, so no dictionary of all of them is built."""

    __slots__ = ("_index", "_values")

    def __init__(self, index: dict[str, int], values: np.ndarray):
        self._index, self._values = index, values

    def __getitem__(self, name: str) -> float:
        return float(self._values[self._index[name]])

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)


#: compiled library -> {output name: position in its values array} (forgotten with the library)
_output_index: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class InstantReader:
    """Every variable at one instant, as a function of (t, y) under the parameters p and modes z;
    bound once for many evaluations (a Newton solve).  NaN where the modes make a value undefined."""

    def __init__(self, model: Any, p: np.ndarray, z: np.ndarray):
        self.model, self.p, self.z = model, p, np.ascontiguousarray(z, dtype=float)
        self.native = native = model.code.native
        if native is not None:
            index = _output_index.get(native)
            if index is None:
                index = _output_index[native] = {name: k for k, name in enumerate(native.output_names)}
            self.index, D = index, _FFI.typeof("double[]")
            self.pointers = (_FFI.from_buffer(D, p), _FFI.from_buffer(D, self.z))

    def __call__(self, t: float, y: np.ndarray) -> Mapping[str, float]:
        native = self.native
        if native is None:
            return _generated_values(self.model, self.p, t, y, self.z)
        out = np.empty(len(self.index))
        fb, D = _FFI.from_buffer, _FFI.typeof("double[]")
        native.lib.values(float(t), fb(D, np.ascontiguousarray(y, dtype=float)), *self.pointers, fb(D, out))
        native.raise_pending()
        return InstantValues(self.index, out)

    def bound(self, t: float, y: np.ndarray) -> Callable[[], np.ndarray]:
        """(native code only) A function () -> every variable at ``t`` with the states as the
        contiguous float array ``y`` holds them when it is called (a Newton solve changes y in
        place), in the order of ``self.index``: one buffer, bound once and filled by every call."""
        native, D = self.native, _FFI.typeof("double[]")
        assert native is not None and y.flags.c_contiguous and y.dtype == float
        out = np.empty(len(self.index))
        f_values, args = native.lib.values, (float(t), _FFI.from_buffer(D, y), *self.pointers, _FFI.from_buffer(D, out))

        def values() -> np.ndarray:
            f_values(*args)
            native.raise_pending()
            return out

        return values

    def instant(self, t: float, y: np.ndarray) -> Callable[[], Mapping[str, float]]:
        """A function () -> every variable by name at ``t`` with the states and modes as the float
        arrays ``y`` and ``self.z`` hold them when it is called (an event affect sets them in place);
        with native code the values share one buffer, bound once and refilled by every call."""
        if self.native is None:
            return lambda: _generated_values(self.model, self.p, t, y, self.z)
        values, index = self.bound(t, y), self.index
        return lambda: InstantValues(index, values())


def scalar_values(model: Any, p: np.ndarray, t: float, y: np.ndarray, z: np.ndarray) -> Mapping[str, float]:
    """Every variable at one instant; NaN where the current modes make a value undefined."""
    if model.code.native is not None:
        return InstantReader(model, p, z)(t, y)
    return _generated_values(model, p, t, y, z)


def _generated_values(model: Any, p: np.ndarray, t: float, y: np.ndarray, z: np.ndarray) -> dict:
    """scalar_values with the generated Python code."""
    try:
        with np.errstate(all="ignore"):
            return model.code.values(t, y, p, z)
    except (ArithmeticError, ValueError):  # e.g. 0/0 in a mode that cannot hold
        with np.errstate(all="ignore"):
            return model.code.outputs(t, np.asarray(y, dtype=float), p, z)


@dataclass
class Track:
    """The pieces of a run so far: (times, states, modes) per piece, and the events."""

    pieces: list = field(default_factory=list)
    events: list[EventRecord] = field(default_factory=list)

    def add(self, t: Any, y: np.ndarray, z: np.ndarray) -> None:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if len(t):
            self.pieces.append((t, np.asarray(y, dtype=float).reshape(len(t), -1).copy(), np.array(z, dtype=float)))


def table(run: Any, track: Track) -> tuple[np.ndarray, list[str], np.ndarray]:
    """Time, the names of every series (variables, then modes) and their values (rows) over all pieces."""
    native = run.model.code.native
    if native is not None:
        return _native_table(run, track, native)
    model = run.model
    names: list[str] = []
    picks: dict[tuple, np.ndarray] = {}  # key order of an instant's values -> where the table's names are
    blocks = []
    for ts, ys, z in track.pieces:
        if len(ts) == 1:  # event limits: one instant, cheaper in scalar code
            values = run.values(float(ts[0]), ys[0], z)
        else:
            with np.errstate(all="ignore"):
                values = model.code.outputs(ts, ys.T, run.p, z)
        names = names or list(values)
        block = np.empty((len(names) + len(z), len(ts)))
        if len(ts) != 1 or not _fill_instant(block, names, values, picks):
            for i, name in enumerate(names):
                block[i] = values[name]  # broadcasts constants over the piece
        block[len(names) :] = z[:, None]
        blocks.append(block)
    t_all = np.concatenate([ts for ts, _, _ in track.pieces])
    return t_all, names + list(model.mode_names), np.concatenate(blocks, axis=1)


def _native_table(run: Any, track: Track, native: Any) -> tuple[np.ndarray, list[str], np.ndarray]:
    """The table from the compiled library's ``values`` into the table's own rows: one C loop over
    every instant (bondsim.solve.native_cvode.values_rows), else one call per instant (a stick-slip
    run has thousands of one-instant pieces; a chain hundreds of variables)."""
    names, modes = list(native.output_names), run.model.mode_names
    t_all = np.concatenate([ts for ts, _, _ in track.pieces])
    y_all = np.concatenate([ys for _, ys, _ in track.pieces])
    z_all = np.repeat([z for _, _, z in track.pieces], [len(ts) for ts, _, _ in track.pieces], axis=0)
    rows = np.empty((len(t_all), len(names) + len(modes)))
    if not native_cvode.values_rows(native, t_all, y_all, run.p, z_all, rows):
        _values_one_by_one(native, t_all, y_all, run.p, z_all, rows)
    rows[:, len(names) :] = z_all
    native.raise_pending()
    return t_all, names + list(modes), rows.T


def _values_one_by_one(native: Any, ts: np.ndarray, ys: np.ndarray, p: np.ndarray, zs: np.ndarray, out: np.ndarray):
    """values_rows without the C driver: one call of the library per instant (modes ``zs``: a row each)."""
    ffi = _FFI
    D = ffi.typeof("double[]")
    ys, zs = np.ascontiguousarray(ys, dtype=float), np.ascontiguousarray(zs, dtype=float)
    y_row, out_row = ffi.cast("double *", ffi.from_buffer(D, ys)), ffi.cast("double *", ffi.from_buffer(D, out))
    z_row, pp = ffi.cast("double *", ffi.from_buffer(D, zs)), ffi.from_buffer(D, p)
    n, nz, width = ys.shape[1], zs.shape[1], out.shape[1]
    for k, time in enumerate(ts.tolist()):
        native.lib.values(time, y_row + k * n, pp, z_row + k * nz, out_row + k * width)


def _fill_instant(block: np.ndarray, names: list[str], values: dict, picks: dict) -> bool:
    """The values of one instant into the first column of ``block`` in one vector assignment
    (a stick-slip run has thousands of such instants); False where they are not all plain numbers."""
    order = tuple(values)
    if order not in picks:
        position = {name: k for k, name in enumerate(order)}
        picks[order] = np.array([position[name] for name in names], dtype=np.intp)
    try:
        column = np.fromiter(values.values(), dtype=float, count=len(order))
    except (TypeError, ValueError):
        return False
    block[: len(names), 0] = column[picks[order]]
    return True


def first_violation(run: Any, names: list[str], columns: np.ndarray) -> tuple[str, int, str] | None:
    """(variable, first index, why) of the earliest non-finite or out-of-bounds value."""
    if _all_good(run.model, names, columns):
        return None  # (the usual case; else find the first offender)
    series = dict(zip(names, columns, strict=True))
    found = [(name, idx, "bounds") for name, idx in run.model.bound_violations(series)]
    bad = ~np.isfinite(columns)
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        found += [(names[r], int(np.argmax(bad[r])), "finite") for r in rows]
    return min(found, key=lambda f: (f[1], f[2] != "finite")) if found else None


def _all_good(model: Any, names: list[str], columns: np.ndarray) -> bool:
    """Whether every value of the table is finite and in its bounds: one pass for finiteness (a
    finite sum has no NaN or infinity; one that overflows takes the exact search), then the bounded rows."""
    if not columns.size:
        return True
    with np.errstate(over="ignore"):
        if not np.isfinite(columns.sum()):
            return False
    rows, lowest, highest = model.bound_rows(tuple(names))
    if not len(rows):
        return True
    bounded = columns[rows]
    return bool((bounded.min(axis=1) >= lowest).all() and (bounded.max(axis=1) <= highest).all())


def result(run: Any, track: Track, until: int | None = None, checked: bool = False) -> Result:
    """The Result of the pieces (the first ``until`` instants only, when given); with ``checked``,
    a SimulationError at the first non-finite or out-of-bounds value instead."""
    t_all, names, columns = table(run, track)
    if checked:
        _check(run, track, t_all, names, columns)
    if until is not None:
        t_all, columns = t_all[:until], columns[:, :until]
    units = run.model.units
    info = {"solver": run.solver, "params": run.parameter_values(), "stats": dict(run.stats)}
    events = [e for e in track.events if until is None or len(t_all) and e.time <= t_all[-1]]
    return Result(t_all, SeriesTable(names, columns), events, units, info, symbol_names=run.model.symbol_names)


def _check(run: Any, track: Track, t_all: np.ndarray, names: list[str], columns: np.ndarray) -> None:
    bad = first_violation(run, names, columns)
    if bad is None:
        return
    name, idx, why = bad
    value, time = columns[names.index(name), idx], float(t_all[idx])
    info = run.model.flat.variables.get(name)
    unit = f" [{info.unit}]" if info is not None else ""
    if why == "finite":
        message = f"t = {time:.9g} s: variable {name} = {value}{unit} is not finite"
    else:
        message = (
            f"t = {time:.9g} s: variable {name} = {value:.6g}{unit} left its physical range [{info.min}, {info.max}]"
        )
    raise SimulationError(message, time, [name], result=result(run, track, until=idx), stats=dict(run.stats))


def diagnose(run: Any, t: float, y: np.ndarray, z: np.ndarray) -> list[str]:
    """Names of variables that are non-finite or out of their declared bounds at one instant."""
    try:
        with np.errstate(all="ignore"):
            values = run.model.code.outputs(t, np.asarray(y, dtype=float), run.p, z)
    except (ArithmeticError, ValueError):
        return [s.name for s in run.model.layout.y]
    names = [n for n, _ in run.model.bound_violations(values)]
    return names + [n for n, v in values.items() if n not in names and not np.all(np.isfinite(v))]
