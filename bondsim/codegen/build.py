"""Compiling generated C and loading the library with cffi.

The compiler is ``$CC`` or ``cc`` (``gcc`` as a last resort); without one, or
with ``BONDSIM_NATIVE=off``, models run on their generated Python code alone
(same results to rounding, slower).
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from . import cache

_CDEF = """
void rhs(double t, const double *y, const double *p, const double *z, double *out);
void residual(double t, const double *y, const double *yp, const double *p, const double *z, double *out);
void jacobian(double t, const double *y, const double *p, const double *z, double *out);
void indicators(double t, const double *y, const double *p, const double *z, double *out);
void bondsim_set_callback(double (*cb)(int, int, const double *));
const char *bondsim_callback_name(int k);
void values(double t, const double *y, const double *p, const double *z, double *out);
const char *bondsim_output_name(int k);
int bondsim_jacobian_nnz(void);
const int *bondsim_jacobian_colptr(void);
const int *bondsim_jacobian_rowind(void);
"""
_ffi: Any = None

#: Above this many lines in a translation unit the optimiser is switched off: gcc -O1 grows
#: faster than linearly with the size of one straight-line function (register allocation,
#: combiner): 0.4 s for the 720-line rhs of a 100-mass chain, 1.6 s for 2100 lines, 10 s for
#: the 7000 of a 1000-mass chain (-O0: 0.6 s), and a model that large spends its time in linear algebra.
OPTIMISE_LINES = 6000


def ffi() -> Any:
    """The process's one cffi FFI, with the declarations of a model library."""
    global _ffi
    if _ffi is None:
        _ffi = declared(_CDEF)
    return _ffi


def declared(cdef: str) -> Any:
    """A cffi FFI with the C declarations ``cdef``.

    Parsing declarations takes pycparser, whose import alone costs more than the rest
    of a warm compile; cffi's out-of-line ABI mode prints the parsed declarations as a
    short Python module once, which the code cache keeps (verified) for the next
    process.  (cffi shares its C types between FFIs: a pointer of one passes to a
    function of another.)"""
    import cffi

    if cache.cache_dir() is None:  # nowhere to keep the parsed declarations: parse them
        parsed = cffi.FFI()
        parsed.cdef(cdef)
        return parsed
    name = f"functions/ffi-{cffi.__version__}-{cache.sha256(cdef.encode())[:16]}"
    text = cache.load_text(name)
    if text is None:
        text = _ffi_module(cffi, cdef)
        cache.store_text(name, text)
    namespace: dict = {}
    exec(compile(text, f"<bondsim {name}>", "exec"), namespace)  # written by cffi for bondsim, verified
    return namespace["ffi"]


def _ffi_module(cffi: Any, cdef: str) -> str:
    """The Python source of an FFI with the declarations ``cdef`` (cffi's out-of-line ABI mode)."""
    builder = cffi.FFI()
    builder.cdef(cdef)
    builder.set_source("_bondsim_ffi", None)
    with tempfile.TemporaryDirectory(prefix="bondsim-ffi-") as folder:
        path = Path(folder) / "_bondsim_ffi.py"
        with contextlib.redirect_stdout(io.StringIO()):  # (cffi reports the file it writes)
            builder.emit_python_code(str(path))
        return path.read_text()


def compiler() -> str | None:
    """Path of the C compiler native code is built with, or None (then: Python only)."""
    if native_disabled():
        return None
    try:
        import cffi  # noqa: F401
    except ImportError:
        return None
    cc = os.environ.get("CC") or "cc"
    return shutil.which(cc) or shutil.which("gcc")


def native_disabled() -> bool:
    """Whether the user switched native code off (``BONDSIM_NATIVE=off``)."""
    return os.environ.get("BONDSIM_NATIVE", "").lower() in ("off", "0", "no", "false")


def _run(cmd: list[str]) -> None:
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")


def _level(text: str, optimise: bool) -> str:
    """The optimisation level of one translation unit (none above OPTIMISE_LINES)."""
    return "-O1" if optimise and text.count("\n") <= OPTIMISE_LINES else "-O0"


class Compilation:
    """Translation units compiled in the background as they are added (in parallel, one
    per core), then linked into one shared library.  ``extra``: further compiler and
    linker arguments."""

    def __init__(self, cc: str, extra: Sequence[str] = ()) -> None:
        self.cc, self.extra = cc, list(extra)
        self.folder = tempfile.TemporaryDirectory(prefix="bondsim-cc-")
        # (a pool per build: a process forked by a worker pool never inherits a pool whose thread it lacks)
        self.pool = ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="bondsim-cc")
        self.objects: list[str] = []
        self.jobs: list[Future] = []

    def add(self, text: str, optimise: bool = True) -> None:
        """Start compiling one translation unit (``optimise``: whether it is worth the optimiser)."""
        c_file = Path(self.folder.name) / f"unit{len(self.objects)}.c"
        c_file.write_text(text)
        self.objects.append(f"{c_file}.o")
        cmd = [self.cc, _level(text, optimise), "-fPIC", "-c", "-o", self.objects[-1], str(c_file)]
        self.jobs.append(self.pool.submit(_run, cmd))

    def link(self, target: Path) -> None:
        """Wait for every unit, link them into ``target`` (written atomically), clean up."""
        try:
            for job in self.jobs:
                job.result()
            so_file = Path(self.folder.name) / "library.so"
            _run([self.cc, "-shared", "-o", str(so_file), *self.objects, *self.extra, "-lm"])
            cache.write_atomic(target, so_file.read_bytes())
        finally:
            self.pool.shutdown()
            self.folder.cleanup()


def compile_library(
    source: str | Sequence[str],
    target: Path,
    cc: str,
    extra: Sequence[str] = (),
    optimise: Sequence[bool] | None = None,
) -> None:
    """Compile C ``source`` into the shared library ``target`` (written atomically).
    ``source`` may be several translation units: they are compiled in parallel,
    then linked.  ``extra``: further compiler and linker arguments.  ``optimise``:
    per unit, whether it is worth the optimiser (a unit above OPTIMISE_LINES never is)."""
    units = [source] if isinstance(source, str) else list(source)
    wanted = list(optimise) if optimise is not None else [True] * len(units)
    levels = [_level(text, w) for text, w in zip(units, wanted, strict=True)]
    if len(units) > 1:
        build = Compilation(cc, extra)
        # the costliest units first (-O1 costs several times -O0 per line): the last to start is a short one
        cost = [text.count("\n") * (3 if lv == "-O1" else 1) for lv, text in zip(levels, units, strict=True)]
        for k in sorted(range(len(units)), key=lambda k: -cost[k]):
            build.add(units[k], wanted[k])
        build.link(target)
        return
    with tempfile.TemporaryDirectory(prefix="bondsim-cc-") as tmp:
        so_file, c_file = Path(tmp) / "library.so", Path(tmp) / "unit0.c"
        c_file.write_text(units[0])
        _run([cc, levels[0], "-fPIC", "-shared", "-o", str(so_file), str(c_file), *extra, "-lm"])
        cache.write_atomic(target, so_file.read_bytes())


def load_library(name: str, source: str, cc: str, extra: Sequence[str] = (), cdef: str = "") -> Any:
    """The cffi library compiled from ``source``, kept in the code cache as ``name``
    with its sha256 beside it (a damaged copy is rebuilt, never loaded).  With the
    cache off it is built in a temporary folder, removed once loaded.  ``cdef``:
    the library's declarations (else those of a model library)."""
    f = declared(cdef) if cdef else ffi()
    folder = cache.cache_dir()
    if folder is None:
        with tempfile.TemporaryDirectory(prefix="bondsim-lib-") as tmp:
            compile_library(source, Path(tmp) / name, cc, extra)
            return f.dlopen(str(Path(tmp) / name))
    target, stamp = folder / name, folder / f"{name}.sha256"
    recorded = stamp.read_text().strip() if stamp.is_file() else None
    if not cache.verified_bytes(target, recorded):
        compile_library(source, target, cc, extra)
        cache.write_atomic(stamp, cache.sha256(target.read_bytes()))
    return f.dlopen(str(target))


def _strings(get: Callable) -> list[str]:
    """The NULL-terminated list of names a library function returns one by one."""
    f, out = ffi(), list[str]()
    while (name := get(len(out))) != f.NULL:
        out.append(f.string(name).decode())
    return out


class NativeCode:
    """The compiled library of one model, with Python-callable wrappers (a code backend).

    ``bind(p, z)`` returns the per-segment callables the solvers take:
    rhs(t, y, out), residual(t, y, yp, out), jacobian(t, y, out) (dense,
    row-major n×n) and indicators(t, y, out).
    """

    def __init__(self, path: Path, functions: dict, n: int):
        f = ffi()
        self.lib = f.dlopen(str(path))
        self.functions = functions  # looked up at call time: Input signals can be swapped
        names = self.callback_names = _strings(self.lib.bondsim_callback_name)
        self.output_names = _strings(self.lib.bondsim_output_name)
        self._values = np.empty(len(self.output_names))
        self.error: BaseException | None = None
        self.last_stats: dict = {}
        nnz = self.lib.bondsim_jacobian_nnz()
        self.colptr = np.array(f.unpack(self.lib.bondsim_jacobian_colptr(), n + 1), dtype=np.intc)
        self.rowind = np.array(f.unpack(self.lib.bondsim_jacobian_rowind(), max(nnz, 1))[:nnz], dtype=np.intc)
        self.jac_rows = self.rowind.astype(np.intp)
        self.jac_cols = np.repeat(np.arange(n), np.diff(self.colptr)).astype(np.intp)
        if names:

            def dispatch(k: int, n_args: int, args: Any) -> float:
                return float(self.functions[names[k]](*(args[i] for i in range(n_args))))

            def onerror(exc_type: type, exc_value: BaseException, tb: object) -> None:
                # a trial point outside a function's domain is NaN (the step is rejected);
                # anything else is a bug in the function, raised after the solver returns
                if not issubclass(exc_type, (ArithmeticError, ValueError)) and self.error is None:
                    self.error = exc_value

            self._callback = f.callback(
                "double(int, int, const double *)", dispatch, error=float("nan"), onerror=onerror
            )
            self.lib.bondsim_set_callback(self._callback)

    def values(self, t: float, y: np.ndarray, p: np.ndarray, z: np.ndarray) -> dict:
        """Every variable at one instant: {name: value} (NaN or inf where the
        modes make a value undefined)."""
        self._at_instant(self.lib.values, t, y, p, z, self._values)
        return dict(zip(self.output_names, self._values.tolist(), strict=True))

    def indicators(self, t: float, y: np.ndarray, p: np.ndarray, z: np.ndarray, out: np.ndarray) -> None:
        """Every event indicator at one instant into ``out`` (as the generated Python's)."""
        self._at_instant(self.lib.indicators, t, y, p, z, out)

    def _at_instant(
        self, function: Any, t: float, y: np.ndarray, p: np.ndarray, z: np.ndarray, out: np.ndarray
    ) -> None:
        """Call a library function of (t, y, p, z) -> out on numpy arrays."""
        f = ffi()
        fb, D = f.from_buffer, f.typeof("double[]")
        ys, zs = np.ascontiguousarray(y, dtype=float), np.ascontiguousarray(z, dtype=float)
        function(float(t), fb(D, ys), fb(D, p), fb(D, zs), fb(D, out))
        self.raise_pending()

    def raise_pending(self) -> None:
        """Raise an exception a called-back Python function raised during a solver run."""
        if self.error is not None:
            err, self.error = self.error, None
            raise err

    def bind(self, p: np.ndarray, z: np.ndarray) -> dict:
        """rhs or residual, jacobian (dense) and indicators with ``p`` and ``z`` bound."""
        f, lib = ffi(), self.lib
        fb, D = f.from_buffer, f.typeof("double[]")
        pp, zp = fb(D, p), fb(D, z)
        out: dict = {}
        try:
            f_rhs = lib.rhs
            out["rhs"] = lambda t, y, yp: f_rhs(t, fb(D, y), pp, zp, fb(D, yp))
        except (AttributeError, f.error):  # a DAE library has a residual instead
            f_res = lib.residual
            out["residual"] = lambda t, y, yp, res: f_res(t, fb(D, y), fb(D, yp), pp, zp, fb(D, res))
        f_jac, f_ind = lib.jacobian, lib.indicators
        values = np.empty(len(self.rowind))
        rows, cols = self.jac_rows, self.jac_cols

        def jacobian(t: float, y: np.ndarray, jj: np.ndarray) -> None:  # dense n×n from the compressed columns
            f_jac(t, fb(D, y), pp, zp, fb(D, values))
            jj[:, :] = 0.0
            jj[rows, cols] = values

        out["jacobian"] = jacobian
        # (pp and zp keep p and z alive as long as the callables hold them)
        out["indicators"] = lambda t, y, ev: f_ind(t, fb(D, y), pp, zp, fb(D, ev))
        return out
