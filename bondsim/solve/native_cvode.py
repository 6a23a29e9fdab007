"""CVODE segments in C: the driver ``cvode_driver.c`` integrates one smooth
segment of an ODE model with SUNDIALS CVODE on the model's native functions
(bondsim.codegen), so no Python runs per right-hand side, Jacobian or
indicator evaluation — only once per segment, i.e. per event.

A torn DAE runs there too, in its states: the driver solves the torn unknowns
inside every evaluation by Newton's method on the library's residual and
Jacobian, as :class:`bondsim.solve.torn.TornODE` does in Python (the same
iteration limit and tolerance, passed in), and returns the whole solver vector,
torn unknowns filled, at every output and event.

The driver is compiled once per machine (into the code cache) against the
SUNDIALS libraries that scikit-sundae ships: they are found among the
libraries the process has loaded after importing scikit-sundae, and the
build's index type comes from scikit-sundae's configuration.  Where any of
that is missing, :func:`cvode_driver` returns None and the solver path uses
scikit-sundae's Python interface instead.
"""

from __future__ import annotations

import hashlib
import re
import threading
import warnings
import weakref
from pathlib import Path

import numpy as np

from ..codegen.build import compiler, load_library
from ..codegen.build import ffi as ffi_
from .segment import Segment, SegmentFailed, SegmentTask
from .torn import NEWTON_CONTRACTION, NEWTON_ITERATIONS, NEWTON_TOLERANCE

_DRIVER_CDEF = """
int bondsim_cvode_segment(int n, int n_states, void *rhs, void *residual, void *jac, void *ind, int n_roots,
                          const int *directions, const double *p, const double *z, double t0, const double *y0,
                          int n_out, const double *t_out, double rtol, const double *atol, double max_step,
                          long max_steps, int max_order, int nnz, const int *colptr, const int *rowind, int sparse,
                          const double *newton, double *t_res, double *y_res, int *n_res, double *t_root,
                          double *y_root, int *roots_found, long *stats);
void bondsim_values_rows(void *values, int n_rows, const double *t, const double *y, int n, const double *p,
                         const double *z, int z_stride, double *out, int width);
"""
_SUNDIALS_PARTS = (
    "core",
    "cvode",
    "nvecserial",
    "sunmatrixdense",
    "sunlinsoldense",
    "sunmatrixsparse",
    "sunlinsolsuperlumt",
)
#: CVODE's return flags for a failed integration (cvode.h); other negative flags (bad input) fall
#: back to scikit-sundae's interface
_FAILURES = {
    -1: "too much work (max_num_steps steps taken before the next output)",
    -2: "too much accuracy requested",
    -3: "error test failures at the minimum step",
    -4: "corrector convergence failures at the minimum step",
    -6: "the linear solver setup failed",
    -7: "the linear solver failed",
    -8: "the right-hand side failed",
    -10: "repeated recoverable right-hand side errors (non-finite values)",
}
#: the driver's first five statistics (then a torn DAE's Newton residuals and Jacobians)
_CVODE_STATS = ("nfev", "nsteps", "njev", "netfails", "nncfails")
_driver = None  # (ffi, lib) once built, False if it cannot be
_build_lock = threading.Lock()  # one build, even when the first simulations start in several threads


def _sundials_libraries():
    """Paths of the SUNDIALS libraries scikit-sundae loaded into this process, and
    the index C type of that build; None where they cannot be found."""
    import sksundae._cy_common as common
    import sksundae._cy_cvode  # noqa: F401  (loads the libraries)

    config = common.config
    if not str(config.get("SUNDIALS_VERSION", "")).startswith("7.") or config.get("SUNDIALS_FLOAT_TYPE") != "double":
        return None
    index = config.get("SUNDIALS_INT_TYPE")
    if index not in ("int", "long int", "int64_t", "int32_t"):
        return None
    found = {}
    try:
        maps = Path("/proc/self/maps").read_text().splitlines()
    except OSError:
        return None
    for line in maps:
        path = line.split()[-1] if line.split() else ""
        name = Path(path).name
        for part in _SUNDIALS_PARTS:  # libsundials_cvode.so.7, libsundials_cvode-cf29dc23.so.7.9.0, ...
            if re.match(rf"libsundials_{part}[-.].*so", name):
                found.setdefault(part, path)
    if set(found) != set(_SUNDIALS_PARTS):
        return None
    return [found[p] for p in _SUNDIALS_PARTS], index


def _one_thread(folders: set[str]) -> None:
    """SuperLU_MT factors through the OpenBLAS and OpenMP runtime bundled with SUNDIALS, which
    start a thread per core: on a busy machine (another process, a parallel sweep) those threads
    wait for each other and the sparse solve ran 10–383x slower than the dense one.  One thread
    (benchmarks/sparse_chain.py); only the libraries bundled with SUNDIALS are touched."""
    from threadpoolctl import ThreadpoolController

    for lib in ThreadpoolController().lib_controllers:
        if str(Path(lib.filepath).parent) in folders:
            lib.set_num_threads(1)


def cvode_driver():
    """(ffi, lib) of the C CVODE segment driver, built once per machine; None
    when SUNDIALS' libraries or a compiler are not available (then CVODE runs
    through scikit-sundae's Python interface)."""
    if _driver is not None:
        return _driver or None
    with _build_lock:
        return _build_driver()


def _build_driver():
    global _driver
    if _driver is not None:
        return _driver or None
    _driver = False
    cc = compiler()
    found = _sundials_libraries() if cc else None
    if found is None:
        return None
    libs, index = found
    source = (Path(__file__).parent.parent / "cvode_driver.c").read_text()
    digest = hashlib.sha256("\0".join([source, index, *libs]).encode()).hexdigest()[:16]
    flags = [f"-DSUNINDEX={index}", *libs, *sorted({f"-Wl,-rpath,{Path(p).parent}" for p in libs})]
    try:  # (kept in the code cache, verified by its sha256; with the cache off, no folder is left behind)
        _driver = (ffi_(), load_library(f"cvode_driver.{digest}.so", source, cc, flags, _DRIVER_CDEF))
        _one_thread({str(Path(p).parent) for p in libs})
    except (OSError, RuntimeError) as exc:
        warnings.warn(f"bondsim: CVODE driver unavailable ({exc}); using scikit-sundae's interface", stacklevel=2)
        return None
    return _driver


def runs_in_c(model) -> bool:
    """Whether the CVODE segments of a compiled model run in C: it has a native library and the
    driver is available."""
    return getattr(model.code, "native", None) is not None and cvode_driver() is not None


# compiled library -> its function pointers and Jacobian pattern as C arguments (forgotten with the library)
_static_args: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _model_arguments(ffi, native, torn: bool) -> tuple:
    """(rhs or residual, jacobian, indicators, nnz, colptr, rowind) of a compiled library as the driver
    takes them (an ODE's library has rhs, a torn DAE's residual); built once per library, not once per
    segment (a stick-slip run has thousands of segments)."""
    args = _static_args.get(native)
    if args is None:
        lib, fb = native.lib, ffi.from_buffer
        first = lib.residual if torn else lib.rhs
        casts = (ffi.cast("void *", first), ffi.cast("void *", lib.jacobian), ffi.cast("void *", lib.indicators))
        pattern = (ffi.cast("int *", fb(native.colptr)), ffi.cast("int *", fb(native.rowind)))
        args = _static_args[native] = (*casts, len(native.rowind), *pattern)
    return args


_values_function: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # library -> its values as void *


def values_rows(native, t: np.ndarray, y: np.ndarray, p: np.ndarray, z: np.ndarray, out: np.ndarray) -> bool:
    """Every variable at the instants t [s] with the states y (rows) under p and the modes z (one
    row per instant, or one vector for all) into the leading columns of the rows of ``out``, in one
    C loop over the library's ``values`` (a run's result table: hundreds of instants, thousands of
    pieces in a stick-slip run); False when the driver is unavailable (nothing is written)."""
    driver = cvode_driver()
    if driver is None:
        return False
    ffi, drv = driver
    fb, D = ffi.from_buffer, ffi.typeof("double[]")
    values = _values_function.get(native)
    if values is None:
        values = _values_function[native] = ffi.cast("void *", native.lib.values)
    t, y = np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(y, dtype=float)
    z = np.ascontiguousarray(z, dtype=float)
    z_stride = z.shape[1] if z.ndim == 2 else 0
    assert out.flags.c_contiguous and out.shape[0] == len(t) == y.shape[0] and (z.ndim == 1 or len(z) == len(t))
    drv.bondsim_values_rows(
        values, len(t), fb(D, t), fb(D, y), y.shape[1], fb(D, p), fb(D, z), z_stride, fb(D, out), out.shape[1]
    )
    return True


_newton_args: list = []  # [the C array of torn.py's Newton constants], made once


def _newton(ffi):
    """torn.py's Newton iteration limit, tolerance and contraction as the driver's ``const double *``."""
    if not _newton_args:
        _newton_args.append(ffi.new("double[3]", [NEWTON_ITERATIONS, NEWTON_TOLERANCE, NEWTON_CONTRACTION]))
    return _newton_args[0]


_direction_args: dict[tuple[int, ...], tuple] = {}  # watched directions -> (C array, its int pointer)


def _directions(ffi, directions: list[int]):
    """The indicators' watched directions as the driver's ``const int *`` (one array per list of them)."""
    key = tuple(directions)
    found = _direction_args.get(key)
    if found is None:
        array = ffi.new("int[]", list(key) or [0])
        found = _direction_args[key] = (array, ffi.cast("int *", array))
    return found[1]


def segment(task: SegmentTask) -> Segment | None:
    """One CVODE segment in C (cvode_driver.c) of an ODE, or of a torn DAE in its states (whole
    vectors returned); None when the driver is unavailable or refuses the input (scikit-sundae's
    interface runs it then); SegmentFailed where CVODE fails."""
    driver = cvode_driver()
    if driver is None or task.native is None or task.n_states == 0:
        return None
    ffi, drv = driver
    fb, D = ffi.from_buffer, ffi.typeof("double[]")
    n, ns, m, nr = task.n, task.n_states, len(task.t_out), task.n_indicators
    first, jac, ind, nnz, colptr, rowind = _model_arguments(ffi, task.native, ns < n)
    rhs, residual = (ffi.NULL, first) if ns < n else (first, ffi.NULL)
    t_res, y_res, y_root = np.empty(m), np.empty((m, n)), np.empty(n)
    roots, n_res = ffi.new("int[]", max(nr, 1)), ffi.new("int *")  # (zeroed)
    t_root, stats = ffi.new("double *"), ffi.new("long[7]")
    opt = task.options
    rtol, atol = opt.tolerance_vector(ns)
    flag = drv.bondsim_cvode_segment(
        n,
        ns,
        rhs,
        residual,
        jac,
        ind,
        nr,
        _directions(ffi, task.directions),
        fb(D, task.p),
        fb(D, task.z),
        float(task.t0),
        fb(D, np.ascontiguousarray(task.y0, dtype=float)),
        m,
        fb(D, np.ascontiguousarray(task.t_out, dtype=float)),
        rtol,
        fb(D, atol),
        float(opt.max_step),
        int(opt.max_num_steps),
        int(opt.max_order or 0),
        nnz,
        colptr,
        rowind,
        int(opt.sparse),
        _newton(ffi),
        fb(D, t_res),
        fb(D, y_res),
        n_res,
        t_root,
        fb(D, y_root),
        roots,
        stats,
    )
    task.native.raise_pending()
    return _segment(flag, n_res[0], t_res, y_res, float(t_root[0]), y_root, [roots[i] for i in range(nr)], stats)


def _segment(
    flag: int, k: int, t_res: np.ndarray, y_res: np.ndarray, t_root: float, y_root: np.ndarray, roots: list, stats
) -> Segment | None:
    """The driver's answer as a Segment: ``k`` outputs reached, the root (or where CVODE failed:
    SegmentFailed); None for a flag that refuses the input."""
    counts = dict(zip(_CVODE_STATS, list(stats), strict=False))
    if stats[5]:  # a torn DAE's Newton solves
        counts.update(newton_residuals=stats[5], newton_jacobians=stats[6])
    counts["c_segments"] = 1
    if flag in _FAILURES:  # the integration itself failed: no point in repeating it elsewhere
        message = f"CVODE failed at t = {t_root:.9g} s: {_FAILURES[flag]} (flag {flag})"
        raise SegmentFailed(message, t_root, y_root, Segment(t_res[:k], y_res[:k], stats=counts))
    if flag < 0:
        return None
    if flag == 2:
        fired = [(i, 1 if root > 0 else -1) for i, root in enumerate(roots) if root]
        return Segment(t_res[:k], y_res[:k], fired, t_root, y_root, counts)
    return Segment(t_res[:k], y_res[:k], stats=counts)
