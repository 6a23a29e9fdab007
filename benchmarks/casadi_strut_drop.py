"""The naval two-stage strut's drop test in bondsim and written directly in CasADi + CVODES.

Issue 11, goal 5: bondsim <= 1.5x CasADi on the strut's drop test.  The CasADi model is the
same equations written by hand from the component laws (ideal-gas nitrogen, compressible oil
with temperature, metering-pin orifice with stroke-dependent area, recoil annulus refilled from the
lower chamber through its check valve and emptied through the recoil holes, seals in Coulomb-Stribeck
slip, floating piston pressed on its seat by the penalty stop, heat transfer to the wall); see
``strut_ode``.  CasADi's integrator has no event location, so both run the compression stroke
from touchdown up to DURATION, before the floating piston leaves its seat (the first event
after touchdown, at about 0.049 s); the strut's extension stop, preloaded at touchdown and
released within microseconds, is a max() in CasADi and located events in bondsim.  Same CVODE
settings (BDF, Newton with a dense Jacobian, rtol 1e-6, atol 1e-9), same output grid; bondsim
runs its usual simulate (initial equations, event indicators watched, the checked result table).

The CasADi model tracks the oil by pressure and temperature (seed eq. 8 and 15), so the bondsim
model it is compared with is built with that formulation (hydraulic.OIL_STATE = LIQUID_STATE =
"pressure", see pressure_state_strut); the strut as it ships tracks every oil volume by mass (the
gas chamber's oil fill a torn unknown), which is timed as one more row.  Two bondsim models of the
(p, T) strut are timed: the same equations as the CasADi model (the rig compiled without
the energy audit: the goal's comparison), and the drop rig as it ships, whose energy audit adds
15 quadrature states (the work, storage and dissipation of every component) that CasADi's model
does not compute.  bondsim remembers a model's consistent start per set of its inputs
(bondsim.solve.run.MAX_STARTS), as CasADi is handed its start vector x0: the repeated runs here
start from it.  The same equations are timed once more with that memo off, the start (modes,
start rules, the initial equations' Newton solve) computed in every run, as in a sweep whose
runs change parameters or initial values.

Printed: the largest differences of the trajectories (to check it is the same model), the CVODE
work of each, the best wall time and the best CPU time (this thread: what a loaded machine does
not inflate) of REPEAT interleaved rounds of BURST runs of each (compile excluded) and the ratios.

Run: python benchmarks/casadi_strut_drop.py   (needs the bench extra: pip install -e ".[bench]")
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np

os.environ.setdefault("BONDSIM_CACHE", tempfile.mkdtemp(prefix="bondsim-bench-cache-"))
from bondsim.components import hydraulic  # noqa: E402
from bondsim.models import drop_test, load_strut  # noqa: E402

from bondsim.solve import native_cvode  # noqa: E402
from bondsim.solve import run as solve_run  # noqa: E402

GOAL, REPEAT, BURST = 1.5, 15, 3
DURATION, N_OUT, FREE_AFTER = 0.045, 226, 1e-3
RTOL, ATOL = 1e-6, 1e-9
R_N2 = 8.314462618 / 0.0280134  # J/(kg K), the ideal gas of bondsim ("ideal")
CV_N2 = 2.5 * R_N2
OIL_P0, OIL_T0 = 101325.0, 293.15  # reference state of the oil's density law
#: bondsim states -> CasADi state order
STATES = (
    "body.s",
    "body.v",
    "strut.floating_piston.s",
    "strut.piston_friction.v",
    "strut.lower.p",
    "strut.lower.T",
    "strut.recoil.p",
    "strut.recoil.T",
    "strut.primary.V_liquid",
    "strut.primary.T_liquid",
    "strut.primary.T",
    "strut.secondary.T",
)


def oil_density(oil: dict, p, T, exp):
    """rho = rho0 exp((p - p0)/beta - alpha (T - T0))  [kg/m^3]."""
    return oil["density"] * exp((p - OIL_P0) / oil["bulk_modulus"] - oil["expansion"] * (T - OIL_T0))


def check_valve_weight(ca, dp, dp_t):
    """Smooth 0..1 weight of the flow direction, 1/2 (1 + dp / sqrt(dp^2 + dp_t^2))."""
    return dp / (2 * ca.sqrt(dp**2 + dp_t**2)) + 0.5


def orifice_flow(ca, oil: dict, area, Cd, dp_t, a: tuple, b: tuple) -> tuple:
    """(mass flow a -> b [kg/s], the flow's enthalpy drop [W], upstream weight w) of a regularised
    turbulent orifice between the oil states a = (p, T) and b; w of the heat goes downstream."""
    (p_a, T_a), (p_b, T_b), alpha, cp = a, b, oil["expansion"], oil["specific_heat"]
    dp = p_a - p_b
    w = check_valve_weight(ca, dp, dp_t)
    rho_a, rho_b = oil_density(oil, p_a, T_a, ca.exp), oil_density(oil, p_b, T_b, ca.exp)
    rho_up = w * rho_a + (1 - w) * rho_b
    m_flow = np.sqrt(2) * area * Cd * dp * ca.sqrt(rho_up) / (dp**2 + dp_t**2) ** 0.25
    H = m_flow * (cp * (T_a - T_b) + (w * (1 - alpha * T_a) / rho_a + (1 - w) * (1 - alpha * T_b) / rho_b) * dp)
    return m_flow, H, w


def oil_rates(oil: dict, p, T, V, dV, m_in, Q, exp) -> tuple:
    """(dp/dt, dT/dt) of an oil volume V [m^3] changing at dV [m^3/s], mass inflow m_in [kg/s], heat
    in Q [W]: the mass and energy balances (seed eq. 8 and 15) solved for the two rates."""
    beta, alpha, cp = oil["bulk_modulus"], oil["expansion"], oil["specific_heat"]
    rho = oil_density(oil, p, T, exp)
    rate = beta * (m_in - rho * dV) / (V * rho)
    dT = (alpha * T * V * rate + Q) / (cp * V * rho - alpha * T * V * alpha * beta)
    return rate + alpha * beta * dT, dT


def strut_ode(ca, par: dict, oil: dict, m1: float, m2: float):
    """(state vector, right-hand side) of the strut segment; par: bondsim's parameter values."""
    x = ca.SX.sym("x", len(STATES))
    s_b, v_b, s_p, v_rel, p_l, T_l, p_r, T_r, V_liq, T_liq, T1, T2 = (x[k] for k in range(len(STATES)))
    beta, alpha, cp = oil["bulk_modulus"], oil["expansion"], oil["specific_heat"]
    T_w, v_p = par["strut.wall.T"], v_b + v_rel
    # stroke and orifice (flow from the lower chamber to the primary chamber's oil when dp > 0)
    stroke = par["ground.s0"] - s_b
    A_or = par["strut.orifice.A_ext"] + (par["strut.orifice.A_comp"] - par["strut.orifice.A_ext"]) * ca.fmin(
        1, ca.fmax(0, stroke / par["strut.orifice.stroke"])
    )
    V1 = par["strut.primary.V0"] - V_liq + par["strut.primary.area_float"] * (s_p - s_b)
    p1 = m1 * R_N2 * T1 / V1
    m_flow, H, w = orifice_flow(
        ca, oil, A_or, par["strut.orifice.Cd"], par["strut.orifice.dp_transition"], (p_l, T_l), (p1, T_liq)
    )
    # recoil valve (lower chamber -> recoil annulus): the refill valve's area forward, the holes' in reverse
    dp_r, hole = p_l - p_r, par["strut.recoil_valve.recoil_area"]
    A_rv = hole + (par["strut.recoil_valve.A0"] - hole) * check_valve_weight(
        ca, dp_r, par["strut.recoil_valve.valve_dp"]
    )
    m_rv, H_rv, w_rv = orifice_flow(
        ca, oil, A_rv, par["strut.recoil_valve.Cd"], par["strut.recoil_valve.dp_transition"], (p_l, T_l), (p_r, T_r)
    )
    # lower oil chamber (V = V0 - A stroke) and recoil annulus (V = V0 + A stroke): (dp/dt, dT/dt)
    area_l, area_r = par["strut.lower.area"], par["strut.recoil.area"]
    V_l = par["strut.lower.V0"] - area_l * stroke
    Q_l = -par["strut.lower_heat.G"] * (T_l - T_w) + (1 - w) * H + (1 - w_rv) * H_rv
    dp_l, dT_l = oil_rates(oil, p_l, T_l, V_l, area_l * v_b, -m_flow - m_rv, Q_l, ca.exp)
    V_r = par["strut.recoil.V0"] + area_r * stroke
    Q_r = -par["strut.recoil_heat.G"] * (T_r - T_w) + w_rv * H_rv
    dp_r_dt, dT_r = oil_rates(oil, p_r, T_r, V_r, -area_r * v_b, m_rv, Q_r, ca.exp)
    # primary chamber: gas over oil; unknowns (dT1, dV_liq, dT_liq, dp1), linear
    Q_gl = par["strut.primary.G_gas_liquid"] * (T1 - T_liq)
    Q_1 = -par["strut.primary_heat.G"] * (T1 - T_w)
    Q_hl = w * H - par["strut.primary_oil_heat.G"] * (T_liq - T_w)
    dV1_piston = par["strut.primary.area_float"] * (v_p - v_b)
    m_liq = V_liq * oil_density(oil, p1, T_liq, ca.exp)
    # gas energy m1 cv dT1 = -p1 dV1 - Q_gl + Q_1 with dV1 = dV1_piston - dV_liq; gas pressure
    # dp1 = p1 (dT1/T1 - dV1/V1); oil energy m_liq cp dT_liq = a T_liq V_liq dp1 + Q_gl + Q_hl; oil
    # volume dV_liq = m_flow/rho - V_liq (dp1/beta - a dT_liq): eliminated down to dV_liq
    b_gas, b_oil = -p1 * dV1_piston - Q_gl + Q_1, Q_gl + Q_hl
    c0 = p1 * b_gas / (T1 * m1 * CV_N2) - p1 * dV1_piston / V1  # dp1 = c0 + c1 dV_liq
    c1 = p1**2 / (T1 * m1 * CV_N2) + p1 / V1
    d0, d1 = (b_oil + alpha * T_liq * V_liq * c0) / (m_liq * cp), alpha * T_liq * V_liq * c1 / (m_liq * cp)
    rho_1 = oil_density(oil, p1, T_liq, ca.exp)
    dV_liq = (m_flow / rho_1 + alpha * V_liq * d0 - V_liq * c0 / beta) / (1 - alpha * V_liq * d1 + V_liq * c1 / beta)
    dT1 = (b_gas + p1 * dV_liq) / (m1 * CV_N2)
    dT_liq = d0 + d1 * dV_liq
    # secondary chamber: gas only
    V2 = par["strut.secondary.V0"] - par["strut.secondary.area_float"] * (s_p - s_b)
    p2 = m2 * R_N2 * T2 / V2
    dT2 = (p2 * dV1_piston - par["strut.secondary_heat.G"] * (T2 - T_w)) / (m2 * CV_N2)
    # floating piston on its seat: the lower piston stop pushes while penetrated (penalty spring-damper)
    gap = s_p - s_b - par["strut.piston_stops.x_min"]
    f_stop = par["strut.piston_stops.Db"] * (1 - ca.exp(gap / par["strut.piston_stops.Pd"])) * (v_b - v_p)
    f_stop = ca.if_else(gap < 0, ca.fmax(f_stop - par["strut.piston_stops.Kb"] * gap, 0), 0)  # inside, pushing
    A_f = par["strut.primary.area_float"]
    a_p = (A_f * p1 - A_f * p2 + f_stop) / par["strut.floating_piston.m"]
    # seals slip (+): Coulomb with a Stribeck peak
    v_seal = -v_b
    f_seal = par["strut.seals.F_V"] * v_seal + par["strut.seals.F_C"]
    f_seal += (par["strut.seals.F_S"] - par["strut.seals.F_C"]) * ca.exp(-3 * v_seal / par["strut.seals.V_S"])
    # the strut's extension stop, pressed at touchdown by the primary gas
    inside = par["strut.stops.x_min"] - stroke
    f_top = par["strut.stops.Db"] * (1 - ca.exp(-inside / par["strut.stops.Pd"])) * v_b + par["strut.stops.Kb"] * inside
    f_top = ca.if_else(inside > 0, ca.fmax(f_top, 0), 0)
    housing = -area_l * p_l + area_r * p_r + f_stop + A_f * p1 - f_seal - A_f * p2 + f_top
    a_b = (par["lift.F_value"] - par["body.m"] * par["body.g"] - housing) / par["body.m"]
    rhs = ca.vertcat(v_b, a_b, v_p, a_p - a_b, dp_l, dT_l, dp_r_dt, dT_r, dV_liq, dT_liq, dT1, dT2)
    return x, rhs


def best_times(*runs) -> tuple[list[float], list[float]]:
    """(best wall times, best CPU times of this thread) [s] of each run: REPEAT rounds, the runs
    interleaved so that all see the same load, each run BURST times in a row within a round (as a
    sweep or a fit calls one model: alternating models after every call would time the cold
    caches left by the other one)."""
    wall, cpu = [float("inf")] * len(runs), [float("inf")] * len(runs)
    for _ in range(REPEAT):
        for k, run in enumerate(runs):
            for _ in range(BURST):
                t0, c0 = time.perf_counter(), time.thread_time()
                run()
                cpu[k] = min(cpu[k], time.thread_time() - c0)
                wall[k] = min(wall[k], time.perf_counter() - t0)
    return wall, cpu


def segment_share(run) -> tuple[float, float, int]:
    """(wall time [s] of one run, of it inside the C CVODE segments [s], number of segments)."""
    segment, inside = native_cvode.segment, []

    def timed(task):
        t0 = time.perf_counter()
        try:
            return segment(task)
        finally:
            inside.append(time.perf_counter() - t0)

    native_cvode.segment = timed
    try:
        t0 = time.perf_counter()
        run()
        return time.perf_counter() - t0, sum(inside), len(inside)
    finally:
        native_cvode.segment = segment


def start_solved(run):
    """``run`` with the memo of consistent starts off: every call solves its start again."""

    def fresh():
        remembered, solve_run.MAX_STARTS = solve_run.MAX_STARTS, 0
        try:
            return run()
        finally:
            solve_run.MAX_STARTS = remembered

    return fresh


def compiled_drop(strut, t_out: np.ndarray, energy: bool):
    """(the drop rig's model compiled with or without the energy audit, a simulate from touchdown)."""
    res = drop_test(
        strut,
        duration=DURATION,
        output=t_out,
        rtol=RTOL,
        atol=ATOL,
        compiler=lambda system: system.compile(energy=energy),
    )
    model = res.model
    touchdown = {name: float(res[name][0]) for name in model.states if name.endswith(".v")}
    return model, lambda: model.simulate(DURATION, initial=touchdown, output=t_out, rtol=RTOL, atol=ATOL)


def pressure_state_strut():
    """The naval strut (ideal gas) with its oil tracked by pressure and temperature, as the CasADi model is
    written (the switches are read when the chambers are built, so they are restored at once)."""
    saved = hydraulic.OIL_STATE, hydraulic.LIQUID_STATE
    hydraulic.OIL_STATE = hydraulic.LIQUID_STATE = "pressure"
    try:
        return load_strut("naval_two_stage", eos="ideal")
    finally:
        hydraulic.OIL_STATE, hydraulic.LIQUID_STATE = saved


def compare_runs(a, b) -> bool:
    """Whether two bondsim results have the same times, series and events, bit for bit."""
    same = a.t.tobytes() == b.t.tobytes() and a.names == b.names
    same = same and all(a[n].tobytes() == b[n].tobytes() for n in a.names)
    return same and [(e.time, e.name) for e in a.events] == [(e.time, e.name) for e in b.events]


def compare(res, xf: np.ndarray, t_out: np.ndarray) -> None:
    """The largest difference of each state between bondsim's result and CasADi's states xf (rows)."""
    print(f"  {'state':28s} {'max |bondsim - CasADi|':>24s} {'range':>12s} {'relative':>10s}")
    worst = 0.0
    for k, name in enumerate(STATES):
        ours = np.interp(t_out, res.t, res[name])  # (res.t repeats the event instants)
        diff, span = np.max(np.abs(ours - xf[k])), np.ptp(ours)
        worst = max(worst, diff / span)
        print(f"  {name:28s} {diff:24.3e} {span:12.3e} {diff / span:10.1e}")
    print(f"  largest difference / range: {worst:.1e} (the same model: the two runs agree to the tolerances)")


def main() -> None:
    strut = pressure_state_strut()
    t_out = np.linspace(0.0, DURATION, N_OUT)
    model, run_bondsim = compiled_drop(strut, t_out, energy=False)  # the rig, compiled once
    _, run_audited = compiled_drop(strut, t_out, energy=True)
    _, run_shipped = compiled_drop(load_strut("naval_two_stage", eos="ideal"), t_out, energy=False)
    res = run_bondsim()
    par = res.info["params"]
    late = [e.name for e in res.events if e.time > FREE_AFTER]
    assert not late, f"the segment must be free of events after touchdown, found {late}"
    try:
        import casadi as ca
    except ImportError:
        print("casadi is not installed (pip install -e '.[bench]'): only bondsim was timed")
        print(f"bondsim {best_times(run_bondsim)[0][0] * 1e3:.1f} ms")
        return
    oil = strut.params["oil"]
    start = {name: float(res[name][0]) for name in model.states}
    x, rhs = strut_ode(ca, par, oil, start["strut.primary.m"], start["strut.secondary.m"])
    options = {"abstol": ATOL, "reltol": RTOL, "max_num_steps": 100000}  # BDF, Newton, dense LU: the defaults
    integrator = ca.integrator("strut", "cvodes", {"x": x, "ode": rhs}, 0.0, t_out[1:], options)
    x0 = np.array([start[name] for name in STATES])
    xf = np.hstack([x0[:, None], np.array(integrator(x0=x0)["xf"])])
    fresh = start_solved(run_bondsim)
    assert compare_runs(fresh(), run_bondsim()), "the remembered start must give the same run"
    wall, cpu = best_times(run_bondsim, run_audited, lambda: integrator(x0=x0), fresh, run_shipped)

    print(
        f"naval two-stage strut, ideal gas, drop from touchdown to {DURATION:g} s, {N_OUT} outputs; "
        f"bondsim located {len(res.events)} events (all before {FREE_AFTER:g} s)"
    )
    compare(res, xf, t_out)
    stats, theirs = res.info["stats"], integrator.stats()
    print(f"CVODE work   bondsim: {stats['nsteps']} steps, {stats['nfev']} right-hand sides, {stats['njev']} Jacobians")
    print(
        f"             CasADi:  {theirs['nsteps']} steps, {theirs['nfevals']} right-hand sides, "
        f"{theirs['n_call_jacF']} Jacobians"
    )
    timed = (("same equations", run_bondsim), ("with the energy audit", run_audited), ("start solved", fresh))
    for label, run in timed:
        total, inside, segments = min((segment_share(run) for _ in range(REPEAT)), key=lambda w: w[0])
        print(
            f"bondsim ({label}): {inside * 1e3:.2f} of {total * 1e3:.2f} ms in its {segments} C CVODE segments "
            f"({100 * inside / total:.0f} %); the rest is Python per simulate (initial equations, events, result table)"
        )
    print(f"best of {REPEAT} x {BURST}, interleaved    wall [ms]   CPU [ms]   bondsim / CasADi (wall, CPU)")
    rows = (
        ("bondsim, same equations", 0),
        ("bondsim, same eq., start solved", 3),
        ("bondsim, with energy audit", 1),
        ("bondsim, as shipped (oil by mass)", 4),
        ("CasADi + CVODES", 2),
    )
    for label, k in rows:
        ratios = f"{wall[k] / wall[2]:8.2f} {cpu[k] / cpu[2]:6.2f}" if k != 2 else ""
        print(f"  {label:34s} {wall[k] * 1e3:8.2f} {cpu[k] * 1e3:9.2f}   {ratios}")
    ratio = wall[0] / wall[2]
    print(
        f"bondsim / CasADi = {ratio:.2f} on the same equations  "
        f"(goal <= {GOAL:g}: {'met' if ratio <= GOAL else 'NOT met'})"
    )
    print(
        f"  start solved in every run: {wall[3] / wall[2]:.2f}; with the energy audit: {wall[1] / wall[2]:.2f}; "
        f"as shipped: {wall[4] / wall[2]:.2f}; "
        f"machine load average {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    main()
