"""Fitting equations to the page: a width estimate of LaTeX math and a line breaker.

``tex_width`` estimates the typeset width of a math string in em (10 pt Computer Modern:
a letter ≈ 0.5 em, scripts at 70 %, a fraction as wide as its wider part, ``cases`` and
``array`` as their widest row).  ``Breaker`` cuts an expression into lines no wider than a
budget: a sum at its top-level ``+``/``−``, a product between factors (``·`` starts the next
line), a long factor, function argument or power base inside ``\\Bigl( … \\Bigr)`` (sized
delimiters need no partner on the same line), a ``Piecewise`` into ``cases`` whose long values
and conditions are stacked in ``array``s, a condition at its top-level ∧/∨.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import sympy
from sympy.core.relational import Relational

from .printer import Printer, piecewise_pieces, tidy

__all__ = [
    "EQUATION_WIDTH",
    "PREAMBLE_MACROS",
    "Breaker",
    "Row",
    "align_block",
    "chain",
    "seed_references",
    "tex_width",
]

_TOKEN = re.compile(r"\\[A-Za-z]+|\\.|\s+|.", re.S)
_SCRIPT = 0.78  # scripts are set at 7 pt, but their roman letters are wider than italic ones
_ZERO_WIDTH = {"left", "right", "Bigl", "Bigr", "bigl", "bigr", "Big", "big", "biggl", "biggr", "displaystyle"}
_SPACES = {
    "quad": 1.0,
    "qquad": 2.0,
    ",": 0.17,
    ":": 0.22,
    ";": 0.28,
    " ": 0.33,
    "!": -0.17,
    "\\": 0.0,
    "notag": 0.0,
    "nonumber": 0.0,
}
_OPERATORS = {"cdot": 0.8, "times": 1.2, "wedge": 1.2, "vee": 1.2, "leq": 1.3, "geq": 1.3, "neq": 1.3, "neg": 0.9}
_ONE_GROUP = {"mathrm", "mathit", "mathbf", "text", "operatorname", "texttt", "dot", "ddot", "dddot", "ddddot", "hat"}
_SKIP_GROUP = {"tag", "label", "eqdesc", "hbox"}
_NAMED_FUNCTIONS = {"log", "ln", "exp", "sin", "cos", "tan", "sinh", "cosh", "tanh", "min", "max", "arctan", "sgn"}
_CHAR = {"+": 1.2, "-": 1.2, "=": 1.3, "<": 1.3, ">": 1.3, ",": 0.45, ".": 0.3, "'": 0.3, "/": 0.5, "|": 0.3}


class _Measure:
    """Recursive-descent width of a token list."""

    def __init__(self, tex: str):
        self.tokens = [t for t in _TOKEN.findall(tex) if not t.isspace()]
        self.i = 0

    def next(self) -> str:
        tok = self.tokens[self.i] if self.i < len(self.tokens) else ""
        self.i += 1
        return tok

    def atom(self) -> float:
        """Width of the next atom: a group, a command with its arguments, or a character."""
        tok = self.next()
        if tok == "{":
            return self.sequence("}")
        if tok.startswith("\\"):
            return self.command(tok[1:])
        return _char_width(tok)

    def sequence(self, stop: str, cells: bool = False) -> float:
        width, prev_script = 0.0, 0.0
        while self.i < len(self.tokens):
            tok = self.tokens[self.i]
            if tok == stop or (cells and tok in ("&", "\\\\", "\\end")):
                if tok == stop:
                    self.i += 1
                return width
            if tok in ("^", "_"):
                self.i += 1
                w = _SCRIPT * self.atom()
                width += max(0.0, w - prev_script)  # sub- and superscript stack: the wider counts
                prev_script = w
                continue
            prev_script = 0.0
            width += self.atom()
        return width

    def command(self, name: str) -> float:
        if name in _ZERO_WIDTH:
            return 0.0 if self.next() == "." else 0.45
        if name in _SPACES:
            return _SPACES[name]
        if name in _OPERATORS:
            return _OPERATORS[name]
        if name == "frac":
            return max(self.atom(), self.atom()) + 0.3
        if name == "sqrt":
            return self.atom() + 1.0
        if name == "begin":
            return self.environment()
        if name in _ONE_GROUP:
            return self.atom()
        if name in _SKIP_GROUP:
            self.atom()
            return 0.0
        if name in _NAMED_FUNCTIONS:
            return 0.5 * len(name) + 0.17
        return 0.6  # a Greek letter or symbol

    def environment(self) -> float:
        """cases / array / aligned: the widest row, columns side by side."""
        env = "".join(self.tokens[self.i + 1 : self.tokens.index("}", self.i)])
        self.i = self.tokens.index("}", self.i) + 1
        if self.i < len(self.tokens) and self.tokens[self.i] == "[":  # [t] placement
            self.i = self.tokens.index("]", self.i) + 1
        if env == "array":
            self.atom()  # column specification
        rows, cells = [], [0.0]
        while self.i < len(self.tokens):
            cells[-1] += self.sequence("", cells=True)
            tok = self.next()
            if tok == "&":
                cells.append(0.0)
            elif tok == "\\\\":
                rows.append(cells)
                cells = [0.0]
            else:  # \end{env}
                self.atom()
                break
        rows.append(cells)
        ncol = max(len(r) for r in rows)
        col = [max((r[k] for r in rows if k < len(r)), default=0.0) for k in range(ncol)]
        return sum(col) + 1.0 * (ncol - 1) + (1.2 if env == "cases" else 0.0)


def _char_width(tok: str) -> float:
    if tok in _CHAR:
        return _CHAR[tok]
    if tok in "()[]":
        return 0.4
    if tok.isupper():
        return 0.72
    return 0.5


def tex_width(tex: str) -> float:
    """Estimated typeset width [em] of a LaTeX math string at 10 pt."""
    return _Measure(tex).sequence("")


def _wrap(lines: list[str], left: str = r"\Bigl(", right: str = r"\Bigr)") -> list[str]:
    out = list(lines)
    out[0] = left + out[0]
    out[-1] = out[-1] + right
    return out


def _sized(tex: str) -> str:
    """``\\left(``/``\\right)`` as sized delimiters, which may sit on different lines."""
    return tex.replace(r"\left(", r"\Bigl(").replace(r"\right)", r"\Bigr)")


class Breaker:
    """Cuts expressions into lines of at most a given width [em]."""

    def __init__(self, printer: Printer):
        self.p = printer

    def tex(self, expr: Any) -> str:
        return self.p._print(expr)

    def fit(self, expr: Any, budget: float) -> list[str]:
        """Lines of ``expr``; continuation lines begin with their operator (``+``, ``−``, ``·``)."""
        tex = self.tex(expr)
        if tex_width(tex) <= budget or not isinstance(expr, sympy.Basic) or not expr.args:
            return [tex]
        if isinstance(expr, sympy.Add):
            return self._sum(expr, budget)
        if isinstance(expr, sympy.Mul) or (isinstance(expr, sympy.Pow) and expr.exp.is_negative):
            return self._product(expr, budget)
        if isinstance(expr, sympy.Piecewise):
            return [self.piecewise(expr, budget)]
        if isinstance(expr, sympy.Equality):
            left = self.tex(expr.lhs)
            if tex_width(left) <= 0.3 * budget:  # a short left side stays in front
                right = self.fit(expr.rhs, budget - tex_width(left) - 1.3)
                return [f"{left} = {right[0]}"] + right[1:]
            right = self.fit(expr.rhs, budget - 1.5)
            return self.fit(expr.lhs, budget) + ["= " + right[0]] + right[1:]
        if isinstance(expr, sympy.Pow):
            return self._power(expr, budget)
        if isinstance(expr, sympy.Function):
            return self._function(expr, budget)
        return [tex]

    def _sum(self, expr: sympy.Add, budget: float) -> list[str]:
        pieces = []
        for k, term in enumerate(self.p._as_ordered_terms(expr, order=None)):
            negative = term.could_extract_minus_sign()
            body = -term if negative else term
            sign = "- " if negative else ("" if k == 0 else "+ ")
            lines = self.fit(body, budget - 1.5)
            if isinstance(body, sympy.Add):  # -(a + b) printed as one term
                lines = _wrap(lines, r"\left(", r"\right)") if len(lines) == 1 else _wrap(lines)
            pieces.extend(_pieces([sign + lines[0]] + lines[1:]))
        return _pack(pieces, budget)

    def _product(self, expr: Any, budget: float) -> list[str]:
        if expr.could_extract_minus_sign():
            lines = self.fit(-expr, budget - 1.0)
            return ["- " + lines[0]] + lines[1:]
        num, den = sympy.fraction(expr, exact=True)
        if den == 1:
            return self._factors(expr, budget)
        den_tex = self.tex(den)
        if tex_width(den_tex) <= 0.4 * budget:
            head = rf"\frac{{1}}{{{den_tex}}}"
            lines = self._factors(num, budget - tex_width(head)) if num != 1 else ["1"]
            return [head + " " + lines[0]] + lines[1:]
        top = _wrap(self.fit(num, budget - 1.0)) if num != 1 else ["1"]
        bottom = _wrap(self.fit(den, budget - 2.0))
        return top + [r"\Bigl/ " + bottom[0]] + bottom[1:]

    def _factors(self, expr: Any, budget: float) -> list[str]:
        pieces = []
        for f in sympy.Mul.make_args(expr) if isinstance(expr, sympy.Mul) else [expr]:
            tex = self.tex(f)
            if isinstance(f, sympy.Add):
                tex = rf"\left({tex}\right)"
            if tex_width(tex) <= budget - 1.0:
                pieces.append((tex, False))
                continue
            lines = self.fit(f, budget - 1.5)
            pieces.extend(_pieces(_wrap(lines) if isinstance(f, sympy.Add) else lines))
        return _pack(pieces, budget, lead=r"\cdot")

    def _power(self, expr: sympy.Pow, budget: float) -> list[str]:
        exp_tex = self.tex(expr.exp)
        lines = _wrap(self.fit(expr.base, budget - 1.0 - 0.7 * tex_width(exp_tex)))
        lines[-1] += f"^{{{exp_tex}}}"
        return lines

    def _function(self, expr: Any, budget: float) -> list[str]:
        """``name\\Bigl(arg, … \\Bigr)`` with long arguments broken."""
        if isinstance(expr, sympy.exp):
            head, tail = r"\exp\Bigl(", r"\Bigr)"
        else:
            marks = [sympy.Symbol(f"__arg{k}") for k in range(len(expr.args))]
            template = _sized(self.tex(expr.func(*marks)))
            first, last = (self.tex(m) for m in (marks[0], marks[-1]))
            if first not in template or last not in template:
                return [self.tex(expr)]
            head, tail = template.split(first, 1)[0], template.rsplit(last, 1)[1]
            if head.count("{") != head.count("}"):  # the arguments sit inside a group
                head, tail = rf"\operatorname{{{expr.func.__name__}}}\Bigl(", r"\Bigr)"
        pieces = []
        for k, arg in enumerate(expr.args):
            lines = self.fit(arg, budget - 2.0)
            if k < len(expr.args) - 1:
                lines[-1] += ","
            pieces.extend(_pieces(lines))
        return _wrap(_pack(pieces, budget - 1.0), head, tail)

    def logic(self, cond: Any, budget: float) -> list[str]:
        """A condition broken at its top-level ∧/∨ (the operator starts the next line)."""
        tex = self.p.logic(cond)
        if tex_width(tex) <= budget:
            return [tex]
        parts, op = self.p.logic_parts(cond)
        if len(parts) < 2:
            return [tex]
        return _pack([(parts[0], False)] + [(f"{op} {x}", False) for x in parts[1:]], budget)

    def piecewise(self, expr: sympy.Piecewise, budget: float) -> str:
        """``cases`` fitted into ``budget``: values and conditions side by side when they fit,
        each stacked in an ``array`` when long, a condition under its value when both are long."""
        pieces = piecewise_pieces(expr)
        values = [self.tex(v) for v, _ in pieces]
        conds = [self.p.condition(c) for _, c in pieces]
        wv, wc = max(map(tex_width, values)), max(map(tex_width, conds))
        side = wv + wc + 2.2 <= budget
        cond_budget = min(wc, 0.45 * budget)
        value_budget = budget - 1.2 if not side else min(wv, budget - cond_budget - 2.2)
        rows = []
        for (v, c), ctex in zip(pieces, conds, strict=True):
            vtex = _stack(self.fit(v, value_budget))
            if c is sympy.true:
                clines = [ctex]
            else:
                clines = self.logic(c, cond_budget - 1.0 if side else budget - 3.0)
                clines[0] = r"\text{if } " + clines[0]
            ctex = _stack(clines)
            if side or (c is sympy.true and tex_width(vtex) + tex_width(ctex) + 2.2 <= budget):
                rows.append(f"{vtex} & {ctex}")
            else:
                rows.append(rf"{vtex} \\ \qquad {ctex}")
        return r"\begin{cases} " + r" \\ ".join(rows) + r" \end{cases}"

    def relation(self, rel: Relational, budget: float) -> list[str]:
        """Lines of a relational: its left side broken, the relation and right side on the last line."""
        ops = {sympy.StrictGreaterThan: ">", sympy.GreaterThan: r"\geq", sympy.StrictLessThan: "<"}
        op = ops.get(type(rel), r"\leq")
        lines = self.fit(rel.lhs, budget - 3.0)
        lines[-1] += f" {op} {self.tex(rel.rhs)}"
        return lines


def chain(texs: list[str], budget: float, op: str = "=") -> list[str]:
    """``a = b = c …`` in lines of at most ``budget`` [em], each next line starting with ``op``."""
    return _pack([(texs[0], False)] + [(f"{op} {t}", False) for t in texs[1:]], budget)


def _stack(lines: list[str]) -> str:
    if len(lines) == 1:
        return lines[0]
    body = r" \\ \quad ".join(lines)
    return r"\begin{array}[t]{@{}l@{}}" + body + r"\end{array}"


def _pieces(lines: list[str]) -> list[tuple[str, bool]]:
    """The lines of a broken sub-expression as pieces: all but the first continue it."""
    return [(line, k > 0) for k, line in enumerate(lines)]


def _pack(pieces: list[tuple[str, bool]], budget: float, lead: str = "") -> list[str]:
    """Greedy line filling.  A piece is (LaTeX, continuation); pieces on one line are joined by a
    space; a new line starts with ``lead`` (``\\cdot`` between factors) unless the piece continues
    a broken sub-expression or already begins with its operator."""
    lines: list[str] = []
    cur = ""
    for tex, continuation in pieces:
        if cur and tex_width(cur + " " + tex) > budget:
            lines.append(cur)
            own_operator = continuation or not lead or tex[:1] in "+-" or tex.startswith(r"\Bigl/")
            cur = tex if own_operator else f"{lead} {tex}"
        else:
            cur = f"{cur} {tex}" if cur else tex
    lines.append(cur)
    return lines


# ---------------------------------------------------------------------------------------------
# numbered equation blocks

#: [em] widest equation row: A4 text width with 2 cm margins (48 em at 10 pt) less the number.
#: On the shipped strut the estimate errs wide by about 10 %: rows first overflow at 51 em.
EQUATION_WIDTH = 45.0
#: a left-hand side wider than this share of a row sits on its own line, unless the whole
#: equation fits on one row and its left side is narrower than the second share
_SHORT_LHS, _LONG_LHS = 0.4, 0.6

#: the macro of equation descriptions, for a document's preamble
PREAMBLE_MACROS = (
    r"\newcommand{\eqdesc}[1]{\noalign{\vskip 1pt\hbox to \displaywidth{\parbox{\displaywidth}"
    r"{\footnotesize\itshape\raggedright #1}\hss}\vskip 1pt}}"
)

_SEED = re.compile(r"\beq(?:s?\.|uations?)\s*(\d+(?:\s*[\u2013\-,]\s*\d+)*)", re.I)


def seed_references(text: str) -> list[str]:
    """Seed-paper equation numbers cited in ``text`` (``eq. 16–25``, ``eq. 8``), in order, as LaTeX
    (ranges with an en dash, ``16--25``)."""
    refs = [re.sub(r"\s*[\u2013\-]+\s*", "--", m.group(1).strip()) for m in _SEED.finditer(text or "")]
    return list(dict.fromkeys(refs))


@dataclass
class Row:
    """One equation ``lhs = rhs``; ``lhs`` may be ready LaTeX, or a list of LaTeX terms that are
    all equal (``a = b = c``, broken at ``=`` when long); ``rhs`` None: ``lhs`` is the whole
    statement (a ``Piecewise`` of equations); ``note``: its description (LaTeX)."""

    lhs: Any
    rhs: Any
    note: str = ""


def align_block(rows: list[Row], breaker: Breaker, width: float = EQUATION_WIDTH) -> str:
    """A numbered ``align`` of ``rows``, each described and broken to ``width`` [em].

    A left-hand side sits in the left column when it is short or the whole equation fits on
    one row; a longer one gets rows of its own above ``= …``."""
    if not rows:
        return ""
    rows = [Row(tidy(r.lhs), tidy(r.rhs), r.note) for r in rows]
    lhs_tex = [_lhs_tex(r.lhs, breaker) for r in rows]
    left = [_fits_left(lt, r, breaker, width) for lt, r in zip(lhs_tex, rows, strict=True)]
    column = max((tex_width(t) for t, ok in zip(lhs_tex, left, strict=True) if ok), default=0.0)
    entries = []
    for row, lt, ok in zip(rows, lhs_tex, left, strict=True):
        lines = _equation_lines(row, lt, ok, breaker, width - column - 2.5)
        note = rf"\eqdesc{{{row.note}}}" + "\n" if row.note else ""
        entries.append(note + " \\notag \\\\\n".join(lines))
    return "\\begin{align}\n" + " \\\\\n".join(entries) + "\n\\end{align}\n"


def _lhs_tex(lhs: Any, breaker: Breaker) -> str:
    if isinstance(lhs, list):
        return " = ".join(lhs)
    return lhs if isinstance(lhs, str) else breaker.tex(lhs)


def _fits_left(lt: str, row: Row, breaker: Breaker, width: float) -> bool:
    if row.rhs is None:
        return False
    w = tex_width(lt)
    return w <= _SHORT_LHS * width or (w <= _LONG_LHS * width and w + 1.3 + tex_width(breaker.tex(row.rhs)) <= width)


def _equation_lines(row: Row, lt: str, left: bool, breaker: Breaker, rhs_budget: float) -> list[str]:
    if row.rhs is None:  # a statement of its own (equations per mode), set at the alignment point
        return [f"&{x}" for x in breaker.fit(row.lhs, rhs_budget + 1.5)]
    rl = breaker.fit(row.rhs, rhs_budget)
    rhs = [rf"&\quad {x}" for x in rl[1:]]
    if left:
        return [f"{lt} &= {rl[0]}"] + rhs
    if isinstance(row.lhs, (str, list)):
        ll = chain(row.lhs, rhs_budget + 1.5) if isinstance(row.lhs, list) else [row.lhs]
    else:
        ll = breaker.fit(row.lhs, rhs_budget + 1.5)
    return [f"&{ll[0]}"] + [rf"&\quad {x}" for x in ll[1:]] + [f"&= {rl[0]}"] + rhs
