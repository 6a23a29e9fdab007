"""The generated code of one model, from the code cache or freshly generated.

:func:`generate` is the one entry point: it looks the model up in the cache
(bondsim.codegen.cache), else builds the :class:`Plan` and prints it; the
Python code always runs (result series, initialisation), the C library serves
the solvers wherever a compiler is available.
"""

from __future__ import annotations

import functools
import tempfile
import time
import warnings
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
import sympy

from ..structure import ReducedModel
from . import build, cache
from .c import CSource
from .plan import Layout, Plan
from .python import PythonCode, python_source


@runtime_checkable
class Backend(Protocol):
    """What the solvers need of generated code, Python or native."""

    def bind(self, p: np.ndarray, z: np.ndarray) -> dict:
        """rhs(t, y, out) or residual(t, y, yp, out), jacobian(t, y, jj), indicators(t, y, out)."""
        ...

    def values(self, t: float, y: np.ndarray, p: np.ndarray, z: np.ndarray) -> dict:
        """Every variable at one instant: {name: value}."""
        ...

    def raise_pending(self) -> None:
        """Raise an error a called-back Python function left during a solver run."""
        ...


class GeneratedCode:
    """The code of one model: ``python`` (always) and ``native`` (the C library, or
    None without a compiler).  The Python functions are also reachable directly
    (``rhs``, ``residual``, ``jacobian``, ``indicators``, ``values``, ``outputs``).
    ``from_cache`` tells whether the code came from the code cache."""

    def __init__(
        self,
        layout: Layout,
        functions: dict,
        source: str,
        python: PythonCode,
        native: build.NativeCode | None,
        cached: bool,
    ):
        self.layout, self.functions, self.source = layout, functions, source
        self.python = python
        self.native = native
        self.from_cache = cached
        self.digest = cache.sha256(source.encode())[:16]
        self.timings: dict = {}  # seconds per stage of generate()
        self.key = ""  # the code cache key
        py = self.python
        self.rhs, self.residual, self.indicators = py.rhs, py.residual, py.indicators
        self.jacobian, self.values, self.outputs = py.jacobian, py.values, py.outputs

    def bind(self, p: np.ndarray, z: np.ndarray, guard: bool = True) -> dict:
        """The Python code's solver callables (see PythonCode.bind)."""
        return self.python.bind(p, z, guard)

    def raise_pending(self) -> None:
        self.python.raise_pending()


def register_derivatives(functions: dict, atoms: Iterable[sympy.Basic]) -> None:
    """With cached source, the Jacobian's calls of first partial derivatives of
    implemented functions (e.g. (∂p/∂T)_v of an opaque EOS) need registering."""
    for atom in atoms:
        for i in range(1, len(atom.args) + 1):
            try:
                d = atom.fdiff(i)
            except (TypeError, ValueError, IndexError, AttributeError, sympy.ArgumentIndexError):
                continue
            for g in d.atoms(sympy.Function):
                if hasattr(g, "_imp_"):
                    functions.setdefault(g.func.__name__, g._imp_)


_warned: set[str] = set()
LABEL = "<bondsim generated code>"  # the file name of the generated Python code in tracebacks


def warn_once(kind: str, message: str) -> None:
    """One warning of each kind per process."""
    if kind not in _warned:
        _warned.add(kind)
        warnings.warn(message, stacklevel=4)


def generate(
    reduced: ReducedModel,
    layout: Layout,
    functions: dict,
    atoms: Iterable[sympy.Basic] = (),
    key: str | None = None,
) -> GeneratedCode:
    """The generated code of ``reduced``: from the code cache where an intact entry
    exists, else generated (and stored).  A damaged entry is discarded and rebuilt
    with one warning.  ``key``: the code's cache key where known (a cached reduced
    structure records it), else computed from ``reduced`` (not with the cache off)."""
    functions = dict(functions)
    times = Stopwatch()
    if not key:  # (the key is for look-ups in the cache: none without one)
        key = cache.model_key(reduced, layout) if cache.cache_dir() is not None else ""
    entry, problem = cache.load(key) if key else (None, None)
    times.lap("key")
    plans: list[Plan] = []

    def plan(complete: bool = True) -> Plan:
        """The plan, built once; ``complete=False``: only its sequence is needed yet
        (its Jacobian is computed when first read)."""
        if not plans:
            plans.append(Plan(reduced, layout))
        if complete:
            plans[0].functions()
        times.lap("plan")
        return plans[0]

    finish = _native(key, entry, plan, functions, len(layout.y), times)
    if entry is not None:
        source = entry.source
        register_derivatives(functions, atoms)
    else:
        source = python_source(plan(), functions)
        times.lap("python")
    # cold: each Python function compiled when first called; warm: the whole source, compiled once and kept
    compiled = cache.load_code(key, source) if entry is not None else None
    if entry is not None and compiled is None:
        compiled = compile(source, LABEL, "exec")
        cache.store_code(key, source, compiled)
    python = PythonCode(source, functions, LABEL, compiled)
    times.lap("load")
    native, library_sha, lib_problem = finish()
    if key and (entry is None or library_sha != entry.library_sha256):
        cache.store(key, source, library_sha)
    problems = [p for p in (problem, lib_problem) if p]
    if problems:
        warnings.warn(f"bondsim: damaged code cache entry discarded and rebuilt: {'; '.join(problems)}", stacklevel=3)
    code = GeneratedCode(layout, functions, source, python, native, entry is not None and not lib_problem)
    times.lap("load")
    code.timings, code.key = dict(times), key
    return code


class Stopwatch(dict):
    """Seconds spent in each named stage: ``lap(name)`` books the time since the last lap."""

    def __init__(self) -> None:
        super().__init__()
        self._last = time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self[name] = self.get(name, 0.0) + now - self._last
        self._last = now


NativeResult = tuple[build.NativeCode | None, str | None, str | None]


def _native(
    key: str, entry: cache.Entry | None, plan: Callable[..., Plan], functions: dict, n: int, times: Stopwatch
) -> Callable[[], NativeResult]:
    """A function that gives (library or None, its sha256, what was wrong with the
    cached one).  A library to build is compiled in the background meanwhile."""
    cc = build.compiler()
    if cc is None:
        if not build.native_disabled():
            warn_once("cc", "bondsim: no C compiler found (set $CC); models run on the slower generated Python code")
        recorded = entry.library_sha256 if entry else None
        return lambda: (None, recorded, None)
    target = cache.library_path(key)
    problem = None
    if target is not None and entry is not None and entry.library_sha256 is not None:
        if cache.verified_bytes(target, entry.library_sha256):
            try:
                lib = build.NativeCode(target, functions, n)
                return lambda: (lib, entry.library_sha256, None)
            except OSError as exc:
                problem = f"{target.name} does not load ({exc})"
        else:
            problem = f"{target.name} is missing or does not match its sha256"
    tmp = None
    if target is None:  # no cache: build in a temporary folder, deleted once the library is loaded
        tmp = tempfile.TemporaryDirectory(prefix="bondsim-native-")
    path = target if target is not None else Path(tmp.name) / "model.so"  # type: ignore[union-attr]
    source = CSource(plan(complete=False))
    first = source.first_unit()  # (a large model's sequence: compiled while the Jacobian is computed)
    staged = build.Compilation(cc) if first is not None else None
    if staged is not None and first is not None:
        staged.add(first.text, first.hot)
    times.lap("c")
    plan()
    units = ([first] if first is not None else []) + source.units()
    times.lap("c")
    if target is not None:  # kept beside the library, for reading
        cache.write_atomic(target.with_suffix(".c"), "\n".join(u.text for u in units))
    if staged is not None:
        for u in units[1:]:
            staged.add(u.text, u.hot)
        return _finish(functools.partial(staged.link, path), path, tmp, functions, n, times, problem)
    # (a pool per build: a process forked by a worker pool never inherits a pool whose thread it lacks)
    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="bondsim-cc")
    job = pool.submit(build.compile_library, [u.text for u in units], path, cc, (), [u.hot for u in units])
    pool.shutdown(wait=False)
    return _finish(job.result, path, tmp, functions, n, times, problem)


def _finish(
    wait: Callable[[], object],
    path: Path,
    tmp: tempfile.TemporaryDirectory | None,
    functions: dict,
    n: int,
    times: Stopwatch,
    problem: str | None,
) -> Callable[[], NativeResult]:
    """The function that waits for the library being compiled in the background (the
    compiler runs while Python prints and loads its own code) and loads it."""

    def finish() -> NativeResult:
        try:
            build.ffi()  # (cffi's declarations parsed while the compiler runs, not after it)
            wait()
            times.lap("cc")
            digest = None if tmp is not None else cache.sha256(path.read_bytes())
            return build.NativeCode(path, functions, n), digest, problem
        except (OSError, RuntimeError) as exc:
            warn_once("native", f"bondsim: native code unavailable ({exc}); using generated Python code")
            return None, None, problem
        finally:
            if tmp is not None:
                tmp.cleanup()

    return finish
