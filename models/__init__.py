"""Strut models, test rigs and studies (installed as ``bondsim.models``)."""

from .params import SCHEMA, load_parameters, load_strut
from .rigs import drop_test, dynamic_test, quasi_static_test
from .strut import SeedTwoStageStrut, SingleStageStrut, TwoStageStrut

__all__ = [
    "SCHEMA",
    "load_parameters",
    "load_strut",
    "drop_test",
    "dynamic_test",
    "quasi_static_test",
    "SeedTwoStageStrut",
    "SingleStageStrut",
    "TwoStageStrut",
]
