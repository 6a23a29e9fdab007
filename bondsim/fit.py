"""Calibration of a strut model to a measured curve (scipy.optimize.least_squares with bounds).

``fit(strut, rig, data, free)`` adjusts the ``free={key: (lo, hi)}`` inputs (keys as in
bondsim.sweep) until the rig's channels match ``data`` on its own abscissa:

- quasi-static rig: abscissa ``stroke``, channel ``force`` (the loading branch);
- dynamic and drop rigs: abscissa ``t``, channels ``stroke`` and/or ``force``.

Each channel's residuals are divided by the measured channel's spread, so stroke [m] and
force [N] weigh alike.  The standard errors come from the Jacobian at the optimum:
cov = s²·(JᵀJ)⁻¹ with s² the residual variance per degree of freedom.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .errors import ParameterError

ABSCISSA = {"quasi_static": "stroke", "dynamic": "t", "drop": "t"}
CHANNELS = ("stroke", "force")


@dataclass
class FitResult:
    """Fitted values with their standard errors, the residual RMS and the curves.

    Variables
    ---------
    values [-]: {key: fitted value} in the key's unit
    stderr [-]: {key: standard error} from the Jacobian at the optimum
    rms [-]: residual RMS, in the channel's unit for one channel (normalised for several)
    rms_by_channel [-]: {channel: residual RMS in its unit}
    """

    values: dict[str, float]
    stderr: dict[str, float]
    rms: float
    rms_by_channel: dict[str, float]
    measured: pd.DataFrame
    fitted: pd.DataFrame
    abscissa: str
    nfev: int
    message: str
    extra: dict[str, Any] = field(default_factory=dict)

    def plot(self, path: str | os.PathLike) -> None:
        """Measured against fitted, one panel per channel, written as an image to ``path``."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        channels = [c for c in self.fitted.columns if c != self.abscissa]
        fig, axes = plt.subplots(len(channels), 1, figsize=(7, 3.2 * len(channels)), sharex=True, squeeze=False)
        x = self.measured[self.abscissa]
        for ax, channel in zip(axes[:, 0], channels, strict=True):
            ax.plot(x, self.measured[channel], ".", ms=3, label="measured")
            ax.plot(x, self.fitted[channel], "-", label="fitted")
            ax.set_ylabel(channel)
            ax.grid(True, alpha=0.3)
        axes[0, 0].legend()
        axes[0, 0].set_title(
            "\n".join(f"{k} = {v:.4g} ± {self.stderr[k]:.2g}" for k, v in self.values.items()), fontsize=9
        )
        axes[-1, 0].set_xlabel(self.abscissa)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)


def read_measured(data: str | os.PathLike | pd.DataFrame, rig: str) -> pd.DataFrame:
    """The measured curve with columns named by channel (a header's " [unit]" is dropped)."""
    frame = pd.read_csv(data) if isinstance(data, (str, os.PathLike)) else pd.DataFrame(data)
    frame = frame.rename(columns=lambda c: str(c).split(" [")[0].strip())
    abscissa = ABSCISSA[rig]
    channels = [c for c in CHANNELS if c in frame.columns and c != abscissa]
    if abscissa not in frame.columns or not channels:
        want = "force" if rig == "quasi_static" else "stroke and/or force"
        raise ParameterError(f"measured data for the {rig} rig needs columns {abscissa!r} and {want}")
    frame = frame[[abscissa, *channels]].astype(float)
    if not np.isfinite(frame.to_numpy()).all():
        raise ParameterError("measured data holds non-finite values")
    frame = frame.sort_values(abscissa).reset_index(drop=True)
    if abscissa == "t":
        _refuse_repeated_instants(frame["t"].to_numpy())
    return frame


def _refuse_repeated_instants(t: np.ndarray) -> None:
    """A measured time series has one sample per instant: at a repeated instant the residual would
    compare one side of a jump (a stiction break, a contact) with whichever side the model's
    interpolation happens to give."""
    repeated = t[1:][np.diff(t) == 0.0]
    if repeated.size:
        raise ParameterError(
            f"measured data has {repeated.size} repeated instant(s), the first at t = {float(repeated[0])!r} s; "
            "keep one sample per instant (a simulated Result repeats its event instants: "
            "np.unique(res.t, return_index=True) gives the first of each)"
        )


def build_strut(strut: Any, eos: Any, overrides: dict) -> Any:
    """A strut from a parameter-file name or path, or a copy of a strut object's parameters, with overrides."""
    from .models.params import load_strut, validate

    if isinstance(strut, (str, os.PathLike)):
        return load_strut(strut, eos=eos, overrides=overrides)
    params = copy.deepcopy(strut.params)
    for key, value in overrides.items():
        node = params
        *parents, last = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    rebuilt = type(strut)(strut.name, validate(params, "fit"), eos=eos)
    rebuilt.params = params
    return rebuilt


class CurveModel:
    """The rig's channels on the measured abscissa as a function of the free values."""

    def __init__(self, strut: Any, rig: str, measured: pd.DataFrame, fixed: dict, structural: tuple):
        from .models.keys import EOS_KEY, RIG_PREFIX, rig_function

        self.strut, self.rig, self.measured = strut, rig, measured
        self.rig_function = rig_function(rig)
        self.eos = fixed.get(EOS_KEY, getattr(getattr(strut, "primary", None), "eos", "pr"))
        self.fixed = {k: v for k, v in fixed.items() if k != EOS_KEY}
        self.structural, self.prefix = structural, RIG_PREFIX
        self.abscissa = ABSCISSA[rig]
        self.channels = [c for c in measured.columns if c != self.abscissa]

    def __call__(self, values: dict[str, float]) -> pd.DataFrame:
        from .sweep import ReusingCompiler

        inputs = {**self.fixed, **values}
        overrides = {k: v for k, v in inputs.items() if not k.startswith(self.prefix)}
        rig_args = {k[len(self.prefix) :]: v for k, v in inputs.items() if k.startswith(self.prefix)}
        group = ("fit", id(self), tuple(repr(inputs.get(k)) for k in self.structural))
        component = build_strut(self.strut, self.eos, overrides)
        res = self.rig_function(component, **rig_args, compiler=ReusingCompiler(group))
        return self.sample(res)

    def sample(self, res: Any) -> pd.DataFrame:
        """The result's channels at the measured abscissa."""
        from .models.rigs import loading_curve

        x = self.measured[self.abscissa].to_numpy()
        out = {self.abscissa: x}
        if self.abscissa == "stroke":
            stroke, force = loading_curve(res["stroke"], res["force"])
            if x.max() > stroke.max() + 1e-9:
                raise ParameterError(f"the measured stroke reaches {x.max()} m, the rig only {stroke.max()} m")
            out["force"] = np.interp(x, stroke, force)
        else:
            if x.max() > res.t[-1] + 1e-12:
                raise ParameterError(
                    f"the measured time reaches {x.max()} s, the rig only {res.t[-1]} s (rig.duration)"
                )
            out.update({c: np.interp(x, res.t, res[c]) for c in self.channels})
        return pd.DataFrame(out)


def _bounds(free: dict) -> tuple[list[str], np.ndarray, np.ndarray]:
    if not free:
        raise ParameterError("fit needs at least one free key: free={key: (lo, hi)}")
    from .sweep import bounds_of

    lo, hi = zip(*(bounds_of("free", key, bounds) for key, bounds in free.items()), strict=True)
    return list(free), np.array(lo), np.array(hi)


def _structural_keys(strut: Any, rig: str, keys: list[str], fixed: dict) -> tuple[str, ...]:
    """The free keys whose values change the equations (each value compiled, from the code cache)."""
    from .models.keys import EOS_KEY, STRUCTURAL, route

    if not isinstance(strut, (str, os.PathLike)):
        return tuple(keys)  # a strut object: no parameter file to probe, so every value is compiled
    eos = str(fixed.get(EOS_KEY, "pr"))
    return tuple(k for k in keys if route(str(strut), rig, eos, k) == STRUCTURAL)


def standard_errors(residuals: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """Standard errors of the fitted variables: sqrt(diag(s²·(JᵀJ)⁻¹)), s² = |r|²/(m − n)."""
    n_res, n_free = residuals.size, jacobian.shape[1]
    variance = float(residuals @ residuals) / max(n_res - n_free, 1)
    return np.sqrt(np.diag(variance * np.linalg.pinv(jacobian.T @ jacobian)))


def fit(
    strut: Any,
    rig: str,
    data: str | os.PathLike | pd.DataFrame,
    free: dict,
    fixed: dict | None = None,
    start: dict | None = None,
    diff_step: float = 1e-3,
    max_nfev: int = 60,
) -> FitResult:
    """Fit the ``free={key: (lo, hi)}`` inputs of a strut on a rig to a measured curve.

    Parameters
    ----------
    strut: parameter-file name or path, or a strut object; rig: "quasi_static", "dynamic", "drop";
    data: CSV path or DataFrame with columns named by channel; fixed: {key: value} held for every
    evaluation (``eos``, ``rig.duration`` ...); start: {key: first guess} (default: mid-range);
    diff_step: finite-difference step of the Jacobian, relative to the range (larger than the
    solver's tolerance); max_nfev: model evaluations allowed.
    """
    from scipy.optimize import least_squares

    from .models.keys import check_key

    rig = rig.replace("-", "_")
    measured = read_measured(data, rig)
    keys, lo, hi = _bounds(free)
    fixed = dict(fixed or {})
    for key in [*keys, *fixed]:
        check_key(key, rig)
    model = CurveModel(strut, rig, measured, fixed, _structural_keys(strut, rig, keys, fixed))
    scale = {c: float(np.ptp(measured[c])) or 1.0 for c in model.channels}

    def values_at(z: np.ndarray) -> dict[str, float]:
        return {k: float(v) for k, v in zip(keys, lo + z * (hi - lo), strict=True)}

    def residuals(z: np.ndarray) -> np.ndarray:
        curve = model(values_at(z))
        return np.concatenate([(curve[c] - measured[c]).to_numpy() / scale[c] for c in model.channels])

    z0 = np.array(
        [(float((start or {}).get(k, 0.5 * (a + b))) - a) / (b - a) for k, a, b in zip(keys, lo, hi, strict=True)]
    )
    opt = least_squares(residuals, np.clip(z0, 0.0, 1.0), bounds=(0.0, 1.0), diff_step=diff_step, max_nfev=max_nfev)
    stderr = standard_errors(opt.fun, opt.jac) * (hi - lo)
    fitted = model(values_at(opt.x))
    by_channel = {c: float(np.sqrt(np.mean((fitted[c] - measured[c]) ** 2))) for c in model.channels}
    rms = by_channel[model.channels[0]] if len(by_channel) == 1 else float(np.sqrt(np.mean(opt.fun**2)))
    return FitResult(
        values=values_at(opt.x),
        stderr={k: float(s) for k, s in zip(keys, stderr, strict=True)},
        rms=rms,
        rms_by_channel=by_channel,
        measured=measured,
        fitted=fitted,
        abscissa=model.abscissa,
        nfev=int(opt.nfev),
        message=str(opt.message),
    )
