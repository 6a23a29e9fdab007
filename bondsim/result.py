"""Simulation results: named time series, events, export and plotting."""

from __future__ import annotations

import csv
import difflib
import html
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import ParameterError

if TYPE_CHECKING:
    from .energy import EnergyAudit


class SeriesTable(Mapping):
    """Series of one run as the rows of one array: ``names[k]`` -> ``columns[k]`` (a view)."""

    def __init__(self, names: list[str], columns: np.ndarray):
        if len(names) != len(columns):
            raise ValueError(f"{len(names)} names for {len(columns)} series")
        self.names, self.columns = names, columns
        self._rows: dict[str, int] | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        if self._rows is None:
            self._rows = {n: k for k, n in enumerate(self.names)}
        return self.columns[self._rows[name]]

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)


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

    def __init__(self, t, series: Mapping[str, np.ndarray], events=(), units=None, info=None, symbol_names=None):
        """``series``: {name: values}, or a SeriesTable (its views by name are made on first use)."""
        self.t = np.asarray(t, dtype=float)
        self._table = series if isinstance(series, SeriesTable) else None
        self._built: dict[str, np.ndarray] | None = None if self._table is not None else dict(series)
        self.events = list(events)
        self.units = dict(units or {})
        self.info = dict(info or {})
        # a component's own symbol (``body.s`` in user code) -> its flat name ("body.s")
        self.symbol_names = dict(symbol_names or {})
        self.energy_audit: EnergyAudit | None = None  # when the model was compiled with energy=True

    @property
    def _series(self) -> dict[str, np.ndarray]:
        """The series by name (views on the run's table, made on first use)."""
        if self._built is None:
            assert self._table is not None
            self._built = dict(zip(self._table.names, self._table.columns, strict=True))
        return self._built

    def _name(self, key) -> str:
        if isinstance(key, str):
            return key
        try:
            return self.symbol_names[key]
        except (KeyError, TypeError):
            raise KeyError(f"{key!r} is neither a variable name nor a symbol of this result's model") from None

    def __getitem__(self, key) -> np.ndarray:
        """A series by its flat name (``"body.s"``) or by the component's symbol (``body.s``)."""
        name = self._name(key)
        try:
            return self._series[name]
        except KeyError:
            close = difflib.get_close_matches(name, self._series, n=6, cutoff=0.6)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise KeyError(f"no variable or channel {name!r} in the result{hint}") from None

    def __contains__(self, key) -> bool:
        try:
            return self._name(key) in self._series
        except KeyError:
            return False

    def __len__(self) -> int:
        """Number of series (iteration gives their names, as for a mapping)."""
        return len(self._series)

    def __iter__(self):
        return iter(self._series)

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

    def energy(self, until: float | None = None):
        """The energy audit as a pandas DataFrame: one row per component with power ports
        (dotted name), columns ``supplied`` (by sources), ``stored`` (change of stored energy)
        and ``dissipated`` [J], from the start to the end of the run (or to the last output
        time ≤ ``until`` [s]).  Integrated by the solver (bondsim.energy); needs a model
        compiled with ``energy=True``.  ``attrs``: ``closure`` = Σ supplied − Σ stored −
        Σ dissipated [J], ``input`` (energy released) [J], ``relative_closure``, ``types``."""
        return self._audit().table(self._series, self._audit_index(until))

    def energy_totals(self, until: float | None = None) -> dict[str, dict[str, float]]:
        """The rows of ``energy(until)`` as plain numbers, {component: {"supplied": ..., "stored":
        ..., "dissipated": ...}} [J], without building the DataFrame (a sweep reads them per run)."""
        totals = self._audit().totals(self._series, self._audit_index(until))
        return {name: dict(zip(("supplied", "stored", "dissipated"), row, strict=True)) for name, row in totals.items()}

    def _audit(self) -> EnergyAudit:
        if self.energy_audit is None:
            raise ParameterError("this result has no energy audit: compile the model with compile(energy=True)")
        return self.energy_audit

    def _audit_index(self, until: float | None) -> int:
        """The last output index at or before ``until`` [s] (the end when None)."""
        if not len(self.t):
            raise ParameterError("the result has no output points")
        k = len(self.t) - 1 if until is None else int(np.searchsorted(self.t, until, side="right")) - 1
        if k < 0:
            raise ParameterError(f"until = {until} s is before the first output time {self.t[0]} s")
        return k

    def plot_energy(self, path=None, until: float | None = None, ax=None):
        """Bar chart of the energy audit (supplied, stored, dissipated per component [kJ]);
        saved to ``path`` if given; returns the axes."""
        try:
            import matplotlib.pyplot as plt
        except ImportError:
            raise ImportError("Result.plot_energy() needs matplotlib: pip install matplotlib") from None
        table = self.energy(until)
        shown = table[(table.abs() > 1e-9 * table.attrs["input"]).any(axis=1)]
        shown = shown if len(shown) else table  # (nothing moved: every row, all zero)
        if ax is None:
            _, ax = plt.subplots(figsize=(8, 0.35 * len(shown) + 1.5))
        (shown / 1e3).plot.barh(ax=ax, width=0.8)
        ax.set_xlabel("energy [kJ]")
        ax.set_title(f"energy audit (closure {table.attrs['relative_closure']:.1e} of the input)")
        ax.invert_yaxis()
        ax.grid(True, axis="x", alpha=0.3)
        if path is not None:
            ax.figure.tight_layout()
            ax.figure.savefig(path, dpi=120)
        return ax

    def __repr__(self):
        return f"<Result {len(self.t)} points, {len(self._series)} series, {len(self.events)} events>"

    def _repr_html_(self) -> str:
        """Notebook view: the run's info, then every series with its unit and range."""
        esc = html.escape
        span = f"t = {self.t[0]:.6g} … {self.t[-1]:.6g} s" if len(self.t) else "no points"
        info = "".join(
            f"<tr><td>{esc(str(k))}</td><td>{esc(_short(v))}</td></tr>" for k, v in self.info.items() if k != "params"
        )
        rows = "".join(
            f"<tr><td>{esc(n)}</td><td>{esc(self.units.get(n, ''))}</td>"
            f"<td>{np.min(v):.6g}</td><td>{np.max(v):.6g}</td></tr>"
            for n, v in self._series.items()
            if len(v)
        )
        return (
            f"<div><b>Result</b>: {len(self.t)} points, {len(self._series)} series, {len(self.events)} events, "
            f"{span}<table><tr><th>info</th><th>value</th></tr>{info}</table>"
            f"<div style='max-height:24em;overflow:auto'><table><tr><th>series</th><th>unit</th>"
            f"<th>min</th><th>max</th></tr>{rows}</table></div></div>"
        )


def _short(value) -> str:
    text = f"{value:.6g}" if isinstance(value, float) else str(value)
    return text if len(text) <= 80 else text[:77] + "..."
