"""LaTeX export: the flattened equations or the reduced (sorted, solved) system.

``to_latex(model, flat=False, document=False)`` is what ``CompiledModel.latex()``
calls.  Flat names become readable symbols: the last segment of a dotted name
is the symbol, the component path a roman subscript, shortened to the last
component name wherever that is unique in the model::

    strut.primary.p      ->  p_{\\mathrm{primary}}
    body.flange.s        ->  s_{\\mathrm{body,flange}}   (port variables keep the owner)
    gas.m_flow           ->  \\dot{m}_{\\mathrm{gas}}
    der(body.s)          ->  \\dot{s}_{\\mathrm{body}}      der(der(x)) -> \\ddot{x}
    spring.s_rel0        ->  s_{\\mathrm{rel0},\\mathrm{spring}}
    cell.alpha           ->  \\alpha_{\\mathrm{cell}}
    __rel3 (event mode)  ->  z_{3}

A fragment (``document=False``) needs ``\\usepackage{amsmath,amssymb,longtable}``
in the including document; ``document=True`` returns a complete article that
pdflatex compiles with the Debian packages texlive-latex-base (article,
amsmath, longtable, geometry) and texlive-base (amssymb).
"""

from __future__ import annotations

import re
import unicodedata

import sympy
from sympy.core.function import UndefinedFunction
from sympy.printing.latex import LatexPrinter

from .symbols import der

__all__ = ["to_latex", "latex_names", "LatexNamer"]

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
    "<": r"\textless{}",
    ">": r"\textgreater{}",
    "|": r"\textbar{}",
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


def _unicode_char(ch, math=False):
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
            return ("\\%s " % word) if math else ("$\\%s$" % word)
        if word in _GREEK_CAPS_AS_LATIN:
            return _GREEK_CAPS_AS_LATIN[word]
    m = re.match(r"(SUPERSCRIPT|SUBSCRIPT) (\w+)$", name)
    if m:
        plain = unicodedata.normalize("NFKC", ch)
        if plain.isascii():
            op = "^" if m.group(1) == "SUPERSCRIPT" else "_"
            return ("%s{%s}" % (op, plain)) if math else ("$%s{%s}$" % (op, plain))
    ascii_ = unicodedata.normalize("NFKD", ch).encode("ascii", "ignore").decode()
    return ascii_ if ascii_ else "?"


def escape_text(s) -> str:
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


def _escape_mathrm(s) -> str:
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


def _tt(s) -> str:
    return r"\texttt{%s}" % escape_text(s)


def unit_latex(unit) -> str:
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
                out.append("^{%s}" % m.group(1).strip("() "))
                i += m.end()
                continue
            out.append(r"\hat{}")
        elif ch == "*":
            out.append(r"\cdot ")
        elif ch == " ":
            out.append(r"\,")
        else:
            out.append(_escape_mathrm(ch))
        i += 1
    return r"$\mathrm{%s}$" % "".join(out)


def _number(v) -> str:
    """A parameter value in inline math."""
    try:
        v = float(v)
    except (TypeError, ValueError):
        return escape_text(v)
    if v != v:
        return "NaN"
    if v in (float("inf"), float("-inf")):
        return r"$%s\infty$" % ("-" if v < 0 else "")
    if v == int(v) and abs(v) < 1e6:
        return "$%d$" % int(v)
    s = "%.6g" % v
    if "e" in s:
        mant, exp = s.split("e")
        return r"$%s \times 10^{%d}$" % (mant, int(exp))
    return "$%s$" % s


# ---------------------------------------------------------------------------------------------
# names


def _split_der(name):
    """``der(der(x))`` → (``x``, 2)."""
    n = 0
    m = _DER.match(name)
    while m:
        name, n = m.group(1), n + 1
        m = _DER.match(name)
    return name, n


def _dots(head, n):
    if n <= 0:
        return head
    if n <= 4:
        return r"\%s{%s}" % ({1: "dot", 2: "ddot", 3: "dddot", 4: "ddddot"}[n], head)
    return r"{%s}^{(%d)}" % (head, n)


def _sub_part(word):
    if word.isdigit():
        return word
    if word in GREEK:
        return "\\" + word
    return r"\mathrm{%s}" % _escape_mathrm(word)


def _local_form(local, style):
    """(head LaTeX, dots, [subscript parts]) of a local name.

    style 0: pretty (``m_flow`` → ṁ, ``k1`` → k₁), 1: literal (no ``_flow`` dot),
    2: the whole local name upright (last resort against collisions)."""
    if style >= 2 or not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", local):
        return r"\mathit{%s}" % _escape_mathrm(local), 0, []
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
        head_tex = r"\mathit{%s}" % _escape_mathrm(head)
    return head_tex, dots, [_sub_part(w) for w in tail]


class LatexNamer:
    """Readable, collision-free LaTeX for every flat name of a model.

    ``names``: flat variable/parameter/mode names; ``ports``: the subset that are
    port variables (they keep at least owner and port in the subscript);
    ``der_orders``: name → highest derivative order that occurs.
    """

    def __init__(self, names, ports=(), der_orders=None):
        der_orders = dict(der_orders or {})
        ports = set(ports)
        self.entries = {}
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
        self.mapping = {}
        for n, e in self.entries.items():
            for order in e["orders"]:
                self.mapping[self._der_name(n, order)] = self._render(e, order)

    @staticmethod
    def _der_name(n, order):
        for _ in range(order):
            n = f"der({n})"
        return n

    def _render(self, e, order=0, k=None):
        head, dots, sub = _local_form(e["local"], e["style"])
        k = e["k"] if k is None else k
        path = e["path"][len(e["path"]) - k :] if k else ()
        if path:
            sub = sub + [r"\mathrm{%s}" % ",".join(_escape_mathrm(p) for p in path)]
        tex = _dots(head, dots + order)
        return tex + ("_{%s}" % ",".join(sub) if sub else "")

    def _resolve_local(self):
        """Within one component two local names must not look alike (der(m) vs m_flow)."""
        by_path = {}
        for n, e in self.entries.items():
            by_path.setdefault(e["path"], []).append(n)
        for names in by_path.values():
            for _ in range(3):
                seen = {}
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

    def _resolve_paths(self):
        """Lengthen subscripts (more path segments) only where two names collide."""
        for _ in range(1 + sum(len(e["path"]) for e in self.entries.values())):
            seen = {}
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
        seen = {}
        for n, e in self.entries.items():
            seen.setdefault(self._render(e), []).append(n)
        for group in seen.values():
            if len(group) > 1:
                for n in group:
                    self.entries[n]["local"] = n.replace(".", "_")
                    self.entries[n]["style"], self.entries[n]["path"], self.entries[n]["k"] = 2, (), 0

    def name(self, name: str) -> str:
        """LaTeX of a flat name, a derivative name ``der(x)`` or a mode ``__relK``."""
        if name in self.mapping:
            return self.mapping[name]
        base, order = _split_der(name)
        if order and base in self.entries:
            return self._render(self.entries[base], order)
        m = _REL.match(name)
        if m:
            return "z_{%s}" % m.group(1)
        if name == "t":
            return "t"
        if order:
            return _dots(r"\mathit{%s}" % _escape_mathrm(base), order)
        return r"\mathit{%s}" % _escape_mathrm(name)


class _Printer(LatexPrinter):
    """sympy's LaTeX printer with bondsim names, der() and signal functions."""

    def __init__(self, namer: LatexNamer, **settings):
        super().__init__(settings)
        self.namer = namer

    def _print(self, expr, **kwargs):
        if isinstance(expr, der):  # before der._latex, which would put the dot over the subscript
            return self._print_der(expr, kwargs.get("exp"))
        return super()._print(expr, **kwargs)

    def _print_Symbol(self, expr, style="plain"):
        return self.namer.name(expr.name)

    _print_Dummy = _print_Symbol

    def _print_der(self, expr, exp=None):
        inner, n = expr, 0
        while isinstance(inner, der):
            inner, n = inner.args[0], n + 1
        if isinstance(inner, sympy.Symbol):
            tex = self.namer.name(LatexNamer._der_name(inner.name, n))
        else:
            tex = (
                r"\frac{d^{%d}}{dt^{%d}}\left(%s\right)" % (n, n, self._print(inner))
                if n > 1
                else r"\frac{d}{dt}\left(%s\right)" % self._print(inner)
            )
        return r"\left(%s\right)^{%s}" % (tex, exp) if exp is not None else tex

    def _print_Function(self, expr, exp=None):
        func = expr.func
        if hasattr(func, "bondsim_unit") or hasattr(func, "_imp_") or isinstance(func, UndefinedFunction):
            name, n = func.__name__, 0
            while True:
                if name.endswith("_dd") and len(name) > 3:
                    name, n = name[:-3], n + 2
                elif name.endswith("_d") and len(name) > 2:
                    name, n = name[:-2], n + 1
                else:
                    break
            if not hasattr(func, "bondsim_unit"):  # not a bondsim signal: the suffix was part of the name
                name, n = func.__name__, 0
            primes = "'" * n if n <= 3 else "^{(%d)}" % n
            args = ", ".join(self._print(a) for a in expr.args)
            tex = r"\mathrm{%s}%s\left(%s\right)" % (_escape_mathrm(name), primes, args)
            return r"\left(%s\right)^{%s}" % (tex, exp) if exp is not None else tex
        return super()._print_Function(expr, exp)


# ---------------------------------------------------------------------------------------------
# model access


def _parts(model):
    """(flat, reduced or None) from a CompiledModel, ReducedModel or FlatModel."""
    reduced = getattr(model, "reduced", None)
    if reduced is None and hasattr(model, "sequence") and hasattr(model, "flat"):
        reduced = model
    flat = getattr(model, "flat", None) or (reduced.flat if reduced is not None else None)
    if flat is None and hasattr(model, "equations") and hasattr(model, "variables"):
        flat = model
    if flat is None:
        raise TypeError(f"to_latex() needs a CompiledModel, ReducedModel or FlatModel, got {type(model).__name__}")
    return flat, reduced


def _port_names(flat):
    out = set()
    for comp in flat.components.values():
        for p in comp.ports.values():
            prefix = f"{comp.path}.{p.name}" if comp.path else p.name
            out |= {f"{prefix}.{p.domain.across}", f"{prefix}.{p.domain.through}"}
    return out


def _reduced_exprs(reduced):
    from .structure import TornBlock

    exprs = []
    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            exprs += list(item.tears) + [a.var for a in item.assigns] + [a.expr for a in item.assigns]
            exprs += list(item.residuals)
        else:
            exprs += [item.var, item.expr]
    exprs += list(reduced.observables) + list(reduced.observables.values())
    exprs += list(reduced.states) + list(reduced.derivatives.values())
    exprs += [r.indicator for r in reduced.relations] + [e.indicator for e in reduced.events]
    exprs += [sympy.Symbol(d) for d in reduced.dummies]
    return exprs


def _der_orders(exprs):
    orders = {}
    for e in exprs:
        if not isinstance(e, sympy.Basic):
            continue
        for s in e.free_symbols:
            base, n = _split_der(s.name)
            if n:
                orders[base] = max(orders.get(base, 0), n)
        for d in e.atoms(der):
            inner, n = d, 0
            while isinstance(inner, der):
                inner, n = inner.args[0], n + 1
            if isinstance(inner, sympy.Symbol):
                orders[inner.name] = max(orders.get(inner.name, 0), n)
    return orders


def _namer(flat, reduced):
    exprs = [x for eq in list(flat.equations) + list(flat.initial_equations) for x in (eq.lhs, eq.rhs)]
    exprs += [ev.indicator for ev in flat.events]
    if reduced is not None:
        exprs += _reduced_exprs(reduced)
    names = list(flat.variables) + list(flat.parameters) + list(flat.modes)
    return LatexNamer(names, _port_names(flat), _der_orders(exprs))


def latex_names(model) -> dict:
    """Flat name (and ``der(...)`` name) → LaTeX symbol, as ``to_latex`` prints them."""
    flat, reduced = _parts(model)
    return dict(_namer(flat, reduced).mapping)


# ---------------------------------------------------------------------------------------------
# rendering helpers


def _terms(p, expr):
    """LaTeX of the top-level terms of a sum, each with its sign (``+ a``, ``- b``)."""
    out = []
    for term in p._as_ordered_terms(expr, order=None):
        s = p._print(term)
        if s.startswith("-"):
            out.append(("-", s[1:].lstrip()))
        else:
            out.append(("+", s))
    return out


def _rows(p, lhs, rhs, tag=None):
    """align* rows of ``lhs = rhs``; a long sum on the right is broken over several lines."""
    if rhs == 0 and isinstance(lhs, sympy.Add) and len(p._print(lhs)) > _LINE:
        lhs, rhs = sympy.Integer(0), lhs
    lt = lhs if isinstance(lhs, str) else p._print(lhs)
    rt = p._print(rhs)
    tag_tex = r" \tag*{\small %s}" % escape_text(tag) if tag else ""
    if len(rt) <= _LINE or not isinstance(rhs, sympy.Add):
        return [f"{lt} &= {rt}{tag_tex}"]
    lines, cur = [], ""
    for k, (sign, s) in enumerate(_terms(p, rhs)):
        piece = (("-" + s) if sign == "-" else s) if k == 0 else f" {sign} {s}"
        if cur and len(cur) + len(piece) > _LINE:
            lines.append(cur)
            cur = piece.lstrip()
        else:
            cur += piece
    lines.append(cur)
    rows = [f"{lt} &= {lines[0]}{tag_tex}"]
    rows += [r"&\quad %s" % ln for ln in lines[1:]]
    return rows


def _align(rows):
    if not rows:
        return ""
    return "\\begin{align*}\n" + " \\\\\n".join(rows) + "\n\\end{align*}\n"


def _origin_heading(origin, kind=r"\paragraph"):
    if origin == "connection":
        return kind + "{Connections}\n"
    return kind + "{Component %s}\n" % _tt(origin or "(top level)")


def _inline_list(texs):
    return ", ".join("$%s$" % t for t in texs)


def _parameter_table(flat, p):
    if not flat.parameters:
        return "No parameters.\n"
    lines = [
        r"\begin{longtable}{@{}l l l p{0.45\textwidth}@{}}",
        r"\hline",
        r"symbol & value & unit & description \\",
        r"\hline",
        r"\endhead",
        r"\hline",
        r"\endfoot",
    ]
    for name, info in flat.parameters.items():
        lines.append(
            "$%s$ & %s & %s & %s (%s) \\\\"
            % (p.namer.name(name), _number(info.value), unit_latex(info.unit), escape_text(info.description), _tt(name))
        )
    lines.append(r"\end{longtable}")
    return "\n".join(lines) + "\n"


def _variable_table(flat, p, names=None):
    names = list(flat.variables) if names is None else names
    if not names:
        return ""
    lines = [
        r"\begin{longtable}{@{}l l p{0.55\textwidth}@{}}",
        r"\hline",
        r"symbol & unit & description \\",
        r"\hline",
        r"\endhead",
        r"\hline",
        r"\endfoot",
    ]
    for name in names:
        info = flat.variables[name]
        lines.append(
            "$%s$ & %s & %s (%s) \\\\"
            % (p.namer.name(name), unit_latex(info.unit), escape_text(info.description), _tt(name))
        )
    lines.append(r"\end{longtable}")
    return "\n".join(lines) + "\n"


def _flat_body(flat, p):
    out = [r"\section*{Flattened equations of %s}" % _tt(flat.name), ""]
    n_eq, n_var = len(flat.equations), len(flat.variables)
    out.append(
        f"{n_eq} equations in {n_var} variables and {len(flat.parameters)} parameters, grouped "
        "by the component that declares them; connection sets give the last group (across "
        "variables equal, through variables summing to zero).\n"
    )
    groups = {}
    for eq in flat.equations:
        groups.setdefault(eq.origin or "(top level)", []).append(eq)
    order = [o for o in groups if o != "connection"] + (["connection"] if "connection" in groups else [])
    for origin in order:
        out.append(_origin_heading(origin, r"\subsection*"))
        if origin == "connection":
            sets = {}
            for eq in groups[origin]:
                sets.setdefault(eq.label, []).append(eq)
            for label, eqs in sets.items():
                members = label[len("connection ") :] if label.startswith("connection ") else label
                out.append(r"\paragraph{Connection set} %s" % escape_text(members))
                out.append(_align([r for eq in eqs for r in _rows(p, eq.lhs, eq.rhs)]))
        else:
            rows = [r for eq in groups[origin] for r in _rows(p, eq.lhs, eq.rhs, tag=eq.label or None)]
            out.append(_align(rows))
    if flat.initial_equations:
        out.append(r"\subsection*{Initial equations}")
        out.append(
            _align([r for eq in flat.initial_equations for r in _rows(p, eq.lhs, eq.rhs, tag=eq.origin or None)])
        )
    if flat.events:
        out.append(r"\subsection*{Events}")
        out.append(_events(flat.events, p))
    out.append(r"\subsection*{Variables}")
    out.append(_variable_table(flat, p))
    out.append(r"\subsection*{Parameters}")
    out.append(_parameter_table(flat, p))
    return "\n".join(out)


def _events(events, p):
    lines = [r"\begin{itemize}"]
    for ev in events:
        direction = {1: "rising", -1: "falling"}.get(ev.direction, "either direction")
        item = r"\item %s (component %s): $%s = 0$, %s" % (
            _tt(ev.name),
            _tt(ev.origin or "(top level)"),
            p._print(ev.indicator),
            direction,
        )
        if ev.active is not None:
            item += r", watched while $%s \neq 0$" % p._print(ev.active)
        lines.append(item)
    lines.append(r"\end{itemize}")
    return "\n".join(lines) + "\n"


def _reduced_body(flat, reduced, p):
    from .structure import TornBlock

    states = list(reduced.states)
    n_alg = len(reduced.algebraics)
    tears = reduced.tears
    kind = "an ODE" if not tears else "a semi-explicit index-1 DAE"
    out = [r"\section*{Reduced system of %s}" % _tt(flat.name), ""]
    out.append(
        f"After structural simplification the model is {kind}: {len(states)} states, {n_alg} "
        f"algebraic variables ({len(tears)} of them torn unknowns solved numerically), "
        f"{len(reduced.observables)} eliminated aliases and "
        f"{len(reduced.relations) + len(reduced.events)} "
        "event indicators.\n"
    )
    out.append(r"\subsection*{States}")
    if states:
        out.append(r"$\mathbf{x} = \left(%s\right)$" % r",\ ".join(p._print(s) for s in states) + "\n")
        out.append(_variable_table(flat, p, [s.name for s in states if s.name in flat.variables]))
    else:
        out.append("No states: every variable follows from the inputs and time.\n")
    out.append(r"\subsection*{Evaluation sequence}")
    out.append(
        "Evaluated in this order; each group names the component whose equation is solved. "
        r"Lines $\dot{x} = \dots$ are the state derivatives."
        "\n"
    )
    run_origin, run_rows = None, []

    def flush():
        if run_rows:
            out.append(_origin_heading(run_origin))
            out.append(_align(run_rows))

    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            flush()
            run_origin, run_rows = None, []
            origins = sorted({o for o in item.origins if o})
            out.append(
                r"\paragraph{Torn block} (from %s) tear variable%s %s solved numerically so that "
                r"the residuals vanish:"
                % (
                    ", ".join(_tt(o) for o in origins) or "the model",
                    "s" if len(item.tears) > 1 else "",
                    _inline_list(p._print(v) for v in item.tears),
                )
            )
            rows = [r for a in item.assigns for r in _rows(p, a.var, a.expr)]
            rows += [r for res in item.residuals for r in _rows(p, sympy.Integer(0), res)]
            out.append(_align(rows))
            continue
        if item.origin != run_origin:
            flush()
            run_origin, run_rows = item.origin, []
        run_rows.extend(_rows(p, item.var, item.expr))
    flush()
    if reduced.observables:
        out.append(r"\subsection*{Eliminated aliases}")
        out.append("Computed from the variables above for output only.\n")
        groups = {}
        for v, e in reduced.observables.items():
            groups.setdefault(e, []).append(v)
        rows = []
        for e, vs in sorted(groups.items(), key=lambda kv: sympy.default_sort_key(kv[0])):
            vs = sorted(vs, key=lambda s: s.name)
            rows.extend(_rows(p, " = ".join(p._print(v) for v in vs), e))
        out.append(_align(rows))
    if reduced.dummies or reduced.differentiated:
        out.append(r"\subsection*{Index reduction}")
        if reduced.differentiated:
            out.append(
                "Pantelides' algorithm differentiated these equations (as the components "
                "state them) to make the system index 1:\n"
            )
            out.append(_align(_differentiated_rows(reduced, flat, p)))
        if reduced.dummies:
            out.append(
                "Dummy derivatives (algebraic variables, no longer integrated): "
                + _inline_list(p.namer.name(d) for d in reduced.dummies)
                + ".\n"
            )
    if reduced.relations or reduced.events:
        out.append(r"\subsection*{Event-generating relations}")
        if reduced.relations:
            rows = []
            for rel in reduced.relations:
                op = ">" if rel.strict else r"\geq"
                rows.append(
                    r"%s &= \left[\, %s %s 0 \,\right] \tag*{\small %s}"
                    % (p._print(rel.mode), p._print(rel.indicator), op, escape_text(rel.origin))
                )
            out.append("Each mode $z_{k}$ is 1 while its relation holds and switches at the zero crossing:\n")
            out.append(_align(rows))
        if reduced.events:
            out.append(_events(reduced.events, p))
    out.append(r"\subsection*{Parameters}")
    out.append(_parameter_table(flat, p))
    return "\n".join(out)


def _der_to_symbols(expr):
    """der(x) → the reduced model's derivative symbol ``der(x)``."""
    if not expr.has(der):
        return expr
    return expr.replace(
        lambda e: isinstance(e, der) and isinstance(e.args[0], sympy.Symbol),
        lambda e: sympy.Symbol(f"der({e.args[0].name})", real=True),
    )


def _differentiated_rows(reduced, flat, p):
    """The equations index reduction differentiated, as the components wrote them.

    ``ReducedModel.differentiated`` holds ``"origin: residual = 0"`` strings of the
    equations after alias elimination; each is matched (no parsing, no eval) to the
    flat equation of that component whose residual prints identically after the
    same substitution.  Unmatched ones are shown verbatim.
    """
    sub = dict(reduced.observables)
    params = {q.symbol for q in flat.parameters.values()}
    for v, e in reduced.observables.items():
        coeff, root = e.as_coeff_Mul()
        dv = sympy.Symbol(f"der({v.name})", real=True)
        if isinstance(root, sympy.Symbol) and root in params:
            sub[dv] = sympy.Integer(0)
        elif isinstance(root, sympy.Symbol) and coeff.is_number:
            sub[dv] = coeff * sympy.Symbol(f"der({root.name})", real=True)
    rows = []
    for text in reduced.differentiated:
        origin, _, eq_text = text.partition(": ")
        residual_text = eq_text[:-4] if eq_text.endswith(" = 0") else eq_text
        tag = r" \tag*{\small %s}" % escape_text(origin)
        match = None
        for eq in flat.equations:
            if eq.origin != origin:
                continue
            try:
                r = _der_to_symbols(eq.residual)
                for _ in range(3):
                    r = r.xreplace(sub)
                if str(r) == residual_text:
                    match = eq
                    break
            except Exception:  # noqa: BLE001 - display only
                continue
        if match is not None:
            rows.extend(_rows(p, match.lhs, match.rhs, tag=origin))
        else:
            rows.append(r"&\text{\texttt{%s}}%s" % (escape_text(eq_text), tag))
    return rows


# ---------------------------------------------------------------------------------------------
# entry point


def to_latex(model, flat=False, document=False) -> str:
    """LaTeX of a model: the reduced system (default) or the flattened equations.

    ``model``: a CompiledModel (or ReducedModel; a FlatModel for ``flat=True``).
    ``document=True`` wraps the body in a complete pdflatex-ready article.
    """
    flat_model, reduced = _parts(model)
    if not flat and reduced is None:
        raise TypeError("to_latex(flat=False) needs a compiled or reduced model; pass flat=True for a FlatModel")
    p = _Printer(_namer(flat_model, reduced))
    body = _flat_body(flat_model, p) if flat else _reduced_body(flat_model, reduced, p)
    if not document:
        return body
    title = escape_text(flat_model.name)
    what = "flattened equations" if flat else "reduced system"
    return "\n".join(
        [
            r"\documentclass[10pt]{article}",
            r"\usepackage{amsmath}",
            r"\usepackage{amssymb}",
            r"\usepackage{longtable}",
            r"\usepackage[margin=2cm]{geometry}",
            r"\allowdisplaybreaks",
            r"\setcounter{secnumdepth}{0}",
            r"\title{Model %s: %s}" % (title, what),
            r"\author{generated by bondsim}",
            r"\date{}",
            r"\begin{document}",
            r"\maketitle",
            body,
            r"\end{document}",
            "",
        ]
    )
