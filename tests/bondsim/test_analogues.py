"""User-defined thermal and hydraulic components: first- and second-order analogues of the
mechanical oscillator, checked against closed forms."""

from __future__ import annotations

import numpy as np
import sympy

import bondsim as bs
from bondsim import der


class HeatCapacitor(bs.Component):
    """Lumped heat capacity: C·dT/dt = port.Q_flow."""

    def __init__(self, name, C=1.0, T_start=300.0):
        super().__init__(name)
        self.C = self.parameter("C", C, "J/K", "heat capacity", positive=True)
        self.T = self.variable("T", "K", "temperature", start=T_start, state_priority=1)
        self.port = self.port("port", bs.Thermal)

    def equations(self):
        return [sympy.Eq(self.port.T, self.T), sympy.Eq(self.C * der(self.T), self.port.Q_flow)]


class ThermalConductor(bs.Component):
    """Q = G·(T_a − T_b) from port_a to port_b."""

    def __init__(self, name, G=1.0):
        super().__init__(name)
        self.G = self.parameter("G", G, "W/K", "thermal conductance", nonnegative=True)
        self.Q = self.variable("Q", "W", "heat flow a → b")
        self.port_a = self.port("port_a", bs.Thermal)
        self.port_b = self.port("port_b", bs.Thermal)

    def equations(self):
        return [
            sympy.Eq(self.Q, self.G * (self.port_a.T - self.port_b.T)),
            sympy.Eq(self.port_a.Q_flow, self.Q),
            sympy.Eq(self.port_b.Q_flow, -self.Q),
        ]


class FixedTemperature(bs.Component):
    def __init__(self, name, T0=293.15):
        super().__init__(name)
        self.T0 = self.parameter("T0", T0, "K", "ambient temperature", positive=True)
        self.port = self.port("port", bs.Thermal)

    def equations(self):
        return [sympy.Eq(self.port.T, self.T0)]


def test_thermal_rc_exponential():
    C, G, T_amb, T_0 = 500.0, 2.5, 293.15, 373.15
    sys = bs.System("rc")
    cap = sys.add(HeatCapacitor("cap", C=C, T_start=T_0))
    wall = sys.add(ThermalConductor("wall", G=G))
    amb = sys.add(FixedTemperature("amb", T0=T_amb))
    sys.connect(cap.port, wall.port_a)
    sys.connect(wall.port_b, amb.port)
    model = sys.compile()
    assert model.states == ["cap.T"]
    res = model.simulate(1000.0, rtol=1e-10, atol=1e-10)
    ref = T_amb + (T_0 - T_amb) * np.exp(-G * res.t / C)
    assert np.max(np.abs(res["cap.T"] - ref)) / (T_0 - T_amb) <= 1e-7
    assert np.max(np.abs(res["wall.Q"] - G * (ref - T_amb))) <= 1e-6
    # heat leaving the capacitor = heat entering ambient
    assert np.allclose(res["cap.port.Q_flow"], -res["wall.Q"], atol=1e-12)


# hydraulic RLC: capacitance (C dp/dt = ṁ_in), inertance (I dṁ/dt = p_a − p_b), resistance
class HydraulicCapacitance(bs.Component):
    def __init__(self, name, C=1e-6, p_start=0.0):
        super().__init__(name)
        self.C = self.parameter("C", C, "kg/Pa", "hydraulic capacitance (dm/dp)", positive=True)
        self.p = self.variable("p", "Pa", "pressure", start=p_start)
        self.port = self.port("port", bs.Hydraulic)

    def equations(self):
        return [sympy.Eq(self.port.p, self.p), sympy.Eq(self.C * der(self.p), self.port.m_flow)]


class HydraulicInertance(bs.Component):
    def __init__(self, name, I=1e4, R=0.0):
        super().__init__(name)
        self.I = self.parameter("I", I, "1/m", "inertance (Pa per kg/s^2)", positive=True)
        self.R = self.parameter("R", R, "1/(m*s)", "linear resistance (Pa per kg/s)", nonnegative=True)
        self.m_flow = self.variable("m_flow", "kg/s", "mass flow a → b", start=0.0)
        self.port_a = self.port("port_a", bs.Hydraulic)
        self.port_b = self.port("port_b", bs.Hydraulic)

    def equations(self):
        return [
            sympy.Eq(self.I * der(self.m_flow), self.port_a.p - self.port_b.p - self.R * self.m_flow),
            sympy.Eq(self.port_a.m_flow, self.m_flow),
            sympy.Eq(self.port_b.m_flow, -self.m_flow),
        ]


class Tank(bs.Component):
    def __init__(self, name, p0=0.0):
        super().__init__(name)
        self.p0 = self.parameter("p0", p0, "Pa", "reservoir pressure")
        self.port = self.port("port", bs.Hydraulic)

    def equations(self):
        return [sympy.Eq(self.port.p, self.p0)]


def test_hydraulic_rlc_is_a_damped_oscillator(msd_closed_form):
    C, I, R, p0 = 1e-6, 1e4, 2e4, 1e5
    sys = bs.System("rlc")
    cap = sys.add(HydraulicCapacitance("cap", C=C, p_start=p0))
    line = sys.add(HydraulicInertance("line", I=I, R=R))
    tank = sys.add(Tank("tank"))
    sys.connect(cap.port, line.port_a)
    sys.connect(line.port_b, tank.port)
    model = sys.compile()
    assert sorted(model.states) == ["cap.p", "line.m_flow"]
    res = model.simulate(2.0, rtol=1e-10, atol=1e-12)
    # I C p'' + R C p' + p = 0  ≙  m x'' + d x' + k x = 0 with m = I, d = R, k = 1/C
    ref = msd_closed_form(res.t, p0, k=1.0 / C, d=R, m=I)
    assert np.max(np.abs(res["cap.p"] - ref)) / p0 <= 1e-6
    # mass balance: C dp/dt = −ṁ
    assert np.max(np.abs(C * res["der(cap.p)"] + res["line.m_flow"])) <= 1e-12
