"""Look up a gas EOS by short or full name."""

from __future__ import annotations

from collections.abc import Callable

from bondsim.errors import ParameterError

from .base import HelmholtzEOS
from .cubic import PengRobinson, RedlichKwongSoave, VanDerWaals
from .fluid import NITROGEN, Fluid
from .ideal import IdealGas
from .span import SpanNitrogen

#: Short names of the gas equations of state.
EOS_BY_NAME = {
    "ideal": IdealGas,
    "vdw": VanDerWaals,
    "rks": RedlichKwongSoave,
    "pr": PengRobinson,
    "span": SpanNitrogen,
}

#: Named variants: an EOS class with a labelled simplification, built by the factory.
EOS_VARIANTS: dict[str, Callable[[Fluid], HelmholtzEOS]] = {
    # Span's residual part with the constant c_v0 = 5/2 R/M ideal part of the cubic EOS (as the seed)
    "span-cv0": lambda fluid: SpanNitrogen(fluid, ideal="constant"),
}

# Spellings people use, normalised by _normalise().
_ALIASES = {
    "ideal-gas": "ideal",
    "idealgas": "ideal",
    "van-der-waals": "vdw",
    "vanderwaals": "vdw",
    "redlich-kwong-soave": "rks",
    "soave-redlich-kwong": "rks",
    "srk": "rks",
    "peng-robinson": "pr",
    "pengrobinson": "pr",
    "span-nitrogen": "span",
    "spannitrogen": "span",
    "span2000": "span",
    "span-constant-cv": "span-cv0",
    "span-constant-cv0": "span-cv0",
}


def _normalise(name: str) -> str:
    return "-".join(name.strip().lower().replace("_", " ").replace("-", " ").split())


def make_eos(name_or_obj, fluid: Fluid = NITROGEN) -> HelmholtzEOS:
    """EOS instance from a name (``"pr"``, ``"Peng-Robinson"``, ``"span"``, ``"span-cv0"``, ...),
    an EOS class, or an EOS instance (returned unchanged)."""
    if isinstance(name_or_obj, HelmholtzEOS):
        return name_or_obj
    if isinstance(name_or_obj, type) and issubclass(name_or_obj, HelmholtzEOS):
        return name_or_obj(fluid)
    if isinstance(name_or_obj, str):
        key = _normalise(name_or_obj)
        key = _ALIASES.get(key, key)
        if key in EOS_BY_NAME:
            return EOS_BY_NAME[key](fluid)
        if key in EOS_VARIANTS:
            return EOS_VARIANTS[key](fluid)
    valid = ", ".join(sorted(EOS_BY_NAME) + sorted(EOS_VARIANTS))
    valid += " (or full names: " + ", ".join(sorted(_ALIASES)) + ")"
    raise ParameterError(f"unknown equation of state {name_or_obj!r}; valid names: {valid}")
