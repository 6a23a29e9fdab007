"""Declared ranges of validity of the gas EOS: direct calls outside raise
MediumRangeError (scalar and vectorised), and a gas chamber that leaves its
EOS's range stops with a SimulationError naming chamber, variable, value and time."""

import math
import re

import numpy as np
import pytest
from bondsim.components import FixedTemperature, GasChamber, HeatTransfer
from bondsim.components.media import (
    EOS_BY_NAME,
    IdealGas,
    PengRobinson,
    SpanNitrogen,
    ValidityRange,
    make_eos,
)

import bondsim as bs
from bondsim.errors import MediumRangeError, SimulationError


@pytest.mark.parametrize("name", sorted(EOS_BY_NAME) + ["span-cv0"])
def test_every_eos_declares_its_range(name):
    eos = make_eos(name)
    assert isinstance(eos.validity, ValidityRange)
    assert eos.validity.v_min == eos.v_min
    assert eos.validity.T_min >= 0.0 and eos.validity.T_max > 1000.0


def test_declared_ranges():
    span = SpanNitrogen().validity
    assert (span.T_min, span.T_max, span.p_max) == (63.151, 2000.0, 2200e6)
    assert span.bounds() == {"T": (63.151, 2000.0), "p": (None, 2200e6), "v": (0.0, None)}
    pr = PengRobinson()
    assert pr.validity.bounds() == {"T": (0.0, None), "p": (None, None), "v": (pr.b, None)}
    assert math.isinf(IdealGas().validity.p_max)


def test_span_pressure_from_a_state_above_2200_MPa_raises():
    """Issue 10: SpanNitrogen().pressure(300, 5000) returned 6.4e11 Pa with no error."""
    eos = SpanNitrogen()
    with pytest.raises(
        MediumRangeError,
        match=r"p = 6\.43509e\+11 Pa at T = 300.0 K, rho = 5000.0 kg/m\^3 above the range limit 2200000000",
    ):
        eos.pressure(300.0, 5000.0)
    for method in ("internal_energy", "entropy", "cv", "cp", "speed_of_sound"):
        with pytest.raises(MediumRangeError, match="above the range"):
            getattr(eos, method)(300.0, 5000.0)
    assert eos.pressure(300.0, 1200.0) < 2200e6  # inside: no error


@pytest.mark.parametrize("ideal", ["span", "constant"])
def test_span_vectorised_call_with_one_bad_element_raises(ideal):
    eos = SpanNitrogen(ideal=ideal)
    T, rho = np.array([300.0, 400.0, 500.0]), np.array([10.0, 100.0, 200.0])
    assert np.all(np.isfinite(eos.pressure(T, rho)))
    with pytest.raises(MediumRangeError, match="T = 2500.0 K outside the range"):
        eos.pressure(np.array([300.0, 2500.0, 500.0]), rho)
    with pytest.raises(MediumRangeError, match="T = 60.0 K outside the range"):
        eos.cv(np.array([300.0, 400.0, 60.0]), rho)
    with pytest.raises(MediumRangeError, match="above the range"):
        eos.internal_energy(T, np.array([10.0, 5000.0, 200.0]))
    with pytest.raises(MediumRangeError, match=r"p = 3e\+09 Pa above the range"):
        eos.density(np.array([1e6, 3e9]), 300.0)
    with pytest.raises(MediumRangeError, match="outside the range"):
        eos.density(1e6, np.array([300.0, 2100.0]))


def test_cubic_and_ideal_ranges_raise_below_covolume_and_at_nonpositive_temperature():
    pr = PengRobinson()
    with pytest.raises(MediumRangeError, match="co-volume"):
        pr.entropy(np.array([300.0, 300.0]), np.array([10.0, 1.0 / pr.b]))
    with pytest.raises(MediumRangeError, match="temperature"):
        IdealGas().pressure(np.array([300.0, 0.0]), 10.0)


def test_chamber_leaving_the_range_stops_naming_chamber_variable_value_and_time():
    """A closed 1 L Span chamber heated through G = 50 W/K from a 3000 K furnace passes
    T_max = 2000 K; the SimulationError names it, with the value and the time."""
    eos, G, T_hot, V0, p0, T0 = SpanNitrogen(), 50.0, 3000.0, 1e-3, 1e6, 293.15
    system = bs.System("overheat")
    gas = system.add(GasChamber("vessel", eos=eos, V0=V0, p0=p0, T0=T0))
    wall = system.add(HeatTransfer("wall", G=G))
    hot = system.add(FixedTemperature("furnace", T=T_hot))
    system.connect(gas.heat, wall.port_a)
    system.connect(wall.port_b, hot.port)
    dt = 1e-3
    with pytest.raises(SimulationError) as info:
        system.compile().simulate(1.0, output=1001, rtol=1e-8, atol=1e-8)
    error = info.value
    assert error.variables == ["vessel.T"]
    match = re.search(r"t = ([0-9.]+) s: variable vessel\.T = ([0-9.]+) \[K\] left its physical range", str(error))
    assert match, str(error)
    t_fail, T_fail = float(match[1]), float(match[2])
    assert error.time == pytest.approx(t_fail)
    # independent: at constant volume m c_v(T) dT/dt = G (T_hot - T); the crossing time by quadrature
    rho = float(eos.density(p0, T0))
    rate = G * (T_hot - 2000.0) / (rho * V0 * eos.cv(2000.0, rho))  # K/s at T_max
    assert 2000.0 < T_fail <= 2000.0 + 1.001 * rate * dt  # the first output point past T_max
    T = np.linspace(T0, 2000.0, 20001)
    t_cross = np.trapezoid(rho * V0 * eos.cv(T, rho) / (G * (T_hot - T)), T)
    assert t_cross < t_fail <= t_cross + dt * 1.001
