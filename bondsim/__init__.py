"""bondsim — acausal, equation-based modelling of thermo-hydraulic-mechanical
systems, built first for aircraft oleo-pneumatic shock absorbers."""

from .component import Component, Equation, Event, Port
from .domains import Hydraulic, Thermal, Translational
from .errors import (
    BondsimError,
    ConnectionError,
    MediumRangeError,
    ParameterError,
    SimulationError,
    StructureError,
    UnitError,
)
from .result import Result
from .signals import Input
from .symbols import der, t
from .system import System

__version__ = "0.1.0"

__all__ = [
    "Input",
    "Component",
    "Equation",
    "Event",
    "Port",
    "System",
    "Result",
    "der",
    "t",
    "Translational",
    "Hydraulic",
    "Thermal",
    "BondsimError",
    "ConnectionError",
    "StructureError",
    "UnitError",
    "ParameterError",
    "MediumRangeError",
    "SimulationError",
]
