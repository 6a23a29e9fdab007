"""The parts of a LaTeX model document: component headings, equation descriptions, the
nomenclature tables and the text that names a model's unconnected ports."""

from __future__ import annotations

import itertools
import sys
from typing import Any

import sympy

from ..symbols import der
from .layout import Row, seed_references
from .names import escape_text, number_latex, split_der, texttt, unit_latex
from .printer import Printer, tidy

# ---------------------------------------------------------------------------------------------
# text helpers


def texttt_path(name: str) -> str:
    """A dotted name in typewriter type that may break after its dots and underscores."""
    return texttt(name).replace(".", r".\allowbreak{}").replace(r"\_", r"\_\allowbreak{}")


def component_heading(flat: Any, origin: str) -> str:
    """``\\subsection*`` of a component: its path, class, docstring summary and seed equations."""
    if origin == "connection":
        return "\\subsection*{Connections}\n"
    comp = flat.components.get(origin) or (flat.components.get("") if origin == flat.name else None)
    out = rf"\subsection*{{Component {texttt(origin or '(top level)')}}}" + "\n"
    if comp is None:
        return out
    doc = (type(comp).__doc__ or "").strip()
    summary = " ".join(doc.split("\n\n", 1)[0].split())
    # the seed equations the class cites, else those its module's docstring cites
    refs = seed_references(doc) or seed_references(getattr(sys.modules.get(type(comp).__module__), "__doc__", ""))
    line = rf"\textit{{{escape_text(type(comp).__name__)}}}"
    if summary:
        line += ": " + escape_text(summary)
    if refs:
        line += " Seed paper: eq.~" + ", ".join(refs) + "."
    return out + line + "\n"


def equation_note(eq: Any, flat: Any) -> str:
    """Description of a flat equation: its label, else what its left-hand side defines (the
    variable, or the one derivative it contains), else the component class it comes from."""
    if eq.label:
        return escape_text(eq.label)
    target, rate = eq.lhs, isinstance(eq.lhs, der)
    if not isinstance(target, (sympy.Symbol, der)) and isinstance(target, sympy.Basic):
        ders = [d for d in target.atoms(der) if isinstance(d.args[0], sympy.Symbol)]
        target, rate = (ders[0], True) if len(ders) == 1 else (target, False)
    if isinstance(target, der):
        target = target.args[0]
    info = flat.variables.get(getattr(target, "name", ""))
    if info is not None and info.description:
        return escape_text(("rate of change of " if rate else "") + info.description)
    comp = flat.components.get(eq.origin)
    return escape_text(f"equation of {type(comp).__name__}" if comp is not None else "equation")


def variable_note(var: Any, flat: Any, prefix: str = "") -> str:
    """What an assignment ``var := …`` computes, from the variable's description."""
    base, order = split_der(var.name)
    info = flat.variables.get(base)
    what = info.description if info is not None and info.description else base
    if order:
        what = ("rate of change of " if order == 1 else f"derivative {order} of ") + what
    return prefix + escape_text(what)


def inline_list(texs: Any) -> str:
    return ", ".join(f"${t}$" for t in texs)


# ---------------------------------------------------------------------------------------------
# tables


def _longtable(spec: str, header: str, rows: list[str]) -> str:
    lines = [rf"\begin{{longtable}}{{{spec}}}", r"\hline", header + r" \\", r"\hline", r"\endhead"]
    lines += [r"\hline", r"\endfoot"] + rows + [r"\end{longtable}"]
    return "\n".join(lines) + "\n"


def parameter_table(flat: Any, p: Printer) -> str:
    if not flat.parameters:
        return "No parameters.\n"
    rows = [
        f"${p.namer.name(name)}$ & {number_latex(info.value)} & {unit_latex(info.unit)} & "
        f"{escape_text(info.description)} ({texttt_path(name)}) \\\\"
        for name, info in flat.parameters.items()
    ]
    return _longtable(r"@{}l l l p{0.5\textwidth}@{}", "symbol & value & unit & description", rows)


def variable_table(flat: Any, p: Printer, names: list[str] | None = None) -> str:
    names = list(flat.variables) if names is None else names
    if not names:
        return ""
    rows = []
    for name in names:
        info = flat.variables[name]
        rows.append(
            f"${p.namer.name(name)}$ & {escape_text(info.description)} ({texttt_path(name)}) & "
            f"{unit_latex(info.unit)} \\\\"
        )
    return _longtable(r"@{}l p{0.6\textwidth} l@{}", "symbol & description & unit", rows)


def mode_table(flat: Any, p: Printer) -> str:
    rows = []
    for name, m in flat.modes.items():
        values = ", ".join(number_latex(v) for v in m.values)
        rows.append(f"${p.namer.name(name)}$ & {escape_text(m.description)} ({texttt_path(name)}) & {values} \\\\")
    return _longtable(r"@{}l p{0.6\textwidth} l@{}", "symbol & description & values", rows)


def nomenclature(flat: Any, p: Printer) -> str:
    """Every symbol with its description and unit (the seed's Designation / Denotation / Unit)."""
    out = [r"\section*{Nomenclature}", r"\subsection*{Variables}", variable_table(flat, p)]
    if flat.modes:
        out += [r"\subsection*{Modes}", "Discrete states switched by events; 1 means the named state holds.\n"]
        out.append(mode_table(flat, p))
    out += [r"\subsection*{Parameters}", parameter_table(flat, p)]
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------
# the document


def unconnected_ports(flat: Any) -> list[str]:
    """Ports in no connection set (their flat connection 'set' has one member)."""
    out = []
    for eq in flat.equations:
        if eq.origin == "connection" and eq.label.startswith("connection {") and "," not in eq.label:
            name = eq.label[len("connection {") : -1]
            if name not in out:
                out.append(name)
    return out


def boundary_text(flat: Any) -> str:
    """The closing of a model documented on its own: which ports are left free."""
    free = unconnected_ports(flat)
    if not free:
        return ""
    items = []
    for name in free:
        owner, _, port = name.rpartition(".")
        comp = flat.components.get(owner)
        desc = getattr(getattr(comp, "ports", {}).get(port), "description", "") if comp is not None else ""
        items.append(texttt_path(name) + (f" ({escape_text(desc)})" if desc else ""))
    return (
        "The model is documented on its own, connected to nothing: each port left unconnected "
        "takes its default, a zero through variable (a free end that carries no force, mass flow "
        "or heat flow). Unconnected: " + ", ".join(items) + ".\n"
    )


def equation_rows(eqs: list, flat: Any) -> list[Row]:
    """Rows of flat equations; one weighted by Boolean modes is written out per mode."""
    booleans = {m.symbol for m in flat.modes.values() if tuple(m.values) == (0.0, 1.0)}
    rows = []
    for eq in eqs:
        lhs, rhs = tidy(eq.lhs), tidy(eq.rhs)
        cases = mode_cases(lhs, rhs, booleans)
        note = equation_note(eq, flat)
        rows.append(Row(cases, None, note) if cases is not None else Row(lhs, rhs, note))
    return rows


def _isolated(lhs: Any, rhs: Any) -> sympy.Equality:
    """``lhs = rhs``; a residual ``f − F = 0`` with a lone symbol term as ``f = F``."""
    if rhs == 0 and isinstance(lhs, sympy.Add):
        for term in lhs.args:
            sym = -term if term.could_extract_minus_sign() else term
            if isinstance(sym, sympy.Symbol) and not (lhs - term).has(sym):
                return sympy.Eq(sym, sym - lhs if sym == term else lhs + sym, evaluate=False)
    return sympy.Eq(lhs, rhs, evaluate=False)


#: write an equation out per mode combination only for up to this many Boolean modes
_MAX_CASE_MODES = 3


def mode_cases(lhs: Any, rhs: Any, booleans: set) -> sympy.Piecewise | None:
    """``engaged·(stuck·v̇ + (1 − stuck)·(f − F)) + (1 − engaged)·f = 0`` as the equation that holds in
    each mode: {v̇ = 0 if engaged ∧ stuck; f = F if engaged ∧ ¬stuck; f = 0 otherwise}.

    Combinations giving the same equation share a case; the conditions use the mode-value
    encoding ``(m − c)² < 1/4`` that the printer writes as named states."""
    modes = sorted((lhs - rhs).free_symbols & booleans, key=str) if isinstance(lhs, sympy.Basic) else []
    if not modes or len(modes) > _MAX_CASE_MODES:
        return None
    groups: dict = {}
    for combo in itertools.product((1, 0), repeat=len(modes)):
        values = dict(zip(modes, combo, strict=True))
        case = _isolated(lhs.xreplace(values), rhs.xreplace(values))
        cond = sympy.And(*[sympy.Lt((m - v) ** 2, sympy.Rational(1, 4)) for m, v in values.items()])
        groups.setdefault(case, []).append(cond)
    if len(groups) < 2:
        return None
    pieces = [(case, sympy.Or(*conds)) for case, conds in groups.items()]
    return sympy.Piecewise(*pieces[:-1], (pieces[-1][0], True))
