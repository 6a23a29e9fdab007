"""The recoil chamber: the annulus between the cylinder bore and the piston tube, refilled from the lower chamber on
compression and emptied through small recoil holes on extension, so it is pressurised (not the lower chamber pulled)
when the strut extends.

Before it (a flapper on the main orifice throttled the return into the lower chamber) the pure oil of the lower
chamber was pulled to −19.9 MPa (seed drop) and −4.0 MPa (naval drop); with 0.1 % free air it cavitated instead, the
extension went undamped and the strut topped out at 1.8 m/s: −2.67 MN (seed) and −2.59 MN (naval) on the extension
stop.
"""

from __future__ import annotations

import tomllib
import warnings

import numpy as np
import pytest
import sympy
from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test
from bondsim.models.params import DATA, RECOIL, load_parameters
from bondsim.models.rigs import CavitationWarning

import bondsim as bs
from bondsim.errors import ParameterError

AIR = {"oil.air_fraction": 1e-3}
#: the EOS of each strut's rigs here: those the other rig tests compile, so the code cache serves them
STRUTS = {"seed_two_stage": "pr", "naval_two_stage": "ideal"}
#: [N] the dynamic test's peak applied force (rigs.default_dynamic_force)
APPLIED = 250e3


def _run(rig, strut, **overrides):
    component = load_strut(strut, eos=STRUTS[strut], overrides=overrides)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = {"drop": drop_test, "dynamic": dynamic_test}[rig](component)
    res.info["oil_pressure_names"] = component.oil_pressures(component.name)
    res.info["cavitation_warnings"] = [w for w in caught if issubclass(w.category, CavitationWarning)]
    return res


@pytest.fixture(scope="module", params=[(rig, strut) for strut in STRUTS for rig in ("drop", "dynamic")], ids=str)
def pure(request):
    """The shipped struts (pure oil) in the drop and the dynamic test."""
    return _run(*request.param)


@pytest.fixture(scope="module", params=[(rig, strut) for strut in STRUTS for rig in ("drop", "dynamic")], ids=str)
def aerated(request):
    """The same with 0.1 % free air in the oil."""
    return _run(*request.param, **AIR)


def _lowest_oil_pressure(res) -> float:
    return min(float(np.min(res[name])) for name in res.info["oil_pressure_names"])


def test_pure_oil_is_never_pulled(pure):
    """Every oil volume (the recoil chamber's too) stays above 1 MPa at every output and event time, where the
    flapper design pulled the lower chamber to −19.9 / −4.0 MPa: no CavitationWarning."""
    assert "strut.recoil.p" in pure.info["oil_pressure_names"]
    assert _lowest_oil_pressure(pure) > 1e6  # measured 1.56 MPa (seed drop), 2.5 MPa (naval)
    assert pure.info["min_oil_pressure"] > 0
    assert not pure.info["cavitation_warnings"]
    # the extension is resisted by the recoil chamber's pressure, well above the lower chamber's
    released = np.arange(len(pure.t)) > np.argmax(pure["stroke"])
    assert np.max((pure["strut.recoil.p"] - pure["strut.lower.p"])[released]) > 1e7
    if "actuator.F" in pure:  # the dynamic test's top-out: the extension stop's 25 kN preload, below the load
        assert np.max(pure["strut.stops.f"]) < 0.2 * APPLIED


def test_free_air_changes_nothing_and_the_extension_stays_damped(aerated):
    """With 0.1 % free air nothing cavitates (every pressure stays at megapascals, where the air is squeezed to
    nothing), the dynamic test's top-out force stays below the applied force and the drop never reaches its
    extension stop in its 0.6 s: its most negative strut force is the recoil chamber braking the body's rebound,
    −0.43 of the peak force (seed) and −0.32 (naval), where the undamped top-out gave −9.4 and −5.4 of it."""
    res = aerated
    assert _lowest_oil_pressure(res) > 1e6 and not res.info["cavitation_warnings"]
    stop = res["strut.stops.f"]
    if "actuator.F" in res:  # the dynamic test: the extension stop takes the release no harder than the load
        assert np.max(res["actuator.F"]) == pytest.approx(APPLIED)
        assert np.max(stop) < 0.2 * APPLIED  # measured 25 kN: the stop's static preload only
    else:
        peak = res.info["max_force"]
        after = res["force"][np.argmax(res["stroke"]) :]
        assert np.min(after) > -0.5 * peak
        assert np.max(stop) <= 1e-6  # the extension stop is never touched
        assert res.info["energy_balance_error"] <= 1e-4


def test_energy_closes_and_the_recoil_holes_dissipate(pure):
    """The audit books the recoil valve's loss through Orifice.dissipated_power (drop: up to the maximum stroke the
    refill's small loss; the whole run: the holes' braking of the rebound)."""
    table = pure.energy()
    assert table.attrs["relative_closure"] <= 1e-4
    loss = table.loc["strut.recoil_valve", "dissipated"]
    assert loss > 0.01 * table.attrs["input"]  # the rebound's energy goes into the holes
    if "energy_balance_error" in pure.info:
        assert pure.info["energy_balance_error"] <= 1e-4


P = load_parameters("seed_two_stage")
A_R, HOLES = P["recoil"]["annulus_area"], P["recoil"]["hole_area"]
CD, BETA = P["orifice"]["discharge_coefficient"], P["oil"]["bulk_modulus"]
#: the steady-extension rig: a smooth compression to X1 in T1, then extension at the constant speed V_EXT
T1, X1, V_EXT = 20.0, 0.25, 0.2


@pytest.fixture(scope="module")
def steady():
    tau = bs.t / T1
    stroke = sympy.Piecewise(
        (X1 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), bs.t < T1), (X1 - V_EXT * (bs.t - T1), True)
    )
    return quasi_static_test(load_strut("seed_two_stage", eos="pr"), stroke=stroke, duration=T1 + 0.5, output=2001)


def test_recoil_pressure_is_the_orifice_law_during_steady_extension(steady):
    """At 0.2 m/s the annulus drives A_r·v out through the holes: p_r − p_L = (ρ/2)·(Q/(c_q·A_holes))², Q = A_r·v
    plus the oil its falling pressure releases, V_r·(−dp_r/dt)/β_s (0.45 % of Q here), with the adiabatic bulk
    modulus 1/β_s = 1/β_T − α²·T/(ρ·c_p) (the annulus exchanges 20 W/K with the wall: adiabatic within the 0.5 s).
    The check valve is closed: it leaks (A_refill − A_holes)·2e-9 at 2.7 MPa."""
    t, first = np.unique(steady.t, return_index=True)  # (event instants appear twice)
    names = ("stroke_rate", "strut.recoil.p", "strut.lower.p", "strut.recoil.V", "strut.recoil.rho")
    res = {name.removeprefix("strut."): steady[name][first] for name in names}
    k = t > T1 + 0.05  # past the 3 ms in which the annulus's pressure builds
    v = -res["stroke_rate"][k]
    np.testing.assert_allclose(v, V_EXT, rtol=1e-9)
    p_r, p_L, rho = res["recoil.p"], res["lower.p"], res["recoil.rho"][k]
    alpha, T = P["oil"]["expansion"], steady["strut.recoil.T"][first][k]
    beta_s = 1 / (1 / BETA - alpha**2 * T / (rho * P["oil"]["specific_heat"]))
    Q = A_R * v - np.gradient(p_r, t)[k] * res["recoil.V"][k] / beta_s
    hand = rho / 2 * (Q / (CD * HOLES)) ** 2
    np.testing.assert_allclose((p_r - p_L)[k], hand, rtol=1e-3)  # measured 6.5e-4
    assert np.min((p_r - p_L)[k]) > 2e6  # 2.7 MPa: the annulus is pressurised, nothing pulls


def test_annulus_force_in_the_piston_balance(steady):
    """The drive's force at the piston is eq. 1 with the annulus: the bearing's face (the bore, A_L + A_r) has p_L
    over it, its ring A_r the recoil chamber's p_r under it; during the extension the annulus term −A_r·(p_r − p_L)
    is the recoil force that pulls the drive back (5.4 kN at 0.2 m/s)."""
    res = steady
    g, sup = P["geometry"], P["support"]
    p_u, p_L, p_r = res["strut.primary.p"], res["strut.lower.p"], res["strut.recoil.p"]
    pressures = p_u * g["pin_area"] + p_L * (g["hydraulic_area"] + A_R - g["pin_area"]) - p_r * A_R
    pressures += sup["oil_area"] * (p_u - res["strut.support_oil.p"])
    balance = pressures - res["strut.stops.f"] + res["strut.seals.f"]
    np.testing.assert_allclose(res["force"], balance, rtol=0, atol=1e-9 * np.max(np.abs(res["force"])))
    annulus = A_R * (p_r - p_L)[res.t > T1 + 0.05]
    assert np.min(annulus) > 5e3


def test_the_recoil_keys_come_together(tmp_path):
    text = (DATA / "seed_two_stage.toml").read_text()
    start = text.index("[recoil]")
    end = text.index("\n[", start + 1)
    section = "\n".join(line for line in text[start:end].splitlines() if not line.startswith("volume"))
    partial = text[:start] + section + text[end:]
    path = tmp_path / "partial.toml"
    path.write_text(partial)
    assert "volume" not in tomllib.loads(partial)["recoil"]
    with pytest.raises(ParameterError, match="recoil.volume"):
        load_parameters(path)
    path.write_text(text[:start] + text[end:])  # none of them: no recoil chamber
    strut = load_strut(path, eos="ideal")
    assert not strut.has_recoil and "recoil" not in strut.children
    for shipped in STRUTS:  # both shipped struts have one
        assert {f"recoil.{key}" for key in load_parameters(shipped)["recoil"]} == set(RECOIL)
