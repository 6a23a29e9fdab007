"""Gas chambers against independent references: the ideal-gas adiabat p·V^γ, CoolProp's
isentrope for the Span (2000) nitrogen EOS, the EOS's own entropy for Peng–Robinson,
energy conservation of a gas spring, and the closed-form thermal relaxation."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components import Fixed, FixedTemperature, GasChamber, HeatTransfer, Mass, Position
from bondsim.components.media import IdealGas, PengRobinson, SpanNitrogen

import bondsim as bs

V0, AREA = 1e-3, 1e-3  # 1 L chamber, 10 cm² wall
STROKE = 0.75 * V0 / AREA  # to a quarter of the volume


def _compressed(eos, p0, T0=293.15):
    """Closed adiabatic chamber (heat port unconnected) squeezed to V0/4 in 1 s by a
    Position source with zero velocity at both ends: s = L·(t − sin(2πt)/(2π))."""
    sys = bs.System("adiabat")
    gas = sys.add(GasChamber("gas", eos=eos, V0=V0, p0=p0, T0=T0, area=AREA))
    ground = sys.add(Fixed("ground"))
    piston = sys.add(Position("piston", s=STROKE * (bs.t - sympy.sin(2 * sympy.pi * bs.t) / (2 * sympy.pi))))
    sys.connect(gas.housing, ground.flange)
    sys.connect(gas.wall, piston.flange)
    return sys.compile()


def test_ideal_gas_adiabat_pV_gamma():
    eos = IdealGas()
    gamma = 1.0 + eos.r / eos.cv0  # = 7/5 for the default c_v0 = 5/2 r
    assert gamma == pytest.approx(1.4, rel=1e-12)
    res = _compressed(eos, p0=1e6).simulate(1.0, rtol=1e-10, atol=1e-12, output=201)
    assert res["gas.V"][-1] == pytest.approx(V0 / 4, rel=1e-12)
    pv = res["gas.p"] * res["gas.V"] ** gamma
    err = np.max(np.abs(pv / pv[0] - 1.0))
    assert err <= 1e-7, err  # measured 5.6e-9
    # the same adiabat in closed form: T = T0 (V0/V)^(γ-1), force on the source = p·A
    assert res["gas.T"][-1] == pytest.approx(293.15 * 4 ** (gamma - 1), rel=1e-7)
    assert np.allclose(res["piston.F"], res["gas.p"] * AREA, rtol=1e-12, atol=0)


def test_span_nitrogen_isentrope_matches_coolprop():
    CP = pytest.importorskip("CoolProp.CoolProp")
    p0, T0 = 10e6, 293.15
    res = _compressed(SpanNitrogen(ideal="span"), p0=p0).simulate(1.0, rtol=1e-10, atol=1e-12, output=11)
    rho0 = CP.PropsSI("Dmass", "P", p0, "T", T0, "Nitrogen")
    s0 = CP.PropsSI("Smass", "P", p0, "T", T0, "Nitrogen")
    T_ref = CP.PropsSI("T", "Dmass", 4 * rho0, "Smass", s0, "Nitrogen")
    p_ref = CP.PropsSI("P", "Dmass", 4 * rho0, "Smass", s0, "Nitrogen")
    assert T_ref == pytest.approx(647.7, abs=0.1) and p_ref == pytest.approx(164.5e6, rel=1e-3)
    T_err = abs(res["gas.T"][-1] / T_ref - 1)
    p_err = abs(res["gas.p"][-1] / p_ref - 1)
    assert T_err <= 1e-3 and p_err <= 1e-3, (T_err, p_err)  # measured 5.4e-9, 5.9e-9


def test_peng_robinson_entropy_constant():
    # the EOS's own entropy s(T, v) is the invariant of an adiabatic reversible compression;
    # it is not in the model's equations (the first law is), so this checks the (m, T) form
    res = _compressed(PengRobinson(), p0=10e6).simulate(1.0, rtol=1e-11, atol=1e-13, output=101)
    s = res["gas.s_gas"]
    err = np.max(np.abs(s - s[0])) / abs(s[0])
    assert err <= 1e-8, err  # measured 5.4e-10 (|s0| = 1452 J/(kg K))
    assert res["gas.p"][-1] > 13 * 10e6  # a genuinely real-gas state (≈ 136 MPa, ≈ 613 K)


def test_gas_spring_energy_conserved_20_periods():
    """A mass on a closed adiabatic PR gas spring: KE + m g s + m_gas·u is constant."""
    m, g = 700.0, 9.81
    sys = bs.System("gas_spring")
    body = sys.add(Mass("body", m=m, g=g))
    # direction -1: the wall moving up (+s) expands the gas; the gas pushes the mass up
    gas = sys.add(GasChamber("gas", eos=PengRobinson(), V0=1e-3, p0=10e6, area=1e-3, direction=-1))
    ground = sys.add(Fixed("ground"))
    sys.connect(gas.housing, ground.flange)
    sys.connect(gas.wall, body.flange)
    model = sys.compile()
    res = model.simulate(37.0, rtol=1e-11, atol=1e-13, output=3701)
    v = res["body.v"]
    periods = np.count_nonzero((v[1:] < 0) & (v[:-1] >= 0))
    assert periods >= 20, periods  # period ≈ 1.83 s
    m_gas = res["gas.m"][0]
    E = 0.5 * m * v**2 + m * g * res["body.s"] + m_gas * res["gas.u"]
    KE_max = np.max(0.5 * m * v**2)
    # relative to the energy that sloshes between the forms (u has an arbitrary reference)
    err = np.max(np.abs(E - E[0])) / KE_max
    assert err <= 1e-7, err  # measured 5e-8


@pytest.mark.parametrize("G", [0.5, 5.0])
def test_constant_volume_thermal_relaxation(G):
    """m c_v dT/dt = G (T_w − T): T = T_w + (T0 − T_w) e^{−t/τ}, τ = m c_v / G (ideal gas)."""
    eos = IdealGas()
    p0, T0, Tw = 5e6, 373.15, 293.15
    sys = bs.System("relax")
    gas = sys.add(GasChamber("gas", eos=eos, V0=1e-3, p0=p0, T0=T0))  # no wall: V = V0
    wall = sys.add(FixedTemperature("wall", T=Tw))
    ht = sys.add(HeatTransfer("ht", G=G))
    sys.connect(gas.heat, ht.port_a)
    sys.connect(ht.port_b, wall.port)
    model = sys.compile()
    m_gas = p0 * 1e-3 / (eos.r * T0)
    tau = m_gas * eos.cv0 / G
    res = model.simulate(5 * tau, rtol=1e-10, atol=1e-12, output=201)
    assert res["gas.m"][0] == pytest.approx(m_gas, rel=1e-12)
    ref = Tw + (T0 - Tw) * np.exp(-res.t / tau)
    err = np.max(np.abs(res["gas.T"] - ref)) / (T0 - Tw)
    assert err <= 1e-7, err
    # the heat flow out of the gas is G·(T − T_w) and the pressure follows p = ρ r T
    assert np.allclose(res["ht.Q_flow"], G * (res["gas.T"] - Tw), rtol=1e-12, atol=1e-12)
    assert np.allclose(res["gas.p"], m_gas / 1e-3 * eos.r * res["gas.T"], rtol=1e-12)
