"""Pure-fluid constants: molar mass, critical point, acentric factor, ideal-gas c_v."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from bondsim.errors import ParameterError

#: Molar gas constant [J/(mol K)] (CODATA 2018, exact since the SI redefinition).
R = 8.314462618


def _require_positive(owner: str, field: str, value: Any) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{owner}: {field} must be a number, got {value!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{owner}: {field} must be positive and finite, got {value!r}")
    return value


@dataclass(frozen=True)
class Fluid:
    """Constants of a pure fluid, as needed by the cubic equations of state.

    Parameters
    ----------
    name [-]: fluid name, e.g. ``"nitrogen"``
    molar_mass [kg/mol]: molar mass M
    Tc [K]: critical temperature
    pc [Pa]: critical pressure
    omega [-]: acentric factor, seed paper eq. 35; only required to be finite
        (quantum gases such as He and H2 have a negative one)
    cv0 [J/(kg*K)]: constant ideal-gas isochoric heat capacity; default the rigid
        diatomic value 5/2 R/M (translation + rotation, vibration frozen)
    """

    name: str
    molar_mass: float
    Tc: float
    pc: float
    omega: float
    cv0: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"Fluid: name must be a non-empty string, got {self.name!r}")
        owner = f"Fluid({self.name!r})"
        for field in ("molar_mass", "Tc", "pc"):
            object.__setattr__(self, field, _require_positive(owner, field, getattr(self, field)))
        try:
            omega = float(self.omega)
        except (TypeError, ValueError):
            raise ParameterError(f"{owner}: omega must be a number, got {self.omega!r}") from None
        if not math.isfinite(omega):
            raise ParameterError(f"{owner}: omega must be finite, got {self.omega!r}")
        object.__setattr__(self, "omega", omega)
        cv0 = 2.5 * R / self.molar_mass if self.cv0 is None else self.cv0
        object.__setattr__(self, "cv0", _require_positive(owner, "cv0", cv0))

    @property
    def r(self) -> float:
        """Specific gas constant r = R/M [J/(kg K)]."""
        return R / self.molar_mass


#: Nitrogen: critical point of Span et al. (2000), acentric factor 0.0372.
NITROGEN = Fluid("nitrogen", 0.0280134, 126.192, 3.3958e6, 0.0372)

#: Dry air as a pseudo-pure fluid; critical point as given by Lemmon et al. (2000).
AIR = Fluid("air", 0.0289586, 132.5306, 3.786e6, 0.0335)
