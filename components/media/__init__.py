"""Working media of the oleo-pneumatic strut: gas equations of state and hydraulic oil.

Gas EOS are defined by their specific Helmholtz energy a(T, v) (see
:mod:`.base`); all properties, numeric and symbolic, are derived from it.
"""

from .base import HelmholtzEOS, ValidityRange
from .cubic import CubicEOS, PengRobinson, RedlichKwongSoave, VanDerWaals
from .fluid import AIR, NITROGEN, Fluid, R
from .ideal import IdealGas
from .liquid import HydraulicOil
from .registry import EOS_BY_NAME, EOS_VARIANTS, make_eos
from .span import SpanNitrogen

__all__ = [
    "AIR",
    "EOS_BY_NAME",
    "EOS_VARIANTS",
    "NITROGEN",
    "R",
    "CubicEOS",
    "Fluid",
    "HelmholtzEOS",
    "HydraulicOil",
    "IdealGas",
    "PengRobinson",
    "RedlichKwongSoave",
    "SpanNitrogen",
    "ValidityRange",
    "VanDerWaals",
    "make_eos",
]
