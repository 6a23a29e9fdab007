"""Initialisation: consistent algebraic unknowns, modes, initial equations, equilibrium.

Order at the start of a run: the relation modes from the indicator signs (with
the torn unknowns made consistent at every try), the components' start rules,
then the initial equations and, on request, static equilibrium.

Initial equations (``Component.initial_equations()``) are solved together with
the algebraic consistency: each frees one state that ``initial=`` did not give,
chosen by a structural matching of equations to the states they depend on
(bondsim.solve.matching); those states become unknowns of one Newton solve, with
their start values as guesses.  An equation left without a free state must hold
at the given values, or it is a ParameterError naming it and the values.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.optimize

from ..errors import ParameterError, SimulationError, StructureError
from .assemble import InstantReader
from .events import indicator_values
from .matching import InitialEquations, prepared

NEWTON_XTOL = 1e-13


def start_vector(model: Any, initial: dict) -> tuple[np.ndarray, dict]:
    """The solver vector at the start and {state: value} given (``model.initial_assignment``);
    a state without a start value because it is the position of an unconnected port (a chamber
    housing nothing holds) is a StructureError naming the component and the port."""
    try:
        return model.initial_assignment(initial)
    except ParameterError as exc:
        loose = unconnected_ports(model)
        missing = [s for s in model.states if model.flat.variables[s].start is None and s not in initial]
        held = {s: s.rsplit(".", 1)[0] for s in missing if s.rsplit(".", 1)[0] in loose}
        if not held:
            raise
        ports = sorted(set(held.values()))
        named = ", ".join(f"{port} ({loose[port].name} port of {port.rsplit('.', 1)[0]})" for port in ports)
        raise StructureError(
            f"{named} {'is' if len(ports) == 1 else 'are'} not connected: nothing holds or moves it, so "
            f"{sorted(held)} has no initial value; connect the port (e.g. to a Fixed) or give its position "
            "in initial={...}",
            variables=sorted(held),
        ) from exc


def unconnected_ports(model: Any) -> dict[str, Any]:
    """{port path: domain} of every port of the model's components that no connection joins."""
    components = model.flat.components.values()
    joined = {port.path for component in components for connection in component.connections for port in connection}
    return {
        port.path: port.domain
        for component in components
        for port in component.ports.values()
        if port.path not in joined
    }


def check_initial_ranges(model: Any, given: dict) -> None:
    """A value given in ``initial=`` outside its variable's declared range (a gas temperature
    below the validity of its EOS) is a ParameterError naming the component and the value."""
    for name, value in given.items():
        info = model.flat.variables.get(name)
        if info is None:
            continue
        below = info.min is not None and value < info.min
        above = info.max is not None and value > info.max
        if below or above:
            component = name.rsplit(".", 1)[0] if "." in name else "the model"
            lo = "-inf" if info.min is None else f"{info.min:.6g}"
            hi = "inf" if info.max is None else f"{info.max:.6g}"
            raise ParameterError(
                f"initial value of {name} = {value:.6g} {info.unit} ({component}: {info.description}) "
                f"is outside its valid range [{lo}, {hi}] {info.unit}"
            )


def newton(run: Any, t: float, y: np.ndarray, z: np.ndarray, unknown: list[int], rows: str, xtol: float):
    """Newton (scipy hybr) for the entries ``unknown`` of y so that the same rows of the
    model's derivative/residual vector vanish (``rows``: "rhs" for f(y), "residual" for
    the DAE residual at y' = 0); the Jacobian comes from the generated code.
    Returns (y, scipy result)."""
    y = np.array(y, dtype=float)
    n = len(y)
    out, jac, zero = np.zeros(n), np.zeros((n, n)), np.zeros(n)
    fns = (run.model.code.native or run.model.code).bind(run.p, z)  # NaN outside the model's domain
    rhs, residual, jacobian = fns.get("rhs"), fns.get("residual"), fns["jacobian"]

    def fun(x):
        y[unknown] = x
        if rows == "rhs":
            rhs(t, y, out)
        else:
            residual(t, y, zero, out)
        return out[unknown].copy()

    def fjac(x):
        y[unknown] = x
        jacobian(t, y, jac)
        return jac[np.ix_(unknown, unknown)].copy()

    x0 = y[unknown].copy()
    sol = scipy.optimize.root(fun, x0, jac=fjac, method="hybr", options={"xtol": xtol})
    if not sol.success and np.all(np.isfinite(sol.x)):
        sol.success = _polished(fun, fjac, sol, x0)
    if sol.success and np.all(np.isfinite(sol.x)):
        y[unknown] = sol.x
    return y, sol


def _polished(fun, fjac, sol, x0) -> bool:
    """hybr judges progress relative to the unknowns and by the fall of the residual, so it gives
    up at a root it has in fact reached: one near zero (a force that vanishes at contact), or one
    whose residual is already at round-off (its last ten steps cannot improve on 1e-16): accept
    when Newton steps from its answer are negligible against the size of the unknowns (at the
    start or the answer)."""
    x = sol.x.copy()
    size = np.maximum(np.abs(x), np.abs(x0))
    for _ in range(3):
        try:
            step = np.linalg.solve(fjac(x), -fun(x))
        except np.linalg.LinAlgError:
            return False
        if not np.all(np.isfinite(step)):
            return False
        x = x + step
        if np.all(np.abs(step) <= 1e-8 * size + 1e-300):
            sol.x = x
            return True
    return False


def consistent_tears(run: Any, t: float, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Solve the torn residuals for the algebraic unknowns at fixed states."""
    ns, nt = run.n_states, run.n_tears
    if nt == 0:
        return y
    y, sol = newton(run, t, y, z, list(range(ns, ns + nt)), "residual", NEWTON_XTOL)
    if not sol.success or not np.all(np.isfinite(sol.x)):
        names = run.tear_names
        raise SimulationError(
            f"t = {t:.6g} s: cannot make the algebraic unknowns {names} consistent: {sol.message}"
            + _loose_ports_hint(run.model, names),
            t,
            names,
        )
    return y


def _loose_ports_hint(model: Any, names: list[str]) -> str:
    """A note naming the unconnected ports of the components that own ``names``: an unconnected
    port has zero through variable (a chamber wall nothing pushes makes its pressure zero)."""
    owners = {name.rsplit(".", 1)[0] for name in names if "." in name}
    loose = {port: domain for port, domain in unconnected_ports(model).items() if port.rsplit(".", 1)[0] in owners}
    if not loose:
        return ""
    ports = ", ".join(f"{port} ({port}.{domain.through} = 0)" for port, domain in sorted(loose.items()))
    return f"; these ports are not connected, so nothing acts on them: {ports}"


def initial_modes(run: Any, t: float, y: np.ndarray, overrides: dict | None = None):
    """Relation modes from the indicator signs at the start (iterated to a fixed point);
    component modes from their declared initial values or ``overrides`` {name: value}.
    Returns (modes, consistent y)."""
    model = run.model
    z = model.initial_mode_vector()
    for name, value in (overrides or {}).items():
        z[model.mode_position[name]] = float(value)
    relations = model.reduced.relations
    if not relations:
        return z, consistent_tears(run, t, y, z)
    positions = model.relation_positions
    for _ in range(10):
        y = consistent_tears(run, t, y, z)
        g = indicator_values(run, t, y, z).tolist()
        new = z.copy()
        for k, rel, value in zip(positions, relations, g, strict=False):  # (relations first, then events)
            new[k] = rel.initial_mode(value)
        if new.tolist() == z.tolist():  # (as (new == z).all(): a NaN mode is never equal)
            return z, y
        z = new
    return z, y


def solve_initial_equations(run: Any, t: float, y: np.ndarray, z: np.ndarray, given: set[str]) -> np.ndarray:
    """States fixed by the initial equations (with consistent torn unknowns)."""
    eqs: InitialEquations = prepared(run.model)
    if not eqs.equations:
        return y
    freed, unmatched = eqs.match(given)
    ns = run.n_states
    unknown = [run.model.y_position[s] for s in freed]
    unknown += list(range(ns, ns + run.n_tears))
    matched = [k for k in range(len(eqs.equations)) if k not in unmatched]
    y = np.array(y, dtype=float)
    if freed:
        y = _newton_initial(run, eqs, t, y, z, unknown, matched)
    _check_unmatched(run, eqs, t, y, z, unmatched, given)
    return y


def check_given_conflicts(run: Any, t: float, y: np.ndarray, given: set[str]) -> None:
    """Before any solve: an initial equation in given states and parameters alone that ``initial=``
    leaves without a state to fix must hold (a gas temperature given against the chamber's
    T = T0), or it is a ParameterError naming both; a start that cannot be made consistent
    (the usual consequence of such a value) would hide the cause."""
    eqs: InitialEquations = prepared(run.model)
    if not eqs.equations:
        return
    states = set(run.model.states)
    _, unmatched = eqs.match(given)
    direct = [k for k in unmatched if all(kind != "v" or key in states for kind, key in eqs.sources[k])]
    _check_unmatched(run, eqs, t, y, run.model.initial_mode_vector(), direct, given)


def _newton_initial(run, eqs, t, y, z, unknown, matched):
    """One Newton solve (finite-difference Jacobian) of the matched initial equations
    and the torn residuals for the freed states and the torn unknowns; none where every
    residual is exactly zero at the start values (scipy's hybr returns them unchanged then)."""
    code, p, ns = run.model.code, run.p, run.n_states
    res, zero = np.zeros(len(y)), np.zeros(len(y))
    sides_now = _sides_now(run, eqs, t, y, z)
    at, start = np.asarray(unknown, dtype=np.intp), sides_now()
    scale = [max(abs(float(start[2 * k])), abs(float(start[2 * k + 1])), 1e-300) for k in matched]
    if not all(map(math.isfinite, scale)):
        scale = [1.0] * len(matched)
    rows = [(2 * k, 2 * k + 1, s) for k, s in zip(matched, scale, strict=True)]

    def fun(x):
        y[at] = x
        sides = sides_now()
        out = np.array([(sides[lhs] - sides[rhs]) / s for lhs, rhs, s in rows], dtype=float)
        if run.n_tears:
            code.residual(t, y, zero, p, z, res)
            out = np.concatenate([res[ns:], out])
        return out

    if not run.n_tears and all(start[lhs] == start[rhs] for lhs, rhs, _ in rows):
        return y  # every equation holds exactly at the start: hybr's first step would be 0, it stops there
    x0 = y[unknown].copy()
    sol = scipy.optimize.root(fun, x0, method="hybr", options={"xtol": NEWTON_XTOL})
    residual = sol.fun  # (hybr's residual at its answer)
    if not sol.success and np.all(np.isfinite(sol.x)):
        sol.success = _polished(fun, lambda x: scipy.optimize.approx_fprime(x, fun), sol, x0)
        residual = fun(sol.x)
    if not sol.success or not np.all(np.isfinite(sol.x)) or np.max(np.abs(residual), initial=0.0) > 1e-8:
        raise SimulationError(
            f"t = {t:.6g} s: the initial equations {[eqs.label(k) for k in matched]} have no solution "
            f"near the start values ({sol.message})",
            t,
            [run.model.layout.y[k].name for k in unknown],
        )
    y[unknown] = sol.x
    return y


def _sides_now(run: Any, eqs: InitialEquations, t: float, y: np.ndarray, z: np.ndarray) -> Callable[[], list]:
    """A function () -> the sides of every initial equation, [lhs0, rhs0, lhs1, ...], at ``t`` with
    the states as ``y`` holds them when it is called (the Newton solve changes y in place)."""
    reader = InstantReader(run.model, run.p, z)
    if reader.native is None:
        return lambda: eqs.side_table(t, reader(t, y), run.p).ravel().tolist()
    values, sides = reader.bound(t, y), eqs.side_function(t, run.p, reader.index)
    return lambda: sides(values())


def _check_unmatched(run, eqs, t, y, z, unmatched, given):
    """An equation that frees no state must hold at the given values."""
    if not unmatched:
        return
    sides = eqs.all_sides(t, run.values(t, y, z), run.p)
    for k in unmatched:
        lhs, rhs = sides[k]
        if not abs(lhs - rhs) <= 1e-9 * max(abs(lhs), abs(rhs), 1e-300):
            names = sorted(eqs.depends[k] & given)
            values = {n: run.initial_given[n] for n in names}
            raise ParameterError(
                f"initial equation {eqs.label(k)} conflicts with initial={values}: it has no other state to "
                f"fix, and it does not hold ({lhs:.6g} != {rhs:.6g})"
            )
