"""Events: what an affect sees, and applying the fired indicators.

Indicators are the model's relations first (each flips its mode with the
crossing direction), then the components' events (each runs its affect, which
may set modes and reset states through an :class:`EventContext`).

Coincident crossings.  Two indicators can cross zero at the same instant: a
one-sided stop's contact-force law is proportional to the penetration, so at
separation "penetration falls to 0" and "contact force rises above 0" share one
zero.  Which of the two a backend's root finder reports first is a matter of
round-off (CVODE and IDA report both, scipy only its earliest), and a crossing left
unreported leaves a mode that contradicts the state (a stop still "inside" in free
flight).  So at every event instant each indicator that has changed sign since the
start of the segment is fired too (:func:`coincident_crossings`), whatever the
backend reported; the event is the same for every solver.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy

from ..result import EventRecord
from .assemble import InstantReader


class EventContext:
    """What an event affect sees: values by symbol, and mode/state setters.

    ``run`` is the simulation (bondsim.solve.run.Run): its parameter vector and
    its evaluation of every variable at one instant.
    """

    def __init__(self, run: Any, t: float, y: np.ndarray, z: np.ndarray):
        self.run, self.model = run, run.model
        self.t, self.y, self.z = t, np.array(y, dtype=float), np.array(z, dtype=float)
        self.symbol_map: dict = {}
        self._values: Mapping[str, float] | None = None
        self._modes_set = False  # a mode set since the values were read: only the mode-free ones hold
        self._now: Callable[[], Mapping[str, float]] | None = None  # (bound to self.y and self.z, changed in place)
        self._with: tuple[np.ndarray, Callable[[], Mapping[str, float]]] | None = None  # (its modes, values)

    def _flat(self, sym: Any) -> Any:
        return self.symbol_map.get(sym, sym)

    def __getitem__(self, sym: Any) -> float:
        sym = self.symbol_map.get(sym, sym)
        m = self.model
        k = m.mode_index.get(sym)
        if k is not None:
            return float(self.z[k])
        k = m.param_index.get(sym)
        if k is not None:
            return float(self.run.p[k])
        if self._values is None or (self._modes_set and sym.name not in m.mode_free):
            if self._now is None:
                self._now = InstantReader(m, self.run.p, self.z).instant(self.t, self.y)
            self._values, self._modes_set = self._now(), False
        return float(self._values[sym.name])

    def value_with(self, sym: Any, modes: dict) -> float:
        """Value of ``sym`` if the given modes ({mode symbol: value}) were set."""
        if self._with is None:
            z = self.z.copy()
            self._with = z, InstantReader(self.model, self.run.p, z).instant(self.t, self.y)
        z, values = self._with
        z[:] = self.z
        for msym, v in modes.items():
            z[self.model.mode_index[self._flat(msym)]] = v
        return float(values()[self._flat(sym).name])

    def set_mode(self, sym: Any, value: float) -> None:
        k = self.model.mode_index[self._flat(sym)]
        if self.z[k] != value:  # (the values seen so far hold on if the mode stays; the mode-free ones always)
            self.z[k] = value
            self._modes_set = True

    def set_state(self, sym: Any, value: float) -> None:
        """Reset a state; a no-op if index reduction made ``sym`` algebraic."""
        flat = self._flat(sym)
        if flat in self.model.state_index:
            self.y[self.model.state_index[flat]] = value
            self._values = None


@lru_cache(maxsize=4096)
def _printed(expr: Any) -> str:
    """An indicator as text (sympy's printer is slow; each is printed once)."""
    return str(expr)


def apply_events(
    run: Any, t: float, y: np.ndarray, z: np.ndarray, fired: list[tuple[int, int]]
) -> tuple[np.ndarray, np.ndarray, list[EventRecord]]:
    """Modes and states right after the fired indicators [(index, ±1)], and their records.

    Crossings at one instant are applied in the model's order of indicators (not in the order
    a backend reported them), and an event that an earlier affect of the same instant made
    inactive is not fired: the outcome depends on the set of crossings only."""
    model = run.model
    z, y = z.copy(), np.array(y, dtype=float)
    records = []
    relations, events = model.reduced.relations, model.reduced.events
    for k, direction in sorted(fired):
        if k < len(relations):
            rel = relations[k]
            z[model.mode_index[rel.mode]] = 1.0 if direction > 0 else 0.0
            what = f"{_printed(rel.indicator)} {'rises' if direction > 0 else 'falls'} through 0"
            records.append(EventRecord(t, what, "relation", rel.origin))
            continue
        ev = events[k - len(relations)]
        if (ev.direction and ev.direction != direction) or not _is_active(model, ev.active, z):
            continue
        if ev.affect is not None:
            ctx = EventContext(run, t, y, z)
            ev.affect(ctx)
            z, y = ctx.z.copy(), ctx.y.copy()
        records.append(EventRecord(t, ev.name, "event", ev.origin))
    return z, y, records


@lru_cache(maxsize=4096)
def _activity(active: Any) -> tuple[tuple, Any]:
    """An event's activity expression as a function of its modes (compiled once)."""
    modes = tuple(sorted(active.free_symbols, key=str))
    return modes, sympy.lambdify(modes, active, "math")


def _is_active(model: Any, active: Any, z: np.ndarray) -> bool:
    """Whether an event with activity expression ``active`` (None: always) is watched under z."""
    if active is None:
        return True
    modes, fn = _activity(active)
    return fn(*(float(z[model.mode_index[m]]) for m in modes)) != 0


def indicator_values(run: Any, t: float, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Every indicator (an inactive event's held at 1) at one instant under modes z."""
    g = np.zeros(run.model.n_indicators)
    if len(g):
        code = run.model.code
        (code.native or code).indicators(t, np.ascontiguousarray(y, dtype=float), run.p, z, g)
    return g


def coincident_crossings(
    run: Any, g_start: np.ndarray, t: float, y: np.ndarray, z: np.ndarray, fired: list[tuple[int, int]]
) -> list[tuple[int, int]]:
    """The fired indicators and every other one that has crossed zero, in its watched direction,
    between the start of the segment (indicators ``g_start``) and the event state (t, y): they
    cross at the located instant, within its tolerance (the backend reports the earliest root)."""
    reported = {k for k, _ in fired}
    now = indicator_values(run, t, y, z).tolist()
    more = []
    for k, (before, after, direction) in enumerate(zip(g_start.tolist(), now, run.model.event_directions, strict=True)):
        sign = _sign(after)
        if before != 0.0 and sign == -_sign(before) and k not in reported and direction in (0, sign):
            more.append((k, int(sign)))
    return list(fired) + more


def _sign(x: float) -> float:
    """numpy's sign of a float (NaN for NaN) without numpy's cost per scalar."""
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else x * 0.0


def apply_start_rules(run: Any, t: float, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, dict]:
    """The components' initial-mode rules (e.g. slipping if moving): the states after
    them and the component modes they chose {mode name: value}."""
    model = run.model
    ctx = EventContext(run, t, y, z)
    for rule in model.reduced.start_rules:
        rule.affect(ctx)
    chosen = {name: ctx.z[k] for k, name in model.component_modes}
    return ctx.y, chosen
