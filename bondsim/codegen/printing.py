"""What the Python and C printers share: symbols by their plan names, and sums and
products printed in linear time.

sympy's code printers order the terms of every sum and the factors of every
product before printing them (``as_ordered_terms``), which dominated code
generation for large models.  Here a sum or product is printed in the order
sympy stores its arguments — deterministic, so a cached and a regenerated
source are the same text — and numbers are printed as the shortest decimal
that reads back as the same double.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import sympy
from sympy.core.function import AppliedUndef, UndefinedFunction
from sympy.printing.precedence import PRECEDENCE, PRECEDENCE_FUNCTIONS, PRECEDENCE_VALUES

_DEFER = object()  # (a class whose printing is left to sympy's own dispatch)
_methods: dict[tuple[type, type], Any] = {}
_precedences: dict[type, Any] = {}


def _method_name(printer: type, cls: type) -> Any:
    """The ``_print_<Class>`` method sympy's ``Printer._print`` picks for instances of ``cls``
    (the same walk of the class's MRO), or _DEFER where an instance may print itself."""
    method = getattr(printer, "printmethod", None)
    if (method and hasattr(cls, method)) or issubclass(cls, type):
        return _DEFER
    classes = cls.__mro__
    for marker in (AppliedUndef, UndefinedFunction):
        if marker in classes:
            classes = classes[classes.index(marker) :]
    if sympy.Function in classes:
        i = classes.index(sympy.Function)
        head = classes[0].__name__
        classes = tuple(c for c in classes[:i] if c.__name__ == head or c.__name__.endswith("Base")) + classes[i:]
    return next((f"_print_{c.__name__}" for c in classes if hasattr(printer, f"_print_{c.__name__}")), _DEFER)


def _precedence_mul(item: sympy.Mul) -> int:
    """sympy's ``precedence_Mul`` without building ``-item`` (a new product, one per printed
    product): a product led by a negative number prints negated, at the precedence of a sum,
    unless a factor is a function that binds less tightly than a product.  (sympy also
    compares ``item`` with ``-item``, which are equal only for a coefficient such as zoo,
    which is not negative.)"""
    mul = PRECEDENCE["Mul"]
    if any(isinstance(a, sympy.Function) and getattr(a, "precedence", mul) < mul for a in item.args):
        return mul
    c = item.args[0]
    return PRECEDENCE["Add"] if c.is_Number and c.is_extended_negative else mul


_OWN_RULES = {"Mul": _precedence_mul}


def precedence(item: object) -> int:
    """sympy's ``precedence(item)``, with what it finds along the class's MRO kept per class."""
    kind = type(item)
    rule: Any = _precedences.get(kind)
    if rule is None:
        rule = PRECEDENCE["Atom"]
        if hasattr(kind, "precedence"):
            rule = _DEFER
        else:
            for c in kind.__mro__:
                if c.__name__ in PRECEDENCE_FUNCTIONS:
                    rule = _OWN_RULES.get(c.__name__, PRECEDENCE_FUNCTIONS[c.__name__])
                    break
                if c.__name__ in PRECEDENCE_VALUES:
                    rule = PRECEDENCE_VALUES[c.__name__]
                    break
        _precedences[kind] = rule
    if rule is _DEFER:
        return item.precedence  # type: ignore[attr-defined]
    return rule if isinstance(rule, int) else rule(item)


class NamedPrinting:
    """Mixin for a sympy code printer (put it first among the bases).

    ``names``: printed name of each symbol; a symbol not in it (cse temporaries,
    gradient symbols) prints as its own name.  The dispatch to ``_print_<Class>`` and the
    precedence of each class are looked up once per class (sympy walks the class's MRO
    for every node, which was most of the printing time of a large model).
    """

    names: dict = {}

    def _print(self, expr: sympy.Basic, **kwargs: Any) -> str:
        key = (type(self), type(expr))
        name = _methods.get(key)
        if name is None:
            name = _methods[key] = _method_name(type(self), type(expr))
        if name is _DEFER or kwargs:
            return super()._print(expr, **kwargs)  # type: ignore[misc]
        return getattr(self, name)(expr)

    def parenthesize(self, item: sympy.Basic, level: int, strict: bool = False) -> str:
        """As sympy's StrPrinter.parenthesize (its precedence, looked up per class)."""
        prec = precedence(item)
        if prec < level or (not strict and prec <= level):
            return f"({self._print(item)})"
        return self._print(item)

    def text(self, expr: sympy.Basic) -> str:
        """The printed expression, printed once per printer (the sequence's
        statements recur in several generated functions)."""
        memo = self.__dict__.setdefault("_texts", {})
        out = memo.get(expr)
        if out is None:
            out = memo[expr] = self._print(expr)
        return out

    def int_literal(self, n: int) -> str:
        """An integer constant in a position where integer division must not happen."""
        return str(n)

    def _print_Symbol(self, expr: sympy.Symbol) -> str:
        return self.names.get(expr) or expr.name

    def _print_Float(self, expr: sympy.Float) -> str:
        return repr(float(expr))

    def _print_Add(self, expr: sympy.Add, order: str | None = None) -> str:
        out = ""
        for a in expr.args:
            term = self.parenthesize(a, PRECEDENCE["Add"], strict=True)
            if not out:
                out = term
            elif term.startswith("-"):
                out += " - " + term[1:]
            else:
                out += " + " + term
        return out

    def _print_Mul(self, expr: sympy.Mul) -> str:
        prec = PRECEDENCE["Mul"]
        num: list[str] = []
        den: list = []
        sign = ""
        for a in expr.args:
            if a.is_Number:
                if a.is_negative:
                    sign, a = "-", -a
                if a == 1:
                    continue
                if a.is_Rational and a.q != 1:
                    if a.p != 1:
                        num.append(self.int_literal(int(a.p)))
                    den.append(sympy.Integer(a.q))
                    continue
            elif a.is_Pow and a.exp.is_Rational and a.exp.is_negative:
                # (x**-1: the divisor is x, which sympy's Pow(x, 1) gives too; not built: each
                # distinct Pow built is an entry in sympy's bounded cache, which a large model's
                # thousands of divisors overflow, so every later one is built anew)
                den.append(a.base if a.exp is sympy.S.NegativeOne else sympy.Pow(a.base, -a.exp))
                continue
            num.append(self.parenthesize(a, prec, strict=True))
        text = "*".join(num) or self.int_literal(1)
        if den:
            text = f"{text}/{self._divisor(den)}"
        return sign + text

    def _divisor(self, den: list) -> str:
        prec = PRECEDENCE["Mul"]
        if len(den) == 1:
            d = den[0]
            return self.int_literal(int(d)) if d.is_Integer else self.parenthesize(d, prec)
        parts = [self.int_literal(int(d)) if d.is_Integer else self.parenthesize(d, prec, strict=True) for d in den]
        return "(" + "*".join(parts) + ")"


#: Largest |n| of an integer power x**n that C prints as products (by squaring) rather than pow().
MAX_PRODUCT_POWER = 32


class CPowerPrinting:
    """Mixin for a C code printer: integer and half-integer powers without ``pow()``.

    libm's pow costs tens of nanoseconds a call; a reference EOS's property
    functions are sums of hundreds of powers delta**d * tau**t with small
    integer and half-integer exponents.  x**n (2 <= |n| <= MAX_PRODUCT_POWER)
    is printed as a product by repeated squaring, ``(x*x)*(x*x)*x``, and
    x**(n + 1/2) as that product times ``sqrt(x)`` (a negative exponent as
    ``1.0/(...)``).  Each multiplication is correctly rounded, so the value is
    within about |n|/2 ulp of the correctly rounded power (pow is within 1 ulp).
    """

    if TYPE_CHECKING:  # provided by the sympy printer this is mixed into

        def parenthesize(self, item: sympy.Basic, level: int, strict: bool = False) -> str: ...

        def _print(self, expr: sympy.Basic) -> str: ...

    def _print_Pow(self, expr: sympy.Pow) -> str:
        e = expr.exp
        twice = float(2 * e) if e.is_Number else math.nan
        if not (math.isfinite(twice) and twice.is_integer() and 1 <= abs(twice) <= 2 * MAX_PRODUCT_POWER + 1):
            return super()._print_Pow(expr)  # type: ignore[misc]
        n, half = divmod(int(abs(twice)), 2)
        base = self.parenthesize(expr.base, PRECEDENCE["Mul"], strict=True)
        factors = [_squarings(base, n)] if n else []
        if half:
            factors.append(f"sqrt({self._print(expr.base)})")
        text = "*".join(factors)
        if twice < 0:
            return f"1.0/({text})" if "*" in text else f"1.0/{text}"
        return f"({text})" if "*" in text else text


def _squarings(base: str, n: int) -> str:
    """base**n (n >= 1) as a product by repeated squaring: n = 5 gives (b*b)*(b*b)*b."""
    if n == 1:
        return base
    half = _squarings(base, n // 2)
    square = f"{half}*{half}" if n // 2 == 1 else f"({half})*({half})"
    return f"{square}*{base}" if n % 2 else square
