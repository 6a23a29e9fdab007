"""Strut parameter files (TOML, parsed with tomllib — never executed).

Every key is declared in SCHEMA with its unit and physical constraint; unknown,
missing, mistyped or unphysical values raise ParameterError naming the key.
"""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

from bondsim.errors import ParameterError

DATA = Path(__file__).parent / "data"

# dotted key -> (unit, constraint, description); constraint: ">0", ">=0", "0..1" (0 < v <= 1),
# "[0,1)" (0 <= v < 1), "str"
SCHEMA = {
    "name": ("", "str", "parameter-set name"),
    "kind": ("", "str", "two_stage (floating piston), seed_two_stage (orifice support) or single_stage"),
    "description": ("", "str", "free text"),
    "geometry.stroke": ("m", ">0", "full stroke"),
    "geometry.pneumatic_area": ("m^2", ">0", "area compressing the primary gas"),
    "geometry.hydraulic_area": ("m^2", ">0", "area pushing oil through the orifice"),
    "geometry.lower_oil_volume": ("m^3", ">0", "lower oil chamber volume at full extension"),
    "geometry.pin_area": ("m^2", ">0", "metering-pin cross-section A_mp (its end sees the upper chamber's pressure)"),
    "primary.volume": ("m^3", ">0", "primary gas volume at full extension"),
    "primary.pressure": ("Pa", ">0", "primary precharge pressure"),
    "primary.temperature": ("K", ">0", "primary precharge temperature"),
    "primary.heat_conductance": ("W/K", ">=0", "primary wall heat transfer h·A (0 = adiabatic)"),
    "secondary.volume": ("m^3", ">0", "secondary gas volume"),
    "secondary.pressure": ("Pa", ">0", "secondary precharge pressure"),
    "secondary.temperature": ("K", ">0", "secondary precharge temperature"),
    "secondary.heat_conductance": ("W/K", ">=0", "secondary wall heat transfer h·A"),
    "floating_piston.area": ("m^2", ">0", "floating (separator) piston area"),
    "floating_piston.mass": ("kg", ">0", "floating piston mass"),
    "floating_piston.travel": ("m", ">0", "floating piston travel"),
    "support.area": ("m^2", ">0", "secondary-chamber area A_HP closed by the orifice support"),
    "support.mass": ("kg", ">0", "orifice support mass"),
    "support.travel": ("m", ">0", "orifice support travel (second-stage stroke)"),
    "support.oil_area": ("m^2", ">0", "area A_ph of the oil volume in the orifice support (pressure p_ph)"),
    "support.oil_volume": ("m^3", ">0", "oil volume in the orifice support at full extension"),
    "support.hole_area": ("m^2", ">0", "flow area of the holes between the orifice-support oil and the upper chamber"),
    "recoil.annulus_area": ("m^2", ">0", "recoil-chamber ring A_r between the cylinder bore and the piston tube"),
    "recoil.volume": ("m^3", ">0", "recoil-chamber oil volume at full extension"),
    "recoil.hole_area": ("m^2", ">0", "recoil holes: the recoil chamber's only outlet on extension"),
    "recoil.refill_area": ("m^2", ">0", "refill (check) valve area from the lower chamber on compression"),
    "orifice.discharge_coefficient": ("1", "0..1", "discharge coefficient c_q"),
    "orifice.area_extended": ("m^2", ">0", "net orifice area at full extension"),
    "orifice.area_compressed": ("m^2", ">0", "net orifice area at full stroke"),
    "orifice.recoil_area": ("m^2", ">0", "flapper design: the main orifice's extension flow area (flapper closed)"),
    "primary.oil_volume": ("m^3", ">0", "oil under the primary gas at full extension"),
    "primary.gas_oil_conductance": ("W/K", ">=0", "heat conductance between the primary gas and its oil"),
    "thermal.oil_conductance": ("W/K", ">=0", "heat conductance of each oil volume to the housing wall"),
    "oil.density": ("kg/m^3", ">0", "oil density"),
    "oil.bulk_modulus": ("Pa", ">0", "isothermal bulk modulus"),
    "oil.expansion": ("1/K", ">0", "volumetric expansion coefficient"),
    "oil.specific_heat": ("J/(kg*K)", ">0", "oil c_p"),
    "oil.air_fraction": ("1", "[0,1)", "free-air volume fraction at 1 atm and 20 C (0 = pure oil)"),
    "friction.seals.stiction": ("N", ">=0", "main seal stiction F_S"),
    "friction.seals.coulomb": ("N", ">=0", "main seal Coulomb F_C"),
    "friction.seals.viscous": ("N*s/m", ">=0", "main seal viscous coefficient"),
    "friction.seals.stribeck_velocity": ("m/s", ">0", "main seal Stribeck velocity"),
    "friction.floating_piston.stiction": ("N", ">=0", "floating piston stiction"),
    "friction.floating_piston.coulomb": ("N", ">=0", "floating piston Coulomb"),
    "friction.floating_piston.viscous": ("N*s/m", ">=0", "floating piston viscous coefficient"),
    "friction.floating_piston.stribeck_velocity": ("m/s", ">0", "floating piston Stribeck velocity"),
    "friction.support.stiction": ("N", ">=0", "orifice support seal stiction (F_mu3)"),
    "friction.support.coulomb": ("N", ">=0", "orifice support seal Coulomb"),
    "friction.support.viscous": ("N*s/m", ">=0", "orifice support seal viscous coefficient"),
    "friction.support.stribeck_velocity": ("m/s", ">0", "orifice support seal Stribeck velocity"),
    "end_stops.stiffness": ("N/m", ">0", "end-stop stiffness Kb"),
    "end_stops.damping": ("N*s/m", ">=0", "end-stop damping Db"),
    "end_stops.penetration": ("m", ">0", "penetration for full damping Pd"),
    "thermal.wall_temperature": ("K", ">0", "wall temperature for heat transfer"),
}
#: keys a file may omit, with the value used then (None: the feature is absent)
OPTIONAL_DEFAULTS: dict[str, float | None] = {
    "orifice.recoil_area": None,  # no recoil path: the extension flow passes the metering pin
    # no pin section: the whole hydraulic area sees the lower chamber's pressure (a pin of
    # negligible section, as in naval_two_stage and single-stage files)
    "geometry.pin_area": None,
    # no orifice-support oil volume (all three keys or none)
    "support.oil_area": None,
    "support.oil_volume": None,
    "support.hole_area": None,
    # no recoil chamber (all four keys or none)
    "recoil.annulus_area": None,
    "recoil.volume": None,
    "recoil.hole_area": None,
    "recoil.refill_area": None,
    # 0.1 L: a thin oil layer over the orifice plate (a strut is serviced with oil above it)
    "primary.oil_volume": 1.0e-4,
    # free convection at the gas-oil interface, h ~ 200 W/(m^2 K), on ~0.01 m^2 (the bore)
    "primary.gas_oil_conductance": 2.0,
    # oil wets the housing: h ~ 200 W/(m^2 K) on ~0.1 m^2 of wall per oil volume
    "thermal.oil_conductance": 20.0,
    # pure oil, as the shipped files (why 0.1 % free air is not yet the default: their comment)
    "oil.air_fraction": 0.0,
}


def setting(params: dict, dotted: str):
    """The value of ``dotted`` in a validated parameter tree, or its OPTIONAL_DEFAULTS value."""
    node = params
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return OPTIONAL_DEFAULTS[dotted]
        node = node[part]
    return node


#: the keys of the orifice-support oil volume (p_ph, A_ph), given together or not at all
SUPPORT_OIL = ("support.oil_area", "support.oil_volume", "support.hole_area")
#: the keys of the recoil chamber, given together or not at all
RECOIL = ("recoil.annulus_area", "recoil.volume", "recoil.hole_area", "recoil.refill_area")
#: the optional features whose keys come together: their name (for the error) -> keys
KEY_GROUPS = {"the orifice-support oil volume": SUPPORT_OIL, "the recoil chamber": RECOIL}
_FLOATING = ("floating_piston.", "friction.floating_piston.")
_SUPPORT = ("support.", "friction.support.")
#: the keys a kind of strut does without
NOT_USED = {
    "two_stage": tuple(k for k in SCHEMA if k.startswith(_SUPPORT)),
    "seed_two_stage": tuple(k for k in SCHEMA if k.startswith(_FLOATING)),
    "single_stage": tuple(k for k in SCHEMA if k.startswith(("secondary.", *_FLOATING, *_SUPPORT))),
}
SINGLE_STAGE_OPTIONAL = tuple(
    k for k in SCHEMA if k.startswith(("secondary.", "floating_piston.", "friction.floating_piston."))
)


def _flatten(tree, prefix=""):
    for key, value in tree.items():
        full = f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _flatten(value, f"{full}.")
        else:
            yield full, value


def _set(tree, dotted, value):
    parts = dotted.split(".")
    node = tree
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ParameterError(f"{dotted}: {part} is not a table")
    node[parts[-1]] = value


def _may_be_missing(key: str, kind: str) -> bool:
    if key in ("name", "kind", "description") or key in OPTIONAL_DEFAULTS:
        return True
    return key in NOT_USED[kind]


def _check_value(params: dict, key: str, value, unit: str, rule: str, source: str) -> None:
    """One key's value against its rule; numbers are stored back as floats."""
    if rule == "str":
        if not isinstance(value, str):
            raise ParameterError(f"{source}: {key} must be a string, got {type(value).__name__}")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{source}: {key} must be a number [{unit}], got {value!r}")
    value = float(value)
    rules = {">0": value > 0, ">=0": value >= 0, "0..1": 0 < value <= 1, "[0,1)": 0 <= value < 1}
    ok = math.isfinite(value) and rules[rule]
    if not ok:
        raise ParameterError(f"{source}: {key} = {value} [{unit}] is unphysical (must be {rule})")
    _set(params, key, value)


def _check_groups(flat: dict, source: str) -> None:
    """ParameterError naming the missing keys of a feature (KEY_GROUPS) given in part."""
    for feature, keys in KEY_GROUPS.items():
        missing = [k for k in keys if k not in flat]
        if 0 < len(missing) < len(keys):
            raise ParameterError(
                f"{source}: {feature} needs {', '.join(keys)} together: missing {', '.join(map(repr, missing))}"
            )


def validate(params: dict, source: str = "parameters") -> dict:
    """Check every key against SCHEMA; returns the params (floats normalised)."""
    flat = dict(_flatten(params))
    for key in flat:
        if key not in SCHEMA:
            close = [k for k in SCHEMA if k.rsplit(".", 1)[-1] == key.rsplit(".", 1)[-1]]
            raise ParameterError(f"{source}: unknown key {key!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
    kind = flat.get("kind", "two_stage")
    if kind not in NOT_USED:
        raise ParameterError(f"{source}: kind must be one of {', '.join(NOT_USED)}, got {kind!r}")
    for key, (unit, rule, _) in SCHEMA.items():
        if key in flat:
            _check_value(params, key, flat[key], unit, rule, source)
        elif not _may_be_missing(key, kind):
            raise ParameterError(f"{source}: missing key {key!r} [{unit}]")
    fr = params.get("friction", {})
    for part, f in fr.items():
        if f["coulomb"] > f["stiction"]:
            raise ParameterError(f"{source}: friction.{part}.coulomb exceeds friction.{part}.stiction")
    _check_groups(flat, source)
    geometry = params.get("geometry", {})
    if geometry.get("pin_area", 0.0) >= geometry["hydraulic_area"]:
        raise ParameterError(f"{source}: geometry.pin_area must be below geometry.hydraulic_area")
    if kind != "single_stage" and params["secondary"]["pressure"] <= params["primary"]["pressure"]:
        raise ParameterError(f"{source}: secondary.pressure must exceed primary.pressure")
    return params


def load_parameters(name_or_path, overrides=None) -> dict:
    """Parameters from a shipped name (``"naval_two_stage"``) or a TOML path, with
    ``overrides={"dotted.key": value}`` applied before validation."""
    path = Path(name_or_path)
    if not path.suffix:
        path = DATA / f"{name_or_path}.toml"
    if not path.is_file():
        shipped = sorted(p.stem for p in DATA.glob("*.toml"))
        raise ParameterError(f"no strut parameter file {name_or_path!r} (shipped: {', '.join(shipped)})")
    try:
        params = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: invalid TOML: {exc}") from None
    params = copy.deepcopy(params)
    for key, value in (overrides or {}).items():
        if key not in SCHEMA:
            raise ParameterError(f"override: unknown key {key!r}")
        _set(params, key, value)
    return validate(params, str(path.name))


def oil_medium(params: dict):
    """The HydraulicOil of a validated parameter set (its ``oil.*`` keys; air at 1 atm, 293.15 K)."""
    from bondsim.components.media import HydraulicOil

    oil = params["oil"]
    return HydraulicOil(
        rho0=oil["density"],
        bulk_modulus=oil["bulk_modulus"],
        expansion=oil["expansion"],
        cp=oil["specific_heat"],
        air_fraction=setting(params, "oil.air_fraction"),
    )


def load_strut(name_or_path, eos="pr", overrides=None, name="strut"):
    """A TwoStageStrut or SingleStageStrut component from a parameter file."""
    from bondsim.components.media import make_eos

    from .strut import SeedTwoStageStrut, SingleStageStrut, TwoStageStrut

    params = load_parameters(name_or_path, overrides)
    eos = make_eos(eos)  # one EOS object for both gas chambers: its expressions are built once
    kinds = {"two_stage": TwoStageStrut, "seed_two_stage": SeedTwoStageStrut, "single_stage": SingleStageStrut}
    cls = kinds[params.get("kind", "two_stage")]
    strut = cls(name, params, eos=eos)
    strut.params = params
    return strut
