"""Nonlinear algebraic loops: tearing, IDA, consistent initialisation."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import sympy
from bondsim.components.interfaces import PartialCompliant
from bondsim.components.mechanical import Damper, Fixed, Mass
from scipy.integrate import quad
from scipy.optimize import brentq

import bondsim as bs
from bondsim.solve.native_cvode import runs_in_c
from bondsim.structure import TornBlock

sys.path.append(str(Path(__file__).resolve().parents[1]))  # tests/bondsim must not shadow bondsim
from implicit_models import Implicit  # noqa: E402


def _x_ref(tt, w=3.0):
    return brentq(lambda x: x + np.exp(x) - 2 - np.sin(w * tt), -10, 10, xtol=1e-15, rtol=1e-15)


def test_implicit_equation_is_torn_and_solved_by_cvode_in_c_and_by_ida():
    sys = bs.System("imp")
    sys.add(Implicit("c"))
    model = sys.compile()
    torn = [item for item in model.reduced.sequence if isinstance(item, TornBlock)]
    assert len(torn) == 1 and [s.name for s in torn[0].tears] == ["c.x"]
    assert model.states == ["c.q"]
    # the default: CVODE in C around the torn unknowns where the driver is there, else IDA; IDA by choice
    default = "cvode" if runs_in_c(model) else "ida"
    for solver in ("auto", "ida"):
        res = model.simulate(2.0, rtol=1e-10, atol=1e-12, solver=solver)
        assert res.info["solver"] == (default if solver == "auto" else solver)
        ref = np.array([_x_ref(tt) for tt in res.t])
        assert np.max(np.abs(res["c.x"] - ref)) <= 1e-8
        # the state integrates the torn unknown
        q_ref = quad(_x_ref, 0.0, 2.0, epsabs=1e-13, epsrel=1e-13)[0]
        assert abs(res["c.q"][-1] - q_ref) <= 1e-8
    # every solver solves every model kind (issue 10): the ODE backends see the DAE in its state
    for solver in ("cvode", "scipy-radau"):
        other = model.simulate(2.0, rtol=1e-10, atol=1e-12, solver=solver)
        assert np.max(np.abs(other["c.x"] - np.array([_x_ref(tt) for tt in other.t]))) <= 1e-7


class CubicDamper(PartialCompliant):
    """f = c·v³ (nonlinear; c in N·s³/m³)."""

    def __init__(self, name, c=1.0):
        super().__init__(name)
        self.c = self.parameter("c", c, "N*s^3/m^3", "cubic damping coefficient", nonnegative=True)

    def equations(self):
        return super().equations() + [sympy.Eq(self.f, self.c * self.relative_velocity() ** 3)]


def test_nonlinear_loop_between_components():
    """Mass — linear damper — massless node — cubic damper — ground: the node velocity solves
    d (v_m − v_n) = c v_n³, a nonlinear loop across two components."""
    d, c, m = 4.0, 2.0, 1.0
    sys = bs.System("nl")
    g = sys.add(Fixed("g"))
    cubic = sys.add(CubicDamper("cubic", c=c))
    lin = sys.add(Damper("lin", d=d))
    body = sys.add(Mass("body", m=m, v_start=2.0, s_start=0.0))
    sys.connect(g.flange, cubic.flange_a)
    sys.connect(cubic.flange_b, lin.flange_a)
    sys.connect(lin.flange_b, body.flange)
    model = sys.compile()
    assert model.layout.tears  # torn, not solved symbolically
    node_v = "der(cubic.flange_b.s)" if "der(cubic.flange_b.s)" in model.algebraics else "der(lin.flange_a.s)"
    init = {n: 0.0 for n in model.states if n not in ("body.v",)}
    res = model.simulate(1.0, initial=init, rtol=1e-10, atol=1e-12)
    assert res.info["solver"] == ("cvode" if runs_in_c(model) else "ida")  # (a torn DAE: C CVODE where it can)
    vn = res[node_v]
    ref = np.array([brentq(lambda x, vm=vm: d * (vm - x) - c * x**3, -10, 10, xtol=1e-15) for vm in res["body.v"]])
    assert np.max(np.abs(vn - ref)) <= 1e-8
    # Newton's law on the body with the damper force
    assert np.max(np.abs(m * res["der(body.v)"] + d * (res["body.v"] - vn))) <= 1e-8
    # energy: kinetic energy lost = ∫ dissipated power; check monotone decay
    assert np.all(np.diff(res["body.v"]) <= 1e-12)
