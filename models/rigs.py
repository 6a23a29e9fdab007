"""Test rigs of the seed paper's section 4, plus a drop test.

Each rig puts a strut component into a System with sources, compiles, runs,
and returns a Result with the standard channels: stroke [m], stroke_rate
[m/s], force [N], p_primary, p_secondary [Pa], T_primary, T_secondary [K]
(besides every model variable by name).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator

import numpy as np
import sympy
from bondsim.components import Fixed, Force, Mass, Position, Tyre, Velocity

import bondsim as bs
from bondsim import Component, ParameterError

#: tyre keys of ``drop_test(tyre={...})`` and their defaults
TYRE_DEFAULTS = {
    "stiffness": 2e6,  # N/m, linear load-deflection law
    "damping": 2e3,  # N s/m
    "unsprung_mass": 100.0,  # kg: axle, wheel and the strut's sliding part
    "ramp": 5e-3,  # m, deflection over which the damping ramps in
    "table": None,  # (deflections [m], loads [N]): a tabulated law instead of the stiffness
}


class BottomingWarning(UserWarning):
    """The stroke reached the strut's compression stop."""


class CavitationWarning(UserWarning):
    """An oil volume's pressure fell below the oil's vapour pressure."""


#: the rigs' own warnings, which studies and sweeps record instead of printing
RIG_WARNINGS = (BottomingWarning, CavitationWarning)


@contextlib.contextmanager
def recorded_warnings() -> Iterator[list[str]]:
    """Collect the rigs' warnings (RIG_WARNINGS) as "Category: message" lines (for a study's log or a
    sweep's row) instead of printing them; other warnings pass as usual."""
    lines: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        for category in RIG_WARNINGS:
            warnings.simplefilter("always", category)
        try:
            yield lines
        finally:
            ours = [issubclass(w.category, RIG_WARNINGS) for w in caught]
            lines.extend(f"{w.category.__name__}: {w.message}" for w, mine in zip(caught, ours, strict=True) if mine)
    for w, mine in zip(caught, ours, strict=True):
        if not mine:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def mount(system: bs.System, strut: Component) -> Component:
    """Add ``strut`` to a rig's ``system``, detaching it from a rig it served before:
    one strut object serves any number of rigs, one after the other."""
    previous = strut.parent
    if previous is not None:
        del previous.children[strut.name]
        strut.parent = None
    return system.add(strut)


def _report_bottoming(res, strut):
    """res.info["bottomed"] (and a BottomingWarning) when the stroke reached the compression stop."""
    x_max = strut.stroke_limit
    reached = float(np.max(res["stroke"]))
    res.info.update(bottomed=bool(reached >= x_max), stroke_limit=float(x_max))
    if reached >= x_max:
        warnings.warn(
            f"{strut.name}: the stroke reached {reached:.4f} m, past the compression stop at {x_max} m "
            "(the strut bottomed: the stop carried the load)",
            BottomingWarning,
            stacklevel=3,
        )


def _report_cavitation(res, strut):
    """res.info["min_oil_pressure"] [Pa] over the strut's oil volumes (and a CavitationWarning naming the
    volume and the time when it is below the oil's vapour pressure: the oil would boil)."""
    lowest = {name: float(np.min(res[name])) for name in strut.oil_pressures(strut.name)}
    volume = min(lowest, key=lowest.get)
    p_min, p_vapour = lowest[volume], strut.oil.vapour_pressure
    res.info.update(min_oil_pressure=p_min, oil_vapour_pressure=p_vapour)
    if p_min < p_vapour:
        when = float(res.t[int(np.argmin(res[volume]))])
        consequence = (
            "its free air fills the space the oil left, and the damping is lost there"
            if strut.oil.air_fraction > 0
            else "the model lets pure oil pull, which real oil cannot: what follows that instant (the rebound) is "
            "not physical; oil.air_fraction > 0 models the air the oil releases"
        )
        warnings.warn(
            f"{strut.name}: the oil pressure {volume} fell to {p_min:.4g} Pa at t = {when:.4g} s, below the oil's "
            f"vapour pressure {p_vapour:g} Pa: the oil cavitates ({consequence})",
            CavitationWarning,
            stacklevel=3,
        )


def _channels(res, strut):
    for channel, name in strut.channels(strut.name).items():
        if isinstance(name, tuple):  # a sum of variables (strokes of stages in series)
            res.add_channel(channel, sum(res[n] for n in name), res.units.get(name[0], ""))
        else:
            res.add_channel(channel, res[name], res.units.get(name, ""))
    res.units["stroke_rate"] = "m/s"
    if "p_secondary" not in res:  # single-stage strut
        res.add_channel("p_secondary", np.full_like(res.t, np.nan), "Pa")
        res.add_channel("T_secondary", np.full_like(res.t, np.nan), "K")
    _report_bottoming(res, strut)
    _report_cavitation(res, strut)
    return res


def ramp_stroke(stroke=0.44, duration=6000.0):
    """Default slow stroke history: smooth (C²) ramp 0 → stroke over duration [s]."""
    tau = bs.t / duration
    # (for t >= 0; a relation that starts exactly at its zero would never fire)
    shape = sympy.Piecewise((1, tau >= 1), (10 * tau**3 - 15 * tau**4 + 6 * tau**5, True))
    return stroke * shape


def loading_curve(stroke, force, resolution=1e-9):
    """The loading branch of a force–stroke record: the samples at which the
    stroke passes every earlier one by more than ``resolution`` [m] (so a force
    at stroke x is read where the strut first gets there, not where it creeps,
    rests or rounds about that stroke later — at the end of a smooth ramp the
    stroke creeps by femtometres while the gas cools at constant stroke)."""
    stroke, force = np.asarray(stroke, dtype=float), np.asarray(force, dtype=float)
    keep, reached = [], -np.inf
    for k, x in enumerate(stroke):
        if x > reached + resolution:
            keep.append(k)
            reached = x
    return stroke[keep], force[keep]


#: the stroke's correction time towards the history, as a fraction of the run's duration (Velocity.tracking).
#: The correction's velocity is the integration's drift rate over the tracking time's filter: near the ramp's
#: end, where the drive slows to 1e-7 m/s, ~1e-8 m/s decides whether the seed strut's support seal sticks
#: again.  Measured on the 6000 s ramp (seed, PR): stroke within 2.5e-8 m and the support's 3-5 events (5 with
#: a Position drive) at 1e-4; 4.8e-6 m uncorrected; at 1e-3 / 1e-5 / 1e-6 one, two and four more stick-slips
#: at the ramp's end (at 1e-3 the stroke passed 0.44 m and came back: final force 289.0 kN against 295.0 kN)
TRACKING_FRACTION = 1e-4


def stroke_drive(name: str, stroke: object, duration: float) -> Component:
    """The quasi-static rig's actuator for a stroke history: a Velocity source tracking it (the stroke is
    a state, integrating the history's exact derivative from its start value with a correction towards it
    over TRACKING_FRACTION of the ``duration`` [s], so every volume the strut's walls sweep is affine in the
    states and the oil mass, V_ref·q + ρ_ref·V, is conserved to round-off), or for a bare Python callable,
    which has no exact derivative, a Position source (index reduction differentiates it numerically; the
    oil mass then holds only to the solver's tolerance)."""
    if callable(stroke) and not isinstance(stroke, sympy.Expr):
        return Position(name, s=stroke)
    return Velocity.tracking(name, stroke, tracking_time=TRACKING_FRACTION * duration)


#: BDF order of the quasi-static rig where a separator floats free: the A-stable orders 1-2 (see quasi_static_test)
QUASI_STATIC_MAX_ORDER = 2
#: the struts' separator friction components (None when the file's friction is zero)
SEPARATOR_FRICTIONS = ("piston_friction", "support_friction")


def free_separator(strut: Component) -> bool:
    """True when a secondary stage's separator (floating piston, support) has no friction: off its stops it is
    then a mass between gas springs, a lightly damped mode (see quasi_static_test)."""
    return any(hasattr(strut, name) and getattr(strut, name) is None for name in SEPARATOR_FRICTIONS)


#: steps per output interval: the floating piston's ringing after lift-off is resolved for ~20 s (~1e5 steps)
QUASI_STATIC_MAX_STEPS = 1_000_000


def quasi_static_test(
    strut,
    stroke=None,
    duration=6000.0,
    output=400,
    rtol=1e-6,
    atol=1e-9,
    max_events=200000,
    compiler=None,
    max_order=None,
):
    """Prescribed stroke history (default: smooth ramp to 0.44 m over ``duration`` s), driven by a
    Velocity source whose position is a state (see stroke_drive: the oil mass is then conserved to
    round-off; a bare callable history is driven by a Position source instead).

    Slow enough means the gas stays near wall temperature, i.e. the duration is
    long against the thermal time constants m·c_v/G of the chambers — with the
    shipped G = 5 W/K about 15 s (primary, 0.10 kg) and 51 s (secondary, 0.35 kg).
    Measured with the Span EOS (wall 293 K), the hottest gas is 502 K for a
    60 s ramp, 339 K for 600 s, 303 K for 3000 s and 298 K for the default
    6000 s; the force at 0.40 m is 462, 341, 301 and 295 kN, against 292 kN
    for a 12000 s ramp (so the default is within 1 % of the isothermal curve).
    A slower ramp costs hardly more: the floating piston's stick–slip cycles
    (about 2000 with Span, each two located events) are set by the friction
    and the second-stage force range, not by the ramp speed: 2(F_S − F_C) per
    cycle, so a seal with a smaller stiction excess makes proportionally more
    events — hence ``max_events`` well above the solver's default of 20000.
    ``stroke``: a number (ramp target), a sympy expression of bondsim.t, a
    callable, or a (times, strokes) table.
    ``compiler``: every rig takes it: a callable System -> CompiledModel used instead of
    ``system.compile()`` (bondsim.sweep passes one that reuses a model compiled for the same structure).

    ``max_order`` (BDF order limit; default 2 where a separator has no friction, else the solver's 5):
    after a frictionless floating piston lifts off its seat it is a mass
    between two gas springs, a mode at 260-300 Hz (naval strut) whose damping (the gases' heat exchange)
    is light: eigenvalues about −0.3 ± 1700i 1/s.  The lift-off excites it (the equilibrium velocity of
    the piston jumps from 3e-7 to 6e-5 m/s); physically the ringing decays below 1e-8 m/s within ~20 s
    (measured at rtol 1e-8).  BDF orders 3-5 are stable only in a sector about the negative real axis
    (A(α) with α = 86°, 73°, 52°), so for such eigenvalues the step stays bound by stability to about 1/24
    of the period for the rest of the ramp whatever the tolerance (13 million steps with all friction off,
    at rtol 1e-6 and 1e-8 alike, and the ringing held at the tolerance's level by the solver itself).
    Orders 1-2 are A-stable: the step grows once the ringing has decayed (124 000 steps in all).  With the
    separator's friction the piston sticks and slips instead, and the solver keeps its orders (at order 2 the
    naval ramp-end force at rtol 1e-6 was 1.1e-3 off its rtol-1e-9 value, against 1.7e-4 at order 5).
    """
    if max_order is None:
        max_order = QUASI_STATIC_MAX_ORDER if free_separator(strut) else 0  # (0: the solver's default)
    system = bs.System("quasi_static", energy=True)
    mount(system, strut)
    ground = system.add(Fixed("ground"))
    if stroke is None or isinstance(stroke, (int, float)):  # a target: the default smooth ramp
        stroke = ramp_stroke(0.44 if stroke is None else stroke, duration)
    drive = system.add(stroke_drive("drive", stroke, duration))
    system.connect(ground.flange, strut.flange_a)
    system.connect(drive.flange, strut.flange_b)
    model = system.compile() if compiler is None else compiler(system)
    # (the seals' initial-mode rule starts them slipping: a kinematically driven strut cannot stick)
    res = model.simulate(
        duration,
        output=output,
        rtol=rtol,
        atol=atol,
        max_events=max_events,
        max_order=max_order,
        max_num_steps=QUASI_STATIC_MAX_STEPS,
    )
    res = _channels(res, strut)
    res.add_channel("force", res["drive.F"], "N")
    res.model = model
    return res


def default_dynamic_force(F_max=250e3, rise=0.010, hold=0.300, fall=0.050):
    """Ramp 0 → F_max in ``rise`` s, hold, ramp to 0 in ``fall`` s [N]."""
    t = bs.t
    return sympy.Piecewise(
        (F_max * t / rise, t < rise),
        (F_max, t < rise + hold),
        (F_max * (1 - (t - rise - hold) / fall), t < rise + hold + fall),
        (0, True),
    )


def dynamic_test(strut, force=None, moving_mass=50.0, duration=0.45, output=450, rtol=1e-6, atol=1e-9, compiler=None):
    """Prescribed force history drives the strut's piston with a moving mass [kg]."""
    system = bs.System("dynamic", energy=True)
    mount(system, strut)
    ground = system.add(Fixed("ground"))
    mass = system.add(Mass("rod", moving_mass, s_start=strut.static_extension))
    actuator = system.add(Force("actuator", F=default_dynamic_force() if force is None else force))
    system.connect(ground.flange, strut.flange_a)
    system.connect(actuator.flange, mass.flange, strut.flange_b)
    model = system.compile() if compiler is None else compiler(system)
    res = model.simulate(duration, output=output, rtol=rtol, atol=atol)
    res = _channels(res, strut)
    res.add_channel("force", res["actuator.F"], "N")
    res.model = model
    return res


def _tyre_options(tyre):
    unknown = set(tyre) - set(TYRE_DEFAULTS)
    if unknown:
        raise ParameterError(f"drop_test: unknown tyre key(s) {sorted(unknown)} (known: {sorted(TYRE_DEFAULTS)})")
    return {**TYRE_DEFAULTS, **tyre}


def _add_ground(system, strut, tyre, sink_speed, g):
    """Rigid ground under the piston, or a one-sided tyre under an unsprung axle mass."""
    ground = system.add(Fixed("ground", s0=strut.static_extension))
    if tyre is None:
        system.connect(strut.flange_b, ground.flange)
        return
    axle = system.add(
        Mass("axle", tyre["unsprung_mass"], g=g, s_start=strut.static_extension, v_start=-float(sink_speed))
    )
    contact = system.add(Tyre("tyre", k=tyre["stiffness"], d=tyre["damping"], ramp=tyre["ramp"], table=tyre["table"]))
    system.connect(strut.flange_b, axle.flange, contact.flange_b)
    system.connect(ground.flange, contact.flange_a)


def _touchdown(model, strut, sink_speed, tyre) -> dict:
    """Start values at touchdown: the whole strut, floating piston included, moves at the sink
    speed; on rigid ground the piston is stopped, so the stroke rate is the sink speed.  Index
    reduction may keep a relative velocity (seals, piston friction) as the state instead
    of a mass's, so each candidate that is a state gets its value."""
    rate = 0.0 if tyre is not None else float(sink_speed)
    values = {
        "floating_piston.v": -float(sink_speed),
        "piston_friction.v": 0.0,
        "seals.v": rate,
    }
    return {f"{strut.name}.{k}": v for k, v in values.items() if f"{strut.name}.{k}" in model.states}


def drop_test(
    strut,
    mass=6000.0,
    sink_speed=6.0,
    lift_factor=1.0,
    tyre=None,
    duration=0.6,
    output=600,
    rtol=1e-6,
    atol=1e-9,
    g=9.81,
    compiler=None,
):
    """Drop mass with gravity and wing lift (lift = lift_factor·m·g) touching
    down at ``sink_speed`` [m/s].  ``tyre``: None (rigid ground) or a dict with
    stiffness [N/m], damping [N·s/m], unsprung_mass [kg], ramp [m] and table
    ((deflections [m], loads [N]), replacing the stiffness); missing keys take
    TYRE_DEFAULTS.  The tyre is one-sided: the axle lifts off, the ground never pulls.

    Reports in ``res.info``: max_stroke, max_force, load_factor, efficiency
    ∫F ds/(F_max·s_max), the energy balance (energy in vs strut + tyre work), and
    ``bottomed`` (with a BottomingWarning) when the stroke reached the compression stop.
    """
    tyre = None if tyre is None else _tyre_options(tyre)
    system = bs.System("drop", energy=True)
    mount(system, strut)
    body = system.add(Mass("body", mass, g=g, s_start=0.0, v_start=-float(sink_speed)))
    lift = system.add(Force("lift", F=lift_factor * mass * g))
    system.connect(body.flange, lift.flange, strut.flange_a)
    _add_ground(system, strut, tyre, sink_speed, g)
    model = system.compile() if compiler is None else compiler(system)
    res = model.simulate(
        duration, initial=_touchdown(model, strut, sink_speed, tyre), output=output, rtol=rtol, atol=atol
    )
    res = _channels(res, strut)
    force = res[f"{strut.name}.flange_b.f"]
    res.add_channel("force", force, "N")
    res.info.update(_drop_summary(res, strut, mass, g))
    res.model = model
    return res


#: where a drop's energy goes: info key -> (component classes, audit columns) of bondsim.energy's table
DROP_ENERGY_SPLIT = {
    "energy_kinetic_potential": (("Mass",), ("stored",)),
    "energy_gas_stored": (("GasChamber", "PolytropicGasChamber"), ("stored",)),
    "energy_heat": (("GasChamber",), ("dissipated",)),
    "energy_orifice": (("Orifice",), ("dissipated",)),
    "energy_friction": (("KarnoppFriction", "Damper"), ("dissipated",)),
    "energy_tyre": (("Tyre",), ("stored", "dissipated")),
    "energy_stops": (("EndStop",), ("stored", "dissipated")),
    "energy_oil": (("OilChamber", "Orifice"), ("stored",)),  # the oil's compression (see Orifice)
}


def drop_energy_split(table) -> dict:
    """The drop's energy split [J] from an energy-audit table (Result.energy()): per item of
    DROP_ENERGY_SPLIT the sum of its components' columns, ``energy_kinetic_potential`` as the
    energy the masses give up (> 0), ``energy_lift`` the sources' supply (the lift's, < 0 as
    the body falls).  energy_kinetic_potential + energy_lift = the sum of the other items,
    to the audit's closure."""
    return _energy_split(table.attrs["types"], table.to_dict("index"))


def _energy_split(types: dict[str, str], rows: dict[str, dict[str, float]]) -> dict:
    """drop_energy_split from the audit's rows {component: {column: J}} and classes {component: class}."""
    split = {
        key: sum(rows[name][c] for name, cls in types.items() if cls in classes for c in columns)
        for key, (classes, columns) in DROP_ENERGY_SPLIT.items()
    }
    split["energy_kinetic_potential"] = -split["energy_kinetic_potential"]
    split["energy_lift"] = sum(row["supplied"] for row in rows.values())
    return {key: float(value) for key, value in split.items()}


def _drop_balance(res, strut) -> dict:
    """The energy balance up to the maximum stroke from the solver-integrated audit: energy in
    (the rig's masses and sources), the strut's and the tyre's work, the split, and the
    relative closure ``energy_balance_error``.  (From the audit's totals: no DataFrame.)"""
    rows = res.energy_totals(until=res.info["t_max_stroke"])
    types = {c.name: c.type for c in res.energy_audit.components}
    in_strut = [name for name in rows if name.startswith(f"{strut.name}.")]  # (in the table's order: sums repeat)
    rig = {name: row for name, row in rows.items() if name not in in_strut}
    e_in = sum(row["supplied"] - (row["stored"] if types[name] == "Mass" else 0.0) for name, row in rig.items())
    strut_work = sum(rows[name]["stored"] + rows[name]["dissipated"] for name in in_strut)
    tyre_work = rows["tyre"]["stored"] + rows["tyre"]["dissipated"] if "tyre" in rows else 0.0
    balance = {
        "energy_in": float(e_in),
        "strut_work": float(strut_work),
        "tyre_work": float(tyre_work),
        "energy_balance_error": float(abs(e_in - strut_work - tyre_work) / max(abs(e_in), 1.0)),
    }
    return {**balance, **_energy_split(types, rows)}


def _drop_summary(res, strut, mass, g):
    """Peak values, efficiency and the energy balance up to the maximum stroke."""
    force, x = res["force"], res["stroke"]
    i_max = int(np.argmax(x))
    s_max, f_max = float(x[i_max]), float(np.max(force))
    work = float(np.trapezoid(force[: i_max + 1], x[: i_max + 1]))
    summary = {
        "max_stroke": s_max,
        "t_max_stroke": float(res.t[i_max]),
        "max_force": f_max,
        "load_factor": f_max / (mass * g),
        "efficiency": work / (f_max * s_max) if s_max > 0 else np.nan,
    }
    res.info.update(summary)
    # (a compiler hook may hand over a model compiled without the audit: then no balance)
    return {} if res.energy_audit is None else _drop_balance(res, strut)
