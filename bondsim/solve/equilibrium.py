"""Static equilibrium at the start: every chosen state with a zero derivative.

The unknowns are the chosen states (by default all but temperatures, which keep
their start values) and the torn unknowns; the equations their derivatives
f(x, w) = 0 and the torn residuals g(x, w) = 0.  Newton's method alone goes
astray far from the solution, so the solve first follows the model's own
dynamics with growing implicit-Euler steps — pseudo-transient continuation
(Kelley & Keyes 1998, switched-evolution-relaxation step rule) — then polishes
with Newton.

Conserved masses.  Rest does not say where a closed oil network's oil sits (with
no flow every chamber of it has the same pressure whatever the stroke), so rest
alone leaves a family of equilibria.  The sums of masses that the dynamics
conserve (found numerically, ConservedMasses) keep their start values: with any,
the rates and those sums are solved together by Levenberg–Marquardt, and the
equilibrium is the one the model reaches from its start, whatever path the
solve takes there.

It runs in fixed modes; when the solution leaves a contact (a relation changes
sign) or a component mode no longer holds (a stuck friction beyond its
stiction), the modes are updated and the solve repeated — also when the solve
failed at a point where its modes no longer hold (it pulled a contact open).
Where that fails (a strut released at full extension under a load that
compresses it by 0.2 m) the model settles by itself: it is simulated from the
start, events and all, over doubling spans, and the solve is tried again from
where it got to, in its modes there.  A state whose derivative is zero and
depends on none of the unknowns in the current modes (the velocity across a
stuck friction, then a position that moves only with it) stays where it is: a
stuck strut does not move.

Friction at rest.  A stuck seal holds any force inside its stiction band, so with
friction the rest position is not determined by the equations: every position
whose unbalanced force lies inside the band is an equilibrium.  The one chosen is
the friction-free equilibrium with the seals stuck there, holding zero force: it
lies inside any band, and it is the static position a landing-gear engineer
expects (the gas carries the whole load).  It is solved with every friction
slipping under a zeroed force law (each friction component names its parameters,
velocity and modes with ``friction_free()``), so a floating piston moves to where
its gases balance; then the frictions stick in their declared modes (the start
rules decide: a piston off its stops engages its seal) and the point is checked
to be still.  If that fails, the general solve runs with the frictions as they are.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import scipy.optimize

from ..errors import ParameterError, SimulationError
from .assemble import Track
from .events import apply_start_rules
from .initial import consistent_tears, initial_modes, newton

MAX_MODE_ROUNDS = 10
MAX_FAILED_ROUNDS = 1  # failed solves that may go on in the modes where they stopped
MAX_LM_EVALUATIONS = 200  # Levenberg–Marquardt converges quadratically on a consistent system, or not at all
MAX_STEPS = 2000
FIRST_STEP = 1e-4  # [s] first pseudo-time step
LONGEST_STEP = 1e12  # [s] a step this long is a Newton step
SETTLE_FIRST, SETTLE_ROUNDS = 0.05, 12  # [s] first span of settling; spans (each twice the last)
MASS_UNIT = "kg"  # the unit of the variables whose conserved sums the equilibrium keeps
#: step of the mass gradient's central differences, relative to |y| + 1 (SI): a step relative to |y| alone
#: is round-off sized for a state near zero (a wall at s = 6e-4 m: 6e-11 m, an error 3e-5 of ∂m/∂s)
MASS_STEP = 1e-7
MASS_SCATTER, MASS_SAMPLES = 1e-2, 3  # relative scatter of the sample points; samples beyond one per mass
CONSERVED_TOL = 1e-6  # mass rates this far below the largest (and the terms they sum) mark a conserved sum
RUNAWAY = 1e12  # a state this many times its start scale (|start| + 1 in SI) is no rest position
KEPT_TOL = 1e-6  # relative to the masses summed: an equilibrium keeps each conserved sum this well
SNAP = 1e-4  # a coefficient of a conserved sum this close to a whole number is that number
VELOCITY_UNITS, REST_SPEED = ("m/s", "rad/s"), 1e-9  # [m/s or rad/s] a velocity this small is round-off at rest
REST_TOL = 1e-10  # scaled residual of a solution (rates relative to their Jacobian's size)


def equilibrium(run: Any, t: float, y: np.ndarray, z: np.ndarray, which: Any, component_modes: dict):
    """(y, z) at static equilibrium of the states ``which`` (True: every state except
    temperatures, unit K; or a list of state names), the modes consistent with it."""
    chosen = _chosen_states(run, which)
    masses = ConservedMasses(run, t, y)
    free = _friction_free(run)
    found = _at_rest(run, t, y, chosen, free, masses) if free is not None else None
    if found is None:
        found = _solved_or_settled(run, t, y, z, chosen, component_modes, masses)
    _check_found(run, t, y, found, chosen, masses)
    return found


def _check_found(run: Any, t: float, y0: np.ndarray, found: tuple, chosen: list[int], masses: ConservedMasses) -> None:
    """Refuse what a search that ran away returns (rates that vanish far out, where a scaled test
    passes): states beyond RUNAWAY times their start scale, or conserved masses not kept."""
    y = found[0]
    far = [n for k, n in enumerate(run.model.states) if not abs(y[k]) <= RUNAWAY * (abs(y0[k]) + 1.0)]
    if far:
        values = ", ".join(f"{n} = {y[run.model.states.index(n)]:.4g}" for n in far)
        _no_equilibrium(run, t, chosen, f"the search ran away ({values}: beyond {RUNAWAY:g} times its start scale)")
    lost = masses.not_kept(*found)
    if lost:
        _no_equilibrium(run, t, chosen, f"the solution does not keep the conserved masses: {lost}")


@dataclass
class FrictionFree:
    """The model with every friction at rest and carrying no force, as the components'
    ``friction_free()`` name it: the parameter vector with their force laws zeroed, their
    relative velocities {state name: 0} and their modes {mode name: value} (slipping)."""

    p: np.ndarray
    states: dict[str, float]
    modes: dict[str, float]


def _friction_free(run: Any) -> FrictionFree | None:
    """The frictions at rest without force (see FrictionFree); None if there is no friction, or
    none that carries a force."""
    model, p, states, modes = run.model, run.p.copy(), {}, {}
    for path, component in model.flat.components.items():
        rule = getattr(component, "friction_free", None)
        for name, value in (rule() if callable(rule) else {}).items():
            full = f"{path}.{name}" if path else name
            info = model.flat.parameters.get(full)
            if info is not None and info.symbol in model.param_index:
                p[model.param_index[info.symbol]] = value
            elif full in model.mode_names:
                modes[full] = value
            else:
                with contextlib.suppress(ParameterError):  # not a state here (e.g. made algebraic)
                    states.update(model.initial_assignment({full: value})[1])  # a state or an alias
    return None if np.array_equal(p, run.p) else FrictionFree(p, states, modes)


def _at_rest(run: Any, t: float, y: np.ndarray, chosen: list[int], free: FrictionFree, masses: ConservedMasses):
    """Equilibrium with the frictions at rest.  A stuck seal holds any force inside its stiction
    band, so the rest position is not determined; the one chosen is the friction-free equilibrium,
    a root of the rates of the model with every friction slipping under a zeroed force law (so
    every part, a floating piston too, moves to where the forces balance without friction; the
    contacts' modes follow the solution).  There the seals stick in their declared modes (the
    components' start rules decide: a part off its stops engages its seal) holding zero force,
    which lies inside any band.  None if that has no solution or the frictions do not stay there."""
    model, p = run.model, run.p
    run.p = free.p
    try:
        z, y, modes = _start_modes(run, t, y, free.modes)
        y_free, z_free = _solved_or_settled(run, t, y, z, chosen, modes, masses, free.modes)
        f_free = _Rates(run, t, z_free, len(y_free)).value(y_free)  # the rates it converged to
    except SimulationError:
        return None
    finally:
        run.p = p
    for name, value in free.states.items():
        y_free[model.states.index(name)] = value  # exactly at rest (Newton leaves round-off)
    y_free[_creeping(run, y_free, chosen)] = 0.0  # (a friction's start rule asks v != 0 exactly)
    z, y_rest, modes = _start_modes(run, t, y_free)
    if apply_start_rules(run, t, y_rest, z)[1] != modes:  # not a fixed point of the start rules
        return None
    f = _Rates(run, t, z, len(y_rest)).value(y_rest)
    still = np.abs(f[chosen]) <= 10.0 * np.abs(f_free[chosen]) + 1e-9 * (np.abs(y_rest[chosen]) + 1e-9)
    return (y_rest, z) if np.all(still) else None


def _creeping(run: Any, y: np.ndarray, chosen: list[int]) -> list[int]:
    """The chosen states that are velocities (m/s, rad/s) at rest to round-off (|v| <= REST_SPEED)."""
    variables = run.model.flat.variables
    units = [getattr(variables.get(name), "unit", "") for name in run.model.states]
    return [k for k in chosen if units[k] in VELOCITY_UNITS and abs(y[k]) <= REST_SPEED]


def _start_modes(run: Any, t: float, y: np.ndarray, imposed: dict | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """(modes, y, component modes) as at the start of a run: the declared modes, then the
    components' start rules (a friction stuck beyond its stiction slips, a contact closes);
    the ``imposed`` component modes {name: value} win over both."""
    imposed = imposed or {}
    z, y = initial_modes(run, t, y, imposed)
    y, modes = apply_start_rules(run, t, y, z)
    modes = {**modes, **imposed}
    z, y = initial_modes(run, t, y, modes)
    return z, y, modes


def _solved_or_settled(
    run: Any,
    t: float,
    y: np.ndarray,
    z: np.ndarray,
    chosen: list[int],
    component_modes: dict,
    masses: ConservedMasses,
    imposed: dict | None = None,
):
    """Solved in fixed modes, or else after letting the model settle by itself (module text);
    the ``imposed`` component modes {name: value} hold in the solves after settling too."""
    try:
        return _solve(run, t, y, z, chosen, component_modes, masses)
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
        settled.update(imposed or {})
        try:
            return _solve(run, t, guess, z, chosen, settled, masses)
        except SimulationError:
            continue
    raise first


def _solve(
    run: Any, t: float, y: np.ndarray, z: np.ndarray, chosen: list[int], component_modes: dict, masses: ConservedMasses
):
    """Newton (after continuation) in fixed modes, repeated until the modes hold at the solution;
    with conserved masses, Levenberg–Marquardt on the rates and the masses' start values.  A solve
    that fails where its modes no longer hold (a contact it pulled open) goes on in the modes there."""
    failures = 0
    for _ in range(MAX_MODE_ROUNDS):
        active = _movable(run, t, y, z, chosen)
        unknown = active + list(range(run.n_states, run.n_states + run.n_tears))
        guess = _continuation(run, t, y, z, unknown)
        kept = masses.constraints(guess, z, unknown)
        if kept is None:
            _, sol = newton(run, t, guess, z, unknown, _rows(run), 1e-12)
        else:
            sol = _least_squares(run, t, guess, z, unknown, masses, kept)
        if not np.all(np.isfinite(sol.x)):
            _no_equilibrium(run, t, chosen, sol.message)
        y = guess.copy()
        y[unknown] = sol.x
        if run.model.reduced.start_rules:  # a friction stuck beyond its stiction slips
            component_modes = {**component_modes, **apply_start_rules(run, t, y, z)[1]}
        new, y = initial_modes(run, t, y, component_modes)
        failures += not sol.success
        if np.array_equal(new, z) or failures > MAX_FAILED_ROUNDS:
            if sol.success and np.array_equal(new, z):
                return y, z
            _no_equilibrium(run, t, chosen, sol.message)
        z = new
    raise SimulationError(f"t = {t:.6g} s: no static equilibrium found: the modes keep changing", t, [])


def _no_equilibrium(run: Any, t: float, chosen: list[int], why: str) -> None:
    names = [run.model.states[k] for k in chosen]
    raise SimulationError(f"t = {t:.6g} s: no static equilibrium found for {names}: {why}", t, names)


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
    if not np.isfinite(norm):  # rates beyond floating point: no direction to follow
        return y
    best = (norm, y.copy())
    for _ in range(MAX_STEPS):
        trial, f_new = _implicit_euler(rates, y, unknown, f, tau, is_state)
        norm_new = float(np.linalg.norm(f_new / size)) if f_new is not None else np.inf
        if f_new is None or not norm_new <= 10.0 * norm:  # out of the domain or diverging: a shorter step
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


# -- conserved masses ----------------------------------------------------------------------


class ConservedMasses:
    """Sums of the model's masses (its variables in kg: the oil of a chamber, a gas) that its
    dynamics keep constant, with their start values.

    At rest the rates do not say where a closed oil network's oil sits: with no flow the lower
    chamber's pressure equals the primary's whatever the stroke, so rest alone leaves a family
    of equilibria, one for every amount of oil pushed across.  The network's total oil mass
    picks the one the model reaches from its start.  The sums are found numerically: at points
    scattered around the start, in every mode set met, the mass rates dm/dt = (∂m/∂y)·ẏ (torn
    unknowns following the states) are sampled; the combinations c with c·dm/dt = 0 at every
    point (the null space of the samples) are the conserved sums c·m."""

    def __init__(self, run: Any, t: float, y: np.ndarray) -> None:
        model = run.model
        self.run, self.t, self.y0 = run, t, np.array(y, dtype=float)
        # (not a mass with a nominal: an excess over a reference, whose own mass counts)
        variables = model.flat.variables.items()
        self.names = [n for n, v in variables if getattr(v, "unit", "") == MASS_UNIT and v.nominal is None]
        self.samples: list[np.ndarray] = []
        self.gross: list[np.ndarray] = []  # per sample, Σ_k |∂m/∂x_k·ẋ_k|: the terms each mass rate sums
        self.modes_seen: list[np.ndarray] = []
        self.start: np.ndarray | None = None

    def masses(self, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Every mass variable [kg] at y in modes z."""
        values = self.run.values(self.t, y, z)
        return np.array([values[n] for n in self.names], dtype=float)

    def gradient(self, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """∂m/∂y by central differences (masses × len(y))."""
        grad = np.zeros((len(self.names), len(y)))
        for k in range(len(y)):
            h = MASS_STEP * (abs(y[k]) + 1.0)
            up, down = y.copy(), y.copy()
            up[k] += h
            down[k] -= h
            grad[:, k] = (self.masses(up, z) - self.masses(down, z)) / (2.0 * h)
        return grad

    def _sample(self, z: np.ndarray) -> None:
        """Mass rates at points scattered around the start, in modes z."""
        run, ns = self.run, self.run.n_states
        rng = np.random.default_rng(len(self.modes_seen))
        rates = _Rates(run, self.t, z, len(self.y0))
        for _ in range(len(self.names) + MASS_SAMPLES):
            y = self.y0.copy()
            y[:ns] += MASS_SCATTER * (np.abs(y[:ns]) + MASS_SCATTER) * rng.standard_normal(ns)
            try:
                y = consistent_tears(run, self.t, y, z)
            except SimulationError:
                continue
            f, jac, grad = rates.value(y), rates.jacobian(y), self.gradient(y, z)
            if not (np.all(np.isfinite(f)) and np.all(np.isfinite(jac)) and np.all(np.isfinite(grad))):
                continue  # outside the model's domain
            dm_dx = grad[:, :ns]
            if run.n_tears:  # the torn unknowns w follow the states: dw/dx = −g_w⁻¹·g_x
                dw_dx = -np.linalg.lstsq(jac[ns:, ns:], jac[ns:, :ns], rcond=None)[0]
                dm_dx = dm_dx + grad[:, ns:] @ dw_dx
            rate = dm_dx @ f[:ns]
            if np.all(np.isfinite(rate)):
                self.samples.append(rate)
                self.gross.append(np.abs(dm_dx) @ np.abs(f[:ns]))

    def not_kept(self, y: np.ndarray, z: np.ndarray) -> str:
        """The conserved sums that (y, z) does not keep at their start values (to KEPT_TOL of the
        masses summed), as "c·m = value kg (start: value kg)" text; empty when all are kept."""
        if not self.names:
            return ""
        sums = self._sums(z)
        if not len(sums):
            return ""
        start = self.masses(self.y0, z) if self.start is None else self.start
        before, after = sums @ start, sums @ self.masses(y, z)
        scale = np.abs(sums) @ np.abs(start)
        lost = ~(np.abs(after - before) <= KEPT_TOL * scale)  # (NaN counts as lost)
        return "; ".join(
            f"{_sum_text(c, self.names)} = {a:.6g} kg (start: {b:.6g} kg)"
            for c, a, b in zip(sums[lost], after[lost], before[lost], strict=True)
        )

    def _sums(self, z: np.ndarray) -> np.ndarray:
        """The conserved combinations (rows c) in every mode set met so far, z included."""
        if not any(np.array_equal(z, seen) for seen in self.modes_seen):
            self._sample(z)
            self.modes_seen.append(np.array(z, dtype=float))
        if not self.samples:
            return np.zeros((0, len(self.names)))
        rates, gross = np.array(self.samples), np.array(self.gross)
        # each mass's rate relative to the terms it sums (not to its own size: a mass conserved by
        # construction, m = V_ref·q + ρ_ref·V(s), has rates of round-off only)
        scale = np.max(gross, axis=0)
        scale[scale == 0.0] = 1.0
        _, sv, vt = np.linalg.svd(rates / scale)
        rank = int(np.sum(sv > CONSERVED_TOL * max(sv[0], 1.0))) if sv.size else 0
        return _whole_sums(vt[rank:] / scale, rates, gross)

    def constraints(self, y: np.ndarray, z: np.ndarray, unknown: list[int]) -> tuple[np.ndarray, np.ndarray] | None:
        """(c, c·m at the start) for the conserved sums that the unknowns can change, independent
        of each other; None if there are none (then rest alone fixes the equilibrium)."""
        if not self.names or not unknown:
            return None
        sums = self._sums(z)
        if not len(sums):
            return None
        moved = sums @ self.gradient(y, z)[:, unknown]
        if self.start is None:
            self.start = self.masses(self.y0, z)
        if not (np.all(np.isfinite(moved)) and np.all(np.isfinite(self.start))):
            return None  # (outside the model's domain: the plain solve reports it)
        kept: list[int] = []
        for k in range(len(sums)):  # each sum the unknowns change, independent of those kept before
            if np.linalg.matrix_rank(moved[kept + [k]], tol=CONSERVED_TOL * np.abs(moved).max()) > len(kept):
                kept.append(k)
        if not kept:
            return None
        sums = sums[kept]
        return sums, sums @ self.start


def _least_squares(
    run: Any, t: float, y: np.ndarray, z: np.ndarray, unknown: list[int], masses: ConservedMasses, kept: tuple
):
    """The unknowns that zero the rates and keep the conserved sums c·m at their start values:
    an overdetermined, consistent system (rest leaves a family; the sums pick one member),
    solved by Levenberg–Marquardt, each row scaled by its Jacobian's size.  Returns scipy's
    result, ``success`` only for a solution to round-off."""
    sums, start = kept
    rates, y = _Rates(run, t, z, len(y)), np.array(y, dtype=float)
    x_scale = np.abs(y[unknown]) + 1e-6

    def parts(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        y[unknown] = x
        return rates.value(y)[unknown], sums @ masses.masses(y, z) - start

    def jac_parts(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        y[unknown] = x
        return rates.jacobian(y)[np.ix_(unknown, unknown)], sums @ masses.gradient(y, z)[:, unknown]

    x0 = y[unknown].copy()
    row_scale = np.concatenate([np.linalg.norm(j * x_scale, axis=1) for j in jac_parts(x0)])
    row_scale[~(row_scale > 0.0)] = 1.0
    if not (np.all(np.isfinite(row_scale)) and np.all(np.isfinite(np.concatenate(parts(x0))))):
        return scipy.optimize.OptimizeResult(x=x0, success=False, message="rates not finite at the start point")
    sol = scipy.optimize.least_squares(
        lambda x: np.concatenate(parts(x)) / row_scale,
        x0,
        jac=lambda x: np.vstack(jac_parts(x)) / row_scale[:, None],
        method="lm",
        x_scale=x_scale,
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        max_nfev=MAX_LM_EVALUATIONS,
    )
    sol.success = bool(np.all(np.isfinite(sol.fun)) and np.max(np.abs(sol.fun), initial=0.0) <= REST_TOL)
    return sol


def _sum_text(c: np.ndarray, names: list[str]) -> str:
    """A conserved combination as text, e.g. "oil0.m + oil1.m"."""
    coefficient = {1.0: "", -1.0: "-"}
    terms = [coefficient.get(k, f"{k:g}·") + n for k, n in zip(c, names, strict=True) if k]
    return " + ".join(terms).replace("+ -", "- ")


def _whole_sums(basis: np.ndarray, rates: np.ndarray, gross: np.ndarray) -> np.ndarray:
    """The conserved combinations as plain sums where they are: the null-space basis in reduced
    row-echelon form (a separate network's total on each row), each coefficient within SNAP of a
    whole number rounded to it if the row stays conserved — a network's total mass is the plain
    sum of its chambers' masses, and the sampled rates' round-off must not tilt it."""
    a = np.array(basis, dtype=float)
    row = 0
    for col in range(a.shape[1]):
        if row == len(a):
            break
        pivot = row + int(np.argmax(np.abs(a[row:, col])))
        if abs(a[pivot, col]) <= CONSERVED_TOL * np.abs(a).max():
            continue
        a[[row, pivot]] = a[[pivot, row]]
        a[row] /= a[row, col]
        others = [k for k in range(len(a)) if k != row]
        a[others] -= np.outer(a[others, col], a[row])
        row += 1
    for k in range(len(a)):
        whole = np.round(a[k])
        if np.all(np.abs(a[k] - whole) <= SNAP) and _conserved(rates, gross, whole):
            a[k] = whole
    return a


def _conserved(rates: np.ndarray, gross: np.ndarray, c: np.ndarray) -> bool:
    """Whether the sampled mass rates cancel in the combination c (to the round-off of the terms
    they sum, ``gross``)."""
    size = gross @ np.abs(c)
    return bool(np.all(np.abs(rates @ c) <= CONSERVED_TOL * np.max(size, initial=0.0) + 1e-300))
