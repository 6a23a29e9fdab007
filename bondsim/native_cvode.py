"""CVODE segments in C: the driver ``cvode_driver.c`` integrates one smooth
segment of an ODE model with SUNDIALS CVODE on the model's native functions
(bondsim.native), so no Python runs per right-hand side, Jacobian or
indicator evaluation — only once per segment, i.e. per event.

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
import warnings
from pathlib import Path

import numpy as np

from .codegen.build import NativeCode, compiler, load_library
from .codegen.build import ffi as ffi_

_DRIVER_CDEF = """
int bondsim_cvode_segment(int n, void *rhs, void *jac, void *ind, int n_roots, const int *directions,
                          const double *p, const double *z, double t0, const double *y0, int n_out,
                          const double *t_out, double rtol, double atol, double max_step, long max_steps,
                          int max_order, int nnz, const int *colptr, const int *rowind, int sparse,
                          double *t_res, double *y_res, int *n_res, double *t_root,
                          double *y_root, int *roots_found, long *stats);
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
_driver = None  # (ffi, lib) once built, False if it cannot be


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


def cvode_driver():
    """(ffi, lib) of the C CVODE segment driver, built once per machine; None
    when SUNDIALS' libraries or a compiler are not available (then CVODE runs
    through scikit-sundae's Python interface)."""
    global _driver
    if _driver is not None:
        return _driver or None
    _driver = False
    cc = compiler()
    found = _sundials_libraries() if cc else None
    if found is None:
        return None
    libs, index = found
    source = (Path(__file__).with_name("cvode_driver.c")).read_text()
    digest = hashlib.sha256("\0".join([source, index, *libs]).encode()).hexdigest()[:16]
    flags = [f"-DSUNINDEX={index}", *libs, *sorted({f"-Wl,-rpath,{Path(p).parent}" for p in libs})]
    try:  # (kept in the code cache, verified by its sha256; with the cache off, no folder is left behind)
        _driver = (ffi_(), load_library(f"cvode_driver.{digest}.so", source, cc, flags, _DRIVER_CDEF))
    except (OSError, RuntimeError) as exc:
        warnings.warn(f"bondsim: CVODE driver unavailable ({exc}); using scikit-sundae's interface", stacklevel=2)
        return None
    return _driver


def cvode_segment(
    native: NativeCode, p, z, t0, y0, t_out, rtol, atol, max_step, max_steps, max_order, directions, sparse=False
):
    """One CVODE segment in C (see cvode_driver.c) over the output times
    ``t_out`` (> t0, the last one the end): (output times, states, fired
    [(indicator, ±1)] or None, root time, root state) as the solver path
    expects; None when the driver is unavailable or CVODE fails (the caller
    then steps through scikit-sundae, which diagnoses the failure)."""
    driver = cvode_driver()
    if driver is None:
        return None
    ffi, drv = driver
    fb, D = ffi.from_buffer, ffi.typeof("double[]")
    n, m, nr = len(y0), len(t_out), len(directions)
    y0 = np.ascontiguousarray(y0, dtype=float)
    t_out = np.ascontiguousarray(t_out, dtype=float)
    t_res, y_res, y_root = np.empty(m), np.empty((m, n)), np.empty(n)
    dirs, roots = np.asarray(directions, dtype=np.intc), np.zeros(max(nr, 1), dtype=np.intc)
    n_res, t_root, stats = ffi.new("int *"), ffi.new("double *"), ffi.new("long[3]")
    lib = native.lib
    flag = drv.bondsim_cvode_segment(
        n,
        ffi.cast("void *", lib.rhs),
        ffi.cast("void *", lib.jacobian),
        ffi.cast("void *", lib.indicators),
        nr,
        ffi.cast("int *", fb(dirs)),
        fb(D, p),
        fb(D, z),
        float(t0),
        fb(D, y0),
        m,
        fb(D, t_out),
        float(rtol),
        float(atol),
        float(max_step),
        int(max_steps),
        int(max_order or 0),
        len(native.rowind),
        ffi.cast("int *", fb(native.colptr)),
        ffi.cast("int *", fb(native.rowind)),
        int(sparse),
        fb(D, t_res),
        fb(D, y_res),
        n_res,
        t_root,
        fb(D, y_root),
        ffi.cast("int *", fb(roots)),
        stats,
    )
    native.raise_pending()
    native.last_stats = {"nfev": stats[0], "nsteps": stats[1], "njev": stats[2]}
    k = n_res[0]
    if flag == 2:
        fired = [(i, int(np.sign(d))) for i, d in enumerate(roots[:nr]) if d != 0]
        return t_res[:k], y_res[:k], fired, float(t_root[0]), y_root
    if flag < 0:
        return None
    return t_res[:k], y_res[:k], None, None, None
