"""EOS properties as opaque sympy functions with compiled numeric bodies.

A large EOS (Span et al.: dozens of exponential terms) inlined into model
equations makes code generation slow (cse and differentiation of huge trees)
and the exported LaTeX unreadable.  Here each property becomes a function
symbol ``p(T, v)`` whose partial derivatives are again such functions, derived
from the same Helmholtz expression on first use — so the model stays
consistent and differentiable.  Native code prints each one as a static C
function from its symbolic body (``c_expression``); each declares its output
unit and its argument units (``bondsim_unit``, ``bondsim_arg_units``).

Numeric values in Python (the generated Python code: initial modes, event
instants, the output table) come from the EOS's direct evaluation where it has
one (``HelmholtzEOS.numeric_properties``: every property at once, numpy-
vectorised, no symbolic work), kept in a small memo of recent states so that
two chambers sharing one EOS do not evict each other; otherwise, and for the
partial derivatives, from lambdified expressions: the properties a gas
chamber's right-hand side needs — p, c_v and (∂p/∂T)_v — share, per derivative
order, one compiled function (one cse over the three).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping

import numpy as np
import sympy as sp

from .base import ARGUMENT_UNITS, PROPERTY_UNITS, derivative

#: Properties evaluated together (what the first law and the wall force need).
CORE = ("cv", "dpdT_v", "p")

#: Version of the derivation of u, s, c_v, ... from a (bump when it changes: printed C is cached by name).
DERIVATION = "u by Gibbs-Helmholtz, expanded at the top level only; derivatives by SymEngine (3)"

#: States kept by the memo of direct evaluations (one per gas chamber sharing the EOS, with room).
MEMO_STATES = 8


def group_keys(key: str) -> tuple[str, ...]:
    """The properties evaluated together with ``key`` (its group), in a fixed order."""
    return CORE if key in CORE else (key,)


def derivative_unit(key: str, suffix: tuple[str, ...]) -> str:
    """Unit of property ``key`` differentiated by the arguments in ``suffix`` ("T" or "v")."""
    unit = PROPERTY_UNITS[key]
    for wrt in suffix:
        unit = f"({unit})/({ARGUMENT_UNITS[0] if wrt == 'T' else ARGUMENT_UNITS[1]})"
    return unit


class _DirectValues:
    """Every property at (T, v) from the EOS's direct evaluation, memoised: the generated code
    asks for p, u, s, ... of one state (or one output table of states) one after the other."""

    def __init__(self, evaluate: Callable):
        self.evaluate = evaluate
        self.memo: dict[tuple[float, float], dict[str, float]] = {}
        self.tables: list[tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]] = []

    def value(self, key: str, T, v):
        if np.ndim(T) or np.ndim(v):
            return self._table(T, v)[key]
        state = (float(T), float(v))
        values = self.memo.get(state)
        if values is None:
            if len(self.memo) >= MEMO_STATES:
                del self.memo[next(iter(self.memo))]  # the oldest state
            values = {k: float(x) for k, x in self.evaluate(*state).items()}
            self.memo[state] = values
        return values[key]

    def _table(self, T, v) -> dict[str, np.ndarray]:
        """Properties over arrays of states (an output table): one vectorised evaluation per table."""
        T, v = np.broadcast_arrays(np.asarray(T, dtype=float), np.asarray(v, dtype=float))
        for T_old, v_old, values in self.tables:
            if T_old.shape == T.shape and np.array_equal(T_old, T) and np.array_equal(v_old, v):
                return values
        values = self.evaluate(T, v)
        self.tables = [(T.copy(), v.copy(), values), *self.tables[: MEMO_STATES - 1]]
        return values


class OpaqueProperties:
    """Factory of property functions f(T, v) for one set of expressions in (T_sym, v_sym)."""

    def __init__(self, expressions: Mapping, T_sym, v_sym, tag: str, direct: Callable | None = None):
        self._expressions = expressions
        self._direct = _DirectValues(direct) if direct is not None else None
        self._args = (T_sym, v_sym)
        # the name (and so native code's cache of printed functions) follows the defining expressions
        # and the way the others are derived from them
        defining = [DERIVATION] + [(k, sp.srepr(expressions[k])) for k in ("a", "p")]
        digest = hashlib.sha1(repr(defining).encode()).hexdigest()[:8]
        self._tag = f"{tag}_{digest}"
        self._classes: dict[tuple[str, tuple[str, ...]], type] = {}  # (key, derivative suffix) -> Function class
        self._groups: dict[tuple[tuple[str, ...], tuple[str, ...]], _Group] = {}  # compiled on first numeric call
        self._derivatives: dict[tuple[str, tuple[str, ...]], sp.Expr] = {}  # (key, suffix) -> expression

    def __call__(self, key, T, v):
        return self._function(key, ())(T, v)

    def expression(self, key: str, suffix: tuple[str, ...]) -> sp.Expr:
        """The property ``key`` differentiated by each of ``suffix`` ("T" or "v") in turn, derived
        once: a code generator asks for a function's body and for its group's bodies, and a Span
        derivative costs half a second of sympy."""
        found = self._derivatives.get((key, suffix))
        if found is None:
            if suffix:
                wrt = self._args[0] if suffix[-1] == "T" else self._args[1]
                found = derivative(self.expression(key, suffix[:-1]), wrt)
            else:
                found = self._expressions[key]
            self._derivatives[key, suffix] = found
        return found

    def _function(self, key, suffix):
        if (key, suffix) not in self._classes:
            factory = self

            if self._direct is not None and not suffix:
                numeric = self._direct_numeric(key)
            else:

                def numeric(T, v):
                    return factory._group(key, suffix).value(key, T, v)

            def fdiff(fn, argindex=1):
                return factory._function(key, suffix + ("T" if argindex == 1 else "v",))(*fn.args)

            def _latex(fn, printer, exp=None):
                marks = "".join("_{" + q + "}" for q in suffix)
                name = key.replace("_", r"\_")
                args = ", ".join(printer._print(a) for a in fn.args)
                text = r"\mathrm{" + name + r"}^{\mathrm{eos}}" + marks + "(" + args + ")"
                return text if exp is None else r"\left(" + text + r"\right)^{" + exp + "}"  # a power of it

            def c_expression():
                # the symbolic body, for native code (bondsim.codegen.c prints it as a C function)
                return factory.expression(key, suffix), factory._args

            keys = group_keys(key)

            def c_group_expressions():
                # the bodies of this function's group, in c_group order (one cse serves them all)
                return [factory.expression(k, suffix) for k in keys], factory._args

            marks = "".join(f"__d{q}" for q in suffix)
            name = f"{self._tag}_{key}{marks}"
            self._classes[key, suffix] = type(
                name,
                (sp.Function,),
                {
                    "nargs": 2,
                    "_imp_": staticmethod(numeric),
                    "fdiff": fdiff,
                    "_latex": _latex,
                    "is_real": True,
                    "c_expression": staticmethod(c_expression),
                    # (group name, index, size): functions a code generator may evaluate together
                    "c_group": (f"{self._tag}_{'_'.join(keys)}{marks}", keys.index(key), len(keys)),
                    "c_group_expressions": staticmethod(c_group_expressions),
                    "bondsim_unit": derivative_unit(key, suffix),
                    "bondsim_arg_units": ARGUMENT_UNITS,
                    "bondsim_arg_unit": ARGUMENT_UNITS[0],
                },
            )
        return self._classes[key, suffix]

    def _direct_numeric(self, key):
        direct = self._direct

        def numeric(T, v):
            return direct.value(key, T, v)

        return numeric

    def _group(self, key, suffix):
        keys = group_keys(key)
        if (keys, suffix) not in self._groups:
            self._groups[keys, suffix] = _Group(list(keys), [self.expression(k, suffix) for k in keys], self._args)
        return self._groups[keys, suffix]


class _Group:
    """One compiled function for several properties, with a one-entry memo."""

    def __init__(self, keys, exprs, args):
        self.keys = keys
        self.index = {k: i for i, k in enumerate(keys)}
        self.body = sp.lambdify(args, exprs, modules="math", cse=True)
        self.last = (None, None, None)

    def value(self, key, T, v):
        lastT, lastv, values = self.last
        if lastT != T or v != lastv:
            values = self.body(T, v)
            self.last = (T, v, values)
        return values[self.index[key]]
