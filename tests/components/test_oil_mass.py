"""Oil volumes tracked by mass (``state="mass"``): the pressure from the oil law at the volume's density, the
temperature from eq. 15 with eq. 8 substituted, against independent inversions and integrations of the same law."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize
from bondsim.components import Fixed, Force, Mass, OilChamber, Orifice, Position
from bondsim.components.hydraulic import MeteringPin
from bondsim.components.media import HydraulicOil

import bondsim as bs
from bondsim.solve.segment import SolverOptions

P_START, T_START = 1e6, 293.15


def pressure_at(oil: HydraulicOil, rho: float, T: float) -> float:
    """The pressure [Pa] at which the oil (numpy law) has density ``rho`` at ``T``: a root search,
    independent of the chamber's explicit inverse or Newton block."""
    return scipy.optimize.brentq(lambda p: oil.density(p, T) - rho, 1e3, 5e9, xtol=1e-6, rtol=1e-14)


def squeezed_chamber(oil: HydraulicOil, stroke: float, duration: float = 1.0):
    """A closed adiabatic oil chamber (1 L, wall area 1e-3 m²) whose wall moves ``stroke`` [m] in ``duration`` [s]."""
    system = bs.System("squeeze")
    chamber = system.add(OilChamber("oil", oil, V0=1e-3, area=1e-3, p_start=P_START, T_start=T_START, state="mass"))
    ground, piston = system.add(Fixed("ground")), system.add(Position("piston", s=stroke * bs.t / duration))
    system.connect(chamber.housing, ground.flange)
    system.connect(chamber.wall, piston.flange)
    # (CVODE on the states, the air's Newton block solved inside: IDA starts a torn unknown with a zero
    # derivative, and at rtol 1e-10 its first steps fail on the air's fast initial compression)
    return system.compile().simulate(duration, rtol=1e-10, atol=1e-12, output=11, solver="cvode")


@pytest.mark.parametrize(
    ("oil", "stroke"),
    [
        (HydraulicOil(expansion=1e-12), 0.5),  # constant β: the explicit ln inverse, to V/2
        (HydraulicOil(expansion=1e-12, bulk_modulus_slope=8.0), 0.2),  # β(p): the explicit expm1 inverse
        (HydraulicOil(expansion=1e-12, air_fraction=1e-3), 0.2),  # with air: a Newton block
    ],
    ids=["constant-beta", "beta-of-p", "air"],
)
def test_closed_chamber_squeezed_follows_the_oil_law(oil, stroke):
    """α ≈ 0, so the compression is isothermal: the mass stays, ρ = m/V, and p is the root of ρ(p, T) = m/V
    (to V/2 with the constant modulus: 1 GPa; to 0.8·V with β(p) or air: 0.9 GPa, 0.3 GPa)."""
    res = squeezed_chamber(oil, stroke)
    m = res["oil.m"]
    assert m[0] == pytest.approx(oil.density(P_START, T_START) * 1e-3, rel=1e-12)
    # m = dm + ρ_ref·V(s), an affine function of the states whose rate is the (zero) port flow: kept to round-off
    assert np.max(np.abs(m / m[0] - 1)) <= 8 * np.finfo(float).eps
    assert res["oil.V"][-1] == pytest.approx((1 - stroke) * 1e-3, rel=1e-12)
    expected = [pressure_at(oil, m[0] / V, T) for V, T in zip(res["oil.V"], res["oil.T"], strict=True)]
    np.testing.assert_allclose(res["oil.p"], expected, rtol=1e-9)
    if oil.air_fraction == 0.0 and oil.bulk_modulus_slope == 0.0:  # by hand: p = p_start + β·ln(V0/V)
        assert res["oil.p"][-1] == pytest.approx(P_START + 1.5e9 * np.log(2.0), rel=1e-9)
    # (the air's own expansion, x·r/p, heats the mixture by 0.3 mK: nearly isothermal too)
    np.testing.assert_allclose(res["oil.T"], T_START, rtol=0, atol=1e-3 if oil.air_fraction else 1e-6)


def test_adiabatic_compression_heats_the_oil_along_its_isentrope():
    """Eq. 15 with eq. 8 substituted, for a closed adiabatic chamber: ds = c_p·dT/T − α·dp/ρ = 0 with
    d ln ρ = dp/β − α·dT gives dT/d ln ρ = α·T·β/(ρ·c_p − α²·T·β), integrated here independently."""
    oil = HydraulicOil()  # α = 7e-4 1/K, β = 1.5 GPa, c_p = 1900 J/(kg K)
    res = squeezed_chamber(oil, stroke=0.05)  # 5 % of the volume: about +77 MPa
    rho0 = oil.density(P_START, T_START)
    rho_end = rho0 / 0.95
    alpha, beta, cp = 7e-4, 1.5e9, 1900.0

    def slope(ln_rho, T):
        rho = np.exp(ln_rho)
        return alpha * T * beta / (rho * cp - alpha**2 * T * beta)

    isentrope = scipy.integrate.solve_ivp(slope, (np.log(rho0), np.log(rho_end)), [T_START], rtol=1e-12, atol=1e-12)
    T_end = isentrope.y[0, -1]
    assert T_end - T_START > 2.0  # the oil really heats (about 3.5 K)
    assert res["oil.T"][-1] == pytest.approx(T_end, abs=1e-7)
    assert res["oil.p"][-1] == pytest.approx(pressure_at(oil, rho_end, T_end), rel=1e-8)


def throttle(oil: HydraulicOil, state: str = "mass"):
    """A piston pushes oil (1 L, wall area 1e-3 m², 0.1 m/s) through an orifice (1e-6 m²) into a closed 10 L
    volume, both adiabatic but for the orifice's enthalpy stream, with the energy audit; compiled."""
    system = bs.System("throttle", energy=True)
    up = system.add(OilChamber("up", oil, V0=1e-3, area=1e-3, p_start=P_START, T_start=T_START, state=state))
    down = system.add(OilChamber("down", oil, V0=1e-2, p_start=P_START, T_start=T_START, state=state))
    orifice = system.add(Orifice("orifice", MeteringPin.constant(1e-6), oil=oil))
    ground, piston = system.add(Fixed("ground")), system.add(Position("piston", s=0.1 * bs.t))
    system.connect(up.housing, ground.flange)
    system.connect(up.wall, piston.flange)
    system.connect(up.port_a, orifice.port_a)
    system.connect(orifice.port_b, down.port_a)
    system.connect(up.heat, orifice.heat_a)
    system.connect(orifice.heat_b, down.heat)
    return system.compile()


def test_throttled_flow_heats_the_receiving_oil_by_the_dissipated_energy():
    """A piston pushes oil through an orifice into a closed 10 L volume.  With α ≈ 0 the upwind enthalpy
    c_p·(T_u − T_d) + Δp/ρ heats the receiving oil only by the throttling loss:
    c_p·(m·T − m0·T0) = c_p·T0·(m − m0) + E_diss, so T − T0 = E_diss/(m·c_p), with E_diss the orifice's
    dissipation from the energy audit (∫ ṁ·Δp/ρ dt, integrated by the solver)."""
    oil = HydraulicOil(expansion=1e-12)
    res = throttle(oil).simulate(1.0, rtol=1e-9, atol=1e-12, output=11)
    assert np.min(res["orifice.dp"][1:]) > 1e6  # a real throttle (MPa), in one direction
    total = res["up.m"] + res["down.m"]
    assert np.max(np.abs(total / total[0] - 1)) <= 1e-12
    dissipated = res.energy().loc["orifice", "dissipated"]
    m = res["down.m"][-1]
    assert m - res["down.m"][0] > 0.05  # kg passed (of the 0.1 L displaced; the rest compressed the upstream oil)
    rise = res["down.T"][-1] - T_START
    assert rise == pytest.approx(dissipated / (m * 1900.0), rel=1e-5)
    assert rise > 0.02  # K
    assert res["up.T"][-1] == pytest.approx(T_START, abs=1e-6)  # the outflow takes no heat from the upstream oil


@pytest.mark.parametrize("slope", [0.0, 1.0, 8.0])
def test_the_pure_oils_explicit_inverse_undoes_its_density_law(slope):
    """p(ρ, T) of HydraulicOil.pressure_symbolic applied to the numpy density law's ρ(p, T) gives p again, to
    1 mPa over 0–500 MPa and 250–400 K."""
    import sympy

    oil = HydraulicOil(bulk_modulus_slope=slope)
    rho, T = sympy.symbols("rho T", positive=True)
    inverse = sympy.lambdify((rho, T), oil.pressure_symbolic(rho, T), modules="numpy")
    p = np.linspace(0.0, 5e8, 11)[:, None]
    temperature = np.linspace(250.0, 400.0, 4)[None, :]
    densities = oil.density(p, temperature)
    np.testing.assert_allclose(inverse(densities, temperature), np.broadcast_to(p, densities.shape), rtol=0, atol=1e-3)
    assert HydraulicOil(air_fraction=1e-3).pressure_symbolic(rho, T) is None  # no closed form: a Newton block


def test_a_mass_state_holds_the_pressure_to_the_pressure_states_tolerance():
    """At the default rtol 1e-6 the pressure of oil tracked by mass must err as little as a pressure state's
    own rtol·p: the states are the excesses dm ≈ m·p/β and dT over references (mass_excess, temperature_excess),
    so the solver's weights rtol·|dm|, rtol·|dT| are pressure errors of about rtol·p.  (With the mass m and the
    temperature T as states the weights rtol·m, rtol·T are pressure errors of rtol·β = 1.5 kPa and
    rtol·T·α·β = 0.3 kPa: measured 54.6 kPa off at 23.6 MPa.)  Reference: the same model at rtol 1e-11."""
    model = throttle(HydraulicOil())  # α = 7e-4 1/K: the temperature moves the pressure by 1 MPa/K
    reference = model.simulate(1.0, rtol=1e-11, atol=1e-14, output=11)
    res = model.simulate(1.0, output=11)
    for name in ("up.p", "down.p"):
        peak = np.max(reference[name])
        assert peak > 1.5e7  # Pa: a real throttle
        assert np.max(np.abs(res[name] - reference[name])) <= 10 * 1e-6 * peak
    total = res["up.m"] + res["down.m"]
    assert np.max(np.abs(total / total[0] - 1)) <= 1e-12  # conserved by construction, at any tolerance


def test_a_states_nominal_sets_its_absolute_tolerance():
    """SolverOptions.tolerances: a state with a nominal gets atol rtol·nominal; with a quadrature in y every
    tolerance shrinks by √(N₀/n), the quadrature's atol is 1e300 (by hand for n = 3, N₀ = 2)."""
    options = SolverOptions(rtol=1e-6, atol=1e-9, quadratures=(2,), nominals=((1, 2.0),))
    rtol, atol = options.tolerances(3)
    shrink = np.sqrt(2.0 / 3.0)
    assert rtol == pytest.approx(1e-6 * shrink, rel=1e-15)
    np.testing.assert_allclose(atol, [1e-9 * shrink, 2e-6 * shrink, 1e300], rtol=1e-15)
    assert SolverOptions(rtol=1e-4, nominals=((0, 5.0),)).tolerance_vector(2)[1].tolist() == [5e-4, 1e-9]


def test_a_nominal_must_be_positive():
    component = bs.Component("c")
    with pytest.raises(bs.ParameterError, match="c.x_nominal"):
        component.variable("x", "m", nominal=0.0)


def test_stiff_oil_spring_rings_at_its_closed_form_amplitude_with_its_mass_kept():
    """A 10 kg mass on a closed 1 L chamber of stiff oil (β_T = 1e12 Pa, α_P = 1e-9 1/K: isothermal to 0.04 Pa),
    wall 10 cm² at s = 0.4 m (as a strut's), loaded at rest by 100 kN: it rings between its start and the stroke
    x_max where the oil's work equals the load's, ∫₀^x_max (p(x)·A − F) dx = 0 with p(x) = p_start +
    β_T·ln(V/(V − A·x)) (constant β: by hand, solved here by a root search), at ω = √(β_T·A²/(V·M)) = 1e4 rad/s.
    With the wall's position a state the chamber's mass V_ref·q + ρ_ref·V(s) is affine in the states: kept to
    round-off (the (p, T) states keep it to the tolerance only)."""
    oil = HydraulicOil(bulk_modulus=1e12, expansion=1e-9)
    M, A, V0, F, s0 = 10.0, 1e-3, 1e-3, 1e5, 0.4  # V0: the volume at the start position s0
    system = bs.System("stiff_spring")
    chamber = system.add(OilChamber("oil", oil, V0=V0 + A * s0, area=A, p_start=P_START, T_start=T_START))
    ground, load = system.add(Fixed("ground")), system.add(Force("load", F))
    body = system.add(Mass("body", m=M, s_start=s0))
    system.connect(chamber.housing, ground.flange)
    system.connect(chamber.wall, body.flange, load.flange)
    period = 2 * np.pi / np.sqrt(1e12 * A**2 / (V0 * M))
    res = system.compile().simulate(3 * period, output=3001)  # default rtol 1e-6

    def work(s: float) -> float:
        log_term = (V0 - A * s) * np.log((V0 - A * s) / V0) + A * s  # ∫₀^s ln(V0/(V0 − A·s')) ds'·A
        return P_START * A * s + 1e12 * log_term - F * s

    s_max = scipy.optimize.brentq(work, 1e-6, 1e-3, xtol=1e-16, rtol=1e-14)
    assert s_max == pytest.approx(2 * (F / A - P_START) * V0 / (1e12 * A), rel=1e-3)  # the linear spring's 2·s_eq
    assert np.max(res["body.s"]) - s0 == pytest.approx(s_max, rel=1e-4)
    p_max = P_START + 1e12 * np.log(V0 / (V0 - A * s_max))
    assert np.max(res["oil.p"]) == pytest.approx(p_max, rel=1e-4)
    assert abs(np.min(res["body.s"]) - s0) <= 1e-4 * s_max
    m = res["oil.m"]
    assert np.max(np.abs(m / m[0] - 1)) <= 1e-13
