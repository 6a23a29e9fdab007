"""Single-chamber polytropic strut drop test: bondsim vs hand-written scipy (and CasADi).

Physics (s = stroke, positive in compression; gravity acts in +s):
    M s'' = M g − F_gas(s) − F_hyd(s')
    F_gas = p0 (V0 / (V0 − Ap s))^n Ap
    F_hyd = rho Ah³ / (2 (Cd Ao)²) · s'·|s'|
M = 5000 kg, s(0) = 0, s'(0) = 3 m/s, 0–0.5 s, rtol 1e-6, atol 1e-9.
Reference (DOP853 at 1e-13): max stroke 0.177386807 m at t = 0.454646229 s.

|s'| is written with Abs, so bondsim turns it into an event-generating relation: the
velocity sign change (the instant of maximum stroke) is located as an event and the
integrator restarts there.  The scipy/CasADi versions use abs() inside the RHS and a
non-terminal event function v = 0 to locate the maximum.

Run: python benchmarks/drop_simple.py
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time

import numpy as np

# a fresh code cache: the first compile below is cold, the second one is served from the cache
os.environ["BONDSIM_CACHE"] = tempfile.mkdtemp(prefix="bondsim-bench-cache-")
T0 = time.perf_counter()
import sympy  # noqa: E402
from bondsim.components.mechanical import Mass  # noqa: E402

import bondsim as bs  # noqa: E402
from bondsim import der  # noqa: E402

P = dict(M=5000.0, g=9.81, p0=1.5e6, V0=2.0e-3, Ap=0.008, Ah=0.008, n=1.3, rho=850.0, Ao=5e-5, Cd=0.7)
S_MAX_REF, T_MAX_REF = 0.177386807, 0.454646229
RTOL, ATOL, T_END, N_OUT, REPEAT = 1e-6, 1e-9, 0.5, 501, 20


class SimpleStrut(bs.Component):
    """Polytropic gas spring plus orifice damping; flange.s is the stroke."""

    def __init__(self, name, p0, V0, Ap, Ah, n, rho, Ao, Cd):
        super().__init__(name)
        self.p0 = self.parameter("p0", p0, "Pa", "initial gas pressure", positive=True)
        self.V0 = self.parameter("V0", V0, "m^3", "initial gas volume", positive=True)
        self.Ap = self.parameter("Ap", Ap, "m^2", "pneumatic area", positive=True)
        self.Ah = self.parameter("Ah", Ah, "m^2", "hydraulic area", positive=True)
        self.n = self.parameter("n", n, "1", "polytropic exponent", positive=True)
        self.rho = self.parameter("rho", rho, "kg/m^3", "oil density", positive=True)
        self.Ao = self.parameter("Ao", Ao, "m^2", "orifice area", positive=True)
        self.Cd = self.parameter("Cd", Cd, "1", "discharge coefficient", positive=True)
        self.F_gas = self.variable("F_gas", "N", "gas spring force")
        self.F_hyd = self.variable("F_hyd", "N", "hydraulic damping force")
        self.flange = self.port("flange", bs.Translational)

    def equations(self):
        s, sdot = self.flange.s, der(self.flange.s)
        return [
            sympy.Eq(self.F_gas, self.p0 * (self.V0 / (self.V0 - self.Ap * s)) ** self.n * self.Ap),
            sympy.Eq(self.F_hyd, self.rho * self.Ah**3 / (2 * (self.Cd * self.Ao) ** 2) * sdot * sympy.Abs(sdot)),
            sympy.Eq(self.flange.f, self.F_gas + self.F_hyd),  # force on the strut (compression)
        ]


def build():
    sys_ = bs.System("drop")
    # Mass applies gravity along −s; s is positive downward (compression), so g = −9.81
    body = sys_.add(Mass("body", m=P["M"], g=-P["g"], s_start=0.0, v_start=3.0))
    strut = sys_.add(SimpleStrut("strut", **{k: P[k] for k in ("p0", "V0", "Ap", "Ah", "n", "rho", "Ao", "Cd")}))
    sys_.connect(body.flange, strut.flange)
    return sys_


def rhs(t, y):
    s, v = y
    fg = P["p0"] * (P["V0"] / (P["V0"] - P["Ap"] * s)) ** P["n"] * P["Ap"]
    fh = P["rho"] * P["Ah"] ** 3 / (2 * (P["Cd"] * P["Ao"]) ** 2) * v * abs(v)
    return [v, P["g"] - (fg + fh) / P["M"]]


def jac(t, y):
    s, v = y
    dfg = P["p0"] * P["n"] * P["Ap"] ** 2 / P["V0"] * (P["V0"] / (P["V0"] - P["Ap"] * s)) ** (P["n"] + 1)
    dfh = P["rho"] * P["Ah"] ** 3 / (2 * (P["Cd"] * P["Ao"]) ** 2) * 2 * abs(v)
    return [[0.0, 1.0], [-dfg / P["M"], -dfh / P["M"]]]


def v_zero(t, y):
    return y[1]


v_zero.direction = -1


def median_time(fn):
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    from scipy.integrate import solve_ivp

    t_import = time.perf_counter() - T0
    t0 = time.perf_counter()
    sys_ = build()
    model = sys_.compile()
    t_compile = time.perf_counter() - t0
    print(
        f"bondsim import {t_import:.3f} s, cold compile {t_compile:.3f} s (goal <= 0.5 s)  stages: "
        + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in sys_.timings.items())
    )
    cached = []
    for _ in range(5):
        t0 = time.perf_counter()
        again = build().compile()
        cached.append(time.perf_counter() - t0)
    assert again.code.from_cache
    print(f"compile from the code cache: median {statistics.median(cached) * 1e3:.1f} ms of 5 (goal <= 50 ms)")
    print(model)

    rows = []

    def bondsim_run():
        return model.simulate(T_END, rtol=RTOL, atol=ATOL, output=N_OUT)

    res = bondsim_run()
    te = [e.time for e in res.events]
    i = np.flatnonzero(res.t == te[0])[0]
    rows.append(("bondsim (CVODE)", res["body.s"][i], te[0], median_time(bondsim_run)))

    t_eval = np.linspace(0.0, T_END, N_OUT)
    for method in ("LSODA", "Radau"):
        kw = {} if method == "LSODA" else {"jac": jac}

        def run(method=method, kw=kw):
            return solve_ivp(
                rhs, (0.0, T_END), [0.0, 3.0], method=method, t_eval=t_eval, rtol=RTOL, atol=ATOL, events=v_zero, **kw
            )

        sol = run()
        rows.append((f"scipy {method}", sol.y_events[0][0][0], sol.t_events[0][0], median_time(run)))

    try:
        import casadi as ca
    except ImportError:
        print("casadi not importable: CasADi+CVODES skipped")
    else:
        x = ca.SX.sym("x", 2)
        fg = P["p0"] * (P["V0"] / (P["V0"] - P["Ap"] * x[0])) ** P["n"] * P["Ap"]
        fh = P["rho"] * P["Ah"] ** 3 / (2 * (P["Cd"] * P["Ao"]) ** 2) * x[1] * ca.fabs(x[1])
        ode = ca.vertcat(x[1], P["g"] - (fg + fh) / P["M"])
        integ = ca.integrator("F", "cvodes", {"x": x, "ode": ode}, 0.0, t_eval[1:], {"abstol": ATOL, "reltol": RTOL})

        def run_ca():
            return np.array(integ(x0=[0.0, 3.0])["xf"])

        xs = np.hstack([[[0.0], [3.0]], run_ca()])
        k = int(np.argmax(xs[0]))  # no event location: max over the output grid
        rows.append(("CasADi CVODES (grid max)", xs[0, k], t_eval[k], median_time(run_ca)))

    print(
        f"\n{'solver':<26} {'max stroke [m]':>15} {'err [m]':>10} {'t_max [s]':>12} {'err [s]':>10} {'median [ms]':>12}"
    )
    for name, smax, tmax, dt in rows:
        print(
            f"{name:<26} {smax:15.9f} {smax - S_MAX_REF:10.2e} {tmax:12.9f} {tmax - T_MAX_REF:10.2e} {dt * 1e3:12.2f}"
        )
    tb = rows[0][3]
    for name, _, _, dt in rows[1:]:
        print(f"bondsim / {name}: {tb / dt:.2f}")


if __name__ == "__main__":
    main()
