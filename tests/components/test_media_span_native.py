"""The Span (2000) property functions as the C printer writes them for a model (static C
functions of the symbolic bodies, integer and half-integer powers as products and square roots) against CoolProp's
nitrogen over gas, liquid and dense supercritical states."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import cffi
import CoolProp.CoolProp as CP
import pytest
import sympy
from bondsim.components.media import SpanNitrogen

import bondsim.codegen.build as native
from bondsim.codegen.c import static_function

pytestmark = pytest.mark.skipif(native.compiler() is None, reason="no C compiler (or cffi) on this machine")

# (T [K], p [Pa]) of gas, compressed gas, dense supercritical and compressed liquid states
STATES = [(80.0, 1e6), (120.0, 0.1e6), (150.0, 10e6), (200.0, 50e6), (293.15, 2.5e6), (293.15, 15e6)]
STATES += [(293.15, 100e6), (400.0, 30e6), (700.0, 200e6), (1000.0, 1e6)]
KEYS = {"p": "P", "cv": "Cvmass"}  # what a gas chamber's right-hand side calls
#: relative; measured p 4.7e-13 (the compressed liquid, where p is a small difference of the terms),
#: c_v 4.7e-15
TOLERANCE = {"p": 5e-12, "cv": 1e-13}


@pytest.fixture(scope="module")
def compiled():
    """{key: C function (T [K], v [m^3/kg]) -> value} of the printed Span properties."""
    T, v = sympy.symbols("T v", positive=True)
    functions = SpanNitrogen().property_functions(T, v)
    static: dict = {}
    names = {}
    for key in KEYS:
        func = functions[key].func
        cname = "f_" + re.sub(r"\W", "_", func.__name__)
        static[cname] = static_function(cname, func.c_expression, static, [])
        names[key] = cname
    wrappers = "".join(f"double call_{key}(double T, double v) {{ return {c}(T, v); }}\n" for key, c in names.items())
    source = "#include <math.h>\n" + "".join(static.values()) + wrappers
    ffi = cffi.FFI()
    ffi.cdef("".join(f"double call_{key}(double T, double v);\n" for key in KEYS))
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "span.so"
        native.compile_library(source, target, native.compiler())
        lib = ffi.dlopen(str(target))
    return {key: getattr(lib, f"call_{key}") for key in KEYS} | {"_keep": (ffi, lib)}


def test_printed_span_functions_have_no_integer_pow(compiled):
    T, v = sympy.symbols("T v", positive=True)
    func = SpanNitrogen().property_functions(T, v)["p"].func
    text = static_function("f_" + re.sub(r"\W", "_", func.__name__), func.c_expression, {}, [])
    assert not re.search(r"pow\([^()]*, -?\d+\)", text) and "sqrt(" in text and "exp(" in text


@pytest.mark.parametrize("key", list(KEYS))
def test_printed_span_functions_match_coolprop(compiled, key):
    worst = 0.0
    for T, p in STATES:
        rho = CP.PropsSI("Dmass", "T", T, "P", p, "HEOS::Nitrogen")
        reference = CP.PropsSI(KEYS[key], "T", T, "Dmass", rho, "HEOS::Nitrogen")
        worst = max(worst, abs(compiled[key](T, 1.0 / rho) / reference - 1.0))
    assert worst <= TOLERANCE[key], worst
