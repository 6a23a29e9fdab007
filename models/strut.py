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

SeedTwoStageStrut (seed paper, eq. 1): the orifice support carries the primary
unit and engages the secondary chamber once the piston is on its stops; a
metering pin of section A_mp reaches into the upper chamber (it displaces A_mp
of it per metre of stroke and sees p_u), and a ring of the piston (A_ph) moves
oil from the upper chamber into the orifice-support volume (p_ph) through the
support's holes.

Recoil chamber (any strut with a ``[recoil]`` section): the annulus between the
cylinder bore and the piston tube, closed by the piston's upper bearing and the
cylinder's gland.  The compression stroke enlarges it (A_r per metre), and it
refills from the lower chamber through a check valve of large area; the extension
stroke shrinks it and drives its oil back through small recoil holes only, so it
is pressurised on extension and its pressure on the ring A_r resists the extension
(no oil is pulled anywhere).  The bearing's upper face then is the bore, A_h + A_r:
the lower chamber's wall, of which A_r·v refills the annulus and A_h·v (less the
pin's A_mp) passes the orifice, so ``geometry.hydraulic_area`` keeps its meaning.
"""

from __future__ import annotations

from bondsim.components.contact import EndStop
from bondsim.components.friction import KarnoppFriction
from bondsim.components.gas import GasChamber
from bondsim.components.hydraulic import MeteringPin, OilChamber, Orifice
from bondsim.components.mechanical import Mass
from bondsim.components.thermal import FixedTemperature, HeatTransfer
from bondsim.components.volumes import WallSpec

from bondsim import Component, Port, Translational

from .params import oil_medium, setting

#: [Pa] the refill valve's transition (Orifice's smooth check-valve weight; its default, 0.1 MPa, is for the main
#: orifice's flapper).  A smooth valve of 160 times the holes' area leaves a leaky branch: the half-open valve passes a
#: slow extension at a few hundred pascal (over 10 kPa a 0.2 m/s extension settled at 800 Pa instead of the holes'
#: 2.7 MPa).  Over 1 kPa only extensions below 8.5 cm/s can stay on it, where the holes would resist with < 1 kN, and
#: the closed valve leaks 5e-6 of the holes' area at 2.7 MPa; 300 Pa, a few times the solver's tolerance on a 40 MPa
#: pressure, stalled CVODE in the naval strut's quasi-static ramp (RKS, t = 5521 s)
RECOIL_VALVE_DP = 1.0e3


class _Strut(Component):
    """Shared parts: ports, lower chamber, orifice, primary gas and oil, seals, main stops."""

    def __init__(self, name, p, eos, secondary):
        """``secondary``: False (single stage), True (floating piston) or "support" (the seed's
        orifice support engaging a secondary chamber behind it)."""
        super().__init__(name)
        self.flange_a = self.port("flange_a", Translational, "cylinder (aircraft side)")
        self.flange_b = self.port("flange_b", Translational, "piston (axle side)")
        self.oil = oil_medium(p)
        self.wall_temperature = self.add(FixedTemperature("wall", p["thermal"]["wall_temperature"]))
        # the stops first: their initial contact modes must be set before the friction's
        # initial-mode rules read the force the seals would have to hold
        st = p["end_stops"]
        self.stops = self.add(
            EndStop("stops", 0.0, p["geometry"]["stroke"], st["stiffness"], st["damping"], st["penetration"])
        )
        self.static_extension = -p["primary"]["pressure"] * p["geometry"]["pneumatic_area"] / st["stiffness"]
        self.stroke_limit = p["geometry"]["stroke"]
        self.housing = self.flange_a  # what the primary unit's chambers and stops are fixed to
        # the seed's orifice-support oil volume (p_ph, A_ph)
        self.has_support_oil = secondary == "support" and setting(p, "support.oil_area") is not None
        if secondary == "support":
            self._add_support(p, eos)
        x0 = self._floating_piston_seat(p) if secondary is True else None
        self.has_recoil = setting(p, "recoil.annulus_area") is not None
        self._add_oil_path(p)
        if self.has_recoil:
            self._add_recoil(p)
        self._add_primary(p, eos, x0)
        if self.has_support_oil:
            self._add_support_oil(p)
        self._add_seals(p)
        if secondary is True:
            self._add_secondary(p, eos, x0)

    def _add_support(self, p: dict, eos) -> None:
        """The seed's second stage: the orifice support carries the primary unit and closes a
        high-pressure chamber (area A_HP, precharge P_HP) on the cylinder; it rests on its seat
        until the primary stops' force exceeds P_HP·A_HP plus its seal stiction F_μ3."""
        sec, sup, st = p["secondary"], p["support"], p["end_stops"]
        # pressed onto its seat by P_HP·A_HP alone: the primary gas's push on the support is held
        # by the primary extension stop, which pulls the support back as hard (it subtracted
        # p0·A_p here, so the support started 25 kN out of balance and jumped in the first ms)
        x0 = -sec["pressure"] * sup["area"] / st["stiffness"]
        self.support, self.support_stops, self.support_friction = self._add_secondary_stage(
            p, eos, x0, "support", ("support", "support_stops", "support_friction")
        )
        self.housing = self.support.flange
        self.static_extension += x0
        self.stroke_limit += sup["travel"]

    @staticmethod
    def _floating_piston_seat(p) -> float:
        """The floating piston's start position [m]: pressed onto its seat by p2 − p1."""
        return (
            -(p["secondary"]["pressure"] - p["primary"]["pressure"])
            * p["floating_piston"]["area"]
            / p["end_stops"]["stiffness"]
        )

    def _oil_to_wall(self, name, port, conductance):
        link = self.add(HeatTransfer(name, conductance))
        self.connect(port, link.port_a)
        self.connect(link.port_b, self.wall_temperature.port)

    def _add_oil_path(self, p: dict) -> None:
        """Lower oil chamber and metering-pin orifice (upstream density, enthalpy upwind)."""
        g, prim, orf = p["geometry"], p["primary"], p["orifice"]
        pin = setting(p, "geometry.pin_area")
        annulus = setting(p, "recoil.annulus_area")
        self.lower = self.add(
            OilChamber(
                "lower",
                self.oil,
                V0=g["lower_oil_volume"],
                # A_L − A_mp: the pin's section sees p_u; with a recoil chamber the bearing's face
                # is the bore, A_L + A_r (its ring A_r has the recoil chamber below it)
                area=g["hydraulic_area"] + (annulus or 0.0) - (pin or 0.0),
                p_start=prim["pressure"],
                T_start=prim["temperature"],
            )
        )
        self.orifice = self.add(
            Orifice(
                "orifice",
                MeteringPin.linear(orf["area_extended"], orf["area_compressed"], g["stroke"]),
                Cd=orf["discharge_coefficient"],
                recoil_area=setting(p, "orifice.recoil_area"),
                oil=self.oil,
            )
        )
        self.connect(self.housing, self.lower.housing, self.orifice.stroke_a, self.stops.flange_a)
        self.connect(self.flange_b, self.lower.wall, self.orifice.stroke_b, self.stops.flange_b)
        self.connect(self.lower.port_a, self.orifice.port_a)
        self.connect(self.lower.heat, self.orifice.heat_a)
        self._oil_to_wall("lower_heat", self.lower.heat, setting(p, "thermal.oil_conductance"))

    def _add_recoil(self, p: dict) -> None:
        """The recoil chamber (``recoil``): the annulus (area A_r) between the cylinder bore and the
        piston tube, enlarged by the compression stroke (direction −1, as the support oil), and the
        ``recoil_valve`` between it and the lower chamber, the oil over the piston head that the
        bearing separates it from: a constant-area Orifice whose forward area is the refill
        (check) valve's, open from the lower chamber into the annulus on compression, and whose
        reverse area is the recoil holes', the only way out on extension (upstream density,
        enthalpy upwind: the holes' loss heats the lower chamber's oil).  Its housing is the body
        the lower chamber and the primary stops are fixed to (the cylinder; the seed strut's
        orifice support, which carries the primary unit: on the cylinder the support's travel
        would pump oil into the annulus and put p_L·A_r on the support's balance).  Its own heat
        link to the housing wall."""
        rc = p["recoil"]
        self.recoil_valve = Orifice(
            "recoil_valve",
            MeteringPin.constant(rc["refill_area"]),
            Cd=p["orifice"]["discharge_coefficient"],
            recoil_area=rc["hole_area"],
            oil=self.oil,
            valve_dp=RECOIL_VALVE_DP,
        )
        self.recoil = self._add_piston_oil_volume(
            p, "recoil", rc["volume"], rc["annulus_area"], self.recoil_valve, self.lower.port_b, self.lower.heat
        )

    def _add_piston_oil_volume(
        self, p: dict, name: str, V0: float, area: float, valve: Orifice, source: Port, source_heat: Port
    ) -> OilChamber:
        """An oil volume ``name`` [V0 m³ at full extension] that a ring of the piston (``area`` [m²])
        enlarges as the strut compresses (direction −1), on ``self.housing``; it fills from and
        empties into the oil at the hydraulic port ``source`` (its heat port ``source_heat``)
        through the Orifice ``valve`` (port_a on the source side: upstream density, enthalpy
        upwind, so the valve's loss heats the receiving oil), and has its own heat link to the
        housing wall.  Returns the OilChamber; the valve is added after it."""
        prim = p["primary"]
        chamber = self.add(
            OilChamber(
                name,
                self.oil,
                V0=V0,
                area=area,
                direction=-1,  # the compression stroke enlarges it
                p_start=prim["pressure"],
                T_start=prim["temperature"],
            )
        )
        self.add(valve)
        self.connect(self.housing, chamber.housing)
        self.connect(self.flange_b, chamber.wall)
        self.connect(source, valve.port_a)
        self.connect(valve.port_b, chamber.port_a)
        self.connect(source_heat, valve.heat_a)
        self.connect(valve.heat_b, chamber.heat)
        self._oil_to_wall(f"{name}_heat", chamber.heat, setting(p, "thermal.oil_conductance"))
        return chamber

    def _add_primary(self, p: dict, eos, x0: float | None) -> None:
        """Primary gas over its oil; walls: an annulus if A_p > A_h, the metering pin (A_mp) and the
        piston's ring over the orifice-support volume (A_ph) entering it, the floating piston."""
        g, prim = p["geometry"], p["primary"]
        A_h, A_p = g["hydraulic_area"], g["pneumatic_area"]
        walls = {}
        if A_p > A_h:
            walls["annulus"] = WallSpec(A_p - A_h, +1, 0.0)
        if setting(p, "geometry.pin_area") is not None:
            walls["pin"] = WallSpec(g["pin_area"], +1, 0.0)
        if self.has_support_oil:
            walls["ring"] = WallSpec(p["support"]["oil_area"], +1, 0.0)
        if x0 is not None:
            walls["float"] = WallSpec(p["floating_piston"]["area"], -1, x0)
        oil_volume = setting(p, "primary.oil_volume")
        self.primary = self.add(
            GasChamber(
                "primary",
                eos,
                V0=prim["volume"] + oil_volume,  # the file's volume is the gas's
                p0=prim["pressure"],
                T0=prim["temperature"],
                liquid=True,
                oil=self.oil,
                V_liquid0=oil_volume,
                G_gas_liquid=setting(p, "primary.gas_oil_conductance"),
                walls=walls,
            )
        )
        if walls:
            self.connect(self.housing, self.primary.housing)
        for name in ("annulus", "pin", "ring"):  # the walls that move with the piston
            if name in walls:
                self.connect(self.flange_b, self.primary.walls[name].port)
        self.connect(self.orifice.port_b, self.primary.liquid)
        self.connect(self.orifice.heat_b, self.primary.heat_liquid)
        self._oil_to_wall("primary_oil_heat", self.primary.heat_liquid, setting(p, "thermal.oil_conductance"))
        self.primary_heat = self.add(HeatTransfer("primary_heat", prim["heat_conductance"]))
        self.connect(self.primary.heat, self.primary_heat.port_a)
        self.connect(self.primary_heat.port_b, self.wall_temperature.port)

    def _add_support_oil(self, p: dict) -> None:
        """The oil volume in the orifice support (pressure p_ph): the piston's ring of area A_ph
        enlarges it as the strut compresses (and shrinks the upper chamber by as much), and it
        fills from and empties into the upper chamber's oil through the support's holes, a
        constant-area orifice (upstream density, enthalpy upwind; the holes' loss heats the
        receiving oil).  Its own heat link to the housing wall."""
        sup = p["support"]
        self.support_holes = Orifice(
            "support_holes",
            MeteringPin.constant(sup["hole_area"]),
            Cd=p["orifice"]["discharge_coefficient"],
            oil=self.oil,
        )
        # the primary's liquid port sums this flow and the orifice's
        self.support_oil = self._add_piston_oil_volume(
            p,
            "support_oil",
            sup["oil_volume"],
            sup["oil_area"],
            self.support_holes,
            self.primary.liquid,
            self.primary.heat_liquid,
        )

    def _add_seals(self, p):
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
        self.connect(self.flange_a, self.seals.flange_a)
        self.connect(self.flange_b, self.seals.flange_b)

    def _add_secondary(self, p, eos, x0):
        """Secondary gas behind the floating piston, its stops and its seal friction; the piston is
        also the primary chamber's moving wall."""
        self.piston, self.piston_stops, self.piston_friction = self._add_secondary_stage(
            p, eos, x0, "floating_piston", ("floating_piston", "piston_stops", "piston_friction")
        )
        self.connect(self.piston.flange, self.primary.walls["float"].port)

    def _add_secondary_stage(self, p, eos, x0, key, names):
        """The secondary gas chamber closed by a separator (``key``: "floating_piston" or "support"):
        a Mass starting at ``x0`` [m] on one-sided stops over its travel, its seal friction acting
        while it is off the stops (none when the file's friction is zero: no events), and the gas's
        wall heat transfer.  ``names``: the (mass, stops, friction) component names.  Returns the
        three components (the friction None when absent)."""
        sec, part, st, fr = p["secondary"], p[key], p["end_stops"], p["friction"][key]
        wall = "float" if key == "floating_piston" else key
        self.secondary = self.add(
            GasChamber(
                "secondary",
                eos,
                V0=sec["volume"],
                p0=sec["pressure"],
                T0=sec["temperature"],
                walls={wall: WallSpec(part["area"], +1, x0)},
            )
        )
        mass = self.add(Mass(names[0], part["mass"], s_start=x0))
        stops = self.add(EndStop(names[1], 0.0, part["travel"], st["stiffness"], st["damping"], st["penetration"]))
        friction = None
        if fr["stiction"] > 0 or fr["viscous"] > 0:
            friction = self.add(
                KarnoppFriction(
                    names[2],
                    fr["stiction"],
                    fr["coulomb"],
                    fr["viscous"],
                    fr["stribeck_velocity"],
                    stuck=fr["stiction"] > 0,
                    free_range=(0.0, part["travel"]),
                )
            )
        parts = [stops] if friction is None else [stops, friction]
        self.connect(self.flange_a, self.secondary.housing, *[c.flange_a for c in parts])
        self.connect(mass.flange, self.secondary.walls[wall].port, *[c.flange_b for c in parts])
        self.secondary_heat = self.add(HeatTransfer("secondary_heat", sec["heat_conductance"]))
        self.connect(self.secondary.heat, self.secondary_heat.port_a)
        self.connect(self.secondary_heat.port_b, self.wall_temperature.port)
        return mass, stops, friction

    def oil_pressures(self, prefix: str) -> list[str]:
        """Flat names of the pressures [Pa] of the strut's oil volumes: each oil chamber's and
        each gas chamber's with an oil fill (its oil is at the gas pressure)."""
        base = f"{prefix}." if prefix else ""
        return [
            f"{base}{child.name}.p"
            for child in self.children.values()
            if isinstance(child, OilChamber) or getattr(child, "has_liquid", False)
        ]

    def channels(self, prefix: str) -> dict:
        """Flat variable names behind the standard result channels."""
        base = f"{prefix}." if prefix else ""
        ch = {
            "stroke": f"{base}stops.x"
            if not hasattr(self, "support")
            else (f"{base}stops.x", f"{base}support_stops.x"),
            "stroke_rate": f"{base}seals.v",
            "force": f"{base}flange_b.f",
            "p_primary": f"{base}primary.p",
            "T_primary": f"{base}primary.T",
            "p_lower": f"{base}lower.p",
            "T_oil_lower": f"{base}lower.T",
            "T_oil_primary": f"{base}primary.T_liquid",
        }
        if self.has_recoil:
            ch.update({"p_recoil": f"{base}recoil.p", "T_oil_recoil": f"{base}recoil.T"})
        if self.has_support_oil:
            ch.update({"p_support_oil": f"{base}support_oil.p", "T_oil_support": f"{base}support_oil.T"})
        if hasattr(self, "support"):
            ch.update({"p_secondary": f"{base}secondary.p", "T_secondary": f"{base}secondary.T"})
            ch["support"] = f"{base}support_stops.x"  # relative to the cylinder
        elif hasattr(self, "secondary"):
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


class SeedTwoStageStrut(_Strut):
    """The seed paper's two-stage strut (sec. 1, eq. 1): the primary unit (lower oil chamber,
    metering-pin orifice, primary gas over oil) strokes until its piston reaches its end-stops
    on the orifice support; then the support, held on its seat by the secondary chamber's
    P_HP·A_HP and its seal friction F_μ3, engages the secondary chamber (Fig. 4's vertical
    line).  The main cylinder's friction F_μ2 acts between flange_a and flange_b.  Eq. 1's
    pressure terms in full: the metering pin's end (area A_mp, ``geometry.pin_area``) sees the
    upper chamber's p_u, the rest of the piston (A_L − A_mp) the lower chamber's p_L, and the
    piston's ring (A_ph, ``support.oil_area``) has p_u above it and the orifice-support oil
    volume (p_ph, ``support_oil``, filled through ``support_holes``) below it.
    Ports: flange_a (cylinder), flange_b (piston)."""

    def __init__(self, name, params, eos="pr"):
        super().__init__(name, params, eos, secondary="support")


class SingleStageStrut(_Strut):
    """Conventional single-chamber strut from the same parts (no secondary chamber)."""

    def __init__(self, name, params, eos="pr"):
        super().__init__(name, params, eos, secondary=False)
