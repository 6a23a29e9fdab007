"""Design studies: parameter sweeps and Latin-hypercube designs of a strut on a rig.

``sweep(strut, rig, grid=..., ranges=..., samples=...)`` runs one simulation per
design point and returns one row per run.  Keys are those of
bondsim.models.keys: a parameter file's dotted keys, ``eos``, ``rig.<argument>``.

Each run builds its strut and rig system as a direct call of the rig would, but
compiles only once per model structure and process: later runs of the same
structure pass every parameter and start value of their own system to the
compiled model through ``simulate(params=..., initial=...)``.  Keys whose value
is baked into the equations (bondsim.models.keys.route says which) take part in
the structure, so each of their values is compiled (from the code cache) once.

Execution: a local process pool by default, or a Dask cluster (``scheduler=``:
a ``dask.distributed.Client`` or an address such as ``"tcp://host:8786"``).
Rows are written to Parquet as they finish (``out=``); a rerun with the same
``out`` skips the runs already recorded; a failing run is recorded with its
error; Ctrl-C keeps the finished rows.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import signal
import time
from collections.abc import Generator, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .errors import ParameterError

FLUSH_SECONDS = 2.0  # the Parquet file is rewritten at most this often while runs finish
STATUS_OK, STATUS_FAILED = "ok", "failed"
# compiled models of this process, by structure: a sweep worker compiles each structure once
_COMPILED: dict[tuple, Any] = {}


@dataclass(frozen=True)
class Run:
    """One design point: the strut, the rig and every input by its study key."""

    strut: str
    rig: str
    values: dict[str, Any]
    structural: tuple[str, ...] = field(default=())

    @property
    def run_id(self) -> str:
        """A stable hash of the inputs: how a rerun recognises a run already done."""
        text = json.dumps([self.strut, self.rig, sorted((k, repr(v)) for k, v in self.values.items())])
        return hashlib.sha1(text.encode()).hexdigest()[:16]


# ------------------------------------------------------------------------- design


def design(
    grid: dict | None = None, ranges: dict | None = None, samples: int | None = None, seed: int = 0
) -> list[dict[str, Any]]:
    """Design points: the full factorial of ``grid={key: [values]}`` crossed with a seeded
    Latin hypercube of ``samples`` points in ``ranges={key: (lo, hi)}`` (scipy.stats.qmc)."""
    grid, ranges = dict(grid or {}), dict(ranges or {})
    for key in set(grid) & set(ranges):
        raise ParameterError(f"{key} is given both in grid and in ranges")
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable) or len(list(values)) == 0:
            raise ParameterError(f"grid[{key!r}] must be a non-empty list of values, got {values!r}")
    points = [dict(zip(grid, combo, strict=True)) for combo in itertools.product(*(list(v) for v in grid.values()))]
    if not ranges:
        if samples is not None:
            raise ParameterError("samples= needs ranges={key: (lo, hi)} to sample from")
        return points
    return [{**p, **s} for p in points for s in latin_hypercube(ranges, samples, seed)]


def bounds_of(argument: str, key: str, bounds: Any) -> tuple[float, float]:
    """``(lo, hi)`` of ``argument[key]`` as finite floats with lo < hi, or a ParameterError naming it."""
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ParameterError(f"{argument}[{key!r}] must be (lo, hi) numbers, got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ParameterError(f"{argument}[{key!r}] = ({lo}, {hi}) must be finite with lo < hi")
    return lo, hi


def latin_hypercube(ranges: dict, samples: int | None, seed: int = 0) -> list[dict[str, float]]:
    """``samples`` points of a scrambled Latin hypercube in ``ranges={key: (lo, hi)}``, seeded."""
    from scipy.stats import qmc

    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
        raise ParameterError(f"ranges= needs samples= a positive whole number of runs, got {samples!r}")
    lows, highs = zip(*(bounds_of("ranges", key, bounds) for key, bounds in ranges.items()), strict=True)
    unit = qmc.LatinHypercube(d=len(ranges), rng=np.random.default_rng(seed)).random(samples)
    scaled = qmc.scale(unit, lows, highs)
    return [{key: float(x) for key, x in zip(ranges, row, strict=True)} for row in scaled]


def plan(strut: str, rig: str, points: list[dict], fixed: dict) -> list[Run]:
    """The runs of a design: keys checked, each point merged with ``fixed``, and the keys
    whose value changes the model structure (bondsim.models.keys.route) marked."""
    from .models.keys import EOS_KEY, STRUCTURAL, check_key, rig_function, route

    rig_function(rig)
    varied = {k for p in points for k in p}
    for key in varied & set(fixed):
        raise ParameterError(f"{key} is both varied and fixed")
    for key in varied | set(fixed):
        check_key(key, rig)
    base = {k: v for k, v in fixed.items() if k != EOS_KEY and _is_number(v)}
    eos_values = {p.get(EOS_KEY, fixed.get(EOS_KEY, "pr")) for p in points} or {fixed.get(EOS_KEY, "pr")}
    structural = {EOS_KEY}
    for key in varied - {EOS_KEY}:
        if any(route(strut, rig, str(eos), key, base) == STRUCTURAL for eos in sorted(map(str, eos_values))):
            structural.add(key)
    structural |= {k for k, v in fixed.items() if not _is_number(v)}
    return [Run(str(strut), rig, {**fixed, **p}, tuple(sorted(structural))) for p in points]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)


# -------------------------------------------------------------------------- a run


class BoundModel:
    """A compiled model seen through the parameter and start values of one built system.

    The rig function calls ``simulate`` on it as on the model it would have compiled;
    the values of its own system (and the rig's own ``params=``/``initial=``) go in.
    """

    def __init__(self, model: Any, parameters: dict[str, float], starts: dict[str, float]):
        self.model = model
        self.parameters = parameters
        unknowns = [s.name for s in getattr(getattr(model, "layout", None), "y", [])] or list(model.states)
        self.starts = {name: starts[name] for name in unknowns if name in starts}

    @property
    def states(self) -> list[str]:
        return list(self.model.states)

    def simulate(self, t_end: float, *, params: dict | None = None, initial: dict | None = None, **kwargs: Any) -> Any:
        return self.model.simulate(
            t_end, params={**self.parameters, **(params or {})}, start=self.starts, initial=initial or {}, **kwargs
        )

    def __getattr__(self, name: str) -> Any:
        return getattr(self.model, name)


class ReusingCompiler:
    """Compiler hook for the rigs: one compiled model per structure and process."""

    def __init__(self, group: tuple):
        self.group = group

    def __call__(self, system: Any) -> BoundModel:
        from .models.keys import model_values

        values = model_values(system)
        key = (self.group, values.structure)
        if key not in _COMPILED:
            _COMPILED[key] = system.compile()
        return BoundModel(_COMPILED[key], values.parameters, values.starts)


@lru_cache(maxsize=16)
def _eos(name: str) -> Any:
    """One EOS object per name and process (its derived expressions are built once)."""
    from .components.media import make_eos

    return make_eos(name)


def simulate_run(run: Run) -> Any:
    """The Result of one run (what a direct call of the rig returns, from a reused compiled model)."""
    from .models.keys import EOS_KEY, RIG_PREFIX, rig_function
    from .models.params import load_strut

    eos = str(run.values.get(EOS_KEY, "pr"))
    overrides = {k: v for k, v in run.values.items() if k != EOS_KEY and not k.startswith(RIG_PREFIX)}
    rig_args = {k[len(RIG_PREFIX) :]: v for k, v in run.values.items() if k.startswith(RIG_PREFIX)}
    group = (run.strut, run.rig, eos, tuple((k, repr(run.values.get(k))) for k in run.structural))
    strut = load_strut(run.strut, eos=_eos(eos), overrides=overrides)
    return rig_function(run.rig)(strut, **rig_args, compiler=ReusingCompiler(group))


def metrics(res: Any) -> dict[str, float]:
    """Every scalar number in ``res.info``; max_stroke and max_force from the channels
    when the rig does not report them (quasi-static and dynamic rigs)."""
    out = {k: float(v) for k, v in res.info.items() if _is_number(v)}
    if "max_stroke" not in out and "stroke" in res:
        out["max_stroke"] = float(np.max(res["stroke"]))
    if "max_force" not in out and "force" in res:
        out["max_force"] = float(np.max(res["force"]))
    return out


def execute(run: Run) -> dict[str, Any]:
    """One row: the inputs, the metrics, ``status`` and ``error``; a failure is recorded, not raised."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {"run_id": run.run_id, **{k: _cell(v) for k, v in run.values.items()}}
    from .models.rigs import recorded_warnings

    with recorded_warnings() as notes:  # a bottomed or cavitating design says so in its row
        try:
            row.update(metrics(simulate_run(run)))
            row.update(status=STATUS_OK, error=None)
        except Exception as exc:  # recorded with its error; the other runs go on
            row.update(status=STATUS_FAILED, error=f"{type(exc).__name__}: {exc}")
    row["warnings"] = "; ".join(notes) or None
    row["seconds"] = time.perf_counter() - t0
    return row


def _cell(value: Any) -> Any:
    """A Parquet-friendly cell: numbers as float, text as is, anything else by its repr."""
    if _is_number(value):
        return float(value)
    return value if isinstance(value, str) else repr(value)


# ---------------------------------------------------------------------- execution


def run_serial(runs: list[Run]) -> Generator[dict[str, Any], None, None]:
    """Rows in this process, one after the other."""
    for run in runs:
        yield execute(run)


def run_local(runs: list[Run], workers: int) -> Generator[dict[str, Any], None, None]:
    """Rows from a local process pool, as they finish."""
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(max_workers=workers, initializer=_leave_interrupts_to_the_parent)
    futures = {pool.submit(execute, run): run for run in runs}
    try:
        for future in as_completed(futures):
            try:
                yield future.result()
            except BrokenProcessPool as exc:  # a worker died (not an exception in the run)
                run = futures[future]
                yield {"run_id": run.run_id, **{k: _cell(v) for k, v in run.values.items()}} | {
                    "status": STATUS_FAILED,
                    "error": f"worker process died: {exc}",
                }
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _leave_interrupts_to_the_parent() -> None:
    """Workers ignore SIGINT: a terminal's Ctrl-C reaches the whole process group, and a worker
    dying of it mid-run would break the pool under the parent's own orderly stop (cancel what has
    not started, let the running runs finish, write the rows)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_dask(runs: list[Run], scheduler: Any) -> Generator[dict[str, Any], None, None]:
    """Rows from a Dask cluster (a ``dask.distributed.Client`` or a scheduler address)."""
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise ParameterError("scheduler= needs Dask: pip install 'bondsim[dask]'") from None
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    futures = client.map(execute, runs, pure=False)
    try:
        for future in dask_completed(futures):
            yield future.result()
    finally:
        client.cancel(futures)
        if client is not scheduler:
            client.close()


# ------------------------------------------------------------------------ storage


def read_rows(out: str | os.PathLike | None) -> pd.DataFrame:
    """The rows recorded in ``out`` (empty when there is no such file)."""
    if out is None or not Path(out).is_file():
        return pd.DataFrame()
    return pd.read_parquet(out)


def write_rows(out: str | os.PathLike, frame: pd.DataFrame) -> None:
    """Write ``frame`` to ``out`` atomically (a half-written file never replaces a good one)."""
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    frame.to_parquet(tmp, index=False)
    os.replace(tmp, path)


class Recorder:
    """Collects rows as they finish, keeps the progress bar and rewrites the Parquet file."""

    def __init__(self, out: str | os.PathLike | None, previous: pd.DataFrame, total: int, progress: bool):
        from tqdm.auto import tqdm

        self.out, self.previous = out, previous
        self.rows: list[dict[str, Any]] = []
        self.failed, self.flushed = 0, time.monotonic()
        self.bar = tqdm(total=total, unit="run", desc="sweep", disable=not progress, dynamic_ncols=True)

    def add(self, row: dict[str, Any]) -> None:
        self.rows.append(row)
        self.failed += row["status"] == STATUS_FAILED
        self.bar.set_postfix(done=len(self.rows) - self.failed, failed=self.failed, refresh=False)
        self.bar.update(1)
        first = len(self.rows) == 1  # the file exists as soon as one run has finished
        if self.out is not None and (first or time.monotonic() - self.flushed > FLUSH_SECONDS):
            self.flush()

    def frame(self) -> pd.DataFrame:
        new = pd.DataFrame(self.rows)
        if self.previous.empty:
            return new
        return pd.concat([self.previous, new], ignore_index=True) if len(new) else self.previous

    def flush(self) -> None:
        if self.out is not None and self.rows:
            write_rows(self.out, self.frame())
        self.flushed = time.monotonic()

    def close(self) -> None:
        self.flush()
        self.bar.close()


# -------------------------------------------------------------------------- sweep


def sweep(
    strut: str = "naval_two_stage",
    rig: str = "drop",
    grid: dict | None = None,
    ranges: dict | None = None,
    samples: int | None = None,
    seed: int = 0,
    fixed: dict | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    out: str | os.PathLike | None = None,
    progress: bool = True,
) -> pd.DataFrame:
    """Run the strut on the rig at every design point; one row per run.

    Parameters
    ----------
    strut: parameter-file name or TOML path; rig: "drop", "dynamic" or "quasi_static";
    grid: {key: [values]} full factorial; ranges: {key: (lo, hi)} with samples: N, a Latin
    hypercube seeded by seed (crossed with the grid when both are given); fixed: {key: value}
    for every run; workers: local processes (default: the number of cores; 1 runs in this
    process); scheduler: a dask.distributed.Client or an address; out: Parquet file, written as
    runs finish and read back to skip the runs it already holds; progress: tqdm bar.

    Returns a DataFrame in design order: the inputs by key, every scalar of ``res.info``,
    ``status`` ("ok"/"failed"), ``error``, ``seconds`` and ``run_id``.
    """
    runs = plan(str(strut), rig.replace("-", "_"), design(grid, ranges, samples, seed), dict(fixed or {}))
    previous = read_rows(out)
    done = set(previous["run_id"]) if "run_id" in previous else set()
    todo = [run for run in runs if run.run_id not in done]
    workers = workers or os.cpu_count() or 1
    if scheduler is not None:
        rows = run_dask(todo, scheduler)
    elif workers == 1 or len(todo) <= 1:
        rows = run_serial(todo)
    else:
        rows = run_local(todo, min(workers, len(todo)))
    recorder = Recorder(out, previous, len(todo), progress)
    try:
        for row in rows:
            recorder.add(row)
    finally:  # Ctrl-C included: what has finished is written
        rows.close()
        recorder.close()
    table = recorder.frame()
    order = {run.run_id: k for k, run in enumerate(runs)}
    table = table[table["run_id"].isin(order)].drop_duplicates("run_id", keep="last")
    return table.sort_values("run_id", key=lambda ids: ids.map(order)).reset_index(drop=True)


def plot_sweep(
    table: pd.DataFrame, x: str, y: str, hue: str | None = None, path: str | os.PathLike = "sweep.png"
) -> None:
    """``y`` against ``x`` from the successful rows of a sweep table, one line per value of ``hue``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for column in (x, y, hue):
        if column is not None and column not in table.columns:
            raise ParameterError(f"the sweep table has no column {column!r}; columns: {', '.join(table.columns)}")
    ok = table[table["status"] == STATUS_OK] if "status" in table else table
    fig, ax = plt.subplots(figsize=(7, 4.5))
    groups = ok.groupby(hue, sort=True) if hue else [(None, ok)]
    for value, part in groups:
        part = part.sort_values(x)
        value = value[0] if isinstance(value, tuple) else value
        label = None if hue is None else f"{hue} = {value:g}" if _is_number(value) else f"{hue} = {value}"
        ax.plot(part[x], part[y], "o-", ms=4, label=label)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, alpha=0.3)
    if hue:
        ax.legend(fontsize=8, loc="best", framealpha=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
