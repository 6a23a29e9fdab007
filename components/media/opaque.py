"""EOS properties as opaque sympy functions with compiled numeric bodies.

A large EOS (Span et al.: dozens of exponential terms) inlined into model
equations makes code generation slow (cse and differentiation of huge trees)
and the exported LaTeX unreadable.  Here each property becomes a function
symbol ``p(T, v)`` whose value comes from a lambdified ``math`` function and
whose partial derivatives are again such functions, derived from the same
Helmholtz expression on first use — so the model stays consistent and
differentiable.

The properties a gas chamber's right-hand side needs — p, c_v and (∂p/∂T)_v —
share, per derivative order, one compiled function (one cse over the three)
and a one-entry memo of (T, v), so the EOS terms are evaluated once per state;
the other properties (u, s, h, ...) are compiled one by one.
"""

from __future__ import annotations

import hashlib

import sympy as sp

#: Properties evaluated together (what the first law and the wall force need).
CORE = ("cv", "dpdT_v", "p")


class OpaqueProperties:
    """Factory of property functions f(T, v) for one set of expressions in (T_sym, v_sym)."""

    def __init__(self, expressions: dict, T_sym, v_sym, tag: str):
        self._expressions = expressions
        self._args = (T_sym, v_sym)
        digest = hashlib.sha1(repr([(k, sp.srepr(expressions[k])) for k in ("a", "p")]).encode()).hexdigest()[:8]
        self._tag = f"{tag}_{digest}"
        self._classes = {}  # (key, derivative suffix) -> Function class
        self._groups = {}  # (keys, suffix) -> _Group, compiled on first numeric call

    def __call__(self, key, T, v):
        return self._function(key, ())(T, v)

    def expression(self, key, suffix):
        expr = self._expressions[key]
        for wrt in suffix:
            expr = sp.diff(expr, self._args[0] if wrt == "T" else self._args[1])
        return expr

    def _function(self, key, suffix):
        if (key, suffix) not in self._classes:
            factory = self

            def numeric(T, v):
                return factory._group(key, suffix).value(key, T, v)

            def fdiff(fn, argindex=1):
                return factory._function(key, suffix + ("T" if argindex == 1 else "v",))(*fn.args)

            def _latex(fn, printer):
                marks = "".join(r"_{%s}" % q for q in suffix)
                return r"\mathrm{%s}^{\mathrm{eos}}%s(%s)" % (
                    key.replace("_", r"\_"),
                    marks,
                    ", ".join(printer._print(a) for a in fn.args),
                )

            def c_expression():
                # the symbolic body, for native code (bondsim.native prints it as a C function)
                return factory.expression(key, suffix), factory._args

            name = f"{self._tag}_{key}" + "".join(f"__d{q}" for q in suffix)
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
                },
            )
        return self._classes[key, suffix]

    def _group(self, key, suffix):
        keys = CORE if key in CORE else (key,)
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
