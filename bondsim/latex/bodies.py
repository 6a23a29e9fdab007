"""The two document bodies: the flattened equations and the reduced (sorted, solved) system."""

from __future__ import annotations

from typing import Any

import sympy

from ..symbols import der
from .layout import EQUATION_WIDTH, Breaker, Row, align_block, tex_width
from .names import escape_text, texttt
from .sections import (
    boundary_text,
    component_heading,
    equation_rows,
    inline_list,
    nomenclature,
    texttt_path,
    variable_note,
    variable_table,
)

__all__ = ["flat_body", "reduced_body"]


# ---------------------------------------------------------------------------------------------
# flattened


def flat_body(flat: Any, br: Breaker) -> str:
    out = [rf"\section*{{Flattened equations of {texttt(flat.name)}}}", ""]
    out.append(
        f"{len(flat.equations)} equations in {len(flat.variables)} variables and {len(flat.parameters)} "
        "parameters, grouped by the component that declares them, each numbered and described; "
        "connection sets give the last group (across variables equal, through variables summing to zero).\n"
    )
    out.append(boundary_text(flat))
    groups: dict[str, list] = {}
    for eq in flat.equations:
        groups.setdefault(eq.origin or "(top level)", []).append(eq)
    for origin in [o for o in groups if o != "connection"]:
        out.append(component_heading(flat, origin))
        out.append(align_block(equation_rows(groups[origin], flat), br))
    if "connection" in groups:
        out.append(component_heading(flat, "connection"))
        out.append(align_block(_connection_rows(groups["connection"], br), br))
    if flat.initial_equations:
        out.append(r"\subsection*{Initial equations}")
        out.append(align_block(equation_rows(flat.initial_equations, flat), br))
    if flat.events:
        out.append(r"\subsection*{Events}")
        out.append(align_block(_event_rows(flat.events, br), br))
    out.append(nomenclature(flat, br.p))
    return "\n".join(out)


def _connection_rows(eqs: list, br: Breaker) -> list[Row]:
    rows = []
    for eq in eqs:
        members = eq.label[len("connection ") :] if eq.label.startswith("connection ") else eq.label
        if "," not in members:
            note = "unconnected port " + texttt_path(members.strip("{}")) + ": zero through variable (free end)"
        elif isinstance(eq.rhs, sympy.Basic) and eq.rhs == 0 and isinstance(eq.lhs, sympy.Add):
            note = "connection set " + escape_text(members) + ": through variables sum to zero"
        else:
            note = "connection set " + escape_text(members) + ": across variables equal"
        rows.append(Row(eq.lhs, eq.rhs, note))
    return rows


def _event_rows(events: list, br: Breaker) -> list[Row]:
    rows = []
    for ev in events:
        direction = {1: "rising", -1: "falling"}.get(ev.direction, "either direction")
        note = f"event {texttt_path(ev.name)} of {texttt_path(ev.origin or '(top level)')}: zero crossing, {direction}"
        if ev.active is not None:
            note += rf", watched while ${br.tex(ev.active)} \neq 0$"
        rows.append(Row(ev.indicator, sympy.Integer(0), note))
    return rows


# ---------------------------------------------------------------------------------------------
# reduced


def reduced_body(flat: Any, reduced: Any, br: Breaker) -> str:
    states = list(reduced.states)
    tears = reduced.tears
    kind = "an ODE" if not tears else "a semi-explicit index-1 DAE"
    out = [rf"\section*{{Reduced system of {texttt(flat.name)}}}", ""]
    out.append(
        f"After structural simplification the model is {kind}: {len(states)} states, "
        f"{len(reduced.algebraics)} algebraic variables ({len(tears)} of them torn unknowns solved "
        f"numerically), {len(reduced.observables)} eliminated aliases and "
        f"{len(reduced.relations) + len(reduced.events)} event indicators.\n"
    )
    out.append(boundary_text(flat))
    out.append(r"\subsection*{States}")
    if states:
        vector = r",\ ".join(br.tex(s) for s in states)
        if tex_width(vector) > EQUATION_WIDTH:  # a list in text, which may wrap
            states_tex = inline_list(br.tex(s) for s in states)
            out.append(r"\begin{sloppypar}$\mathbf{x}$ = (" + states_tex + ")\\end{sloppypar}\n")
        else:
            out.append(rf"$\mathbf{{x}} = \left({vector}\right)$" + "\n")
        out.append(variable_table(flat, br.p, [s.name for s in states if s.name in flat.variables]))
    else:
        out.append("No states: every variable follows from the inputs and time.\n")
    out.append(blt_table(reduced, br))
    out.append(_sequence(flat, reduced, br))
    out.append(_aliases(reduced, br))
    out.append(_index_reduction(flat, reduced, br))
    out.append(_relations(reduced, br))
    out.append(nomenclature(flat, br.p))
    return "\n".join(out)


def _is_mode_split(item: Any) -> bool:
    return isinstance(item.expr, sympy.Piecewise) and any(
        r.rhs == sympy.Rational(1, 4) for r in item.expr.atoms(sympy.StrictLessThan)
    )


def blt_table(reduced: Any, br: Breaker) -> str:
    """The block-lower-triangular order at a glance: one row per block."""
    from ..structure import TornBlock

    rows = []
    for k, item in enumerate(reduced.sequence, 1):
        if isinstance(item, TornBlock):
            unknowns = inline_list(br.tex(v) for v in item.tears + [a.var for a in item.assigns])
            how = f"torn: {len(item.tears)} tear{'s' if len(item.tears) > 1 else ''}, {len(item.residuals)} residuals"
            where = ", ".join(texttt_path(o) for o in sorted({o for o in item.origins if o}))
        else:
            unknowns = f"${br.tex(item.var)}$"
            how = "explicit, per mode" if _is_mode_split(item) else "explicit"
            where = texttt_path(item.origin or "(top level)")
        rows.append(f"{k} & {unknowns} & {how} & {where} \\\\")
    head = [
        r"\subsection*{Block-lower-triangular order}",
        "The equations are solved in this order (Tarjan's strongly connected components of the "
        "matched equation--variable graph); each block computes its unknowns from the states, the "
        "parameters and the blocks before it.\n",
        r"\begin{longtable}{@{}r p{0.3\textwidth} p{0.2\textwidth} p{0.28\textwidth}@{}}",
        r"\hline",
        r"block & unknowns & solved & component \\",
        r"\hline",
        r"\endhead",
        r"\hline",
        r"\endfoot",
    ]
    torn = sum(isinstance(item, TornBlock) for item in reduced.sequence)
    split = sum(not isinstance(item, TornBlock) and _is_mode_split(item) for item in reduced.sequence)
    summary = (
        f"{len(reduced.sequence)} blocks: {torn or 'no'} torn block{'s' if torn != 1 else ''} (solved "
        f"numerically, listed below), {split or 'no'} solved once per mode combination.\n"
    )
    return "\n".join(head + rows + [r"\end{longtable}", summary])


def _sequence(flat: Any, reduced: Any, br: Breaker) -> str:
    from ..structure import TornBlock

    out = [
        r"\subsection*{Evaluation sequence}",
        "Evaluated in the block order above; each group names the component whose equation is "
        r"solved. Lines $\dot{x} = \dots$ are the state derivatives."
        "\n",
    ]
    run_origin: str | None = None
    run_rows: list[Row] = []

    def flush() -> None:
        if run_rows:
            out.append(component_heading(flat, run_origin or "").replace("subsection*", "paragraph"))
            out.append(align_block(run_rows, br))

    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            flush()
            run_origin, run_rows = None, []
            out.append(_torn_block(item, flat, br))
            continue
        if item.origin != run_origin:
            flush()
            run_origin, run_rows = item.origin, []
        prefix = "solved in each mode: " if _is_mode_split(item) else ""
        run_rows.append(Row(item.var, item.expr, variable_note(item.var, flat, prefix)))
    flush()
    return "\n".join(out)


def _torn_block(item: Any, flat: Any, br: Breaker) -> str:
    origins = sorted({o for o in item.origins if o})
    where = ", ".join(texttt_path(o) for o in origins) or "the model"
    plural = "s" if len(item.tears) > 1 else ""
    tears = inline_list(br.tex(v) for v in item.tears)
    head = rf"\paragraph{{Torn block}} (from {where}) tear variable{plural} {tears} solved numerically so that "
    head += "the residuals vanish:"
    rows = [Row(a.var, a.expr, variable_note(a.var, flat, "given the tears: ")) for a in item.assigns]
    rows += [
        Row(sympy.Integer(0), res, f"residual of {texttt_path(o or '(top level)')}")
        for res, o in zip(item.residuals, item.origins, strict=False)
    ]
    return head + "\n" + align_block(rows, br)


def _aliases(reduced: Any, br: Breaker) -> str:
    if not reduced.observables:
        return ""
    groups: dict = {}
    for v, e in reduced.observables.items():
        groups.setdefault(e, []).append(v)
    rows = []
    for e, vs in sorted(groups.items(), key=lambda kv: sympy.default_sort_key(kv[0])):
        vs = sorted(vs, key=lambda s: s.name)
        rows.append(Row([br.tex(v) for v in vs], e, "eliminated alias" + ("es" if len(vs) > 1 else "")))
    return "\n".join(
        [r"\subsection*{Eliminated aliases}", "Computed from the variables above for output only.\n"]
        + [align_block(rows, br)]
    )


def _index_reduction(flat: Any, reduced: Any, br: Breaker) -> str:
    out = [r"\subsection*{Index reduction}"]
    if not (reduced.dummies or reduced.differentiated):
        return (
            out[0] + "\nNone needed: the equations are index 1 as the components state them, so no "
            "equation was differentiated and no dummy derivative was chosen.\n"
        )
    if reduced.differentiated:
        out.append(
            "Pantelides' algorithm differentiated these equations (as the components state them) "
            "to make the system index 1:\n"
        )
        out.append(align_block(_differentiated_rows(reduced, flat), br))
    if reduced.dummies:
        out.append(
            "Dummy derivatives chosen (algebraic variables, no longer integrated): "
            + inline_list(br.p.namer.name(d) for d in reduced.dummies)
            + ".\n"
        )
    return "\n".join(out)


def _der_to_symbols(expr: Any) -> Any:
    """der(x) → the reduced model's derivative symbol ``der(x)``."""
    if not expr.has(der):
        return expr
    return expr.replace(
        lambda e: isinstance(e, der) and isinstance(e.args[0], sympy.Symbol),
        lambda e: sympy.Symbol(f"der({e.args[0].name})", real=True),
    )


def _alias_rules(reduced: Any, flat: Any) -> dict:
    """The substitution alias elimination applied, derivatives included."""
    sub = dict(reduced.observables)
    params = {q.symbol for q in flat.parameters.values()}
    for v, e in reduced.observables.items():
        coeff, root = e.as_coeff_Mul()
        dv = sympy.Symbol(f"der({v.name})", real=True)
        if isinstance(root, sympy.Symbol) and root in params:
            sub[dv] = sympy.Integer(0)
        elif isinstance(root, sympy.Symbol) and coeff.is_number:
            sub[dv] = coeff * sympy.Symbol(f"der({root.name})", real=True)
    return sub


def _differentiated_rows(reduced: Any, flat: Any) -> list[Row]:
    """The equations index reduction differentiated, as the components wrote them.

    ``ReducedModel.differentiated`` holds ``"origin: residual = 0"`` strings of the equations
    after alias elimination; each is matched (no parsing, no eval) to the flat equation of that
    component whose residual prints identically after the same substitution.  Unmatched ones
    are shown verbatim.
    """
    sub = _alias_rules(reduced, flat)
    rows = []
    for text in reduced.differentiated:
        origin, _, eq_text = text.partition(": ")
        residual_text = eq_text.removesuffix(" = 0")
        match = next((eq for eq in flat.equations if eq.origin == origin and _same(eq, sub, residual_text)), None)
        note = f"differentiated, from {texttt_path(origin)}"
        if match is not None:
            rows += [Row(r.lhs, r.rhs, f"{note}: {r.note}" if r.note else note) for r in equation_rows([match], flat)]
        else:
            rows.append(Row(rf"\text{{\texttt{{{escape_text(residual_text)}}}}}", sympy.Integer(0), note))
    return rows


def _same(eq: Any, sub: dict, residual_text: str) -> bool:
    try:
        r = _der_to_symbols(eq.residual)
        for _ in range(3):
            r = r.xreplace(sub)
        return str(r) == residual_text
    except Exception:  # noqa: BLE001 - display only
        return False


def _relations(reduced: Any, br: Breaker) -> str:
    if not (reduced.relations or reduced.events):
        return ""
    out = [r"\subsection*{Event-generating relations}"]
    if reduced.relations:
        out.append(
            "Each mode $z_{k}$ is 1 while its relation holds and switches at the zero crossing; "
            "the conditions above are written with the relations themselves.\n"
        )
        rows = [
            Row(br.tex(rel.mode), rf"\left[\, {br.p.relation_tex(rel)} \,\right]", "of " + texttt_path(rel.origin))
            for rel in reduced.relations
        ]
        out.append(_raw_align(rows))
    if reduced.events:
        out.append(align_block(_event_rows(reduced.events, br), br))
    return "\n".join(out)


def _raw_align(rows: list[Row]) -> str:
    """A numbered align of rows whose right-hand sides are ready LaTeX."""
    entries = [rf"\eqdesc{{{r.note}}}" + "\n" + f"{r.lhs} &= {r.rhs}" for r in rows]
    return "\\begin{align}\n" + " \\\\\n".join(entries) + "\n\\end{align}\n"
