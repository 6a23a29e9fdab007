"""Numerical solution of a compiled model.

ODE (every algebraic block explicit) → SUNDIALS CVODE (BDF); semi-explicit
index-1 DAE (torn nonlinear blocks remain) → SUNDIALS IDA.  scipy's
``solve_ivp`` (Radau, BDF, LSODA) is the fallback.  Events are located by the
solvers' root finding; after each event the affect is applied, the algebraic
unknowns are made consistent again, and the integrator restarts.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from .errors import SimulationError
from .result import EventRecord, Result

SOLVERS = ("auto", "cvode", "ida", "scipy-radau", "scipy-bdf", "scipy-lsoda")
#: From this many solver unknowns on, CVODE (in C) factors the Jacobian as a sparse matrix
#: (benchmarks/sparse_chain.py: SuperLU_MT takes 1.14× the dense LU time at 40 unknowns, 0.87× at 80).
SPARSE_STATES = 60


class EventContext:
    """What an event affect sees: values by symbol, and mode/state setters."""

    def __init__(self, model, t, y, z):
        self.model, self.t, self.y, self.z = model, t, np.array(y, dtype=float), np.array(z, dtype=float)
        self.symbol_map = {}
        self._values = None

    def _flat(self, sym):
        return self.symbol_map.get(sym, sym)

    def __getitem__(self, sym):
        sym = self._flat(sym)
        m = self.model
        if sym in m.mode_index:
            return self.z[m.mode_index[sym]]
        if sym in m.param_index:
            return self.model._p[m.param_index[sym]]
        if self._values is None:
            self._values = _scalar_values(m, self.t, self.y, self.z)
        return float(self._values[sym.name])

    def value_with(self, sym, modes):
        """Value of ``sym`` if the given modes ({mode symbol: value}) were set."""
        z = self.z.copy()
        for msym, v in modes.items():
            z[self.model.mode_index[self._flat(msym)]] = v
        vals = _scalar_values(self.model, self.t, self.y, z)
        return float(vals[self._flat(sym).name])

    def set_mode(self, sym, value):
        self.z[self.model.mode_index[self._flat(sym)]] = value
        self._values = None

    def set_state(self, sym, value):
        """Reset a state; a no-op if index reduction made ``sym`` algebraic."""
        flat = self._flat(sym)
        if flat in self.model.state_index:
            self.y[self.model.state_index[flat]] = value
            self._values = None


def _scalar_values(model, t, y, z):
    """Every variable at one instant; NaN where the current modes make a value undefined."""
    if model.code.native is not None:
        return model.code.native.values(t, y, model._p, z)
    try:
        with np.errstate(all="ignore"):
            return model.code.values(t, y, model._p, z)
    except (ArithmeticError, ValueError):  # e.g. 0/0 in a mode that cannot hold
        with np.errstate(all="ignore"):
            return model.code.outputs(t, np.asarray(y, dtype=float), model._p, z)


def _solve_for(model, t, y, z, unknown, residual, xtol):
    """Newton (scipy hybr) for the entries ``unknown`` of y so that the same rows
    of ``residual(y, out)`` vanish; the Jacobian rows d(f or g)/dy come from the
    generated code.  Returns (y, scipy result)."""
    y = np.array(y, dtype=float)
    n = len(y)
    out, jac = np.zeros(n), np.zeros((n, n))

    def fun(x):
        y[unknown] = x
        residual(y, out)
        return out[unknown].copy()

    def fjac(x):
        y[unknown] = x
        jac[:] = 0.0
        model.code.jacobian(t, y, model._p, z, jac)
        return jac[np.ix_(unknown, unknown)].copy()

    sol = scipy.optimize.root(fun, y[unknown].copy(), jac=fjac, method="hybr", options={"xtol": xtol})
    if sol.success and np.all(np.isfinite(sol.x)):
        y[unknown] = sol.x
    return y, sol


def _consistent_tears(model, t, y, z):
    """Solve the torn residuals for the algebraic unknowns at fixed states."""
    ns, nt = len(model.layout.states), len(model.layout.tears)
    if nt == 0:
        return y
    yp = np.zeros(ns + nt)
    y, sol = _solve_for(
        model,
        t,
        y,
        z,
        list(range(ns, ns + nt)),
        lambda yy, out: model.code.residual(t, yy, yp, model._p, z, out),
        1e-13,
    )
    if not sol.success or not np.all(np.isfinite(sol.x)):
        names = [s.name for s in model.layout.tears]
        raise SimulationError(
            f"t = {t:.6g} s: cannot make the algebraic unknowns {names} consistent: {sol.message}", t, names
        )
    return y


def _equilibrium(model, t, y, z, which):
    """States with zero derivatives: solve f(x) = 0 for the chosen states."""
    names = [s.name for s in model.layout.states]
    if which is True:
        chosen = [
            k for k, n in enumerate(names) if model.flat.variables.get(n) is None or model.flat.variables[n].unit != "K"
        ]
    else:
        unknown = [n for n in which if n not in names]
        if unknown:
            raise ValueError(f"equilibrium: {unknown} are not states; states are {names}")
        chosen = [names.index(n) for n in which]
    if model.layout.tears:
        raise ValueError("equilibrium initialisation is implemented for ODE models (no torn blocks)")
    y, sol = _solve_for(model, t, y, z, chosen, lambda yy, out: model.code.rhs(t, yy, model._p, z, out), 1e-12)
    if not sol.success or not np.all(np.isfinite(sol.x)):
        raise SimulationError(
            f"t = {t:.6g} s: no static equilibrium found for {[names[k] for k in chosen]}: {sol.message}",
            t,
            [names[k] for k in chosen],
        )
    return y


def _initial_modes(model, t, y, overrides=None):
    """Relation modes from the indicator signs at the start (iterated to a fixed point);
    component modes from their declared initial values or ``overrides`` {name: value}."""
    z = model.initial_mode_vector()
    for name, value in (overrides or {}).items():
        z[model.mode_names.index(name)] = float(value)
    nrel = len(model.reduced.relations)
    if nrel == 0:
        return z, _consistent_tears(model, t, y, z)
    g = np.zeros(model.n_indicators)
    for _ in range(10):
        y = _consistent_tears(model, t, y, z)
        model.code.indicators(t, y, model._p, z, g)
        new = z.copy()
        for k, rel in enumerate(model.reduced.relations):
            new[model.mode_index[rel.mode]] = rel.initial_mode(g[k])
        if np.array_equal(new, z):
            return z, y
        z = new
    return z, y


def simulate(model, t_end, **kwargs):
    """Simulate ``model`` to ``t_end`` [s]; returns a Result (options: see _simulate).

    Trial points of the implicit solvers may leave the model's domain (NaN, inf):
    the solver rejects such steps, so floating-point warnings are silenced here;
    the result is checked for non-finite values and declared bounds instead.
    """
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        return _simulate(model, t_end, **kwargs)


def _simulate(
    model,
    t_end,
    *,
    initial=None,
    params=None,
    inputs=None,
    rtol=1e-6,
    atol=1e-9,
    solver="auto",
    output=None,
    t_start=0.0,
    max_events=20000,
    max_step=0.0,
    max_num_steps=100000,
    max_order=None,
    equilibrium=False,
    linear_solver="auto",
):
    """Simulate ``model`` from ``t_start`` to ``t_end`` [s]; returns a Result.

    initial: {state name: value} (other states take their declared start);
    params: {parameter name: value}; inputs: {Input name: number | callable of t |
    (times, values)} for the model's bondsim.signals.Input signals; output: number of output points (default
    501) or an array of times; solver: one of SOLVERS; equilibrium: True to
    start from static equilibrium — every state except temperatures (unit K)
    is solved so that its derivative vanishes (a strut settling under a static
    load), or a list of the state names to solve for; linear_solver: "dense",
    "sparse" (SuperLU_MT on the Jacobian's pattern; CVODE in C only) or "auto"
    (sparse from SPARSE_STATES states on).
    """
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if linear_solver not in ("auto", "dense", "sparse"):
        raise ValueError(f"unknown linear_solver {linear_solver!r}; choose 'auto', 'dense' or 'sparse'")
    sparse = linear_solver == "sparse" or (linear_solver == "auto" and len(model.layout.y) >= SPARSE_STATES)
    if not (np.isfinite(t_end) and t_end > t_start):
        raise ValueError(f"t_end = {t_end} must be finite and greater than t_start = {t_start}")
    model.set_parameters(params or {})
    model.set_inputs(inputs or {})
    initial = dict(initial or {})
    mode_overrides = {k: initial.pop(k) for k in list(initial) if k in model.mode_names}
    y = model.initial_vector(initial)
    times = (
        np.linspace(t_start, t_end, 501 if output is None else int(output))
        if output is None or np.isscalar(output)
        else np.asarray(output, dtype=float)
    )
    t = t_start
    z, y = _initial_modes(model, t, y, mode_overrides)
    if model.reduced.start_rules:  # components' initial-mode rules (e.g. slipping if moving)
        ctx = EventContext(model, t, y, z)
        for rule in model.reduced.start_rules:
            rule.affect(ctx)
        chosen = {name: ctx.z[k] for k, name in enumerate(model.mode_names) if name in model.flat.modes}
        chosen.update(mode_overrides)  # what the user asked for wins
        z, y = _initial_modes(model, t, ctx.y, chosen)
    if equilibrium:
        y = _equilibrium(model, t, y, z, equilibrium)
        z, y = _initial_modes(model, t, y, {n: z[k] for k, n in enumerate(model.mode_names) if n in model.flat.modes})
    if solver == "auto":
        solver = "cvode" if not model.layout.tears else "ida"
    if solver == "cvode" and model.layout.tears:
        raise ValueError("CVODE cannot solve a model with torn algebraic blocks; use solver='ida'")
    seg_t, seg_y, seg_z, events = [], [], [], []
    _check_finite(model, t, y)
    pending = times[times > t]
    seg_t.append(np.array([t]))
    seg_y.append(y[None, :].copy())
    seg_z.append(z.copy())
    n_events = 0
    while True:
        ts, ys, hit, t_hit, y_hit = _integrate(
            model, solver, t, y, z, pending, t_end, rtol, atol, max_step, max_num_steps, max_order, sparse
        )
        if len(ts):
            seg_t.append(ts)
            seg_y.append(ys)
            seg_z.append(z.copy())
        if hit is None:
            break
        n_events += 1
        if n_events > max_events:
            raise SimulationError(f"more than {max_events} events by t = {t_hit:.9g} s (chattering?)", t_hit)
        # left limit at the event
        seg_t.append(np.array([t_hit]))
        seg_y.append(y_hit[None, :].copy())
        seg_z.append(z.copy())
        z, y_new, records = _apply_events(model, t_hit, y_hit, z, hit)
        events.extend(records)
        y = _consistent_tears(model, t_hit, y_new, z)
        t = t_hit
        seg_t.append(np.array([t]))
        seg_y.append(y[None, :].copy())
        seg_z.append(z.copy())
        pending = times[times > t]
        if t >= t_end:
            break
    return _assemble(model, seg_t, seg_y, seg_z, events, solver)


def _integrate(
    model, solver, t0, y0, z, pending, t_end, rtol, atol, max_step, max_num_steps, max_order=None, sparse=False
):
    """Integrate one smooth segment until t_end or the first event.

    Returns (output times, output states, fired indicator list or None, event time, event state).
    """
    code, p = model.code, model._p
    ns = len(model.layout.states)
    n_ind = model.n_indicators
    g = np.zeros(n_ind)
    tspan = np.concatenate([[t0], pending]) if len(pending) else np.array([t0, t_end])
    if tspan[-1] < t_end:
        tspan = np.append(tspan, t_end)
    if len(model.layout.y) == 0:  # purely algebraic (e.g. everything prescribed): nothing to integrate
        return tspan[1:], np.zeros((len(tspan) - 1, 0)), None, None, None
    if solver == "cvode" and code.native is not None:  # the whole segment in C, when the CVODE driver builds
        from .native_cvode import cvode_segment

        fast = cvode_segment(
            code.native,
            p,
            z,
            t0,
            y0,
            tspan[1:],
            rtol,
            atol,
            max_step,
            max_num_steps,
            max_order,
            model.event_directions,
            sparse,
        )
        if fast is not None:
            return fast
    # C functions where there are, else Python ones (NaN at a trial point outside the model's domain)
    lib = code.native or code
    fns = lib.bind(p, z)
    jacobian, indicators = fns["jacobian"], fns["indicators"]
    if solver in ("cvode", "ida"):
        import sksundae as sun

        opts = dict(rtol=rtol, atol=atol, max_num_steps=max_num_steps, max_step=max_step)
        if max_order:
            opts["max_order"] = int(max_order)
        if n_ind:
            if solver == "cvode":

                def eventsfn(t, y, ev):
                    indicators(t, y, ev)
            else:

                def eventsfn(t, y, yp, ev):
                    indicators(t, y, ev)

            eventsfn.terminal = [True] * n_ind
            eventsfn.direction = model.event_directions
            opts.update(eventsfn=eventsfn, num_events=n_ind)
        if solver == "cvode":
            rhsfn = fns["rhs"]

            def jacfn(t, y, yp, jj):
                jacobian(t, y, jj)

            fast = _cvode_solve(sun.cvode.CVODE(rhsfn, jacfn=jacfn, method="BDF", **opts), tspan, y0)
            lib.raise_pending()
            if fast is not None:
                return fast
            solver_obj = sun.cvode.CVODE(rhsfn, jacfn=jacfn, method="BDF", **opts)
            start = solver_obj.init_step(t0, y0)
        else:
            nt = len(model.layout.tears)
            jtmp = np.zeros((ns + nt, ns + nt))
            resfn = fns["residual"]

            def jacfn_ida(t, y, yp, res, cj, jj):
                jacobian(t, y, jtmp)
                jj[:, :] = 0.0
                jj[:ns, :] = -jtmp[:ns, :]
                jj[ns:, :] = jtmp[ns:, :]
                for k in range(ns):
                    jj[k, k] += cj

            yp0 = np.zeros(ns + nt)
            f = np.zeros(ns + nt)
            code.residual(t0, y0, yp0, p, z, f)
            yp0[:ns] = -f[:ns]  # residual = yp - f(y) at yp = 0
            solver_obj = sun.ida.IDA(resfn, jacfn=jacfn_ida, algebraic_idx=list(range(ns, ns + nt)) or None, **opts)
            start = solver_obj.init_step(t0, y0, yp0)
        if not start.success:
            raise SimulationError(
                f"{solver.upper()} could not start at t = {t0:.9g} s: {start.message}", t0, _diagnose(model, t0, y0, z)
            )
        # step output time by output time, so events and restarts stay under our control
        out_t, out_y = [], []
        for tout in tspan[1:]:
            step = solver_obj.step(float(tout), tstop=float(t_end))
            lib.raise_pending()
            if not step.success:
                t_fail = float(np.atleast_1d(step.t)[-1])
                y_fail = np.asarray(step.y, dtype=float).reshape(-1)
                bad = _diagnose(model, t_fail, y_fail, z)
                raise SimulationError(
                    f"{solver.upper()} failed at t = {t_fail:.9g} s: {step.message}"
                    + (f"; offending: {bad}" if bad else ""),
                    t_fail,
                    bad,
                )
            t_now = float(np.atleast_1d(step.t)[-1])
            y_now = np.asarray(step.y, dtype=float).reshape(-1)
            if step.status == 2:  # root found: the segment ends at the event
                info = np.asarray(step.i_events)[-1]
                fired = [(k, int(np.sign(d))) for k, d in enumerate(info) if d != 0]
                return (np.array(out_t), np.array(out_y).reshape(-1, len(y0)), fired, t_now, y_now)
            out_t.append(t_now)
            out_y.append(y_now)
        return np.array(out_t), np.array(out_y).reshape(-1, len(y0)), None, None, None
    # scipy fallback
    from scipy.integrate import solve_ivp

    method = {"scipy-radau": "Radau", "scipy-bdf": "BDF", "scipy-lsoda": "LSODA"}[solver]
    if model.layout.tears:
        raise ValueError(f"{solver} solves ODEs only; this model has torn algebraic blocks (use 'ida')")
    out = np.zeros(ns)
    jj = np.zeros((ns, ns))
    if code.native is None:  # scipy gets the Python code's own exceptions, as before
        fns = code.bind(p, z, guard=False)
    rhs, jacobian, indicators = fns["rhs"], fns["jacobian"], fns["indicators"]

    def fun(t, y):
        rhs(t, np.ascontiguousarray(y, dtype=float), out)
        return out.copy()

    def jac(t, y):
        jacobian(t, np.ascontiguousarray(y, dtype=float), jj)
        return jj.copy()

    evs = []
    for k in range(n_ind):

        def ev(t, y, k=k):
            indicators(t, np.ascontiguousarray(y, dtype=float), g)
            return g[k]

        ev.terminal, ev.direction = True, 0
        evs.append(ev)
    kw = {} if method == "LSODA" else {"jac": jac}
    if max_step:
        kw["max_step"] = max_step
    sol = solve_ivp(
        fun,
        (t0, t_end),
        y0,
        method=method,
        t_eval=pending if len(pending) else None,
        events=evs or None,
        rtol=rtol,
        atol=atol,
        **kw,
    )
    if sol.status < 0:
        bad = _diagnose(model, float(sol.t[-1]) if len(sol.t) else t0, sol.y[:, -1] if sol.y.size else y0, z)
        raise SimulationError(f"{method} failed: {sol.message}", float(sol.t[-1]) if len(sol.t) else t0, bad)
    ts, ys = sol.t, np.asarray(sol.y, dtype=float).reshape(ns, -1).T
    if sol.status == 1:
        hits = [(k, te[0]) for k, te in enumerate(sol.t_events) if len(te)]
        k0, t_hit = min(hits, key=lambda kv: kv[1])
        y_hit = sol.y_events[k0][0]
        before = np.zeros(n_ind)
        prev = ys[-1] if len(ts) and ts[-1] < t_hit else y0
        code.indicators(ts[-1] if len(ts) and ts[-1] < t_hit else t0, prev, p, z, before)
        fired = [(k0, 1 if before[k0] < 0 else -1)]
        keep = ts < t_hit
        return ts[keep], ys[keep], fired, float(t_hit), np.asarray(y_hit, dtype=float)
    return ts, ys, None, None, None


def _cvode_solve(solver_obj, tspan, y0):
    """Fast path: the whole segment in SUNDIALS' own output loop.  Returns None
    when it does not succeed; the caller then steps output by output (slower in
    Python, but it diagnoses failures and copes with restarts next to a root)."""
    try:
        sol = solver_obj.solve(tspan, y0)
    except (RuntimeError, ValueError):
        return None
    if not sol.success:
        return None
    ts, ys = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float)
    if sol.t_events is not None and len(sol.t_events):
        t_hit, y_hit = float(sol.t_events[-1]), np.asarray(sol.y_events[-1], dtype=float)
        fired = [(k, int(np.sign(d))) for k, d in enumerate(sol.i_events[-1]) if d != 0]
        keep = ts[1:] < t_hit  # the terminal point is appended; it becomes the event's left limit
        return ts[1:][keep], ys[1:][keep], fired, t_hit, y_hit
    return ts[1:], ys[1:], None, None, None


def _apply_events(model, t, y, z, fired):
    z = z.copy()
    records = []
    nrel = len(model.reduced.relations)
    ctx = None
    for k, direction in fired:
        if k < nrel:
            rel = model.reduced.relations[k]
            z[model.mode_index[rel.mode]] = 1.0 if direction > 0 else 0.0
            records.append(
                EventRecord(
                    t, f"{rel.indicator} {'rises' if direction > 0 else 'falls'} through 0", "relation", rel.origin
                )
            )
        else:
            ev = model.reduced.events[k - nrel]
            if ev.direction and ev.direction != direction:
                continue
            ctx = ctx or EventContext(model, t, y, z)
            ctx.z = z
            if ev.affect is not None:
                ev.affect(ctx)
            z, y = ctx.z.copy(), ctx.y.copy()
            records.append(EventRecord(t, ev.name, "event", ev.origin))
    return z, y, records


def _check_finite(model, t, y):
    bad = [s.name for s, v in zip(model.layout.y, y, strict=False) if not np.isfinite(v)]
    if bad:
        raise SimulationError(f"t = {t:.9g} s: non-finite initial values of {bad}", t, bad)


def _diagnose(model, t, y, z):
    """Names of variables that are non-finite or out of their declared bounds."""
    try:
        vals = model.code.outputs(t, np.asarray(y, dtype=float), model._p, z)
    except (ArithmeticError, ValueError):
        return [s.name for s in model.layout.y]
    return [n for n, _ in model.bound_violations(vals)]


def _assemble(model, seg_t, seg_y, seg_z, events, solver):
    """All variables over all segments as one table (rows: variables, columns: time)."""
    t_all = np.concatenate(seg_t)
    names = None
    blocks = []
    for ts, ys, z in zip(seg_t, seg_y, seg_z, strict=False):
        if len(ts) == 1:  # event limits: one instant, cheaper in scalar code
            values = _scalar_values(model, float(ts[0]), ys[0], z)
        else:
            with np.errstate(all="ignore"):
                values = model.code.outputs(ts, ys.T, model._p, z)
        names = names or list(values)
        block = np.empty((len(names) + len(z), len(ts)))
        for i, name in enumerate(names):
            block[i] = values[name]  # broadcasts constants over the segment
        block[len(names) :] = np.asarray(z, dtype=float)[:, None]
        blocks.append(block)
    table = np.concatenate(blocks, axis=1)
    series = dict(zip(names + list(model.mode_names), table, strict=False))
    violations = model.bound_violations(series)
    if violations:
        name, idx = min(violations, key=lambda v: v[1])
        info = model.flat.variables[name]
        raise SimulationError(
            f"t = {t_all[idx]:.9g} s: variable {name} = {series[name][idx]:.6g} [{info.unit}] left its "
            f"physical range [{info.min}, {info.max}]",
            float(t_all[idx]),
            [name],
        )
    units = {v.name: v.unit for v in model.flat.variables.values()}
    return Result(t_all, series, events, units, {"solver": solver, "params": model.parameter_values()})
