"""Oleo-pneumatic strut models assembled only from library components.

Coordinates: flange_a is the cylinder (aircraft side), flange_b the piston
(axle side); the stroke is x = s_b − s_a (compression positive).

TwoStageStrut (seed paper, Fig. 1–2):
  lower oil chamber ──(metering-pin orifice)──▶ primary chamber (oil + gas)
  primary gas ⇄ floating piston ⇄ secondary high-pressure gas
The oil pushed through the orifice (hydraulic area A_h) rises under the
primary gas and compresses it; an annulus of (pneumatic − hydraulic) area,
if any, compresses it directly.  The floating piston rests on its stop until
the primary pressure overcomes the secondary precharge.
"""

from __future__ import annotations

from bondsim.components.contact import EndStop
from bondsim.components.friction import KarnoppFriction
from bondsim.components.gas import GasChamber
from bondsim.components.hydraulic import MeteringPin, OilChamber, Orifice
from bondsim.components.mechanical import Mass
from bondsim.components.media import HydraulicOil
from bondsim.components.thermal import FixedTemperature, HeatTransfer

from bondsim import Component, Translational


class _Strut(Component):
    """Shared parts: ports, lower chamber, orifice, primary gas, seals, main stops."""

    def __init__(self, name, p, eos, secondary):
        super().__init__(name)
        self.flange_a = self.port("flange_a", Translational, "cylinder (aircraft side)")
        self.flange_b = self.port("flange_b", Translational, "piston (axle side)")
        g, oil_p, prim, st = p["geometry"], p["oil"], p["primary"], p["end_stops"]
        A_h, A_p, stroke = g["hydraulic_area"], g["pneumatic_area"], g["stroke"]
        oil = HydraulicOil(
            rho0=oil_p["density"],
            bulk_modulus=oil_p["bulk_modulus"],
            expansion=oil_p["expansion"],
            cp=oil_p["specific_heat"],
        )
        self.lower = self.add(
            OilChamber(
                "lower", oil, V0=g["lower_oil_volume"], area=A_h, p_start=prim["pressure"], T_start=prim["temperature"]
            )
        )
        orf = p["orifice"]
        self.orifice = self.add(
            Orifice(
                "orifice",
                MeteringPin.linear(orf["area_extended"], orf["area_compressed"], stroke),
                Cd=orf["discharge_coefficient"],
                rho=oil_p["density"],
                recoil_area=orf.get("recoil_area"),
            )
        )
        walls = {}
        if A_p > A_h:
            walls["annulus"] = (A_p - A_h, +1, 0.0)
        fp = p.get("floating_piston")
        if secondary:
            x0 = -(p["secondary"]["pressure"] - prim["pressure"]) * fp["area"] / st["stiffness"]
            walls["float"] = (fp["area"], -1, x0)
        self.primary = self.add(
            GasChamber(
                "primary",
                eos,
                V0=prim["volume"],
                p0=prim["pressure"],
                T0=prim["temperature"],
                liquid=True,
                liquid_density=oil_p["density"],
                walls=walls,
            )
        )
        self.wall_temperature = self.add(FixedTemperature("wall", p["thermal"]["wall_temperature"]))
        self.primary_heat = self.add(HeatTransfer("primary_heat", prim["heat_conductance"]))
        # the stops first: their initial contact modes must be set before the friction's
        # initial-mode rules read the force the seals would have to hold
        self.stops = self.add(EndStop("stops", 0.0, stroke, st["stiffness"], st["damping"], st["penetration"]))
        seals = p["friction"]["seals"]
        self.seals = self.add(
            KarnoppFriction(
                "seals",
                seals["stiction"],
                seals["coulomb"],
                seals["viscous"],
                seals["stribeck_velocity"],
                stuck=seals["stiction"] > 0,
            )
        )
        a, b = self.flange_a, self.flange_b
        # the primary chamber has a housing port only when it has moving walls
        # (the floating piston, or an annulus when the pneumatic area exceeds the hydraulic one)
        self.connect(
            a,
            self.lower.housing,
            self.orifice.stroke_a,
            self.seals.flange_a,
            self.stops.flange_a,
            *([self.primary.housing] if walls else []),
        )
        self.connect(
            b,
            self.lower.wall,
            self.orifice.stroke_b,
            self.seals.flange_b,
            self.stops.flange_b,
            *([self.primary.walls["annulus"][2]] if "annulus" in walls else []),
        )
        self.connect(self.lower.port_a, self.orifice.port_a)
        self.connect(self.orifice.port_b, self.primary.liquid)
        self.connect(self.primary.heat, self.primary_heat.port_a)
        self.connect(self.primary_heat.port_b, self.wall_temperature.port)
        if secondary:
            sec = p["secondary"]
            self.secondary = self.add(
                GasChamber(
                    "secondary",
                    eos,
                    V0=sec["volume"],
                    p0=sec["pressure"],
                    T0=sec["temperature"],
                    walls={"float": (fp["area"], +1, x0)},
                )
            )
            self.piston = self.add(Mass("floating_piston", fp["mass"], s_start=x0))
            self.piston_stops = self.add(
                EndStop("piston_stops", 0.0, fp["travel"], st["stiffness"], st["damping"], st["penetration"])
            )
            fr = p["friction"]["floating_piston"]
            piston_parts = []
            if fr["stiction"] > 0 or fr["viscous"] > 0:  # zero friction: no component, no events
                # the seal friction acts while the piston is off its stops (on a stop, the stop carries the load)
                self.piston_friction = self.add(
                    KarnoppFriction(
                        "piston_friction",
                        fr["stiction"],
                        fr["coulomb"],
                        fr["viscous"],
                        fr["stribeck_velocity"],
                        stuck=fr["stiction"] > 0,
                        free_range=(0.0, fp["travel"]),
                    )
                )
                piston_parts = [self.piston_friction]
            self.secondary_heat = self.add(HeatTransfer("secondary_heat", sec["heat_conductance"]))
            self.connect(a, self.secondary.housing, self.piston_stops.flange_a, *[c.flange_a for c in piston_parts])
            self.connect(
                self.piston.flange,
                self.primary.walls["float"][2],
                self.secondary.walls["float"][2],
                self.piston_stops.flange_b,
                *[c.flange_b for c in piston_parts],
            )
            self.connect(self.secondary.heat, self.secondary_heat.port_a)
            self.connect(self.secondary_heat.port_b, self.wall_temperature.port)
        self.static_extension = -prim["pressure"] * A_p / st["stiffness"]  # resting on the extension stop

    def channels(self, prefix):
        """Flat variable names behind the standard result channels."""
        base = f"{prefix}." if prefix else ""
        ch = {
            "stroke": f"{base}stops.x",
            "stroke_rate": f"{base}seals.v",
            "force": f"{base}flange_b.f",
            "p_primary": f"{base}primary.p",
            "T_primary": f"{base}primary.T",
            "p_lower": f"{base}lower.p",
        }
        if hasattr(self, "secondary"):
            ch.update(
                {
                    "p_secondary": f"{base}secondary.p",
                    "T_secondary": f"{base}secondary.T",
                    "floating_piston": f"{base}piston_stops.x",
                }
            )  # relative to the cylinder
        return ch


class TwoStageStrut(_Strut):
    """Two-chamber naval strut (seed paper): lower oil chamber, metering-pin
    orifice, primary oil+gas chamber, floating piston and secondary gas chamber,
    Karnopp friction on seals and floating piston, elastic end-stops, wall heat
    transfer.  Ports: flange_a (cylinder), flange_b (piston).
    ``params``: the nested dict of a strut TOML file; ``eos``: any EOS for both gases.
    """

    def __init__(self, name, params, eos="pr"):
        super().__init__(name, params, eos, secondary=True)


class SingleStageStrut(_Strut):
    """Conventional single-chamber strut from the same parts (no secondary chamber)."""

    def __init__(self, name, params, eos="pr"):
        super().__init__(name, params, eos, secondary=False)
