"""Simulation results: named time series, events, export and plotting."""

from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np


@dataclass
class EventRecord:
    """One located event: time [s], name, kind ('relation' or 'event') and origin component."""

    time: float
    name: str
    kind: str
    origin: str


class Result:
    """Named time series of one simulation.

    ``res.t`` is the time vector [s]; ``res["body.s"]`` any model variable (or
    derivative ``"der(body.s)"``, or a channel added by a test rig); ``res.events``
    the located events.  Event instants appear twice in ``t`` (left and right
    limits), so discontinuous variables are exact at both sides.
    """

    def __init__(self, t, series: dict, events=(), units=None, info=None):
        self.t = np.asarray(t, dtype=float)
        self._series = dict(series)
        self.events = list(events)
        self.units = dict(units or {})
        self.info = dict(info or {})

    def __getitem__(self, name):
        try:
            return self._series[name]
        except KeyError:
            close = [k for k in self._series if name.split(".")[-1] in k][:8]
            hint = f"; similar: {', '.join(close)}" if close else ""
            raise KeyError(f"no variable or channel {name!r} in the result{hint}") from None

    def __contains__(self, name):
        return name in self._series

    def add_channel(self, name, values, unit=""):
        values = np.asarray(values, dtype=float)
        if values.shape != self.t.shape:
            raise ValueError(f"channel {name!r} has shape {values.shape}, time has {self.t.shape}")
        self._series[name] = values
        if unit:
            self.units[name] = unit

    @property
    def names(self):
        return list(self._series)

    def at(self, time, name):
        """Linear interpolation of ``name`` at ``time`` (scalar or array) [s]."""
        return np.interp(time, self.t, self[name])

    def event_times(self, name=None):
        return np.array([e.time for e in self.events if name is None or name in e.name])

    def to_csv(self, path, names=None):
        names = names or self.names
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t"] + [f"{n} [{self.units[n]}]" if self.units.get(n) else n for n in names])
            cols = [self.t] + [self[n] for n in names]
            for row in zip(*cols, strict=False):
                w.writerow([f"{v:.10g}" for v in row])

    def to_dataframe(self):
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.to_dataframe() needs pandas: pip install pandas") from None
        return pd.DataFrame({"t": self.t, **self._series})

    def plot(self, names, ax=None, **kwargs):
        """Plot the named series against time with matplotlib; returns the axes."""
        try:
            import matplotlib.pyplot as plt
        except ImportError:
            raise ImportError("Result.plot() needs matplotlib: pip install matplotlib") from None
        if isinstance(names, str):
            names = [names]
        if ax is None:
            _, ax = plt.subplots()
        for n in names:
            unit = self.units.get(n, "")
            ax.plot(self.t, self[n], label=f"{n} [{unit}]" if unit else n, **kwargs)
        ax.set_xlabel("t [s]")
        ax.legend()
        ax.grid(True, alpha=0.3)
        return ax

    def __repr__(self):
        return f"<Result {len(self.t)} points, {len(self._series)} series, {len(self.events)} events>"
