"""bondsim component library (installed as ``bondsim.components``)."""

from .contact import EndStop, Tyre
from .friction import KarnoppFriction
from .gas import GasChamber, PolytropicGasChamber
from .hydraulic import MeteringPin, OilChamber, Orifice
from .interfaces import PartialCompliant, PartialTwoFlanges
from .mechanical import Damper, Fixed, Mass, RigidLink, Spring
from .sources import Force, Position, Velocity
from .thermal import FixedTemperature, HeatCapacitor, HeatTransfer

__all__ = [
    "EndStop",
    "Tyre",
    "KarnoppFriction",
    "GasChamber",
    "PolytropicGasChamber",
    "MeteringPin",
    "OilChamber",
    "Orifice",
    "PartialCompliant",
    "PartialTwoFlanges",
    "Damper",
    "Fixed",
    "Mass",
    "RigidLink",
    "Spring",
    "Force",
    "Position",
    "Velocity",
    "FixedTemperature",
    "HeatCapacitor",
    "HeatTransfer",
]
