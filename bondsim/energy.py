"""Energy audit: the power of every component's ports, integrated by the solver.

``System.compile(energy=True)`` (the rigs turn it on) adds to the flat model, for every leaf
component ``c`` with power ports, a quadrature state

    c.E_in [J]:  der(c.E_in) = Σ_ports P_port,   E_in(0) = 0,

the work done on ``c`` through its ports, and, where the component declares them, its stored
energy ``c.E_stored = stored_energy()`` [J] and the integral of its declared dissipation
``der(c.E_dissipated) = dissipated_power()``.  They are ordinary equations: the structural
passes, the code generation and the solver's error control treat them like any other.

Power bonds only (the bond-graph view): a translational port carries f·der(s), a hydraulic
port the flow work p·ṁ/ρ with the density of the fluid at that port (``port_density(port)``,
declared by each component with hydraulic ports, so every member of a connection set uses the
same ρ and the powers sum to zero there), a bond port e·f.  Heat flows are pseudo-bonds: heat
that leaves a gas through its heat port is that gas's loss (its ``dissipated_power``), and
thermal-only components (walls, conductances) have no row.

Each component is read as its bond-graph element (the table of bondsim.bondgraph.graph):

| element | supplied | stored | dissipated |
|---|---|---|---|
| Se, Sf (sources) | −∫P | 0 | 0 |
| C, I (storage) | 0 | ΔE if declared, else ∫P | see below |
| R (resistors) | 0 | ΔE if declared, else 0 | ∫P − stored |
| TF, GY, junctions, adapters | 0 | 0 | 0 (their ∫P, ideally 0, is unbalanced) |

With a declared stored energy E and a declared dissipation D, stored = ΔE and dissipated = ∫D;
with ``energy_lossless = True`` (ideal stores: masses, springs) dissipated = 0; with E only,
dissipated = ∫P − ΔE; with D only, stored = ∫P − ∫D.  What is left over (∫P − stored −
dissipated of an ideal store, or of a component with both declarations) is the *unbalanced*
energy: the audit's closure Σ supplied − Σ stored − Σ dissipated, which the solver's
integration error and any inconsistency between a model's equations and its declared energy
make nonzero.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy

from .bondgraph.elements import THERMAL
from .bondgraph.graph import element_kind
from .component import Component, Equation, Port
from .domains import Hydraulic, Thermal, Translational
from .errors import StructureError
from .flatten import FlatModel
from .symbols import VarInfo, der

#: names of the audit's variables of a component (suffixes of its dotted path)
WORK, STORED, DISSIPATED = "E_in", "E_stored", "E_dissipated"
#: how each bond-graph element kind is booked
ROLES = {"Se": "source", "Sf": "source", "C": "storage", "I": "storage", "R": "dissipator"}
COLUMNS = ("supplied", "stored", "dissipated")


@dataclass(frozen=True)
class ComponentAudit:
    """How one component is booked: its role ("source", "storage", "dissipator" or
    "conservative"), the flat names of its audit variables, its class name, and whether it is
    an ideal store (dissipated = 0)."""

    name: str
    role: str
    type: str
    work: str
    stored: str | None = None
    dissipated: str | None = None
    lossless: bool = False

    def terms(self, series: dict[str, np.ndarray], k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(supplied, stored, dissipated) [J] from the start to each output index up to ``k``."""

        def change(name: str | None) -> np.ndarray | None:
            return None if name is None else np.asarray(series[name][: k + 1] - series[name][0], dtype=float)

        work, stored, dissipated = change(self.work), change(self.stored), change(self.dissipated)
        assert work is not None
        zero = np.zeros_like(work)
        if self.role == "source":
            return zero - work, zero, zero
        if self.role == "conservative":
            return zero, zero, zero
        if stored is None:
            stored = work - dissipated if dissipated is not None else (work if self.role == "storage" else zero)
        if dissipated is None:
            dissipated = zero if self.lossless else work - stored
        return zero, stored, dissipated

    def totals(self, series: dict[str, np.ndarray], k: int) -> tuple[float, float, float]:
        """(supplied, stored, dissipated) [J] from the start to output index ``k``: the last
        entries of ``terms``, computed from the two instants alone (the same arithmetic)."""

        def change(name: str | None) -> Any:
            return None if name is None else series[name][k] - series[name][0]

        work, stored, dissipated = change(self.work), change(self.stored), change(self.dissipated)
        assert work is not None
        if self.role == "source":
            return float(0.0 - work), 0.0, 0.0
        if self.role == "conservative":
            return 0.0, 0.0, 0.0
        if stored is None:
            stored = work - dissipated if dissipated is not None else (work if self.role == "storage" else 0.0)
        if dissipated is None:
            dissipated = 0.0 if self.lossless else work - stored
        return 0.0, float(stored), float(dissipated)


@dataclass
class EnergyAudit:
    """The audit of one compiled model: one ComponentAudit per component with power ports."""

    components: list[ComponentAudit] = field(default_factory=list)

    def totals(self, series: dict[str, np.ndarray], k: int) -> dict[str, tuple[float, float, float]]:
        """{component: (supplied, stored, dissipated) [J]} from the start to output index ``k``:
        the rows of ``table`` without pandas (a sweep reads them once per run)."""
        return {c.name: c.totals(series, k) for c in self.components}

    def table(self, series: dict[str, np.ndarray], k: int) -> Any:
        """pandas DataFrame (index: dotted component names; columns supplied, stored,
        dissipated [J]) from the start to output index ``k``.  ``attrs``: ``closure`` (Σ supplied
        − Σ stored − Σ dissipated [J]); ``input``, the largest energy released up to any output
        time (supplies > 0 and decreases of stores and dissipations summed [J]: for a drop, the
        kinetic and potential energy given up; for an oscillator, its energy);
        ``relative_closure`` = |closure| / input; ``types`` (class of each component)."""
        import pandas as pd

        terms = {c.name: c.terms(series, k) for c in self.components}
        df = pd.DataFrame.from_dict(self.totals(series, k), orient="index", columns=COLUMNS)
        df.index.name = "component"
        released = sum(
            (np.clip(s, 0, None) - np.clip(st, None, 0) - np.clip(d, None, 0) for s, st, d in terms.values()),
            np.zeros(k + 1),
        )
        closure = float(df["supplied"].sum() - df["stored"].sum() - df["dissipated"].sum())
        scale = float(np.max(released))
        df.attrs.update(
            closure=closure,
            input=scale,
            relative_closure=abs(closure) / scale if scale > 0 else 0.0,
            types={c.name: c.type for c in self.components},
        )
        return df


def _leaves(flat: FlatModel) -> list[tuple[str, Component]]:
    return [(path, comp) for path, comp in flat.components.items() if path and not comp.children]


def _local_to_flat(flat: FlatModel, path: str, comp: Component) -> dict:
    """The flattener's local → flat symbol map of one component (variables, parameters, modes)."""
    mapping = {}
    for table, flat_table in ((comp.variables, flat.variables), (comp.parameters, flat.parameters)):
        for local, info in table.items():
            mapping[info.symbol] = flat_table[f"{path}.{local}"].symbol
    for local, mode in comp.modes.items():
        mapping[mode.symbol] = flat.modes[f"{path}.{local}"].symbol
    return mapping


def port_power(comp: Component, port: Port) -> sympy.Expr | None:
    """The power into ``comp`` through ``port`` [W] in local symbols; None for a heat port."""
    domain = port.domain
    if domain is Thermal or domain is THERMAL.domain:
        return None  # a pseudo-bond: heat is booked by the component that loses it
    if domain is Translational:
        return port.f * der(port.s)
    if domain is Hydraulic:
        density = getattr(comp, "port_density", None)
        if density is None:
            raise StructureError(
                f"energy audit: {comp.path} has the hydraulic port {port.name} but declares no "
                f"port_density(port): the flow work p·m_flow/rho of the port needs the density there"
            )
        return port.p * port.m_flow / density(port)
    return port.across * port.through  # a bond port: effort times flow into the element


def energy_unit(comp: Component) -> str:
    """Unit of the energies of ``comp``: J, or effort·flow·s of its bonds (dimensionless energy
    on generic bonds)."""
    for port in comp.ports.values():
        if port.domain not in (Translational, Hydraulic, Thermal) and port.domain is not THERMAL.domain:
            domain = port.domain
            return f"({domain.across_unit})*({domain.through_unit})*s"
    return "J"


def _audit_variable(flat: FlatModel, path: str, suffix: str, description: str, start: float | None) -> sympy.Symbol:
    name = f"{path}.{suffix}"
    if name in flat.variables or name in flat.parameters:
        raise StructureError(f"energy audit: {path} already has a variable or parameter named {suffix!r}")
    symbol = sympy.Symbol(name, real=True)
    comp = flat.components[path]
    flat.variables[name] = VarInfo(name, energy_unit(comp), description, start, symbol=symbol)
    return symbol


def _component_audit(flat: FlatModel, path: str, comp: Component) -> tuple[ComponentAudit, list[Equation]] | None:
    """How ``comp`` is booked and the audit equations it needs, its audit variables declared in
    ``flat``: der(c.E_in) = Σ port powers, and the declared stored energy and dissipation; None
    (nothing declared) for a component without power ports."""
    powers = [(port, port_power(comp, port)) for port in comp.ports.values()]
    powers = [(port, p) for port, p in powers if p is not None]
    if not powers:
        return None
    mapping = _local_to_flat(flat, path, comp)
    total = sympy.Add(*(p for _, p in powers)).xreplace(mapping)
    # a density from a medium law (numbers without units) is not dimension-checked: declare W
    density = getattr(comp, "port_density", None)
    opaque = any(p.domain is Hydraulic and not isinstance(density(p), sympy.Symbol) for p, _ in powers if density)
    work = _audit_variable(flat, path, WORK, "work done on the component through its ports", 0.0)
    equations = [
        Equation(
            der(work), total, "energy audit: power into the component", origin=path, rhs_unit="W" if opaque else None
        )
    ]
    stored = dissipated = None
    energy = getattr(comp, "stored_energy", lambda: None)()
    if energy is not None:
        symbol = _audit_variable(flat, path, STORED, "stored energy (declared by the component)", None)
        equations.append(Equation(symbol, energy.xreplace(mapping), "energy audit: stored energy", origin=path))
        stored = symbol.name
    loss = getattr(comp, "dissipated_power", lambda: None)()
    if loss is not None:
        symbol = _audit_variable(flat, path, DISSIPATED, "dissipated energy (declared power, integrated)", 0.0)
        equations.append(Equation(der(symbol), loss.xreplace(mapping), "energy audit: dissipation", origin=path))
        dissipated = symbol.name
    role = ROLES.get(element_kind(comp)[0], "conservative")
    lossless = bool(getattr(comp, "energy_lossless", False))
    return ComponentAudit(path, role, type(comp).__name__, work.name, stored, dissipated, lossless), equations


def _audit(flat: FlatModel, add_equations: bool) -> EnergyAudit:
    audit = EnergyAudit()
    for path, comp in _leaves(flat):
        found = _component_audit(flat, path, comp)
        if found is not None:
            audit.components.append(found[0])
            if add_equations:
                flat.equations.extend(found[1])
    return audit


def add_energy_audit(flat: FlatModel) -> EnergyAudit:
    """Add the audit's quadrature states and energy variables to ``flat`` (in place); returns
    the EnergyAudit that books them (entry point of this transformation, before the units check)."""
    return _audit(flat, add_equations=True)


def declare_energy_audit(flat: FlatModel) -> EnergyAudit:
    """Declare the audit's variables in ``flat`` without its equations; returns the booking.
    For a flat model rebuilt from the code cache, whose stored equations include the audit's."""
    return _audit(flat, add_equations=False)
