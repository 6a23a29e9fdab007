"""Escaping and naming: flat model names, units and numbers as pdflatex-safe LaTeX.

Flat names become readable symbols: the last segment of a dotted name is the symbol, the
component path a roman subscript, shortened to the last component name wherever that is
unique in the model::

    strut.primary.p      ->  p_{\\mathrm{primary}}
    body.flange.s        ->  s_{\\mathrm{body,flange}}   (port variables keep the owner)
    gas.m_flow           ->  \\dot{m}_{\\mathrm{gas}}
    der(body.s)          ->  \\dot{s}_{\\mathrm{body}}      der(der(x)) -> \\ddot{x}
    spring.s_rel0        ->  s_{\\mathrm{rel0},\\mathrm{spring}}
    cell.alpha           ->  \\alpha_{\\mathrm{cell}}
    __rel3 (event mode)  ->  z_{3}
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = [
    "GREEK",
    "SIGNIFICANT_DIGITS",
    "LatexNamer",
    "escape_mathrm",
    "escape_text",
    "float_latex",
    "number_latex",
    "split_der",
    "texttt",
    "unit_latex",
]

GREEK = {
    "alpha",
    "beta",
    "gamma",
    "delta",
    "epsilon",
    "varepsilon",
    "zeta",
    "eta",
    "theta",
    "vartheta",
    "iota",
    "kappa",
    "lambda",
    "mu",
    "nu",
    "xi",
    "pi",
    "varpi",
    "rho",
    "varrho",
    "sigma",
    "varsigma",
    "tau",
    "upsilon",
    "phi",
    "varphi",
    "chi",
    "psi",
    "omega",
    "Gamma",
    "Delta",
    "Theta",
    "Lambda",
    "Xi",
    "Pi",
    "Sigma",
    "Upsilon",
    "Phi",
    "Psi",
    "Omega",
}
_GREEK_CAPS_AS_LATIN = {
    "Alpha": "A",
    "Beta": "B",
    "Epsilon": "E",
    "Zeta": "Z",
    "Eta": "H",
    "Iota": "I",
    "Kappa": "K",
    "Mu": "M",
    "Nu": "N",
    "Omicron": "O",
    "Rho": "P",
    "Tau": "T",
    "Chi": "X",
    "omicron": "o",
}
_DER = re.compile(r"^der\((.*)\)$")
_REL = re.compile(r"^__rel(\d+)$")
_LINE = 100  # LaTeX source characters per displayed line before a long sum is broken

# ---------------------------------------------------------------------------------------------
# escaping


_TEXT_ESCAPES = {
    "\\": r"\textbackslash{}",
    "{": r"\{",
    "}": r"\}",
    "$": r"\$",
    "&": r"\&",
    "#": r"\#",
    "%": r"\%",
    "_": r"\_",
    "^": r"\textasciicircum{}",
    "~": r"\textasciitilde{}",
    "<": r"$<$",
    ">": r"$>$",
    "|": r"$|$",
}
_UNICODE_TEXT = {
    "\u00b7": r"$\cdot$",
    "\u00d7": r"$\times$",
    "\u2212": "-",
    "\u2013": "--",
    "\u2014": "---",
    "\u2018": "`",
    "\u2019": "'",
    "\u201c": "``",
    "\u201d": "''",
    "\u00b0": r"$^\circ$",
    "\u00b5": r"$\mu$",
    "\u2026": r"\dots{}",
    "\u2264": r"$\leq$",
    "\u2265": r"$\geq$",
    "\u2248": r"$\approx$",
    "\u00b1": r"$\pm$",
    "\u221e": r"$\infty$",
    "\u2192": r"$\rightarrow$",
    "\u00a0": "~",
    "\u2202": r"$\partial$",
}


def _unicode_char(ch: str, math: bool = False) -> str:
    """pdflatex-safe replacement of one non-ASCII character."""
    if not math and ch in _UNICODE_TEXT:
        return _UNICODE_TEXT[ch]
    try:
        name = unicodedata.name(ch)
    except ValueError:
        name = ""
    m = re.match(r"GREEK (SMALL|CAPITAL) LETTER (\w+)$", name)
    if m:
        word = m.group(2).lower()
        if m.group(1) == "CAPITAL":
            word = word.capitalize()
        word = {"lamda": "lambda", "Lamda": "Lambda"}.get(word, word)
        if word in GREEK:
            return (f"\\{word} ") if math else (f"$\\{word}$")
        if word in _GREEK_CAPS_AS_LATIN:
            return _GREEK_CAPS_AS_LATIN[word]
    m = re.match(r"(SUPERSCRIPT|SUBSCRIPT) (\w+)$", name)
    if m:
        plain = unicodedata.normalize("NFKC", ch)
        if plain.isascii():
            op = "^" if m.group(1) == "SUPERSCRIPT" else "_"
            return (f"{op}{{{plain}}}") if math else (f"${op}{{{plain}}}$")
    ascii_ = unicodedata.normalize("NFKD", ch).encode("ascii", "ignore").decode()
    return ascii_ if ascii_ else "?"


def escape_text(s: object) -> str:
    """Escape a string for LaTeX text mode (descriptions, labels, names)."""
    out = []
    for ch in str(s):
        if ch in _TEXT_ESCAPES:
            out.append(_TEXT_ESCAPES[ch])
        elif ch == "\n" or ch == "\t":
            out.append(" ")
        elif not ch.isascii():
            out.append(_unicode_char(ch))
        else:
            out.append(ch)
    return "".join(out)


def escape_mathrm(s: object) -> str:
    """Escape an identifier for use inside ``\\mathrm{...}`` (math mode)."""
    out = []
    for ch in str(s):
        if ch.isascii() and (ch.isalnum() or ch in " ,.;:!?'()[]/*+-=<>|"):
            out.append({" ": r"\ ", "*": r"\ast "}.get(ch, ch))
        elif ch in "_&#%${}":
            out.append("\\" + ch)
        elif not ch.isascii():
            out.append("}" + _unicode_char(ch, math=True) + r"\mathrm{")
        else:  # \ ^ ~ and control characters
            out.append({"\\": r"\backslash ", "^": r"\hat{}", "~": r"\sim "}.get(ch, ""))
    return "".join(out)


def texttt(s: object) -> str:
    """Typewriter text of ``s``, escaped."""
    return rf"\texttt{{{escape_text(s)}}}"


def unit_latex(unit: object) -> str:
    """A unit string (``m/s^2``, ``N*s/m``, ``J/(kg*K)``, ``%``) as inline math ``$\\mathrm{...}$``."""
    unit = str(unit or "").strip()
    if not unit:
        return ""
    if unit == "1":
        return "1"
    out, i = [], 0
    while i < len(unit):
        ch = unit[i]
        if ch == "^":
            m = re.match(r"\^\s*(\(\s*-?[\d./]+\s*\)|-?[\d.]+)", unit[i:])
            if m:
                out.append("^{{{}}}".format(m.group(1).strip("() ")))
                i += m.end()
                continue
            out.append(r"\hat{}")
        elif ch == "*":
            out.append(r"\cdot ")
        elif ch == " ":
            out.append(r"\,")
        else:
            out.append(escape_mathrm(ch))
        i += 1
    return r"$\mathrm{{{}}}$".format("".join(out))


#: significant digits of every printed floating-point number
SIGNIFICANT_DIGITS = 6


def float_latex(v: float, digits: int = SIGNIFICANT_DIGITS) -> str:
    """Math-mode LaTeX of a number rounded to ``digits`` significant digits.

    Integers below 10^6 print as integers; very large or small magnitudes as
    ``m \\times 10^{e}`` (``10^{e}`` alone when the mantissa is 1)."""
    if v != v:
        return r"\mathrm{NaN}"
    if v in (float("inf"), float("-inf")):
        return r"-\infty" if v < 0 else r"\infty"
    if v == int(v) and abs(v) < 1e6:
        return str(int(v))
    s = f"{v:.{digits}g}"
    if "e" not in s:
        return s
    mant, exp = s.split("e")
    if mant in ("1", "-1"):
        return f"{'-' if mant == '-1' else ''}10^{{{int(exp)}}}"
    return rf"{mant} \times 10^{{{int(exp)}}}"


def number_latex(v: object) -> str:
    """A parameter value in inline math (text that is not a number is escaped)."""
    try:
        x = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return escape_text(v)
    if x != x:
        return "NaN"
    return f"${float_latex(x)}$"


# ---------------------------------------------------------------------------------------------
# names


def split_der(name: str) -> tuple[str, int]:
    """``der(der(x))`` → (``x``, 2)."""
    n = 0
    m = _DER.match(name)
    while m:
        name, n = m.group(1), n + 1
        m = _DER.match(name)
    return name, n


def _dots(head: str, n: int) -> str:
    if n <= 0:
        return head
    if n <= 4:
        accent = {1: "dot", 2: "ddot", 3: "dddot", 4: "ddddot"}[n]
        return rf"\{accent}{{{head}}}"
    return rf"{{{head}}}^{{({n})}}"


def _sub_part(word: str) -> str:
    if word.isdigit():
        return word
    if word in GREEK:
        return "\\" + word
    return rf"\mathrm{{{escape_mathrm(word)}}}"


def _local_form(local: str, style: int) -> tuple[str, int, list[str]]:
    """(head LaTeX, dots, [subscript parts]) of a local name.

    style 0: pretty (``m_flow`` → ṁ, ``k1`` → k₁), 1: literal (no ``_flow`` dot),
    2: the whole local name upright (last resort against collisions)."""
    if style >= 2 or not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", local):
        return rf"\mathit{{{escape_mathrm(local)}}}", 0, []
    parts = [p for p in local.split("_") if p]
    head, tail = parts[0], parts[1:]
    dots = 0
    if style == 0 and tail and tail[0] == "flow":
        dots, tail = 1, tail[1:]
    m = re.match(r"^([A-Za-z]+?)(\d+)$", head)
    if m and (len(m.group(1)) == 1 or m.group(1) in GREEK):
        head, tail = m.group(1), [m.group(2)] + tail
    if head in GREEK:
        head_tex = "\\" + head
    elif head in _GREEK_CAPS_AS_LATIN:
        head_tex = _GREEK_CAPS_AS_LATIN[head]
    elif len(head) == 1:
        head_tex = head
    else:
        head_tex = rf"\mathit{{{escape_mathrm(head)}}}"
    return head_tex, dots, [_sub_part(w) for w in tail]


class LatexNamer:
    """Readable, collision-free LaTeX for every flat name of a model.

    ``names``: flat variable/parameter/mode names; ``ports``: the subset that are
    port variables (they keep at least owner and port in the subscript);
    ``der_orders``: name → highest derivative order that occurs.
    """

    def __init__(
        self, names: Iterable[str], ports: Iterable[str] = (), der_orders: Mapping[str, int] | None = None
    ) -> None:
        der_orders = dict(der_orders or {})
        ports = set(ports)
        self.entries: dict[str, dict[str, Any]] = {}
        for n in dict.fromkeys(names):
            segs = n.split(".")
            path, local = tuple(segs[:-1]), segs[-1]
            kmin = min(2 if n in ports else 1, len(path))
            self.entries[n] = {
                "path": path,
                "local": local,
                "k": kmin,
                "style": 0,
                "orders": range(der_orders.get(n, 0) + 1),
            }
        self._resolve_local()
        self._resolve_paths()
        self.mapping: dict[str, str] = {}
        for n, e in self.entries.items():
            for order in e["orders"]:
                self.mapping[self.der_name(n, order)] = self._render(e, order)

    @staticmethod
    def der_name(n: str, order: int) -> str:
        for _ in range(order):
            n = f"der({n})"
        return n

    def _render(self, e: dict, order: int = 0, k: int | None = None) -> str:
        head, dots, sub = _local_form(e["local"], e["style"])
        k = e["k"] if k is None else k
        path = e["path"][len(e["path"]) - k :] if k else ()
        if path:
            sub = sub + [r"\mathrm{{{}}}".format(",".join(escape_mathrm(p) for p in path))]
        tex = _dots(head, dots + order)
        return tex + ("_{{{}}}".format(",".join(sub)) if sub else "")

    def _resolve_local(self) -> None:
        """Within one component two local names must not look alike (der(m) vs m_flow)."""
        by_path: dict[tuple, list[str]] = {}
        for n, e in self.entries.items():
            by_path.setdefault(e["path"], []).append(n)
        for names in by_path.values():
            for _ in range(3):
                seen: dict[str, set[str]] = {}
                for n in names:
                    e = self.entries[n]
                    for order in e["orders"]:
                        seen.setdefault(self._render(e, order, k=0), set()).add(n)
                clash = set().union(*[g for g in seen.values() if len(g) > 1]) if seen else set()
                if not clash:
                    break
                for n in clash:
                    e = self.entries[n]
                    head0 = _local_form(e["local"], 0)
                    head1 = _local_form(e["local"], 1)
                    # bump the one whose pretty form is special first; then everybody involved
                    if e["style"] == 0 and head0 != head1:
                        e["style"] = 1
                    elif e["style"] == 1 or all(
                        _local_form(self.entries[m]["local"], 0) == _local_form(self.entries[m]["local"], 1)
                        for m in clash
                    ):
                        e["style"] = 2

    def _resolve_paths(self) -> None:
        """Lengthen subscripts (more path segments) only where two names collide."""
        for _ in range(1 + sum(len(e["path"]) for e in self.entries.values())):
            seen: dict[str, set[str]] = {}
            for n, e in self.entries.items():
                for order in e["orders"]:
                    seen.setdefault(self._render(e, order), set()).add(n)
            groups = [g for g in seen.values() if len(g) > 1]
            if not groups:
                return
            bump = {n for g in groups for n in g if self.entries[n]["k"] < len(self.entries[n]["path"])}
            if not bump:
                break
            for n in bump:
                self.entries[n]["k"] += 1
        # last resort (should not happen): spell out the full name
        seen2: dict[str, list[str]] = {}
        for n, e in self.entries.items():
            seen2.setdefault(self._render(e), []).append(n)
        for group in seen2.values():
            if len(group) > 1:
                for n in group:
                    self.entries[n]["local"] = n.replace(".", "_")
                    self.entries[n]["style"], self.entries[n]["path"], self.entries[n]["k"] = 2, (), 0

    def name(self, name: str) -> str:
        """LaTeX of a flat name, a derivative name ``der(x)`` or a mode ``__relK``."""
        if name in self.mapping:
            return self.mapping[name]
        base, order = split_der(name)
        if order and base in self.entries:
            return self._render(self.entries[base], order)
        m = _REL.match(name)
        if m:
            return f"z_{{{m.group(1)}}}"
        if name == "t":
            return "t"
        if order:
            return _dots(rf"\mathit{{{escape_mathrm(base)}}}", order)
        return rf"\mathit{{{escape_mathrm(name)}}}"
