"""CompiledModel: generated functions plus the bookkeeping to call them by name."""

from __future__ import annotations

import difflib
import functools
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .codegen import Layout, generate
from .errors import ParameterError
from .signals import MAX_ORDER, derivative_name, implementations
from .structure import ReducedModel, TornBlock
from .symbols import t as time_symbol

if TYPE_CHECKING:
    from .energy import EnergyAudit


def _hint(name: str, known) -> str:
    """'; did you mean ...?' with the closest known names (difflib), or ''."""
    close = difflib.get_close_matches(name, list(known), n=3, cutoff=0.6)
    return f"; did you mean {' or '.join(close)}?" if close else ""


class CompiledModel:
    """A model ready to simulate.

    Attributes: ``states`` (names), ``algebraics`` (names in evaluation
    order), ``parameters`` (name → default value), ``reduced``, ``flat``.
    """

    def __init__(self, reduced: ReducedModel, functions=None, code_key: str | None = None, atoms: set | None = None):
        """``code_key``: the key of the generated code where known; ``atoms``: the applied
        implemented functions of ``reduced`` where known (else found in its expressions)."""
        self.reduced, self.flat = reduced, reduced.flat
        self.timings: dict[str, float] = {}  # seconds per stage of the compile (System.compile records them)
        self.structure_from_cache = False  # the reduced structure came from the code cache
        self.tree_from_cache = False  # ... looked up by the component tree, before flattening
        flat = self.flat
        modes = [r.mode for r in reduced.relations] + [m.symbol for m in flat.modes.values()]
        self.layout = Layout(
            list(reduced.states), list(reduced.tears), [p.symbol for p in flat.parameters.values()], modes
        )
        atoms = _function_atoms(reduced) if atoms is None else atoms
        self._inputs = {
            a.func.bondsim_base: a.func.bondsim_default for a in atoms if getattr(a.func, "bondsim_input", False)
        }
        self.code = generate(
            reduced, self.layout, functions or {a.func.__name__: a._imp_ for a in atoms}, atoms, key=code_key
        )
        self.param_index = {s: k for k, s in enumerate(self.layout.params)}
        self.mode_index = {s: k for k, s in enumerate(self.layout.modes)}
        self.state_index = {s: k for k, s in enumerate(self.layout.y)}
        self.mode_names = [s.name for s in modes]
        self.mode_position: dict[str, int] = {}  # name -> position in z (the first of a repeated name)
        for k, name in enumerate(self.mode_names):
            self.mode_position.setdefault(name, k)
        self._initial_modes = np.zeros(len(modes))
        for m in flat.modes.values():
            self._initial_modes[self.mode_index[m.symbol]] = m.initial
        self._y_names = {s.name for s in self.layout.y}
        self.y_position = {s.name: k for k, s in enumerate(self.layout.y)}  # state or torn unknown -> position in y
        #: (position in z, name) of the components' modes (the relations' modes come first)
        self.component_modes = [(k, name) for k, name in enumerate(self.mode_names) if name in flat.modes]
        self.relation_positions = [self.mode_index[r.mode] for r in reduced.relations]  # their modes in z
        self.parameter_names = [s.name for s in self.layout.params]
        self._defaults = np.array([p.value for p in flat.parameters.values()], dtype=float)
        self._defaults.flags.writeable = False
        self._p = self._defaults  # the default parameter vector (a run owns its own copy)
        self._install_inputs()
        self.n_indicators = len(reduced.relations) + len(reduced.events)
        # relations flip both ways; component events watch only their declared direction
        self.event_directions = [0] * len(reduced.relations) + [int(e.direction) for e in reduced.events]
        self.energy_audit: EnergyAudit | None = None  # when compiled with energy=True (bondsim.energy)
        self._bounded = [
            (v.name, v.min, v.max) for v in flat.variables.values() if v.min is not None or v.max is not None
        ]
        self._bound_rows: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.units = {v.name: v.unit for v in flat.variables.values()}  # of every variable, by name

    # -- names ------------------------------------------------------------------
    @property
    def states(self):
        return [s.name for s in self.layout.states]

    @property
    def algebraics(self):
        return [s.name for s in self.reduced.algebraics]

    @property
    def parameters(self):
        return {p.name: p.value for p in self.flat.parameters.values()}

    def parameter_values(self) -> dict:
        """The default parameter values by name (a run's own values are in its Result.info)."""
        return {s.name: float(v) for s, v in zip(self.layout.params, self._defaults, strict=True)}

    # -- vectors -----------------------------------------------------------------
    def parameter_vector(self, params: dict) -> np.ndarray:
        """The parameter vector with ``params`` {name: value} over the defaults (validated)."""
        p = self._defaults.copy()
        for name, value in params.items():
            if name not in self.flat.parameters:
                raise ParameterError(f"unknown parameter {name!r}" + _hint(str(name), self.flat.parameters))
            info = self.flat.parameters[name]
            # info.name is already the flat dotted name ("body.m"): no owner prefix
            p[self.param_index[info.symbol]] = info.check(value)
        self._check_relations(p, params)
        return p

    def _check_relations(self, p: np.ndarray, names: Any) -> None:
        """Each component whose parameters ``names`` overrode checks the relations between them with
        the run's values (its ``check_parameters``, e.g. a friction's F_C <= F_S)."""
        for path in {str(name).rpartition(".")[0] for name in names}:
            component = self.flat.components.get(path)
            rule = getattr(component, "check_parameters", None)
            if component is None or not callable(rule):
                continue
            values = {}
            for local in component.parameters:
                info = self.flat.parameters[f"{path}.{local}" if path else local]
                index = self.param_index.get(info.symbol)
                values[local] = info.value if index is None else float(p[index])
            rule(values)

    @property
    def inputs(self) -> list[str]:
        """Names of the model's Input signals (set per simulation with ``inputs=``)."""
        return sorted(self._inputs)

    def _install_inputs(self) -> None:
        """The generated code calls each Input signal (and derivative) through an InputSignal,
        which takes the running simulation's implementation (bondsim.solve.inputs)."""
        if not self._inputs:
            return
        from .solve.inputs import InputSignal  # (bondsim.solve imports scipy: not for every compile)

        for name, default in self._inputs.items():
            for k in range(MAX_ORDER + 1):
                key = derivative_name(name, k)
                if key in self.code.functions:
                    self.code.functions[key] = InputSignal(key, default(k))

    def input_functions(self, inputs: dict) -> dict:
        """{derivative name: callable of t} of the given Input signals, for one run."""
        known = self.inputs
        table = {}
        for name, value in inputs.items():
            if name not in known:
                raise ParameterError(f"unknown input {name!r}; this model's inputs are {known}" + _hint(name, known))
            impl = implementations(value, name)
            for k in range(MAX_ORDER + 1):
                if derivative_name(name, k) in self.code.functions:
                    table[derivative_name(name, k)] = impl(k)
        return table

    def initial_mode_vector(self) -> np.ndarray:
        """The modes at the start: each component mode's declared initial value, relations' 0 (a copy)."""
        return self._initial_modes.copy()

    def initial_vector(self, initial: dict) -> np.ndarray:
        """The solver vector at the start: ``initial`` {name: value} over the declared starts."""
        return self.initial_assignment(initial)[0]

    def initial_assignment(self, initial: dict) -> tuple[np.ndarray, dict]:
        """(solver vector at the start, {state name: value} given by ``initial``); a value for an
        alias of a state is mapped onto the state."""
        given = {}
        for name, value in initial.items():
            state, coeff = self._state_of(name)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"initial value of {name} must be a number, got {value!r}") from None
            if not math.isfinite(number):
                raise ParameterError(f"initial value of {name} must be finite, got {value!r}")
            given[state] = number / coeff
        y = np.zeros(len(self.layout.y))
        missing = []
        for k, s in enumerate(self.layout.y):
            info = self.flat.variables.get(s.name)
            start = given.get(s.name, info.start if info is not None else None)
            if start is None and k >= len(self.layout.states):
                start = 0.0  # torn unknown: a guess, made consistent by the initial solve
            if start is None:
                missing.append(s.name)
            else:
                y[k] = float(start)
        if missing:
            raise ParameterError(
                f"no initial value for state(s) {missing}: give them in initial={{...}} or declare a start value"
            )
        return y, given

    def _state_of(self, name: Any) -> tuple[str, float]:
        """(state, d name / d state) of a state or an alias of one; ParameterError otherwise."""
        if name in self._y_names:
            return name, 1.0
        info = self.flat.variables.get(name)
        if info is None:
            raise ParameterError(f"initial value for unknown variable {name!r}" + _hint(str(name), self.flat.variables))
        expr = self.reduced.observables.get(info.symbol)
        if expr is not None and len(expr.free_symbols) == 1 and next(iter(expr.free_symbols)) in self.state_index:
            s = next(iter(expr.free_symbols))
            return s.name, float(expr.diff(s))
        if expr is not None:
            raise ParameterError(
                f"{name} is fixed by the model equations ({name} = {expr}); "
                f"it cannot take an initial value. States: {self.states}"
            )
        raise ParameterError(
            f"{name} is not a state of this model (index reduction or the structure "
            f"made it algebraic); states are {self.states}"
        )

    def bound_violations(self, values):
        """[(name, first index)] of variables outside their declared bounds or non-finite."""
        out = []
        for name, lo, hi in self._bounded:
            v = np.atleast_1d(values[name])
            bad = ~np.isfinite(v)
            if lo is not None:
                bad |= v < lo
            if hi is not None:
                bad |= v > hi
            if bad.any():
                out.append((name, int(np.argmax(bad))))
        return out

    def bound_rows(self, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, lowest, highest): the positions in ``names`` of the variables with declared bounds
        and their bounds (-inf, inf where only one side is declared), so that a finite table
        ``columns`` (one row per name) is in bounds exactly when ``columns[rows].min(axis=1) >=
        lowest`` and ``columns[rows].max(axis=1) <= highest``.  Built once per list of names."""
        found = self._bound_rows.get(names)
        if found is None:
            position = {name: k for k, name in enumerate(names)}
            bounded = [(position[name], lo, hi) for name, lo, hi in self._bounded if name in position]
            rows = np.array([k for k, _, _ in bounded], dtype=np.intp)
            lowest = np.array([-np.inf if lo is None else float(lo) for _, lo, _ in bounded], dtype=float)
            highest = np.array([np.inf if hi is None else float(hi) for _, _, hi in bounded], dtype=float)
            found = self._bound_rows[names] = (rows, lowest, highest)
        return found

    # -- user API ------------------------------------------------------------------
    def simulate(self, t_end: float, **kwargs: Any):
        """Simulate from ``t_start`` (default 0) to ``t_end`` [s]; returns a bondsim.Result.

        The model is not changed: parameters, modes and inputs belong to the run, so one
        model can be simulated in several threads at once.  Options:

        - initial: {state (or alias, or component mode) name: value}; other states take their
          declared start, or the value the model's initial equations give them;
        - start: {state name: value}: start values that replace the declared ones; unlike
          ``initial`` they do not fix the state where the model's initial equations determine it
          (there they are the initial solve's first guess);
        - params: {parameter name: value}; inputs: {Input name: number | callable of t |
          (times, values)} for the model's bondsim.signals.Input signals;
        - output: number of output points (default 501) or increasing times in [t_start, t_end];
        - solver: "auto" (CVODE for an ODE, IDA for a DAE), "cvode", "ida", "scipy-radau",
          "scipy-bdf", "scipy-lsoda": each solves every model kind;
        - rtol, atol (> 0), max_step [s] (0: none), max_num_steps, max_order, max_events;
        - equilibrium: True to start from static equilibrium (every state except temperatures,
          unit K, with its derivative zero; torn unknowns consistent), or a list of state names;
        - linear_solver: "dense", "sparse" (SuperLU_MT, one thread, on the Jacobian's pattern; CVODE
          in C only) or "auto" (sparse from bondsim.solve.SPARSE_STATES unknowns on);
        - quadrature_error_control: put the energy audit's states (compiled with energy=True) in the
          solver's error control (default False, as SUNDIALS' quadratures: the trajectory is then the
          one without the audit, and the audit's closure is the integration error it gets).

        Raises ParameterError for bad options and SimulationError (with ``.result``, the partial
        Result, and ``.stats``) when the solver fails or a value is non-finite or out of bounds.
        """
        from .solve import simulate

        res = simulate(self, t_end, **kwargs)
        res.energy_audit = self.energy_audit
        return res

    def latex(self, flat=False, document=False):
        """LaTeX of the reduced system (or the flattened one with ``flat=True``)."""
        from .latex import to_latex

        return to_latex(self, flat=flat, document=document)

    def _repr_latex_(self) -> str:
        """Notebook view: the reduced equations."""
        return self.latex()

    @functools.cached_property
    def mode_free(self) -> frozenset[str]:
        """Names of the states and variables whose value at an instant depends on no mode: computed
        from states, parameters and time alone (through the evaluation sequence), so that setting a
        mode leaves them as they were (an event affect reads them without evaluating the model
        again).  A torn unknown, and whatever a torn block with a mode in it computes, is not."""
        modes, fixed = set(self.layout.modes), set(self.layout.params) | {time_symbol}
        depends: dict = {s: False for s in self.layout.states}

        def moded(expr: Any) -> bool:
            return any(s in modes or depends.get(s, s not in fixed) for s in expr.free_symbols)

        for item in self.reduced.sequence:
            if isinstance(item, TornBlock):
                block = any(moded(e) for e in [a.expr for a in item.assigns] + list(item.residuals))
                for v in list(item.tears) + [a.var for a in item.assigns]:
                    depends[v] = True if v in item.tears else block
            else:
                depends[item.var] = moded(item.expr)
        for v, e in self.reduced.observables.items():  # (one pass: an observable of one not yet seen counts as moded)
            depends[v] = moded(e)
        return frozenset(v.name for v, moded_value in depends.items() if not moded_value)

    @functools.cached_property
    def symbol_names(self) -> dict:
        """Each component's own variable symbols (``body.s`` in user code) -> flat name ("body.s")."""
        return {
            info.symbol: f"{path}.{local}" if path else local
            for path, comp in self.flat.components.items()
            for local, info in comp.variables.items()
        }

    def __repr__(self):
        kind = "ODE" if not self.layout.tears else "DAE"
        return (
            f"<CompiledModel {self.flat.name}: {kind}, {len(self.layout.states)} states, "
            f"{len(self.reduced.algebraics)} algebraics, {len(self.layout.tears)} torn unknowns, "
            f"{self.n_indicators} event indicators>"
        )


def _function_atoms(reduced):
    """Applied user functions (tables, callables, opaque media) in the equations."""
    import sympy

    exprs = []
    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            exprs += [a.expr for a in item.assigns] + item.residuals
        else:
            exprs.append(item.expr)
    exprs += list(reduced.observables.values())
    exprs += [r.indicator for r in reduced.relations] + [e.indicator for e in reduced.events]
    return {f for e in exprs for f in e.atoms(sympy.Function) if hasattr(f, "_imp_")}
