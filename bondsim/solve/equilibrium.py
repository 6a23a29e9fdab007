"""Static equilibrium at the start: every chosen state with a zero derivative.

The unknowns are the chosen states (by default all but temperatures, which keep
their start values) and the torn unknowns; the equations their derivatives
f(x, w) = 0 and the torn residuals g(x, w) = 0.  Newton's method alone goes
astray far from the solution, so the solve first follows the model's own
dynamics with growing implicit-Euler steps — pseudo-transient continuation
(Kelley & Keyes 1998, switched-evolution-relaxation step rule) — then polishes
with Newton.

It runs in fixed modes; when the solution leaves a contact (a relation changes
sign) or a component mode no longer holds (a stuck friction beyond its
stiction), the modes are updated and the solve repeated.  Where that fails (a
strut released at full extension under a load that compresses it by 0.2 m) the
model settles by itself: it is simulated from the start, events and all, over
doubling spans, and the solve is tried again from where it got to, in its modes
there.  A state whose derivative is zero and depends on none of the unknowns in
the current modes (the velocity across a stuck friction, then a position that
moves only with it) stays where it is: a stuck strut does not move.

Friction at rest.  A stuck seal holds any force inside its stiction band, so with
friction the rest position is not determined by the equations: every position
whose unbalanced force lies inside the band is an equilibrium.  The one chosen is
the friction-free equilibrium with the seals stuck there, holding zero force: it
lies inside any band, and it is the static position a landing-gear engineer
expects (the gas carries the whole load).  It is found with the frictions' force
laws zeroed (each friction component names them with ``friction_free()``), then
the frictions stick in their declared modes and the point is checked to be still.
If that fails, the general solve below runs with the frictions as they are.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import ParameterError, SimulationError
from .assemble import Track
from .events import apply_start_rules
from .initial import initial_modes, newton

MAX_MODE_ROUNDS = 10
MAX_STEPS = 2000
FIRST_STEP = 1e-4  # [s] first pseudo-time step
LONGEST_STEP = 1e12  # [s] a step this long is a Newton step
SETTLE_FIRST, SETTLE_ROUNDS = 0.05, 12  # [s] first span of settling; spans (each twice the last)


def equilibrium(run: Any, t: float, y: np.ndarray, z: np.ndarray, which: Any, component_modes: dict):
    """(y, z) at static equilibrium of the states ``which`` (True: every state except
    temperatures, unit K; or a list of state names), the modes consistent with it."""
    chosen = _chosen_states(run, which)
    free = _friction_free(run)
    if free is not None:
        at_rest = _at_rest(run, t, y, chosen, free)
        if at_rest is not None:
            return at_rest
    return _solved_or_settled(run, t, y, z, chosen, component_modes)


def _friction_free(run: Any) -> tuple[np.ndarray, dict[str, float]] | None:
    """The frictions at rest without force, each as its component's ``friction_free()`` names it:
    the parameter vector with their force laws zeroed and {state name: value} (their relative
    velocities, zero); None if there is no friction, or none that carries a force."""
    model, p, states = run.model, run.p.copy(), {}
    for path, component in model.flat.components.items():
        rule = getattr(component, "friction_free", None)
        for name, value in (rule() if callable(rule) else {}).items():
            full = f"{path}.{name}" if path else name
            info = model.flat.parameters.get(full)
            if info is not None and info.symbol in model.param_index:
                p[model.param_index[info.symbol]] = value
                continue
            try:  # a state, or an alias of one (a velocity that index reduction renamed)
                states.update(model.initial_assignment({full: value})[1])
            except ParameterError:
                continue  # not a state here (e.g. made algebraic): nothing to set
    return None if np.array_equal(p, run.p) else (p, states)


def _at_rest(run: Any, t: float, y: np.ndarray, chosen: list[int], free: tuple[np.ndarray, dict[str, float]]):
    """Equilibrium with the frictions at rest.  A stuck seal holds any force inside its stiction
    band, so the rest position is not determined; the one chosen is the friction-free equilibrium
    (solved with the friction laws zeroed), where the seals stick in their declared initial modes
    (the components' start rules decide) holding zero force, which lies inside any band: every
    force balances without them.  None if that has no solution or the frictions do not stay there."""
    model, p, (run.p, rest) = run.model, run.p, free
    try:
        z_start, y, modes = _start_modes(run, t, y)
        y_free, z_free = _solved_or_settled(run, t, y, z_start, chosen, modes)
        f_free = _Rates(run, t, z_free, len(y_free)).value(y_free)  # the rates it converged to
    except SimulationError:
        return None
    finally:
        run.p = p
    for name, value in rest.items():
        y_free[model.states.index(name)] = value  # exactly at rest (Newton leaves round-off)
    z, y_rest, modes = _start_modes(run, t, y_free)
    if apply_start_rules(run, t, y_rest, z)[1] != modes:  # not a fixed point of the start rules
        return None
    f = _Rates(run, t, z, len(y_rest)).value(y_rest)
    still = np.abs(f[chosen]) <= 10.0 * np.abs(f_free[chosen]) + 1e-9 * (np.abs(y_rest[chosen]) + 1e-9)
    return (y_rest, z) if np.all(still) else None


def _start_modes(run: Any, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
    """(modes, y, component modes) as at the start of a run: the declared modes, then the
    components' start rules (a friction stuck beyond its stiction slips, a contact closes)."""
    z, y = initial_modes(run, t, y)
    y, modes = apply_start_rules(run, t, y, z)
    z, y = initial_modes(run, t, y, modes)
    return z, y, modes


def _solved_or_settled(run: Any, t: float, y: np.ndarray, z: np.ndarray, chosen: list[int], component_modes: dict):
    """Solved in fixed modes, or else after letting the model settle by itself (module text)."""
    try:
        return _solve(run, t, y, z, chosen, component_modes)
    except SimulationError as failed:
        first = failed
    held = [k for k in range(run.n_states) if k not in chosen]
    start, span, t_now = np.array(y, dtype=float), SETTLE_FIRST, t
    for _ in range(SETTLE_ROUNDS):  # let the model settle by itself, and try again from there
        end = t_now + span
        track = Track()
        try:
            run.integrate(track, t_now, y, z, replace(run.options, t_start=t_now, t_end=end, times=np.array([end])))
        except SimulationError:
            break
        _, ys, z = track.pieces[-1]
        y, t_now, span = ys[-1].copy(), end, 2.0 * span
        guess = y.copy()
        guess[held] = start[held]  # the states not solved for (temperatures) keep their start values
        settled = {n: z[k] for k, n in enumerate(run.model.mode_names) if n in component_modes}
        try:
            return _solve(run, t, guess, z, chosen, settled)
        except SimulationError:
            continue
    raise first


def _solve(run: Any, t: float, y: np.ndarray, z: np.ndarray, chosen: list[int], component_modes: dict):
    """Newton (after continuation) in fixed modes, repeated until the modes hold at the solution."""
    names = run.model.states
    for _ in range(MAX_MODE_ROUNDS):
        active = _movable(run, t, y, z, chosen)
        unknown = active + list(range(run.n_states, run.n_states + run.n_tears))
        y, sol = newton(run, t, _continuation(run, t, y, z, unknown), z, unknown, _rows(run), 1e-12)
        if not sol.success or not np.all(np.isfinite(sol.x)):
            chosen_names = [names[k] for k in chosen]
            raise SimulationError(
                f"t = {t:.6g} s: no static equilibrium found for {chosen_names}: {sol.message}", t, chosen_names
            )
        if run.model.reduced.start_rules:  # a friction stuck beyond its stiction slips
            component_modes = {**component_modes, **apply_start_rules(run, t, y, z)[1]}
        new, y = initial_modes(run, t, y, component_modes)
        if np.array_equal(new, z):
            return y, z
        z = new
    raise SimulationError(f"t = {t:.6g} s: no static equilibrium found: the modes keep changing", t, [])


def _rows(run: Any) -> str:
    return "residual" if run.n_tears else "rhs"


def _chosen_states(run: Any, which: Any) -> list[int]:
    model = run.model
    names = model.states
    if which is True:  # every state except temperatures
        return [k for k, n in enumerate(names) if getattr(model.flat.variables.get(n), "unit", "") != "K"]
    if isinstance(which, str) or not hasattr(which, "__iter__"):
        raise ParameterError(f"equilibrium= must be True or a list of state names, got {which!r}")
    unknown = [n for n in which if n not in names]
    if unknown:
        raise ParameterError(f"equilibrium: {unknown} are not states; states are {names}")
    return [names.index(n) for n in which]


class _Rates:
    """The derivative/residual vector F = [f; g] and its Jacobian, NaN outside the domain."""

    def __init__(self, run: Any, t: float, z: np.ndarray, n: int):
        fns = (run.model.code.native or run.model.code).bind(run.p, z)
        self.t, self.ns, self.fns = t, run.n_states, fns
        self.out, self.jac, self.zero = np.zeros(n), np.zeros((n, n)), np.zeros(n)

    def value(self, y: np.ndarray) -> np.ndarray:
        if "rhs" in self.fns:
            self.fns["rhs"](self.t, y, self.out)
            return self.out.copy()
        self.fns["residual"](self.t, y, self.zero, self.out)  # y' − f at y' = 0, then g
        return np.concatenate([-self.out[: self.ns], self.out[self.ns :]])

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        self.fns["jacobian"](self.t, y, self.jac)
        return self.jac.copy()


def _movable(run: Any, t: float, y: np.ndarray, z: np.ndarray, chosen: list[int]) -> list[int]:
    """The chosen states the solve may move (see the module text)."""
    rates = _Rates(run, t, z, len(y))
    f, jac = rates.value(y), rates.jacobian(y)
    tears = list(range(run.n_states, len(y)))
    active = list(chosen)
    while True:
        still = np.abs(f) <= 1e-9 * (np.abs(y) + 1e-9)  # (a stuck friction creeps by rounding only)
        held = [k for k in active if still[k] and not np.any(jac[k, active + tears])]
        if not held:
            return active
        active = [k for k in active if k not in held]


def _continuation(run: Any, t: float, y: np.ndarray, z: np.ndarray, unknown: list[int]) -> np.ndarray:
    """Implicit-Euler steps of the dynamics of the unknowns, the step growing as the rates fall
    and shrinking when they grow; returns the point with the smallest rates met (a start for Newton)."""
    rates, y = _Rates(run, t, z, len(y)), np.array(y, dtype=float)
    is_state = np.array([k < run.n_states for k in unknown], dtype=float)
    f = rates.value(y)[unknown]
    if not np.all(np.isfinite(f)):
        return y
    size = np.abs(y[unknown]) + 1e-12
    tau, norm = FIRST_STEP, float(np.linalg.norm(f / size))
    best = (norm, y.copy())
    for _ in range(MAX_STEPS):
        trial, f_new = _implicit_euler(rates, y, unknown, f, tau, is_state)
        norm_new = float(np.linalg.norm(f_new / size)) if f_new is not None else np.inf
        if not norm_new <= 10.0 * norm:  # diverging (or out of the domain): a shorter step
            tau /= 4.0
            if tau < 1e-12:
                break
            continue
        step = trial[unknown] - y[unknown]
        y, f, tau = trial, f_new, min(tau * min(norm / max(norm_new, 1e-300), 10.0), LONGEST_STEP)
        norm = norm_new
        if norm < best[0]:
            best = (norm, y.copy())
        if tau >= LONGEST_STEP or np.all(np.abs(step) <= 1e-10 * size):
            break
    return best[1]


def _implicit_euler(rates, y, unknown, f, tau, is_state):
    """One implicit-Euler step (linearised) of pseudo-time step tau: (new y, its rates) or (y, None)."""
    jac = rates.jacobian(y)[np.ix_(unknown, unknown)]
    try:
        step = np.linalg.solve(np.diag(is_state / tau) - jac, f)
    except np.linalg.LinAlgError:
        return y, None
    if not np.all(np.isfinite(step)):
        return y, None
    trial = y.copy()
    trial[unknown] += step
    f_new = rates.value(trial)[unknown]
    return trial, (f_new if np.all(np.isfinite(f_new)) else None)
