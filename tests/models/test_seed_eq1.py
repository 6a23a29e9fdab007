"""The seed strut's force balance, eq. 1, in full: metering-pin area A_mp and the orifice-support oil
volume (p_ph, A_ph) besides the lower and upper chambers, the secondary chamber and the three frictions.

Eq. 1 (seed paper sec. 2) lumps every moving part into one balance,

    F = p_u·A_mp + p_L·(A_L − A_mp) + A_ph·(p_u − p_ph) + A_HP·P_HP + F_μ1 + F_μ2 + F_μ3   (compression > 0),

extended by the recoil chamber (not in the seed): the bearing's face is the bore, A_L + A_r, with p_L over it, and its
ring A_r has the recoil chamber's p_r under it, a term A_r·(p_L − p_r) that resists the extension.

The strut has two moving parts, the piston and the orifice support, so it is written here, by hand from the
result's pressures and the TOML's areas, once at each end of the strut:

- at the piston (flange_b): F = p_u·A_mp + p_L·(A_L − A_mp) + A_ph·(p_u − p_ph) + F_stop + F_μ2, with F_stop the
  primary stops' push on the piston (zero in the first stage: the piston is between its stops);
- at the cylinder (flange_a): F_a = A_HP·P_HP + F_μ2 + F_μ3 − F_seat, with F_seat the support's seat holding it
  (zero in the second stage: the support has left its seat);
- the two differ by the support's inertia: F_b − F_a = m_s·a_s.

F_μ1 (the primary chamber's seal) acts in parallel with F_μ2 while the support rests on its seat and has no
relative motion once the piston rides on the support, so the main seals' friction stands for both.
"""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test
from bondsim.models.params import load_parameters

P = load_parameters("seed_two_stage")
A_L, A_MP = P["geometry"]["hydraulic_area"], P["geometry"]["pin_area"]
A_PH, A_HP, M_SUPPORT = P["support"]["oil_area"], P["support"]["area"], P["support"]["mass"]
A_R = P["recoil"]["annulus_area"]
#: the balances are algebraic equations of the model, evaluated at each output: they hold to rounding
#: (measured 2e-16 of the peak force), far below the solver's tolerance (rtol 1e-6), which does not enter them
ROUNDING = 1e-9


@pytest.fixture(scope="module")
def strut():
    return load_strut("seed_two_stage", eos="pr")


@pytest.fixture(scope="module")
def drop(strut):
    return drop_test(strut)


@pytest.fixture(scope="module")
def dynamic(strut):
    return dynamic_test(strut)


def pressure_terms(res) -> np.ndarray:
    """Eq. 1's primary-unit pressure terms on the piston [N] (compression positive), with the recoil chamber's."""
    p_u, p_L, p_ph = res["strut.primary.p"], res["strut.lower.p"], res["strut.support_oil.p"]
    return p_u * A_MP + p_L * (A_L - A_MP) + A_PH * (p_u - p_ph) + A_R * (p_L - res["strut.recoil.p"])


def piston_balance(res) -> np.ndarray:
    """The force on the piston [N]: pressures, the primary stops' push (stops.f is the contact force on the
    piston, negative at the compression stop) and the main seals' friction F_μ2 (seals.f > 0 resists compression)."""
    return pressure_terms(res) - res["strut.stops.f"] + res["strut.seals.f"]


def cylinder_balance(res) -> np.ndarray:
    """The force the cylinder takes [N]: A_HP·P_HP, F_μ2, the support seal's F_μ3, less the seat's push."""
    return (
        A_HP * res["strut.secondary.p"]
        + res["strut.seals.f"]
        + res["strut.support_friction.f"]
        - res["strut.support_stops.f"]
    )


@pytest.mark.parametrize("rig", ["drop", "dynamic"])
def test_eq1_holds_at_every_output_at_both_ends(rig, request):
    res = request.getfixturevalue(rig)
    F_b, F_a = res["strut.flange_b.f"], -res["strut.flange_a.f"]
    scale = np.max(np.abs(F_b))
    np.testing.assert_allclose(F_b, piston_balance(res), rtol=0, atol=ROUNDING * scale)
    np.testing.assert_allclose(F_a, cylinder_balance(res), rtol=0, atol=ROUNDING * scale)
    # the new terms matter: without them the balance would be off by far more than the tolerance
    pin = A_MP * (res["strut.lower.p"] - res["strut.primary.p"])
    ring = A_PH * (res["strut.primary.p"] - res["strut.support_oil.p"])
    # the orifice's pressure drop on the pin's section: 19.5 kN in the drop (compression), 23 kN in the dynamic test;
    # 32 kN in the drop before the recoil chamber, when the flapper's rebound drop on the pin dominated
    assert np.max(np.abs(pin)) > 1.5e4
    assert np.max(np.abs(ring)) > 1e3  # the support holes' pressure drop on the ring: 1.9 kN
    annulus = A_R * (res["strut.lower.p"] - res["strut.recoil.p"])
    assert np.min(annulus) < -1e5  # the recoil chamber braking the extension: 122 kN (dynamic), 208 kN (drop)
    # first stage (support on its seat, piston between its stops): F = pressures + F_μ2 alone
    first = (res["strut.support_stops.f"] > 0) & (res["strut.stops.f"] == 0)
    assert first.sum() > 10
    np.testing.assert_allclose(
        F_b[first], pressure_terms(res)[first] + res["strut.seals.f"][first], rtol=0, atol=ROUNDING * scale
    )
    # second stage (support off its seat): F = A_HP·P_HP + F_μ2 + F_μ3 at the cylinder
    second = res["strut.support_stops.f"] == 0
    assert second.sum() > 10
    assert np.max(res["strut.secondary.p"][second]) > 1.05 * P["secondary"]["pressure"]


def test_the_two_ends_differ_by_the_support_inertia(dynamic):
    """F_b − F_a = m_s·a_s (the cylinder is grounded in the dynamic test, so a_s is the support's der(v))."""
    difference = dynamic["strut.flange_b.f"] + dynamic["strut.flange_a.f"]
    inertia = M_SUPPORT * dynamic["der(strut.support.v)"]
    scale = np.max(np.abs(dynamic["strut.flange_b.f"]))
    np.testing.assert_allclose(difference, inertia, rtol=0, atol=ROUNDING * scale)
    assert np.max(np.abs(inertia)) > 1e3  # the support is really accelerated at engagement


def test_quasi_static_support_oil_follows_the_upper_chamber(strut):
    """Quasi-statically the holes pass the ring's A_ph·dx/dt ≈ 3e-7 m³/s at a pressure drop of a few pascal, so
    p_ph = p_u and eq. 1's A_ph term vanishes against the force."""
    res = quasi_static_test(strut)
    # (energy closure of this rig too: measured 1.6e-5; the holes dissipate only ~0.5 mJ in the 6000 s, less than
    # the audit's quadrature error outside CVODE's error control, so their dissipation's sign is not checked here)
    assert res.energy().attrs["relative_closure"] <= 1e-4
    gap = res["strut.primary.p"] - res["strut.support_oil.p"]
    assert np.max(np.abs(gap)) < 10.0  # Pa, against 2.5-30 MPa
    assert np.max(np.abs(A_PH * gap)) < 1e-7 * np.max(res["force"])
    # the volume really filled: the ring's displacement, A_ph times the primary stroke, in oil
    gained = res["strut.support_oil.m"][-1] - res["strut.support_oil.m"][0]
    rho = res["strut.support_oil.rho"][-1]
    assert gained / rho == pytest.approx(A_PH * (res["strut.stops.x"][-1] - res["strut.stops.x"][0]), rel=0.02)


def test_oil_mass_is_conserved_over_the_three_volumes(strut):
    """The oil's states are (p, T) (see OilChamber), so its mass is conserved to the integration tolerance:
    measured 6e-7 at the rig's rtol 1e-6 and 6e-11 at 1e-10, where a missing flow term (0.7 kg passes into the
    support volume) would show as a loss of order 0.1."""
    res = drop_test(strut, rtol=1e-10, atol=1e-12)
    masses = [res[f"strut.{name}"] for name in ("lower.m", "primary.m_liquid", "support_oil.m", "recoil.m")]
    total = sum(masses)
    assert np.max(np.abs(total / total[0] - 1)) <= 1e-9
    assert np.max(masses[2]) - masses[2][0] > 0.5  # kg into the support's volume during the stroke


@pytest.mark.parametrize("rig", ["drop", "dynamic"])
def test_energy_audit_closes_and_nothing_dissipates_negatively(rig, request):
    table = request.getfixturevalue(rig).energy()
    assert table.attrs["relative_closure"] <= 1e-4  # measured 5.6e-7 (drop), 1.1e-7 (dynamic)
    assert (table["dissipated"] >= -1e-9 * table.attrs["input"]).all(), table[table["dissipated"] < 0]
    assert table.loc["strut.support_holes", "dissipated"] > 0


def test_drop_energy_closes_with_the_support_oil_and_its_holes(drop):
    info = drop.info
    assert info["energy_balance_error"] <= 1e-4  # measured 1.3e-8
    table = drop.energy(until=info["t_max_stroke"])
    holes = table.loc["strut.support_holes", "dissipated"]
    assert 0 < holes < 0.05 * info["energy_orifice"]  # the holes' loss is booked with the orifices
    assert not drop.info["bottomed"]
