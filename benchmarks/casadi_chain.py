"""Simulate a 100-mass spring–damper chain in bondsim and in CasADi + CVODES, side by side.

Chain: ground — (k, d) — m0 — (k, d) — m1 — … — m(N−1), the last mass released 1 mm off
its rest position; k = 1e4 N/m, d = 2 N·s/m, m = 1 kg; 0–1 s, 101 output points, rtol 1e-6,
atol 1e-9; the same equations written directly in CasADi (SX, CVODES with its own
Jacobian). Both are timed as the median of repeated runs in the same process (compile
excluded); the goal is bondsim ≤ 1.5× CasADi. The answers are compared too.

Run: python benchmarks/casadi_chain.py [N=100]   (needs the bench extra: pip install -e ".[bench]")
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np
from bondsim.components import Damper, Fixed, Mass, Spring

import bondsim as bs
from bondsim.solve.options import SPARSE_STATES

K, D, M, T_END, N_OUT, RTOL, ATOL, REPEAT = 1e4, 2.0, 1.0, 1.0, 101, 1e-6, 1e-9, 7


def chain(n: int) -> bs.System:
    s = bs.System(f"chain{n}")
    prev = s.add(Fixed("ground")).flange
    for i in range(n):
        k, d, m = s.add(Spring(f"k{i}", k=K)), s.add(Damper(f"d{i}", d=D)), s.add(Mass(f"m{i}", m=M))
        s.connect(prev, k.flange_a, d.flange_a)
        s.connect(k.flange_b, d.flange_b, m.flange)
        prev = m.flange
    return s


def casadi_chain(n: int, t_out: np.ndarray):
    import casadi as ca

    x, v = ca.SX.sym("x", n), ca.SX.sym("v", n)
    left = ca.vertcat(0, x[: n - 1]), ca.vertcat(0, v[: n - 1])
    right = ca.vertcat(x[1:], x[n - 1]), ca.vertcat(v[1:], v[n - 1])  # the free end pulls nothing
    force = K * (left[0] - x) + D * (left[1] - v) + K * (right[0] - x) + D * (right[1] - v)
    ode = ca.vertcat(v, force / M)
    return ca.integrator(
        "chain", "cvodes", {"x": ca.vertcat(x, v), "ode": ode}, 0.0, t_out[1:], {"abstol": ATOL, "reltol": RTOL}
    )


def median_time(run) -> float:
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(n: int) -> None:
    t_out = np.linspace(0.0, T_END, N_OUT)
    model = chain(n).compile()
    initial = {f"m{n - 1}.s": 1e-3}
    res = model.simulate(T_END, initial=initial, output=t_out, rtol=RTOL, atol=ATOL)
    t_bondsim = median_time(lambda: model.simulate(T_END, initial=initial, output=t_out, rtol=RTOL, atol=ATOL))
    try:
        integrator = casadi_chain(n, t_out)
    except ImportError:
        print("casadi is not installed (pip install -e '.[bench]'): only bondsim was timed")
        print(f"bondsim {t_bondsim * 1e3:.1f} ms")
        return
    x0 = np.zeros(2 * n)
    x0[n - 1] = 1e-3
    xf = np.array(integrator(x0=x0)["xf"])
    t_casadi = median_time(lambda: integrator(x0=x0))
    diff = np.max(np.abs(xf[n - 1] - res[f"m{n - 1}.s"][1:]))
    print(f"{n}-mass chain, {len(model.states)} states, 0–{T_END} s, {N_OUT} outputs, rtol {RTOL}")
    print(
        f"bondsim {t_bondsim * 1e3:.1f} ms, CasADi+CVODES {t_casadi * 1e3:.1f} ms, "
        f"max |Δ last-mass position| {diff:.1e} m"
    )
    ours, theirs = res.info["stats"], integrator.stats()
    linear = "sparse" if len(model.states) >= SPARSE_STATES else "dense"  # linear_solver="auto"
    print(
        f"CVODE work   bondsim: {ours['nsteps']} steps, {ours['nfev']} right-hand sides, {ours['njev']} Jacobians, "
        f"{ours['netfails']} error-test failures ({linear} LU)"
    )
    print(
        f"             CasADi:  {theirs['nsteps']} steps, {theirs['nfevals']} right-hand sides, "
        f"{theirs['n_call_jacF']} Jacobians, {theirs['netfails']} error-test failures"
    )
    ratio = t_bondsim / t_casadi
    print(f"bondsim / CasADi = {ratio:.2f}  (goal <= 1.5: {'met' if ratio <= 1.5 else 'NOT met'})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
