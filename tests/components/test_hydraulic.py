"""Oil chambers and orifices against the steady orifice law (seed eq. 44)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from bondsim.components import Fixed, MeteringPin, OilChamber, Orifice, Position
from bondsim.components.media import HydraulicOil

import bondsim as bs

A, V_PISTON, AO, CD = 2e-3, 0.2, 2e-5, 0.7  # piston area, speed, orifice area, discharge coefficient
T_RAMP = 0.01  # s = v (t − τ (1 − e^{−t/τ})): velocity v (1 − e^{−t/τ})


def _pushed_through_orifice(dp_transition=1e3):
    oil = HydraulicOil()
    rho = float(oil.density(1e5, 293.15))
    sys = bs.System("orifice_rig")
    pushed = sys.add(OilChamber("pushed", oil=oil, V0=1e-3, area=A))
    sink = sys.add(OilChamber("sink", oil=oil, V0=100.0))  # large: its pressure barely moves
    orifice = sys.add(Orifice("orifice", pin=MeteringPin.constant(AO), Cd=CD, rho=rho, dp_transition=dp_transition))
    ground = sys.add(Fixed("ground"))
    piston = sys.add(Position("piston", s=V_PISTON * (bs.t - T_RAMP * (1 - sympy.exp(-bs.t / T_RAMP)))))
    sys.connect(pushed.housing, ground.flange)
    sys.connect(pushed.wall, piston.flange)
    sys.connect(pushed.port_a, orifice.port_a)
    sys.connect(orifice.port_b, sink.port_a)
    return sys.compile(), rho


def test_orifice_force_on_piston_steady_state():
    model, rho = _pushed_through_orifice()
    res = model.simulate(0.3, rtol=1e-9, atol=1e-9, output=301)
    late = res.t >= 0.1  # the oil transient (ms) has died out
    speed = V_PISTON * (1 - np.exp(-res.t[late] / T_RAMP))
    p_sink = res["sink.p"][late]
    # independent reference: F = ρ A³ v² / (2 (Cd Ao)²) + p_downstream·A
    F_ref = rho * A**3 * speed**2 / (2 * (CD * AO) ** 2) + p_sink * A
    F = res["piston.F"][late]
    err = np.max(np.abs(F / F_ref - 1))
    assert err <= 5e-3, err  # measured 2e-5
    # Δp ≈ 3.5e5 Pa ≫ dp_transition = 1e3 Pa: the regularisation costs (Δp_t/Δp)²/4 ≈ 2e-6
    dp = res["orifice.dp"][late]
    assert np.min(dp) > 300 * 1e3
    # mass balance: the flow through the orifice is the displaced oil (to compressibility)
    assert np.allclose(res["orifice.m_flow"][late], res["pushed.rho"][late] * A * speed, rtol=1e-4)


def test_orifice_regularised_law_exact_inverse():
    """With a large dp_transition the regularised law ṁ = c A √(2ρ) Δp/(Δp² + Δp_t²)^¼ is inverted
    exactly (a quadratic in Δp²) and must match the simulated pressure drop."""
    dpt = 1e5
    model, rho = _pushed_through_orifice(dp_transition=dpt)
    res = model.simulate(0.2, rtol=1e-10, atol=1e-10, output=21)
    mdot, dp = res["orifice.m_flow"][-1], res["orifice.dp"][-1]
    K = (mdot / (CD * AO * np.sqrt(2 * rho))) ** 4  # Δp⁴ = K (Δp² + Δp_t²)
    dp_exact = np.sqrt((K + np.sqrt(K**2 + 4 * K * dpt**2)) / 2)
    assert dp == pytest.approx(dp_exact, rel=1e-9)
    # deviation from eq. 44 with ε = (Δp_t/Δp)²: at a given Δp the flow is (1 + ε)^(-1/4) of
    # eq. 44 (≈ 1 − ε/4, the docstring's figure); at a given flow (what the piston force sees)
    # the pressure drop is (1 + ε)^(1/2) ≈ 1 + ε/2 of eq. 44's
    eps = (dpt / dp) ** 2
    mdot_44 = CD * AO * np.sqrt(2 * rho * dp)
    assert mdot / mdot_44 == pytest.approx((1 + eps) ** -0.25, rel=1e-9)
    dp_44 = mdot**2 / (2 * rho * (CD * AO) ** 2)
    assert dp / dp_44 == pytest.approx((1 + eps) ** 0.5, rel=1e-9)
    assert dp / dp_44 - 1 == pytest.approx(eps / 2, rel=0.05)


def test_closed_oil_chamber_adiabatic_bulk_modulus():
    """Slow compression of a closed chamber with its heat port unconnected (adiabatic). Eq. 8 and
    15 with Q̇ = 0 give dT = α T dp/(ρ c_p), so the chamber stiffens with the adiabatic modulus
    β_s = β_T / (1 − β_T α² T/(ρ c_p)) (≈ 1.15 β_T for the default oil): p − p0 ≈ β_s ln(V0/V)."""
    oil = HydraulicOil()
    sys = bs.System("closed")
    ch = sys.add(OilChamber("oil", oil=oil, V0=1e-3, area=1e-3))
    ground = sys.add(Fixed("ground"))
    piston = sys.add(Position("piston", s=1e-3 * bs.t))  # 0.1 % volume change in 1 s
    sys.connect(ch.housing, ground.flange)
    sys.connect(ch.wall, piston.flange)
    res = sys.compile().simulate(1.0, rtol=1e-10, atol=1e-6, output=11)
    V, p, T, rho = res["oil.V"], res["oil.p"], res["oil.T"], res["oil.rho"]
    # mass conservation is exact: ρ V = ρ0 V0
    assert np.allclose(rho * V, rho[0] * V[0], rtol=1e-9)
    beta = float(oil.bulk_modulus(p[0], T[0]))
    alpha, cp = float(oil.expansion(p[0], T[0])), float(oil.cp(p[0], T[0]))
    beta_s = beta / (1 - beta * alpha**2 * T[0] / (rho[0] * cp))
    assert p[-1] - p[0] == pytest.approx(beta_s * np.log(V[0] / V[-1]), rel=2e-3)
    assert T[-1] - T[0] == pytest.approx(alpha * T[0] * (p[-1] - p[0]) / (rho[0] * cp), rel=2e-3)


def test_metering_pin_table_area_follows_its_natural_spline_and_is_unit_checked():
    """A tabulated pin: the orifice area along a prescribed stroke equals scipy's natural
    cubic spline of the table (an independent evaluation), and the law passes the unit check."""
    from scipy.interpolate import CubicSpline

    strokes, areas = [0.0, 0.1, 0.2], [4e-5, 3.2e-5, 2e-5]
    sys_ = bs.System("pin")
    g, d = sys_.add(Fixed("g")), sys_.add(Position("d", s=0.01 * bs.t))
    chamber = sys_.add(OilChamber("c", V0=1e-3, area=1e-3, p_start=1e5))
    orifice = sys_.add(Orifice("o", MeteringPin.table(strokes, areas)))
    sink = sys_.add(OilChamber("sink", V0=1.0, p_start=1e5))
    sys_.connect(g.flange, chamber.housing, orifice.stroke_a)
    sys_.connect(d.flange, chamber.wall, orifice.stroke_b)
    sys_.connect(chamber.port_a, orifice.port_a)
    sys_.connect(orifice.port_b, sink.port_a)
    res = sys_.compile(check_units=True).simulate(15.0)
    expected = CubicSpline(strokes, areas, bc_type="natural")(res["o.x"])
    assert np.allclose(res["o.A"], expected, rtol=1e-12, atol=0.0)
