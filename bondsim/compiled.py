"""CompiledModel: generated functions plus the bookkeeping to call them by name."""

from __future__ import annotations

import numpy as np

from .codegen import Layout, generate
from .errors import ParameterError
from .structure import ReducedModel, TornBlock


class CompiledModel:
    """A model ready to simulate.

    Attributes: ``states`` (names), ``algebraics`` (names in evaluation
    order), ``parameters`` (name → default value), ``reduced``, ``flat``.
    """

    def __init__(self, reduced: ReducedModel, functions=None, code_key: str | None = None):
        self.reduced, self.flat = reduced, reduced.flat
        flat = self.flat
        modes = [r.mode for r in reduced.relations] + [m.symbol for m in flat.modes.values()]
        self.layout = Layout(
            list(reduced.states), list(reduced.tears), [p.symbol for p in flat.parameters.values()], modes
        )
        atoms = _function_atoms(reduced)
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
        self._defaults = np.array([p.value for p in flat.parameters.values()], dtype=float)
        self._p = self._defaults.copy()
        self.n_indicators = len(reduced.relations) + len(reduced.events)
        # relations flip both ways; component events watch only their declared direction
        self.event_directions = [0] * len(reduced.relations) + [int(e.direction) for e in reduced.events]
        self._bounded = [
            (v.name, v.min, v.max) for v in flat.variables.values() if v.min is not None or v.max is not None
        ]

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

    def parameter_values(self):
        return {s.name: float(v) for s, v in zip(self.layout.params, self._p, strict=False)}

    # -- vectors -----------------------------------------------------------------
    def set_parameters(self, params):
        self._p = self._defaults.copy()
        for name, value in params.items():
            if name not in self.flat.parameters:
                close = [n for n in self.flat.parameters if n.split(".")[-1] == name.split(".")[-1]]
                raise ParameterError(f"unknown parameter {name!r}" + (f"; did you mean {close}?" if close else ""))
            info = self.flat.parameters[name]
            # info.name is already the flat dotted name ("body.m"): no owner prefix
            self._p[self.param_index[info.symbol]] = info.check(value)

    @property
    def inputs(self):
        """Names of the model's Input signals (set per simulation with ``inputs=``)."""
        return sorted(self._inputs)

    def set_inputs(self, inputs):
        """Install the implementations of Input signals (and their derivatives)."""
        from .signals import MAX_ORDER, derivative_name, implementations

        known = self.inputs
        for name, value in inputs.items():
            if name not in known:
                raise ParameterError(f"unknown input {name!r}; this model's inputs are {known}")
        for name in known:
            impl = implementations(inputs[name], name) if name in inputs else self._inputs[name]
            for k in range(MAX_ORDER + 1):
                if derivative_name(name, k) in self.code.functions:
                    self.code.functions[derivative_name(name, k)] = impl(k)

    def initial_mode_vector(self):
        z = np.zeros(len(self.layout.modes))
        for m in self.flat.modes.values():
            z[self.mode_index[m.symbol]] = m.initial
        return z

    def initial_vector(self, initial):
        y = np.zeros(len(self.layout.y))
        given = dict(initial)
        state_names = {s.name: k for k, s in enumerate(self.layout.y)}
        # an initial value given for an alias of a state is mapped onto the state
        for name in list(given):
            if name in state_names:
                continue
            info = self.flat.variables.get(name)
            if info is None:
                raise ParameterError(f"initial value for unknown variable {name!r}")
            expr = self.reduced.observables.get(info.symbol)
            if expr is not None and len(expr.free_symbols) == 1 and next(iter(expr.free_symbols)) in self.state_index:
                s = next(iter(expr.free_symbols))
                coeff = float(expr.diff(s))
                given[s.name] = given.pop(name) / coeff
                continue
            if expr is not None:
                raise ParameterError(
                    f"{name} is fixed by the model equations ({name} = {expr}); "
                    f"it cannot take an initial value. States: {self.states}"
                )
            raise ParameterError(
                f"{name} is not a state of this model (index reduction or the structure "
                f"made it algebraic); states are {self.states}"
            )
        missing = []
        for k, s in enumerate(self.layout.y):
            if s.name in given:
                y[k] = float(given[s.name])
                continue
            info = self.flat.variables.get(s.name)
            start = info.start if info is not None else None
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
        return y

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

    # -- user API ------------------------------------------------------------------
    def simulate(self, t_end, **kwargs):
        """Simulate to ``t_end`` [s]; see bondsim.solve.simulate for the options."""
        from .solve import simulate

        return simulate(self, t_end, **kwargs)

    def latex(self, flat=False, document=False):
        """LaTeX of the reduced system (or the flattened one with ``flat=True``)."""
        from .latex import to_latex

        return to_latex(self, flat=flat, document=document)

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
