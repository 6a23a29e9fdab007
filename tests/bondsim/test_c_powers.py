"""Integer and half-integer powers printed by the C printer as products (and sqrt):
the compiled C evaluates each to the value of the Python printer's ``x**e``
(libm's pow) within the rounding of its multiplications, about |e|/2 ulp."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import cffi
import numpy as np
import pytest
import sympy

import bondsim.codegen.build as native
from bondsim.codegen.c import CPrinter
from bondsim.codegen.python import ScalarPrinter

pytestmark = pytest.mark.skipif(native.compiler() is None, reason="no C compiler (or cffi) on this machine")

X, Y = sympy.symbols("x y", positive=True)
HALF = sympy.Rational(1, 2)
EXPRESSIONS = [
    X**2,
    X**3,
    X**-2,
    X**HALF,
    X**-HALF,
    X**-1,
    X**5,
    X**16,
    X**-17,
    X ** sympy.Float(-3.5),
    X ** sympy.Float(2.5),
    X ** sympy.Rational(7, 2),
    X ** sympy.Float(0.25),  # not a half-integer: still pow()
    (X + Y) ** 3,
    3 * Y / X**4,
    X**40,  # beyond the product limit: pow()
]


@pytest.fixture(scope="module")
def compiled():
    """The C function c<k>(x, y) of each expression, compiled with the model build's flags."""
    printer = CPrinter({}, {}, [])
    texts = [printer._print(e) for e in EXPRESSIONS]
    source = "#include <math.h>\n" + "".join(
        f"double c{k}(double x, double y) {{ return {t}; }}\n" for k, t in enumerate(texts)
    )
    ffi = cffi.FFI()
    ffi.cdef("".join(f"double c{k}(double x, double y);\n" for k in range(len(texts))))
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "powers.so"
        native.compile_library(source, target, native.compiler())
        return texts, ffi.dlopen(str(target))


def test_integer_and_half_integer_powers_are_printed_without_pow(compiled):
    texts, _ = compiled
    assert texts[0] == "(x*x)" and texts[1] == "(x*x*x)" and texts[2] == "1.0/(x*x)"
    assert texts[3] == "sqrt(x)" and texts[4] == "1.0/sqrt(x)"
    with_pow = {k for k, e in enumerate(EXPRESSIONS) if e in (X ** sympy.Float(0.25), X**40)}
    assert all(("pow(" in t) == (k in with_pow) for k, t in enumerate(texts)), texts


@pytest.mark.parametrize("k", range(len(EXPRESSIONS)))
def test_c_power_equals_python_power_to_rounding(compiled, k):
    _, lib = compiled
    expr = EXPRESSIONS[k]
    python = ScalarPrinter({}, {})._print(expr)
    f = eval(f"lambda x, y: {python}", {"math": math})  # noqa: S307 - our own printer's text
    rng = np.random.default_rng(k)
    xs = np.concatenate([rng.uniform(0.05, 20.0, 300), [1.0, 2.0, 0.5, 126.192, 3.1e-3]])
    ys = rng.uniform(0.1, 5.0, xs.size)
    exponent = max(abs(float(p.exp)) for p in expr.atoms(sympy.Pow))
    allowed = max(1.0, math.ceil(exponent)) + 1.0  # ulps: the products' rounding plus pow's
    for x, y in zip(xs, ys, strict=True):
        c_value, py_value = lib.__getattr__(f"c{k}")(x, y), f(x, y)
        assert abs(c_value - py_value) <= allowed * math.ulp(py_value), (expr, x, c_value, py_value)
