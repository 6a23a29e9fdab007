"""One oil medium everywhere: every oil volume of the strut is compressible by HydraulicOil's
law; the orifice takes the upstream density; the gas mass is a state fixed
by the precharge (initial equations)."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.components import Fixed, GasChamber, OilChamber, Position
from bondsim.components.media import HydraulicOil, IdealGas
from bondsim.models import drop_test, load_strut

import bondsim as bs
from bondsim import ParameterError


@pytest.fixture(scope="module")
def drop():
    return drop_test(load_strut("naval_two_stage", eos="ideal"))


def test_oil_mass_is_conserved_to_the_integration_tolerance(drop):
    # (p, T) are the oil states (see OilChamber: a mass state was ill-conditioned), so the mass
    # m = ρ(p, T)·V is conserved to the solver's tolerance (rtol 1e-6), measured 9e-8
    m = drop["strut.lower.m"] + drop["strut.primary.m_liquid"] + drop["strut.recoil.m"]
    assert np.max(np.abs(m / m[0] - 1)) <= 1e-6
    # the fill: 5.6 L below the orifice, 0.06 L in the recoil chamber and 0.1 L under the gas, at the precharge
    # state (the strut starts on its extension stop, 25 um below x = 0: the lower chamber is (A + A_r)·25 um larger,
    # the recoil chamber A_r·25 um smaller; before the recoil chamber: 5 L below the orifice)
    rho0 = HydraulicOil().density(2.5e6, 293.15)
    assert m[0] == pytest.approx(rho0 * (5.6e-3 + 0.012 * 2.5e-5 + 6.0e-5 - 0.002 * 2.5e-5 + 1.0e-4), rel=1e-9)
    # oil really flowed: most of the stroke's volume passed the orifice
    assert np.max(drop["strut.primary.m_liquid"]) > 0.5 * rho0 * 0.01 * drop.info["max_stroke"]


def test_every_oil_volume_obeys_the_density_law_and_the_orifice_takes_the_upstream_density(drop):
    oil = HydraulicOil()
    for p, T, rho in (
        ("strut.lower.p", "strut.lower.T", "strut.lower.rho"),
        ("strut.primary.p", "strut.primary.T_liquid", "strut.primary.rho_liquid"),
    ):
        assert np.allclose(drop[rho], oil.density(drop[p], drop[T]), rtol=1e-10, atol=0)
    # compression (Δp ≫ Δp_t = 1 kPa): the stream leaves the lower chamber with its density
    forward = drop["strut.orifice.dp"] > 1e6
    assert forward.sum() > 50
    expected = oil.density(drop["strut.lower.p"][forward], drop["strut.lower.T"][forward])
    assert np.allclose(drop["strut.orifice.rho_up"][forward], expected, rtol=1e-8)
    # at 40 MPa the oil is 2.7 % denser than at the precharge: the old constant 850 kg/m^3 was off
    assert np.max(drop["strut.orifice.rho_up"]) / 850.0 > 1.02


def test_gas_over_oil_shares_its_pressure_and_splits_the_volume_by_stiffness():
    """A closed adiabatic chamber, 0.5 L gas over 0.5 L oil, squeezed slowly by 10 %: the gas
    follows its adiabat at its own volume, the oil its adiabatic modulus, at one pressure."""
    sys_ = bs.System("gas_over_oil")
    oil = HydraulicOil(bulk_modulus=2e8)  # soft oil, so its share is visible
    gas = sys_.add(GasChamber("gas", eos=IdealGas(), V0=1e-3, p0=5e6, area=1e-3, liquid=True, oil=oil, V_liquid0=5e-4))
    ground, piston = sys_.add(Fixed("ground")), sys_.add(Position("piston", s=0.1 * bs.t))
    sys_.connect(gas.housing, ground.flange)
    sys_.connect(gas.wall, piston.flange)
    res = sys_.compile().simulate(1.0, rtol=1e-10, atol=1e-14, output=11)
    p, V, V_l = res["gas.p"], res["gas.V"], res["gas.V_liquid"]
    assert V[-1] + V_l[-1] == pytest.approx(1e-3 - 1e-4, rel=1e-10)  # the walls' volume
    gamma = 1.4
    assert np.allclose(p * V**gamma, p[0] * V[0] ** gamma, rtol=1e-7)
    assert np.allclose(res["gas.m_liquid"], res["gas.m_liquid"][0], rtol=1e-9)
    assert np.allclose(res["gas.rho_liquid"], oil.density(p, res["gas.T_liquid"]), rtol=1e-10)
    # the oil took its share: Δp/β_s ≈ 1.8 MPa / 0.2 GPa ≈ 0.9 % of its volume
    assert V_l[-1] < V_l[0] * (1 - 0.005)


def test_oil_chamber_refuses_a_negative_start_pressure():
    with pytest.raises(ParameterError, match="oil.p_start"):
        OilChamber("oil", p_start=-1e5)


def test_gas_precharge_through_params_takes_effect_without_recompiling():
    sys_ = bs.System("charge")
    sys_.add(GasChamber("gas", eos=IdealGas(), V0=1e-3, p0=1e6))
    model = sys_.compile()
    res = model.simulate(0.1, params={"gas.p0": 5e6}, output=3)
    assert res["gas.p"][0] == pytest.approx(5e6, rel=1e-9)
    assert res["gas.m"][0] == pytest.approx(5e6 * 1e-3 / (IdealGas().r * 293.15), rel=1e-9)
