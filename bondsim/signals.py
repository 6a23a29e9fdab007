"""Time signals for sources: sympy functions of t with numeric implementations.

A signal is a sympy Function applied to ``t`` whose numeric value comes from a
Python callable, a table (a C² cubic spline) or — for an :func:`Input` — from
``simulate(inputs={name: ...})``.  Its k-th time derivative is the signal
``name_d…d`` (k times ``_d``): the spline's derivative, a user-given
derivative, or for a bare callable a central difference (step h·max(1, |t|)
with h = 1e-5 s for the first and 1e-4 s for higher orders, each order
differenced once from the order below), so a prescribed position can be
differentiated by index reduction.
"""

from __future__ import annotations

import itertools

import numpy as np
import sympy

from .errors import ParameterError
from .symbols import t

_counter = itertools.count()
MAX_ORDER = 4  # highest derivative an implementation is prepared for


def derivative_name(name, order):
    return name + "_d" * order


def _unit(unit, order, arg_unit="s"):
    return unit if order == 0 else f"({unit})/({arg_unit})^{order}"


def _chain(name, unit, implementation, order=0, is_input=False, arg_unit="s"):
    """Function class ``name_d…d`` (``order`` derivatives) whose value is
    ``implementation(order)`` and whose fdiff is the next class of the chain.
    The argument is time by default; ``arg_unit`` declares another (a stroke)."""

    def fdiff(self, argindex=1):
        return _chain(name, unit, implementation, order + 1, is_input, arg_unit)(self.args[0])

    return type(
        derivative_name(name, order),
        (sympy.Function,),
        {
            "nargs": 1,
            "_imp_": staticmethod(implementation(order)),
            "fdiff": fdiff,
            "bondsim_unit": _unit(unit, order, arg_unit),
            "bondsim_arg_unit": arg_unit,
            "is_real": True,
            "bondsim_input": is_input,
            "bondsim_base": name,
            "bondsim_default": staticmethod(implementation),
        },
    )


def implementations(value, name):
    """order → callable of t for a number, a callable or a (times, values) table."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        c = float(value)
        return lambda k: (lambda tt: c + 0.0 * tt) if k == 0 else (lambda tt: 0.0 * tt)
    if callable(value):

        def of_order(k, f=value):
            for j in range(k):
                f = _central_difference(f, 1e-5 if j == 0 else 1e-4)
            return f

        return of_order
    if isinstance(value, (tuple, list)) and len(value) == 2:
        spline = _spline(value[0], value[1], name)
        return lambda k: _evaluator(spline.derivative(k) if k else spline)
    raise ParameterError(
        f"{name}: expected a number, a sympy expression of bondsim.t, a callable "
        f"or a (times, values) table, got {type(value).__name__}"
    )


def _central_difference(f, h):
    def df(tt):
        step = h * max(1.0, abs(float(tt)))
        return (f(tt + step) - f(tt - step)) / (2 * step)

    return df


def _spline(times, values, name):
    from scipy.interpolate import CubicSpline

    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    if times.ndim != 1 or times.shape != values.shape or len(times) < 2:
        raise ParameterError(f"table {name}: times and values must be 1-D arrays of equal length >= 2")
    if not np.all(np.diff(times) > 0) or not np.all(np.isfinite(values)):
        raise ParameterError(f"table {name}: times must increase strictly and values be finite")
    return CubicSpline(times, values, bc_type="natural", extrapolate=True)


def signal(f, unit, name=None, derivative=None):
    """A signal of t from a callable ``f(t)``; ``derivative`` (optional) is df/dt."""
    if not callable(f):
        raise ParameterError(f"signal {name}: expected a callable of time, got {f!r}")
    name = name or f"signal{next(_counter)}"
    base = implementations(f, name)
    impl = base if derivative is None else (lambda k: f if k == 0 else implementations(derivative, name)(k - 1))
    return _chain(name, unit, impl)(t)


def table(times, values, unit, name=None, arg=t, arg_unit="s"):
    """A signal from a measured table: a C² cubic spline (its derivatives are exact).
    A table of another quantity than time takes ``arg`` (a sympy expression) and its ``arg_unit``."""
    name = name or f"table{next(_counter)}"
    return _chain(name, unit, implementations((times, values), name), arg_unit=arg_unit)(arg)


def Input(name, unit, default=0.0):
    """A named input signal: its values are given per simulation with
    ``simulate(inputs={name: number | callable | (times, values)})`` without
    recompiling; ``default`` applies when a simulation gives none."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ParameterError(f"Input name {name!r} must be an identifier")
    return _chain(name, unit, implementations(default, name), is_input=True)(t)


def _evaluator(spline):
    """A float for a scalar time, an array for an array of times."""
    return lambda tt: float(spline(tt)) if np.isscalar(tt) else spline(tt)


def as_signal(value, unit, name):
    """Number → constant; sympy expression of t (or an Input) → itself;
    callable → signal; (times, values) pair → table."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return sympy.Float(value)
    if isinstance(value, sympy.Expr):
        return value
    if callable(value):
        return signal(value, unit, name)
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return table(value[0], value[1], unit, name)
    raise ParameterError(
        f"{name}: expected a number, a sympy expression of bondsim.t, a callable "
        f"or a (times, values) table, got {type(value).__name__}"
    )
