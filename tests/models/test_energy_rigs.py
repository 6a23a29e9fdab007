"""The energy audit of every rig closes (conservation of energy over the solver-integrated port
powers), no component dissipates a negative energy, and the drop's split adds up."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import drop_test, dynamic_test, load_strut, quasi_static_test
from bondsim.models.rigs import DROP_ENERGY_SPLIT


@pytest.fixture(scope="module")
def strut():
    return load_strut("naval_two_stage", eos="ideal")  # the structure test_rig_contacts compiles


def _assert_closes(table, goal):
    assert table.attrs["relative_closure"] <= goal, table.attrs
    # dissipation is never negative (to the rounding of terms of the input's size)
    assert (table["dissipated"] >= -1e-9 * table.attrs["input"]).all(), table[table["dissipated"] < 0]


@pytest.fixture(scope="module")
def drop(strut):
    return drop_test(strut, rtol=1e-6)


def test_drop_balance_closes_and_splits_into_gas_orifice_friction_heat(drop):
    """Kinetic + potential energy given up to the maximum stroke = gas stored + orifice + friction
    + heat + stops + oil + tyre, to 1e-4 of the input at rtol 1e-6 (it was 5e-4 by trapezoids)."""
    info = drop.info
    assert info["energy_balance_error"] <= 1e-4  # measured 1.5e-6
    assert info["energy_in"] == pytest.approx(0.5 * 6000.0 * 6.0**2, rel=1e-6)  # lift = weight: ½·m·v0²
    assert info["strut_work"] == pytest.approx(info["energy_in"], rel=1e-4)
    sinks = sum(info[k] for k in DROP_ENERGY_SPLIT if k != "energy_kinetic_potential")
    released = info["energy_kinetic_potential"] + info["energy_lift"]
    assert sinks == pytest.approx(released, rel=1e-4)
    for key in ("energy_gas_stored", "energy_orifice", "energy_friction", "energy_heat"):
        assert info[key] > 0, key
    # the orifice takes about half of the energy, the gas stores most of the rest
    assert 0.3 < info["energy_orifice"] / released < 0.7
    assert 0.3 < info["energy_gas_stored"] / released < 0.7
    # over the whole run (rebound included) the audit closes as well
    _assert_closes(drop.energy(), 1e-4)


def test_drop_energy_terms_are_the_solver_states_and_the_body_energy(drop):
    """The body's stored energy is ½·m·v² + m·g·s of its states; its port work a quadrature."""
    table = drop.energy()
    v, s = drop["body.v"], drop["body.s"]
    m, g = 6000.0, 9.81
    body = 0.5 * m * (v[-1] ** 2 - v[0] ** 2) + m * g * (s[-1] - s[0])
    assert table.loc["body", "stored"] == pytest.approx(body, rel=1e-12)
    assert "body.E_in" in drop.model.states and "strut.orifice.E_in" in drop.model.states
    # the lift is a force source: it supplies F·v = m·g·(s − s0) (negative while the body falls)
    assert table.loc["lift", "supplied"] == pytest.approx(m * g * (s[-1] - s[0]), rel=1e-6)


def test_drop_with_a_tyre_closes(strut):
    res = drop_test(strut, tyre={"stiffness": 2e6, "damping": 2e3, "unsprung_mass": 100.0})
    info = res.info
    assert info["energy_balance_error"] <= 1e-4  # measured 1.1e-6 (it was 0.658 with the sign error)
    assert info["tyre_work"] > 0 and info["energy_tyre"] == pytest.approx(info["tyre_work"], rel=1e-12)
    _assert_closes(res.energy(), 1e-4)


def test_dynamic_and_quasi_static_rigs_close(strut):
    dynamic = dynamic_test(strut)
    table = dynamic.energy()
    _assert_closes(table, 1e-4)  # measured 8e-9
    # the actuator supplies what the strut and the rod take
    assert table.loc["actuator", "supplied"] == pytest.approx(
        table[["stored", "dissipated"]].to_numpy().sum(), rel=1e-4
    )
    quasi = quasi_static_test(strut, duration=60.0, output=200)
    table = quasi.energy()
    _assert_closes(table, 1e-4)
    # the drive's work is the integral of its force over the stroke, ∫F dx (trapezoids on the
    # loading branch, which at 200 points agree to 1e-3)
    work = np.trapezoid(quasi["force"], quasi["stroke"])
    assert table.loc["drive", "supplied"] == pytest.approx(work, rel=1e-3)
