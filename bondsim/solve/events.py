"""Events: what an affect sees, and applying the fired indicators.

Indicators are the model's relations first (each flips its mode with the
crossing direction), then the components' events (each runs its affect, which
may set modes and reset states through an :class:`EventContext`).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np

from ..result import EventRecord


class EventContext:
    """What an event affect sees: values by symbol, and mode/state setters.

    ``run`` is the simulation (bondsim.solve.run.Run): its parameter vector and
    its evaluation of every variable at one instant.
    """

    def __init__(self, run: Any, t: float, y: np.ndarray, z: np.ndarray):
        self.run, self.model = run, run.model
        self.t, self.y, self.z = t, np.array(y, dtype=float), np.array(z, dtype=float)
        self.symbol_map: dict = {}
        self._values: dict | None = None

    def _flat(self, sym: Any) -> Any:
        return self.symbol_map.get(sym, sym)

    def __getitem__(self, sym: Any) -> float:
        sym = self._flat(sym)
        m = self.model
        if sym in m.mode_index:
            return float(self.z[m.mode_index[sym]])
        if sym in m.param_index:
            return float(self.run.p[m.param_index[sym]])
        if self._values is None:
            self._values = self.run.values(self.t, self.y, self.z)
        return float(self._values[sym.name])

    def value_with(self, sym: Any, modes: dict) -> float:
        """Value of ``sym`` if the given modes ({mode symbol: value}) were set."""
        z = self.z.copy()
        for msym, v in modes.items():
            z[self.model.mode_index[self._flat(msym)]] = v
        return float(self.run.values(self.t, self.y, z)[self._flat(sym).name])

    def set_mode(self, sym: Any, value: float) -> None:
        self.z[self.model.mode_index[self._flat(sym)]] = value
        self._values = None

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
    """Modes and states right after the fired indicators [(index, ±1)], and their records."""
    model = run.model
    z, y = z.copy(), np.array(y, dtype=float)
    records = []
    relations, events = model.reduced.relations, model.reduced.events
    for k, direction in fired:
        if k < len(relations):
            rel = relations[k]
            z[model.mode_index[rel.mode]] = 1.0 if direction > 0 else 0.0
            what = f"{_printed(rel.indicator)} {'rises' if direction > 0 else 'falls'} through 0"
            records.append(EventRecord(t, what, "relation", rel.origin))
            continue
        ev = events[k - len(relations)]
        if ev.direction and ev.direction != direction:
            continue
        if ev.affect is not None:
            ctx = EventContext(run, t, y, z)
            ev.affect(ctx)
            z, y = ctx.z.copy(), ctx.y.copy()
        records.append(EventRecord(t, ev.name, "event", ev.origin))
    return z, y, records


def apply_start_rules(run: Any, t: float, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, dict]:
    """The components' initial-mode rules (e.g. slipping if moving): the states after
    them and the component modes they chose {mode name: value}."""
    model = run.model
    ctx = EventContext(run, t, y, z)
    for rule in model.reduced.start_rules:
        rule.affect(ctx)
    chosen = {name: ctx.z[k] for k, name in enumerate(model.mode_names) if name in model.flat.modes}
    return ctx.y, chosen
