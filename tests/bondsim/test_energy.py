"""The solver-integrated energy audit against conservation laws and closed forms: a lossless
mass–spring (closure, ½kx0² exchanged), a damped oscillator (dissipation = ∫c·v² dt of the
closed-form solution), an adiabatic gas spring (stored = Δ(m·u) from the EOS), a bond graph."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy
from bondsim.components import Fixed, GasChamber, Mass, Orifice, Position
from bondsim.components.media import IdealGas, PengRobinson
from scipy.integrate import quad

import bondsim as bs
from bondsim.bondgraph import C, I, OneJunction, R, Se
from bondsim.errors import StructureError

K, M, X0 = 4e4, 10.0, 0.01  # N/m, kg, m: ω = 63.2 rad/s
OMEGA = math.sqrt(K / M)


@pytest.fixture
def oscillator(build_msd):
    """``oscillator(d, energy=True)``: the conftest mass–spring(–damper) compiled with or without the audit."""

    def make(d: float, energy: bool = True) -> bs.CompiledModel:
        system, _ = build_msd(k=K, d=d, m=M, name="oscillator")
        return system.compile(energy=energy)

    return make


def test_the_audit_stays_out_of_the_error_control_by_default(oscillator):
    """By default the audit's quadratures are out of the error control (as SUNDIALS' are; the
    other tolerances are rescaled so the norm is the unaudited model's): the audited run is as
    accurate as the plain one against the closed form, takes fewer steps than with the
    quadratures controlled, and its balance still closes well inside the strut goal."""
    d = 4.0
    zeta, t = d / (2 * math.sqrt(K * M)), np.linspace(0.0, 0.25, 51)
    wd = OMEGA * math.sqrt(1 - zeta**2)
    exact = X0 * np.exp(-zeta * OMEGA * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    kw = {"initial": {"body.s": X0}, "output": t, "rtol": 1e-6}
    audited, plain = oscillator(d).simulate(0.25, **kw), oscillator(d, energy=False).simulate(0.25, **kw)
    controlled = oscillator(d).simulate(0.25, quadrature_error_control=True, **kw)
    for res in (audited, plain, controlled):  # measured 1.5e-5, 5.0e-5, 7.4e-6
        assert np.max(np.abs(res["body.s"] - exact)) < 1e-4 * X0
    assert audited.info["stats"]["nsteps"] < controlled.info["stats"]["nsteps"]  # measured 195 < 302
    assert audited.energy().attrs["relative_closure"] < 1e-4
    with pytest.raises(bs.ParameterError, match="quadrature_error_control= must be True or False"):
        oscillator(d).simulate(0.1, quadrature_error_control="yes")


def test_lossless_mass_spring_exchanges_half_k_x0_squared(oscillator):
    model = oscillator(0.0)
    assert {"body.E_in", "spring.E_in"} <= set(model.states)  # quadratures integrated by the solver
    quarter = 0.5 * math.pi / OMEGA
    times = np.array([0.0, quarter, 0.25])  # x = 0 at a quarter period: all the energy is kinetic
    res = model.simulate(0.25, initial={"body.s": X0}, output=times, rtol=1e-8, quadrature_error_control=True)
    e0 = 0.5 * K * X0**2
    at_quarter = res.energy(until=quarter)
    assert at_quarter.loc["spring", "stored"] == pytest.approx(-e0, rel=1e-6)
    assert at_quarter.loc["body", "stored"] == pytest.approx(e0, rel=1e-6)
    table = res.energy()
    assert table.attrs["input"] == pytest.approx(e0, rel=1e-6)  # the largest energy released
    assert table.attrs["relative_closure"] <= 1e-6, table.attrs  # measured 5e-7 (2.5 periods)
    assert (table["dissipated"] == 0).all() and (table["supplied"] == 0).all()
    # the integrated port power of each store matches its state-function energy
    work = res["body.E_in"][-1]
    assert work == pytest.approx(table.loc["body", "stored"], abs=1e-5 * e0)


def test_damped_oscillator_dissipation_matches_the_closed_form(oscillator):
    zeta = 0.05
    d = 2 * zeta * math.sqrt(K * M)
    t_end = 0.3
    res = oscillator(d).simulate(t_end, initial={"body.s": X0}, rtol=1e-8, atol=1e-12)
    wd = OMEGA * math.sqrt(1 - zeta**2)

    def velocity(t: float) -> float:  # x = X0 e^{-ζωt}(cos ω_d t + ζω/ω_d sin ω_d t)
        return -X0 * OMEGA**2 / wd * math.exp(-zeta * OMEGA * t) * math.sin(wd * t)

    dissipated = quad(lambda t: d * velocity(t) ** 2, 0.0, t_end, limit=200, epsabs=0, epsrel=1e-12)[0]
    table = res.energy()
    assert table.loc["damper", "dissipated"] == pytest.approx(dissipated, rel=1e-6)
    x, v = res["body.s"][-1], res["body.v"][-1]
    lost = 0.5 * K * X0**2 - (0.5 * K * x**2 + 0.5 * M * v**2)  # initial − final energy
    assert table.loc["damper", "dissipated"] == pytest.approx(lost, rel=1e-6)
    assert table.attrs["relative_closure"] <= 1e-6
    assert (table["dissipated"] >= 0).all()


V0, AREA = 1e-3, 1e-3
STROKE = 0.75 * V0 / AREA


@pytest.mark.parametrize("eos", [IdealGas(), PengRobinson()], ids=["ideal", "pr"])
def test_adiabatic_gas_spring_stores_the_change_of_m_u(eos):
    """A closed adiabatic chamber squeezed to V0/4 by a Position source: the work supplied is
    stored as Δ(m·u), with u from the EOS's own function (not the model's variable)."""
    system = bs.System("adiabat", energy=True)
    gas = system.add(GasChamber("gas", eos=eos, V0=V0, p0=10e6, T0=293.15, area=AREA))
    ground = system.add(Fixed("ground"))
    piston = system.add(Position("piston", s=STROKE * (bs.t - sympy.sin(2 * sympy.pi * bs.t) / (2 * sympy.pi))))
    system.connect(gas.housing, ground.flange)
    system.connect(gas.wall, piston.flange)
    res = system.compile().simulate(1.0, rtol=1e-8, atol=1e-12, output=11, quadrature_error_control=True)
    m, T, rho = res["gas.m"], res["gas.T"], res["gas.m"] / res["gas.V"]
    delta_mu = m[-1] * eos.internal_energy(T[-1], rho[-1]) - m[0] * eos.internal_energy(T[0], rho[0])
    table = res.energy()
    assert table.loc["gas", "stored"] == pytest.approx(delta_mu, rel=1e-9)
    assert table.loc["piston", "supplied"] == pytest.approx(delta_mu, rel=1e-6)
    assert abs(table.loc["gas", "dissipated"]) <= 1e-7 * delta_mu  # adiabatic: no heat leaves
    assert table.attrs["relative_closure"] <= 1e-6, table.attrs
    if isinstance(eos, IdealGas):  # closed form: T = T0·4^(γ−1), ΔU = m·c_v·ΔT
        gamma = 1 + eos.r / eos.cv0
        assert delta_mu == pytest.approx(m[0] * eos.cv0 * 293.15 * (4 ** (gamma - 1) - 1), rel=1e-7)


def test_bond_graph_source_supplies_what_is_stored_and_dissipated():
    """Se → 1-junction → I, C, R: the source's work = stored (½p²/I + ½q²/C) + dissipated."""
    system = bs.System("se_ic_r", energy=True)
    se, one = system.add(Se("se", E=2.0)), system.add(OneJunction("one", inputs=1, outputs=3))
    inertia, spring, resistor = system.add(I("i", I=1.0)), system.add(C("c", C=0.5)), system.add(R("r", R=0.4))
    system.connect(se.p, one.in1)
    for k, element in enumerate((inertia, spring, resistor), 1):
        system.connect(getattr(one, f"out{k}"), element.p)
    res = system.compile().simulate(5.0, rtol=1e-9, atol=1e-12)
    table = res.energy()
    p, q = res["i.momentum"][-1], res["c.q"][-1]
    stored = 0.5 * p**2 / 1.0 + 0.5 * q**2 / 0.5  # both start at zero
    assert table.loc[["i", "c"], "stored"].sum() == pytest.approx(stored, rel=1e-6)
    assert table.loc["se", "supplied"] == pytest.approx(stored + table.loc["r", "dissipated"], rel=1e-6)
    assert table.loc["r", "dissipated"] > 0
    assert table.loc["one", ["supplied", "stored", "dissipated"]].abs().sum() == 0  # a junction books nothing
    assert table.attrs["relative_closure"] <= 1e-9


def test_without_the_audit_energy_is_refused_and_a_hydraulic_port_needs_a_density(tmp_path, oscillator):
    res = oscillator(1.0).simulate(0.01, initial={"body.s": X0})
    ax = res.plot_energy(tmp_path / "energy.png")
    assert (tmp_path / "energy.png").stat().st_size > 0 and ax.get_xlabel() == "energy [kJ]"
    system = bs.System("plain")
    body = system.add(Mass("body"))
    system.connect(body.flange, system.add(Fixed("ground")).flange)
    plain = system.compile().simulate(0.01)
    with pytest.raises(ValueError, match="energy=True"):
        plain.energy()

    class Nozzle(Orifice):  # a user's hydraulic component that declares no port density
        port_density = None

    system = bs.System("nozzle")
    system.add(Nozzle("nozzle"))
    with pytest.raises(StructureError, match="nozzle.*port_density"):
        system.compile(energy=True)
