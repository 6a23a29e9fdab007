"""A simulation run: it owns the parameter vector, the modes and the inputs.

``CompiledModel.simulate`` creates one Run per call, so the compiled model is
never changed by a simulation and one model can run in several threads at once.
The run starts the model (bondsim.solve.initial), integrates segment by segment
with the chosen backend, applies the events between segments
(bondsim.solve.events) and assembles the checked Result (bondsim.solve.assemble).
"""

from __future__ import annotations

import warnings
import weakref
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import SimulationError
from ..result import Result
from . import assemble, inputs, messages, native_cvode, scipy, sundae, torn
from .equilibrium import equilibrium
from .events import apply_events, apply_start_rules, coincident_crossings, indicator_values
from .initial import (
    check_given_conflicts,
    check_initial_ranges,
    consistent_tears,
    initial_modes,
    solve_initial_equations,
    start_vector,
)
from .options import RunOptions, mapping, parse
from .segment import BoundFunctions, Segment, SegmentFailed, SegmentTask, add_stats, empty_segment

#: distinct consistent starts remembered per model (0: none): a study that changes only the
#: solver's options (tolerances, solver, output times, end time) or repeats a run starts from
#: the one it computed before
MAX_STARTS = 16
#: model -> {Run.start_key: (states, modes) at the start} (forgotten with the model)
_starts: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def integrate_segment(task: SegmentTask, solver: str) -> Segment:
    """One segment with the chosen backend; ODE-only backends see a torn DAE in its states (the C
    CVODE driver solves its torn unknowns itself, the Python ones through bondsim.solve.torn)."""
    if task.n == 0:  # purely algebraic (e.g. everything prescribed): nothing to integrate
        return Segment(task.t_out.copy(), np.zeros((len(task.t_out), 0)))
    if solver == "ida":
        return sundae.ida(task)
    if solver == "cvode":
        in_c = native_cvode.segment(task)
        if in_c is not None:
            return in_c
    if task.n > task.n_states:
        reduced, ode = torn.state_task(task)
        return torn.expand(integrate_segment(reduced, solver), ode)
    if solver == "cvode":
        return sundae.cvode(task)
    return scipy.integrate(task, solver)


class Run:
    """One simulation of a compiled model (see CompiledModel.simulate for the options)."""

    def __init__(self, model: Any, t_end: Any, kwargs: dict):
        self.model = model
        self.options: RunOptions = parse(model, t_end, kwargs)
        self.p = model.parameter_vector(mapping(kwargs.get("params"), "params"))
        self.input_table = model.input_functions(mapping(kwargs.get("inputs"), "inputs"))
        self.initial_given = mapping(kwargs.get("initial"), "initial")
        self.start_values = mapping(kwargs.get("start"), "start")  # guesses, not fixed like initial=
        self.n_states, self.n_tears = len(model.layout.states), len(model.layout.tears)
        self.tear_names = [s.name for s in model.layout.tears]
        self.stats: dict = {}
        self.solver = self.options.solver  # the backend: the options' own until it fails and a fallback takes over

    def values(self, t: float, y: np.ndarray, z: np.ndarray) -> Mapping[str, float]:
        """Every variable at one instant under modes z."""
        return assemble.scalar_values(self.model, self.p, t, y, z)

    def parameter_values(self) -> dict:
        """The run's parameter values by name."""
        return dict(zip(self.model.parameter_names, self.p.tolist(), strict=True))

    def simulate(self) -> Result:
        """Run to t_end; what SUNDIALS prints is carried in an error or warned once (bondsim.solve.messages)."""
        self.messages: list[str] = []
        with inputs.active(self.input_table), np.errstate(all="ignore"):
            track = assemble.Track()
            t, y, z = self.start()
            self.integrate(track, t, y, z)
            res = assemble.result(self, track, checked=True)
        if self.messages:  # a run that succeeded although the solver complained on the way
            text = messages.summary(self.messages)
            warnings.warn(f"bondsim: SUNDIALS said: {text}", RuntimeWarning, stacklevel=3)
        return res

    def start(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Consistent start: modes, start rules, initial equations, equilibrium.  The given values
        are checked on every run; the consistent start they lead to is remembered per model
        (MAX_STARTS), as a function of everything it is computed from (see ``start_key``)."""
        model, t = self.model, self.options.t_start
        initial = dict(self.initial_given)
        mode_overrides = {k: initial.pop(k) for k in list(initial) if k in model.mode_position}
        y, given = start_vector(model, {**self.start_values, **initial})
        given = {name: v for name, v in given.items() if name not in self.start_values or name in initial}
        check_initial_ranges(model, given)
        check_given_conflicts(self, t, y, set(given))
        key = self.start_key(t, y, set(given), mode_overrides)
        known = _starts.get(model) if key is not None else None
        if known is not None and key in known:
            y, z = known[key]
            return t, y.copy(), z.copy()
        y, z = self.consistent_start(t, y, set(given), mode_overrides)
        if key is not None:
            known = _starts.setdefault(model, {})
            if len(known) >= MAX_STARTS:
                known.clear()
            known[key] = (y.copy(), z.copy())
        return t, y, z

    def start_key(self, t: float, y: np.ndarray, given: set[str], mode_overrides: dict) -> tuple | None:
        """What the consistent start is a function of: the start time, the parameter vector, the
        start vector, which states were given and the modes set; None where it may depend on more
        (Python functions the model calls: Input signals, user callables, whose results may change
        between runs; a static equilibrium, integrated with the run's solver options) or the memo
        is off (MAX_STARTS = 0)."""
        if MAX_STARTS <= 0 or self.model.code.functions or self.input_table or self.options.equilibrium:
            return None
        modes = tuple(sorted((name, float(value)) for name, value in mode_overrides.items()))
        return t, self.p.tobytes(), y.tobytes(), frozenset(given), modes

    def consistent_start(
        self, t: float, y: np.ndarray, given: set[str], mode_overrides: dict
    ) -> tuple[np.ndarray, np.ndarray]:
        """(states, modes) at the start from the start vector ``y``: relation modes, the components'
        start rules, the initial equations (``given``: the states they must not change), equilibrium."""
        model = self.model
        z, y = initial_modes(self, t, y, mode_overrides)
        if model.reduced.start_rules:  # components' initial-mode rules (e.g. slipping if moving)
            y, chosen = apply_start_rules(self, t, y, z)
            z, y = initial_modes(self, t, y, {**chosen, **mode_overrides})  # what the user asked for wins
        component_modes = {n: z[k] for k, n in model.component_modes}
        if model.flat.initial_equations:
            before, y = y, solve_initial_equations(self, t, y, z, given)
            # modes again where the solve moved a state; where it left every state as it was (bit for
            # bit) and there is no torn unknown, they are what the last pass gave: the same inputs
            if self.n_tears or y.tobytes() != before.tobytes():
                z, y = initial_modes(self, t, y, component_modes)
        if self.options.equilibrium:
            y, z = equilibrium(self, t, y, z, self.options.equilibrium, component_modes)
        if not np.isfinite(y).all():
            bad = [s.name for s, v in zip(model.layout.y, y, strict=True) if not np.isfinite(v)]
            raise SimulationError(f"t = {t:.9g} s: non-finite initial values of {bad}", t, bad)
        return y, z

    def integrate(
        self, track: assemble.Track, t: float, y: np.ndarray, z: np.ndarray, opt: RunOptions | None = None
    ) -> None:
        """Segment after segment to t_end (of ``opt``, default the run's), applying the events between them."""
        opt = opt or self.options
        track.add(t, y[None, :], z)
        n_events = 0
        while True:
            g_start = indicator_values(self, t, y, z)
            seg = self.segment(track, t, y, z, opt)
            track.add(seg.t, seg.y, z)
            if seg.fired is None:
                return
            n_events += 1
            self.stats["n_events"] = n_events
            if n_events > opt.max_events:
                raise SimulationError(
                    f"more than {opt.max_events} events by t = {seg.t_event:.9g} s (chattering?)",
                    seg.t_event,
                    result=assemble.result(self, track),
                    stats=self.stats,
                )
            t_event, y_event = seg.t_event, seg.y_event
            assert t_event is not None and y_event is not None  # a segment that fired has stopped at its event
            track.add(t_event, y_event[None, :], z)  # left limit at the event
            fired = coincident_crossings(self, g_start, t_event, y_event, z, seg.fired)
            z, y, records = apply_events(self, t_event, y_event, z, fired)
            track.events.extend(records)
            t, y = t_event, consistent_tears(self, t_event, y, z)
            track.add(t, y[None, :], z)
            if t >= opt.t_end:
                return

    def integrate_task(self, task: SegmentTask, opt: RunOptions) -> Segment:
        """The segment with the run's backend.  Where that fails and the options name a fallback, the segment
        again from its start (no backend writes into ``task.y0``) with the fallback, which the rest of the run
        keeps (``self.solver`` says which)."""
        if self.solver == opt.fallback or opt.fallback is None:
            return integrate_segment(task, self.solver)
        try:
            return integrate_segment(task, self.solver)
        except SegmentFailed as fail:
            add_stats(self.stats, fail.partial.stats)
            self.stats["fallback_segments"] = self.stats.get("fallback_segments", 0) + 1
        self.solver = opt.fallback
        return integrate_segment(task, self.solver)

    def segment(self, track: assemble.Track, t: float, y: np.ndarray, z: np.ndarray, opt: RunOptions) -> Segment:
        """One segment from (t, y) under modes z; a backend failure becomes a SimulationError."""
        code = self.model.code
        pending = opt.times[np.searchsorted(opt.times, t, side="right") :]  # (increasing: those after t)
        t_out = pending if len(pending) and pending[-1] >= opt.t_end else np.append(pending, opt.t_end)
        lib = code.native or code
        task = SegmentTask(
            t,
            y,
            t_out,
            BoundFunctions(lib.bind, self.p, z),
            self.n_states,
            self.model.event_directions,
            opt.solver_options,
            self.p,
            z,
            code.native,
        )
        try:
            seg = self.integrate_task(task, opt) if len(t_out) else empty_segment(len(y))
        except SegmentFailed as fail:
            lib.raise_pending()
            add_stats(self.stats, fail.partial.stats)
            track.add(fail.partial.t, fail.partial.y, z)
            bad = assemble.diagnose(self, fail.t, fail.y, z)
            raise SimulationError(
                f"{fail}" + (f"; offending: {bad}" if bad else ""),
                fail.t,
                bad,
                result=assemble.result(self, track, until=_last_good(self, track)),
                stats=self.stats,
            ) from None
        lib.raise_pending()
        add_stats(self.stats, seg.stats)
        self.messages += seg.messages
        return seg


def _last_good(run: Run, track: assemble.Track) -> int | None:
    """The number of leading instants of the track with every value finite and in bounds."""
    bad = assemble.first_violation(run, *assemble.table(run, track)[1:])
    return None if bad is None else bad[1]


def simulate(model: Any, t_end: float, **kwargs: Any) -> Result:
    """Simulate ``model`` to ``t_end`` [s]; returns a Result.  Options: see CompiledModel.simulate."""
    return Run(model, t_end, kwargs).simulate()
