"""Native code for the solver's hot functions: right-hand side (or residual),
Jacobian and event indicators, printed as C99 and compiled by the system C
compiler.

Why: an implicit solver calls these functions hundreds of thousands of times
in a long run (a quasi-static strut test with thousands of stick–slip events),
and interpreted Python pays tens of microseconds per call for a strut — far
more for the Span reference EOS, whose 36 exponential terms enter every
pressure.  The same :class:`bondsim.codegen.Plan` that gives the Python code
is printed as C, so both compute the same sequence of operations.

* The compiler is ``$CC`` or ``cc``; the library lands in the code cache
  (bondsim.cache) next to the Python source, under the same model key, so a
  second compile() of the same model in any process only loads it.
* Implemented functions with a symbolic body (opaque EOS properties expose
  ``c_expression``) become static C functions; any other implemented function
  (tables, user callables, Input signals) is called back into Python.
* CVODE segments run in C as well, on these functions (bondsim.native_cvode).
* Without a compiler, or with ``BONDSIM_NATIVE=off``, models run on the
  generated Python code alone (same results to rounding, slower).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import numpy as np
import sympy
from sympy.printing.c import C99CodePrinter

from . import cache
from .codegen import Plan, _Emitter, _print

FORMAT = 3  # bump when the C generator's output changes
_STMT = "    const double {target} = {code};"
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
_ffi = None


def _get_ffi():
    global _ffi
    if _ffi is None:
        import cffi

        _ffi = cffi.FFI()
        _ffi.cdef(_CDEF)
    return _ffi


def compiler() -> str | None:
    """Path of the C compiler native code is built with, or None (then: Python only)."""
    if os.environ.get("BONDSIM_NATIVE", "").lower() in ("off", "0", "no", "false"):
        return None
    try:
        import cffi  # noqa: F401
    except ImportError:
        return None
    cc = os.environ.get("CC") or "cc"
    return shutil.which(cc) or shutil.which("gcc")


class _CPrinter(C99CodePrinter):
    """C99 printer that knows bondsim's implemented functions."""

    def __init__(self, static, callbacks):
        super().__init__()
        self.static, self.callbacks = static, callbacks  # shared with nested printers

    def _print_Piecewise(self, expr):
        # nested conditional expressions; a Piecewise without a True branch gives NaN
        out = "NAN"
        for value, cond in reversed(expr.args):
            if cond is sympy.true:
                out = self._print(value)
            else:
                out = f"(({self._print(cond)}) ? ({self._print(value)}) : ({out}))"
        return out

    def _print_Function(self, expr):
        if not hasattr(expr, "_imp_"):
            return super()._print_Function(expr)
        name = expr.func.__name__
        args = [self._print(a) for a in expr.args]
        body = getattr(expr.func, "c_expression", None)
        if body is not None:
            cname = "f_" + re.sub(r"\W", "_", name)
            if cname not in self.static:  # (a function its body calls is entered first: C order)
                text = _static_function(cname, body, self.static, self.callbacks)
                self.static[cname] = text
            return f"{cname}({', '.join(args)})"
        if name not in self.callbacks:
            self.callbacks.append(name)
        return f"_cb({self.callbacks.index(name)}, {len(args)}, (const double[]){{{', '.join(args)}}})"


_functions_printed: dict = {}  # C name -> source, within this process


def _static_function(cname, body, static, callbacks):
    """C source of an implemented function with a symbolic body.  The name of
    such a function carries a digest of its defining expressions (an opaque EOS
    property, see components.media.opaque), so its source is kept on disk by
    name and printed once per machine: printing Span's property derivatives
    takes seconds, and every model with that EOS needs the same ones."""
    if cname in _functions_printed:
        return _functions_printed[cname]
    folder = cache.cache_dir()
    path = folder / "functions" / f"{cname}.v{FORMAT}.c" if folder else None
    if path is not None and path.is_file():
        text = path.read_text()
    else:
        expr, args = body()
        names = {a: f"a{i}" for i, a in enumerate(args)}
        em = _Emitter(names, _CPrinter(static, callbacks), _STMT)
        em.emit("r", expr)
        params = ", ".join(f"double a{i}" for i in range(len(args)))
        text = f"static double {cname}({params})\n{{\n" + "\n".join(em.lines) + "\n    return r;\n}\n"
        if path is not None and "_cb(" not in text:  # a call-back index belongs to one model only
            try:
                cache.write_atomic(path, text)
            except OSError:
                pass
    if "_cb(" not in text:
        _functions_printed[cname] = text
    return text


def _c_string(text):
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _header(layout):
    lines = [f"    const double y{k} = y[{k}];" for k in range(len(layout.y))]
    lines += [f"    const double p{k} = p[{k}];" for k in range(len(layout.params))]
    lines += [f"    const double z{k} = z[{k}];" for k in range(len(layout.modes))]
    return lines


def c_source(plan: Plan) -> str:
    """C99 source of rhs (or residual), jacobian (compressed columns), indicators
    and values for ``plan``."""
    static, callbacks = {}, []
    printer = _CPrinter(static, callbacks)
    layout, names = plan.layout, plan.names
    fns = []
    em = plan.body(printer, plan.derivs + plan.residuals, _STMT)
    ret_f = [names[d] if d in names else _print(d, names, printer) for d in plan.derivs]
    if layout.tears:
        fns.append(
            "void residual(double t, const double *y, const double *yp, const double *p, "
            "const double *z, double *out)\n{"
        )
        fns += _header(layout) + em.lines
        fns += [f"    out[{k}] = yp[{k}] - ({d});" for k, d in enumerate(ret_f)]
        fns += [f"    out[{plan.n_states + k}] = {_print(r, names, printer)};" for k, r in enumerate(plan.residuals)]
    else:
        fns.append("void rhs(double t, const double *y, const double *p, const double *z, double *out)\n{")
        fns += _header(layout) + em.lines
        fns += [f"    out[{k}] = {d};" for k, d in enumerate(ret_f)]
    fns.append("}\n")
    # the Jacobian's non-zeros in compressed-column order (plan.csc); the solver scatters them
    # into a dense matrix or hands them to a sparse direct solver
    colptr, rowind, order = plan.csc()
    em = plan.jacobian_body(printer, _STMT)
    fns.append("void jacobian(double t, const double *y, const double *p, const double *z, double *out)\n{")
    fns += _header(layout) + em.lines
    for pos, (i, k) in enumerate(order):
        e = plan.rows[i].get(k, 0)
        fns.append(f"    out[{pos}] = {_print(sympy.sympify(e), plan.grad_names, printer)};")
    fns.append("}\n")
    fns.append(f"static const int jac_colptr[] = {{{', '.join(map(str, colptr))}}};")
    fns.append(f"static const int jac_rowind[] = {{{', '.join(map(str, rowind)) or '0'}}};")
    fns.append(f"int bondsim_jacobian_nnz(void) {{ return {len(order)}; }}")
    fns.append("const int *bondsim_jacobian_colptr(void) { return jac_colptr; }")
    fns.append("const int *bondsim_jacobian_rowind(void) { return jac_rowind; }\n")
    em, values = plan.indicator_code(printer, "(({active}) != 0) ? ({value}) : 1.0", _STMT)
    fns.append("void indicators(double t, const double *y, const double *p, const double *z, double *out)\n{")
    fns += _header(layout) + em.lines
    fns += [f"    out[{k}] = {value};" for k, value in enumerate(values)]
    fns.append("}\n")
    # every variable at one instant (event affects, initialisation), in the order of plan.outputs
    em = plan.body(printer, None, _STMT)
    fns.append("void values(double t, const double *y, const double *p, const double *z, double *out)\n{")
    fns += _header(layout) + em.lines
    for k, expr in enumerate(plan.outputs.values()):
        value = names[expr] if expr in names else _print(sympy.sympify(expr), names, printer)
        fns.append(f"    out[{k}] = {value};")
    fns.append("}\n")
    fns.append("static const char *output_names[] = {" + "".join(f"{_c_string(o)}, " for o in plan.outputs) + "0};")
    fns.append("const char *bondsim_output_name(int k) { return output_names[k]; }\n")
    head = [
        "/* generated by bondsim from the reduced model; do not edit */",
        "#include <math.h>",
        "#include <stdbool.h>",
        "#include <string.h>",
        "",
        "typedef double (*bondsim_cb)(int, int, const double *);",
        "static bondsim_cb cb_python = 0;",
        "void bondsim_set_callback(bondsim_cb f) { cb_python = f; }",
        "static double _cb(int k, int n, const double *a) { return cb_python ? cb_python(k, n, a) : NAN; }",
        "static const char *cb_names[] = {" + "".join(f"{_c_string(c)}, " for c in callbacks) + "0};",
        "const char *bondsim_callback_name(int k) { return cb_names[k]; }",
        "",
    ]
    return "\n".join(head + [s for s in static.values()] + fns) + "\n"


#: Above this many lines of C the optimiser is switched off: gcc -O1 needs 19 s for the 41000
#: lines of a 1000-mass chain, -O0 1.6 s, and a model that large spends its time in linear algebra.
OPTIMISE_LINES = 10000


def _compile(source: str, target: Path, cc: str, extra=()) -> None:
    with tempfile.TemporaryDirectory(prefix="bondsim-cc-") as tmp:
        c_file, so_file = Path(tmp) / "model.c", Path(tmp) / "model.so"
        c_file.write_text(source)
        level = "-O1" if source.count("\n") <= OPTIMISE_LINES else "-O0"
        cmd = [cc, level, "-fPIC", "-shared", "-o", str(so_file), str(c_file), *extra, "-lm"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
        cache.write_atomic(target, so_file.read_bytes())


def _strings(get):
    """The NULL-terminated list of names a library function returns one by one."""
    ffi, out = _get_ffi(), []
    while (name := get(len(out))) != ffi.NULL:
        out.append(ffi.string(name).decode())
    return out


class NativeCode:
    """The compiled library of one model, with Python-callable wrappers.

    ``bind(p, z)`` returns the per-segment callables the solvers take:
    rhs(t, y, out), residual(t, y, yp, out), jacobian(t, y, out) (dense,
    row-major n×n) and indicators(t, y, out).
    """

    def __init__(self, path: Path, functions: dict, n: int):
        ffi = _get_ffi()
        self.lib = ffi.dlopen(str(path))
        self.functions = functions  # looked up at call time: Input signals can be swapped
        names = self.callback_names = _strings(self.lib.bondsim_callback_name)
        self.output_names = _strings(self.lib.bondsim_output_name)
        self._values = np.empty(len(self.output_names))
        self.error = None
        nnz = self.lib.bondsim_jacobian_nnz()
        self.colptr = np.array(ffi.unpack(self.lib.bondsim_jacobian_colptr(), n + 1), dtype=np.intc)
        self.rowind = np.array(ffi.unpack(self.lib.bondsim_jacobian_rowind(), max(nnz, 1))[:nnz], dtype=np.intc)
        self.jac_rows = self.rowind.astype(np.intp)
        self.jac_cols = np.repeat(np.arange(n), np.diff(self.colptr)).astype(np.intp)
        if names:

            def dispatch(k, n_args, args):
                return float(self.functions[names[k]](*(args[i] for i in range(n_args))))

            def onerror(exc_type, exc_value, tb):
                # a trial point outside a function's domain is NaN (the step is rejected);
                # anything else is a bug in the function, raised after the solver returns
                if not issubclass(exc_type, (ArithmeticError, ValueError)) and self.error is None:
                    self.error = exc_value

            self._callback = ffi.callback(
                "double(int, int, const double *)", dispatch, error=float("nan"), onerror=onerror
            )
            self.lib.bondsim_set_callback(self._callback)

    def values(self, t, y, p, z):
        """Every variable at one instant: {name: value} (NaN or inf where the
        modes make a value undefined)."""
        ffi = _get_ffi()
        fb, D = ffi.from_buffer, ffi.typeof("double[]")
        self.lib.values(
            float(t),
            fb(D, np.ascontiguousarray(y, dtype=float)),
            fb(D, p),
            fb(D, np.ascontiguousarray(z, dtype=float)),
            fb(D, self._values),
        )
        self.raise_pending()
        return dict(zip(self.output_names, self._values.tolist(), strict=False))

    def raise_pending(self):
        """Raise an exception a called-back Python function raised during a solver run."""
        if self.error is not None:
            err, self.error = self.error, None
            raise err

    def bind(self, p, z):
        ffi, lib = _get_ffi(), self.lib
        fb, D = ffi.from_buffer, ffi.typeof("double[]")
        pp, zp = fb(D, p), fb(D, z)
        out = {}
        try:
            f_rhs = lib.rhs
            out["rhs"] = lambda t, y, yp: f_rhs(t, fb(D, y), pp, zp, fb(D, yp))
        except AttributeError:  # a DAE library has a residual instead
            f_res = lib.residual
            out["residual"] = lambda t, y, yp, res: f_res(t, fb(D, y), fb(D, yp), pp, zp, fb(D, res))
        f_jac, f_ind = lib.jacobian, lib.indicators
        values = np.empty(len(self.rowind))
        rows, cols = self.jac_rows, self.jac_cols

        def jacobian(t, y, jj):  # dense n×n (row-major) from the compressed-column values
            f_jac(t, fb(D, y), pp, zp, fb(D, values))
            jj[:, :] = 0.0
            jj[rows, cols] = values

        out["jacobian"] = jacobian
        # (pp and zp keep p and z alive as long as the callables hold them)
        out["indicators"] = lambda t, y, ev: f_ind(t, fb(D, y), pp, zp, fb(D, ev))
        return out


_warned = False


def build(key: str, plan_factory, functions: dict, n: int) -> NativeCode | None:
    """Load the model's library from the cache or compile it; None if no compiler
    is available or compiling fails (with a warning: the model runs in Python)."""
    global _warned
    cc = compiler()
    if cc is None:
        return None
    folder = cache.cache_dir()
    name = f"{key}.native{FORMAT}.so"
    target = folder / name if folder else None
    try:
        if target is None or not target.is_file():
            source = c_source(plan_factory())
            if target is None:
                tmp = tempfile.mkdtemp(prefix="bondsim-native-")
                target = Path(tmp) / name
            else:  # the source is kept beside the library, for reading
                cache.write_atomic(folder / f"{key}.native{FORMAT}.c", source)
            _compile(source, target, cc)
        return NativeCode(target, functions, n)
    except (OSError, RuntimeError) as exc:
        if not _warned:
            warnings.warn(f"bondsim: native code unavailable ({exc}); using generated Python code", stacklevel=3)
            _warned = True
        return None
