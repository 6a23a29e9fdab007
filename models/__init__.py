"""Strut models, test rigs and studies (installed as ``bondsim.models``)."""

from .keys import model_values, rig_function, route
from .params import SCHEMA, load_parameters, load_strut
from .rigs import drop_test, dynamic_test, quasi_static_test
from .servicing import servicing_chart, servicing_table
from .strut import SeedTwoStageStrut, SingleStageStrut, TwoStageStrut

__all__ = [
    "SCHEMA",
    "load_parameters",
    "load_strut",
    "drop_test",
    "dynamic_test",
    "quasi_static_test",
    "model_values",
    "rig_function",
    "route",
    "servicing_chart",
    "servicing_table",
    "SeedTwoStageStrut",
    "SingleStageStrut",
    "TwoStageStrut",
]
