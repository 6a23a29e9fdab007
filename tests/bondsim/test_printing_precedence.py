"""The printers' own precedence of a product (bondsim.codegen.printing.precedence) is sympy's
``precedence`` for every kind of product the generated code prints, and a quotient by x**-1
prints as sympy's own code printers print it."""

from __future__ import annotations

import math

import sympy
from sympy.printing.precedence import precedence as sympy_precedence
from sympy.printing.pycode import pycode

from bondsim.codegen.printing import precedence
from bondsim.codegen.python import ScalarPrinter
from bondsim.expressions import product

X, Y, Z = sympy.symbols("x y z")
F = sympy.Function("f")


class _Loose(sympy.Function):
    """A function printed with a precedence below a product's (as an operator-like function)."""

    precedence = 10


PRODUCTS = [
    X * Y,
    2 * X,
    -X,
    -2 * X * Y,
    sympy.Rational(-1, 2) * X,
    sympy.Float(-2.5) * X * Y,
    -X * sympy.sin(Y),
    -X * F(Y),
    -X * _Loose(Y),
    X * _Loose(Y),
    X / Y,
    -X / (Y + Z),
    sympy.Mul(-1, X, Y, evaluate=False),
    sympy.Mul(X, -1, evaluate=False),  # a negative number not in front
    product(sympy.Integer(-3), X, Y**-1),
    X * sympy.zoo,
    -X * sympy.oo,
]


def test_precedence_of_products_is_sympys():
    for expr in PRODUCTS:
        assert isinstance(expr, sympy.Mul), expr
        assert precedence(expr) == sympy_precedence(expr), expr


def test_quotients_print_as_sympy_prints_them():
    printer = ScalarPrinter({}, {})
    for expr in (X / Y, 3 * X / Y, X / (Y + Z), X / (Y * Z), -X / Y, X * Y**-2, X / Y ** sympy.Rational(1, 2)):
        ours, theirs = printer._print(expr), pycode(expr)
        point = {"x": 1.7, "y": 0.3, "z": 2.9, "math": math}
        assert eval(ours, dict(point)) == eval(theirs, dict(point)), (expr, ours, theirs)
