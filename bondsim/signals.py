"""Time signals for sources: sympy functions of t with numeric implementations.

A signal is a sympy Function applied to ``t`` whose numeric value comes from a
Python callable or a table (a cubic spline).  Its time derivative is again a
signal (the spline's derivative, a user-given derivative, or — for a bare
callable — a central difference), so a prescribed position can be
differentiated by index reduction.
"""
from __future__ import annotations

import itertools

import numpy as np
import sympy

from .errors import ParameterError
from .symbols import t

_counter = itertools.count()


def _make(name, impl, unit, derivative_factory):
    def fdiff(self, argindex=1):
        return derivative_factory()(self.args[0])

    cls = type(name, (sympy.Function,), {"nargs": 1, "_imp_": staticmethod(impl), "fdiff": fdiff,
                                         "bondsim_unit": unit, "is_real": True})
    return cls


def signal(f, unit, name=None, derivative=None, _order=0, _h=None):
    """A signal function of t from a callable ``f(t) -> float``.

    ``derivative`` is an optional callable for df/dt; without it the derivative
    is a central difference with step ``1e-6`` s (scaled), documented as such.
    Returns the sympy expression ``signal(t)``.
    """
    if not callable(f):
        raise ParameterError(f"signal {name}: expected a callable of time, got {f!r}")
    name = name or f"signal{next(_counter)}"
    h = _h or 1e-6

    def deriv_factory():
        if derivative is not None:
            g = derivative
        else:
            def g(tt, f=f):
                return (f(tt + h) - f(tt - h)) / (2 * h)
        return _make(f"{name}_d", g, f"({unit})/s", lambda: deriv_factory2(g))

    def deriv_factory2(g):
        def gg(tt):
            return (g(tt + h) - g(tt - h)) / (2 * h)
        return _make(f"{name}_dd", gg, f"({unit})/s^2", lambda: deriv_factory2(gg))

    return _make(name, f, unit, deriv_factory)(t)


def table(times, values, unit, name=None):
    """A signal from a measured table: a C² cubic spline (its derivatives are exact)."""
    from scipy.interpolate import CubicSpline

    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    if times.ndim != 1 or times.shape != values.shape or len(times) < 2:
        raise ParameterError(f"table {name}: times and values must be 1-D arrays of equal length >= 2")
    if not np.all(np.diff(times) > 0) or not np.all(np.isfinite(values)):
        raise ParameterError(f"table {name}: times must increase strictly and values be finite")
    spline = CubicSpline(times, values, bc_type="natural", extrapolate=True)
    name = name or f"table{next(_counter)}"

    def build(sp, order):
        suffix = "_d" * order
        u = unit if order == 0 else f"({unit})/s^{order}"
        return _make(f"{name}{suffix}", lambda tt, sp=sp: float(sp(tt)) if np.isscalar(tt) else sp(tt),
                     u, lambda: build(sp.derivative(), order + 1))

    return build(spline, 0)(t)


def as_signal(value, unit, name):
    """Number → constant; sympy expression of t → itself; callable → signal;
    (times, values) pair → table."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return sympy.Float(value)
    if isinstance(value, sympy.Expr):
        return value
    if callable(value):
        return signal(value, unit, name)
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return table(value[0], value[1], unit, name)
    raise ParameterError(f"{name}: expected a number, a sympy expression of bondsim.t, a callable "
                         f"or a (times, values) table, got {type(value).__name__}")
