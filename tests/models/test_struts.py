"""Strut models, parameter files and rigs against independent references."""

import numpy as np
import pytest
from bondsim.models import drop_test, load_strut, quasi_static_test
from bondsim.models.params import DATA

from bondsim import ParameterError
from bondsim.flatten import flatten


@pytest.mark.parametrize(
    "key,value,match",
    [
        ("geometry.stroke", -0.1, "unphysical"),
        ("primary.pressure", "high", "must be a number"),
        ("orifice.discharge_coefficient", 1.5, "unphysical"),
        ("nonsense.key", 1.0, "unknown key"),
    ],
)
def test_load_strut_rejects_bad_values(key, value, match):
    with pytest.raises(ParameterError, match=match):
        load_strut("naval_two_stage", overrides={key: value})


def test_load_strut_rejects_bad_files(tmp_path):
    text = (DATA / "naval_two_stage.toml").read_text()
    missing = tmp_path / "missing.toml"
    missing.write_text(text.replace("stroke = 0.45", ""))
    with pytest.raises(ParameterError, match="missing key 'geometry.stroke'"):
        load_strut(missing)
    unknown = tmp_path / "unknown.toml"
    unknown.write_text(text + "\n[geometry2]\nfoo = 1\n")
    with pytest.raises(ParameterError, match="unknown key 'geometry2.foo'"):
        load_strut(unknown)
    broken = tmp_path / "broken.toml"
    broken.write_text("stroke = = 1")
    with pytest.raises(ParameterError, match="invalid TOML"):
        load_strut(broken)
    with pytest.raises(ParameterError, match="no strut parameter file"):
        load_strut("no_such_strut")


def test_swapping_eos_changes_only_gas_equations():
    flat = {eos: flatten(load_strut("naval_two_stage", eos=eos)) for eos in ("ideal", "pr")}
    gas = ("primary", "secondary")
    other = {eos: [str(e) for e in f.equations if e.origin.split(".")[-1] not in gas] for eos, f in flat.items()}
    assert other["ideal"] == other["pr"]
    gas_eqs = {eos: [str(e) for e in f.equations if e.origin.split(".")[-1] in gas] for eos, f in flat.items()}
    assert gas_eqs["ideal"] != gas_eqs["pr"]


def test_quasi_static_force_is_gas_pressure_times_area_and_secondary_engages_at_precharge():
    """Friction off, adiabatic walls, shipped oil (1.5 GPa; slow stroke so p_lower ≈ p_gas): F = p_gas·A_p; the floating
    piston leaves its stop where the primary pressure reaches the secondary
    precharge; the secondary pressure then follows the isentrope of its own EOS."""
    ov = {
        "friction.seals.stiction": 0.0,
        "friction.seals.coulomb": 0.0,
        "friction.floating_piston.stiction": 0.0,
        "friction.floating_piston.coulomb": 0.0,
        "primary.heat_conductance": 0.0,
        "primary.gas_oil_conductance": 0.0,
        "secondary.heat_conductance": 0.0,
    }
    strut = load_strut("naval_two_stage", eos="ideal", overrides=ov)
    res = quasi_static_test(strut, duration=60.0, output=300)
    A = 0.0100
    x, F, p1 = res["stroke"], res["force"], res["p_primary"]
    sel = (x > 0.02) & (x < 0.43)
    assert np.max(np.abs(F[sel] / (p1[sel] * A) - 1)) < 5e-3
    # independent adiabatic ideal-gas calculation of the primary chamber before engagement
    gamma = 1.4
    V0 = 3.5e-3
    before = (x > 0.05) & (p1 < 14e6)
    # all the oil is compressible (1.5 GPa) and tracked by mass: the whole fill (5 L below the
    # orifice + 0.1 L under the gas, at the precharge) shrinks by e^(−Δp/β) at the gas pressure
    V_oil0 = 5.0e-3 + 1.0e-4
    V_gas = V0 - A * x[before] + V_oil0 * (1 - np.exp(-(p1[before] - 2.5e6) / 1.5e9))
    p_adiabatic = 2.5e6 * (V0 / V_gas) ** gamma
    # 1.5 %: the reference ignores the oil's adiabatic heating (eq. 15), which expands it slightly
    assert np.max(np.abs(p1[before] / p_adiabatic - 1)) < 1.5e-2
    # engagement: the floating piston starts to move when p1 reaches 15 MPa
    moved = res["floating_piston"] > 1e-3
    x_engage = x[np.argmax(moved)]
    x_expected = (V0 - V0 * (2.5e6 / 15e6) ** (1 / gamma)) / A
    assert abs(x_engage - x_expected) < 0.01


def test_drop_test_ideal_gas_strokes_further_than_peng_robinson_and_energy_closes():
    ov = {"friction.floating_piston.stiction": 0.0, "friction.floating_piston.coulomb": 0.0}
    ideal = drop_test(load_strut("naval_two_stage", eos="ideal", overrides=ov))
    pr = drop_test(load_strut("naval_two_stage", eos="pr", overrides=ov))
    assert ideal.info["max_stroke"] > pr.info["max_stroke"]
    for res in (ideal, pr):
        # energy in (kinetic + potential − lift work) = strut work up to max stroke;
        # evaluated by trapezoids on the 1 ms output grid, hence the 0.5 % bound
        assert res.info["energy_balance_error"] < 5e-3


def test_single_stage_strut_from_a_parameter_file(tmp_path):
    """kind = "single_stage" needs no secondary keys; a drop closes its energy balance."""
    text = (DATA / "naval_two_stage.toml").read_text().replace('kind = "two_stage"', 'kind = "single_stage"')
    cut = text.index("[secondary]"), text.index("[orifice]")
    text = text[: cut[0]] + text[cut[1] :]
    cut = text.index("[friction.floating_piston]"), text.index("[end_stops]")
    text = text[: cut[0]] + text[cut[1] :]
    path = tmp_path / "single.toml"
    path.write_text(text)
    from bondsim.models import SingleStageStrut

    strut = load_strut(path, eos="pr")
    assert isinstance(strut, SingleStageStrut) and not hasattr(strut, "secondary")
    res = drop_test(strut, mass=3000.0, sink_speed=3.0)
    assert 0.05 < res.info["max_stroke"] < 0.45
    assert res.info["energy_balance_error"] < 5e-3
    assert np.all(np.isnan(res["p_secondary"]))


def test_loading_curve_reads_first_arrival_not_later_creep():
    from bondsim.models.rigs import loading_curve

    # a ramp to 0.44 m whose last samples creep by rounding while the force relaxes
    stroke = np.array([0.0, 0.2, 0.44 - 1e-7, 0.44, 0.44 + 5e-17, 0.44, 0.3])
    force = np.array([10.0, 20.0, 30.0, 31.0, 29.0, 28.0, 15.0])
    x, f = loading_curve(stroke, force)
    assert list(x) == [0.0, 0.2, 0.44 - 1e-7, 0.44]
    assert np.interp(0.44, x, f) == 31.0  # where the stroke first got there
    assert np.interp(0.1, x, f) == pytest.approx(15.0)
