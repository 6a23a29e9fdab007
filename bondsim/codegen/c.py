"""The plan printed as C99: the solver's hot functions in native code.

An implicit solver calls the right-hand side (or residual), the Jacobian and
the event indicators hundreds of thousands of times in a long run; interpreted
Python pays tens of microseconds per call for a strut, far more for the Span
reference EOS.  The same :class:`Plan` as the Python code is printed here, so
both compute the same sequence of operations.

Implemented functions with a symbolic body (opaque EOS properties expose
``c_expression``) become static C functions; any other implemented function
(tables, user callables, Input signals) is called back into Python through
``_cb``.  The Jacobian's values are written in the compressed-column order of
:meth:`Plan.pattern`, which the library exports with them.
"""

from __future__ import annotations

import re
from typing import NamedTuple

import sympy
from sympy.printing.c import C99CodePrinter

from . import build, cache
from .plan import FunctionSpec, Plan, cse
from .printing import CPowerPrinting, NamedPrinting

FORMAT = 5  # bump when the C printed for the same plan changes


class CPrinter(NamedPrinting, CPowerPrinting, C99CodePrinter):
    """C99 printer that knows bondsim's implemented functions; ``static`` (C name →
    source) and ``callbacks`` (names called back into Python) are shared by the
    printers of one library."""

    def __init__(self, names: dict, static: dict, callbacks: list):
        super().__init__()
        self.names, self.static, self.callbacks = names, static, callbacks

    def int_literal(self, n: int) -> str:
        return f"{n}.0"

    def _print_Piecewise(self, expr: sympy.Piecewise) -> str:
        # nested conditional expressions; a Piecewise without a True branch gives NaN
        out = "NAN"
        for value, cond in reversed(expr.args):
            if cond is sympy.true:
                out = self._print(value)
            else:
                out = f"(({self._print(cond)}) ? ({self._print(value)}) : ({out}))"
        return out

    def _print_Function(self, expr: sympy.Function) -> str:
        if not hasattr(expr, "_imp_"):
            return super()._print_Function(expr)
        name = expr.func.__name__
        args = [self._print(a) for a in expr.args]
        body = getattr(expr.func, "c_expression", None)
        if body is not None:
            cname = "f_" + re.sub(r"\W", "_", name)
            if cname not in self.static:  # (a function its body calls is entered first: C order)
                self.static[cname] = static_function(cname, body, self.static, self.callbacks)
            return f"{cname}({', '.join(args)})"
        if name not in self.callbacks:
            self.callbacks.append(name)
        return f"_cb({self.callbacks.index(name)}, {len(args)}, (const double[]){{{', '.join(args)}}})"


_functions_printed: dict = {}  # C name -> source, within this process


def static_function(cname: str, body: object, static: dict, callbacks: list) -> str:
    """C source of an implemented function with a symbolic body (``body()`` gives
    (expression, arguments)).  The name of such a function carries a digest of
    its defining expressions (an opaque EOS property, see components.media.opaque),
    so its source is kept in the code cache by name and printed once per
    machine: every model with that EOS needs the same ones."""
    if cname in _functions_printed:
        return _functions_printed[cname]
    name = f"functions/{cname}.v{FORMAT}.c"
    text = cache.load_text(name)
    if text is None:
        expr, args = body()  # type: ignore[operator]
        printer = CPrinter({a: f"a{i}" for i, a in enumerate(args)}, static, callbacks)
        temps, (value,) = cse([expr], "c")
        lines = [f"    const double {s.name} = {printer._print(e)};" for s, e in temps]
        params = ", ".join(f"double a{i}" for i in range(len(args)))
        text = (
            f"static double {cname}({params})\n{{\n" + "\n".join(lines) + f"\n    return {printer.text(value)};\n}}\n"
        )
        if "_cb(" not in text:  # a call-back index belongs to one model only
            cache.store_text(name, text)
    if "_cb(" not in text:
        _functions_printed[cname] = text
    return text


def indexed_names(plan: Plan) -> dict:
    """The plan's names with every solver-vector entry read in place (``y[3]``, ``p[0]``,
    ``yp[1]``): no local copy of each entry at the top of every function, which made a
    third of a large model's C and of its compile time."""
    names = dict(plan.names)
    lay = plan.layout
    for vec, group in (("y", lay.y), ("p", lay.params), ("z", lay.modes)):
        names.update({s: f"{vec}[{k}]" for k, s in enumerate(group)})
    names.update({sympy.Symbol(f"yp{k}"): f"yp[{k}]" for k in range(plan.n_states)})
    return names


def _array_names(plan: Plan) -> dict:
    """:func:`indexed_names` with every assigned variable an entry ``w[k]`` of one array
    (the sequence computed once by ``bondsim_sequence``, shared by rhs and values)."""
    names = indexed_names(plan)
    for a in plan.assigns:
        k = plan.names[a.var][1:]
        names[a.var] = names[sympy.Symbol(f"w{k}")] = f"w[{k}]"
    return names


#: A function with at least this many stores that copy one entry of an array (or write a number)
#: writes them in loops over static tables: gcc compiles a table entry in a fraction of the time of
#: a statement (a 1000-mass chain: 12000 of the 12020 lines of ``values``, 2000 of the 7000 of ``rhs``).
TABLE_MIN = 64

_COPY = re.compile(r"(-?)([ypzw])\[(\d+)\]")
_NUMBER = re.compile(r"-?\d+(\.\d*)?(e[+-]?\d+)?")


def _stores(target: str, stores: list[tuple[int, str]], sources: str = "ypzw") -> tuple[list[str], list[str]]:
    """The C of ``target[k] = value`` for each (k, value text): (table loops, other statements).

    With at least TABLE_MIN of them, the stores that copy an entry of one of the arrays
    ``sources`` (negated or not) or write a number are written by one loop per array and
    sign (and one for numbers) over static index tables; the values are the same bits."""
    tables: dict[tuple[str, str], list[tuple[int, str]]] = {}
    rest: list[str] = []
    for k, value in stores:
        copy = _COPY.fullmatch(value)
        if copy is not None and copy[2] in sources:
            tables.setdefault((copy[2], copy[1]), []).append((k, copy[3]))
        elif _NUMBER.fullmatch(value):
            tables.setdefault(("", ""), []).append((k, value))
        else:
            rest.append(f"    {target}[{k}] = {value};")
    if sum(len(entries) for entries in tables.values()) < TABLE_MIN:
        return [], [f"    {target}[{k}] = {value};" for k, value in stores]
    loops = []
    for (vec, sign), entries in tables.items():
        kind, read = ("double", "value[k]") if not vec else ("int", f"{sign}{vec}[from[k]]")
        loops += [
            "    {",
            f"        static const int to[] = {{{', '.join(str(k) for k, _ in entries)}}};",
            f"        static const {kind} {'value' if not vec else 'from'}[] = {{{', '.join(v for _, v in entries)}}};",
            f"        for (int k = 0; k < {len(entries)}; k++) {target}[to[k]] = {read};",
            "    }",
        ]
    return loops, rest


#: A large model's sequence is printed as functions of at least this many statements (each ends
#: with an assignment: the cse temporaries of one never cross into the next function), which
#: ``bondsim_sequence`` calls in order: gcc's register allocation, even at -O0, grows faster than
#: linearly with the length of one function (the 12000-statement sequence of a 3000-mass chain:
#: 1.50 s CPU as one function, 1.18 s in pieces of 500; 1000 masses: 0.46 -> 0.39 s).
SEQUENCE_PIECE = 500

_SEQUENCE_ARGS = "double t, const double *y, const double *p, const double *z, double *w"


def _sequence(body: list, printer: CPrinter) -> list[str]:
    """The function that computes the whole sequence into ``w`` (its temporaries stay local),
    in pieces of about SEQUENCE_PIECE statements, each a static function it calls.
    Entries that copy an input (``w[3] = y[1]``) are written first, from tables."""
    texts = [(printer.text(target), printer.text(expr)) for target, expr in body]
    copies = [(int(name[2:-1]), value) for name, value in texts if name.startswith("w[") and _input_copy(value)]
    loops, _ = _stores("w", copies, sources="ypz")
    pieces: list[list[str]] = [[]]
    for name, value in texts:
        if not name.startswith("w["):
            pieces[-1].append(f"    const double {name} = {value};")
            continue
        if not (loops and _input_copy(value)):
            pieces[-1].append(f"    {name} = {value};")
        if len(pieces[-1]) >= SEQUENCE_PIECE:  # (after an assignment: its temporaries are all before it)
            pieces.append([])
    pieces = [piece for piece in pieces if piece]
    lines = []
    for k, piece in enumerate(pieces):
        lines += [f"static void bondsim_sequence_{k}({_SEQUENCE_ARGS})", "{", *piece, "}", ""]
    calls = [f"    bondsim_sequence_{k}(t, y, p, z, w);" for k in range(len(pieces))]
    return lines + [f"void bondsim_sequence({_SEQUENCE_ARGS})", "{", *loops, *calls, "}", ""]


def _input_copy(value: str) -> bool:
    """Whether a printed value is an entry of an input array (y, p, z), negated or not."""
    copy = _COPY.fullmatch(value)
    return copy is not None and copy[2] != "w"


def _calling_sequence(spec: FunctionSpec, printer: CPrinter, n_body: int, n_w: int) -> list[str]:
    """``spec`` printed as a call of ``bondsim_sequence`` (its first ``n_body`` statements),
    then its own statements and results."""
    args = ", ".join(f"const double *{vec}" for vec, _, _ in spec.inputs)
    lines = [f"void {spec.name}(double t, {args}, double *out)", "{"]
    lines += [
        f"    double *w = malloc({max(n_w, 1)} * sizeof(double));",
        f"    if (!w) {{ for (int k = 0; k < {len(spec.results)}; k++) out[k] = NAN; return; }}",
        "    bondsim_sequence(t, y, p, z, w);",
    ]
    lines += [f"    const double {target.name} = {printer.text(expr)};" for target, expr in spec.body[n_body:]]
    loops, rest = _stores("out", [(k, printer.text(value)) for k, value in enumerate(spec.results)])
    return lines + loops + rest + ["    free(w);", "}", ""]


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _function(spec: FunctionSpec, printer: CPrinter, tables: bool = False) -> list[str]:
    """``spec`` as a C function; a statement whose target is also a result is written
    straight into its ``out`` slot (later statements read it there): one line, not two.
    ``tables``: results that copy an array entry or are numbers may be written from
    tables (see :func:`_stores`)."""
    args = ", ".join(f"const double *{vec}" for vec, _, _ in spec.inputs)
    lines = [f"void {spec.name}(double t, {args}, double *out)", "{"]
    targets = {target for target, _ in spec.body}
    slots: dict = {}
    for k, value in enumerate(spec.results):
        if value in targets and value not in slots:
            slots[value] = k
    printer.names.update({target: f"out[{k}]" for target, k in slots.items()})
    for target, expr in spec.body:
        name = f"out[{slots[target]}]" if target in slots else f"const double {target.name}"
        lines.append(f"    {name} = {printer.text(expr)};")
    stores = [(k, printer.text(v)) for k, v in enumerate(spec.results) if slots.get(v) != k]
    loops, rest = _stores("out", stores) if tables else ([], [f"    out[{k}] = {v};" for k, v in stores])
    return lines + loops + rest + ["}", ""]


_HEAD = """/* generated by bondsim from the reduced model; do not edit */
#include <math.h>
#include <stdbool.h>

typedef double (*bondsim_cb)(int, int, const double *);
extern bondsim_cb bondsim_cb_python;
static double _cb(int k, int n, const double *a) { return bondsim_cb_python ? bondsim_cb_python(k, n, a) : NAN; }
void bondsim_sequence(double t, const double *y, const double *p, const double *z, double *w);
"""

#: Above this many lines the functions are compiled as separate translation units, in parallel,
#: and values (called once per event) without the optimiser: in one unit gcc -O1 spends most of
#: its time on it (a 100-mass chain: 3400 lines, 2.6 s at -O1 in one unit on a loaded machine).
SPLIT_LINES = 1500


class Unit(NamedTuple):
    """A C translation unit; ``hot``: worth the optimiser (called in the solver's inner loop, and
    not above its size limit, counted in statements: a table entry is one)."""

    text: str
    hot: bool


def c_source(plan: Plan) -> list[Unit]:
    """C99 translation units of rhs (or residual), jacobian (compressed columns),
    indicators and values of ``plan``, with the Jacobian's pattern and the names of
    the outputs and of the functions called back into Python (see :class:`CSource`)."""
    source = CSource(plan)
    first = source.first_unit()
    return ([first] if first is not None else []) + source.units()


class CSource:
    """The C translation units of one plan, printed in two stages.

    A small model is one unit, or one per function above SPLIT_LINES (compiled in
    parallel; values, called once per event, is not hot).  A large one (above the
    optimiser's size limit, whose rhs needs the whole sequence) prints its sequence
    once, as a function that rhs (or residual) and values call; that unit, with rhs,
    needs no Jacobian: :meth:`first_unit` prints it before the plan's gradients are
    computed, so the compiler can work on it meanwhile.  :meth:`units` prints the rest
    (with the library's data: the Jacobian's pattern, the names of outputs and call-backs).
    """

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.static: dict = {}  # C name -> source of the static functions printed so far
        self.callbacks: list = []  # (names called back into Python, shared by every unit)
        self.printer = CPrinter(indexed_names(plan), self.static, self.callbacks)
        first, body = plan.first(), plan.body()
        self.large = len(body) + len(first.results) > build.OPTIMISE_LINES and len(first.body) == len(body)
        if self.large:
            self.arrays = CPrinter(_array_names(plan), self.static, self.callbacks)
            self.n_w = sum(1 for name in plan.names.values() if name.startswith("w"))

    def first_unit(self) -> Unit | None:
        """A large model's unit of the sequence and rhs (not optimised: above the limit); None for a small model."""
        if not self.large:
            return None
        plan, body = self.plan, self.plan.body()
        text = "\n".join(
            _sequence(body, self.arrays) + _calling_sequence(plan.first(), self.arrays, len(body), self.n_w)
        )
        return Unit(_unit(text, self.static), False)

    def units(self) -> list[Unit]:
        """The units after :meth:`first_unit` (all of a small model's)."""
        specs, plan = self.plan.functions(), self.plan
        if not self.large:
            functions = ["\n".join(_function(spec, self.printer)) for spec in specs]
            data = _data(plan, self.callbacks)
            if sum(f.count("\n") for f in functions) <= SPLIT_LINES:
                return [Unit(_unit("\n".join(functions + data), self.static), True)]
            units = [Unit(_unit(functions[0] + "\n" + "\n".join(data), self.static), True)]
            return units + [
                Unit(_unit(f, self.static), s.name != "values") for f, s in zip(functions[1:], specs[1:], strict=True)
            ]
        texts = [
            "\n".join(
                _calling_sequence(spec, self.arrays, len(plan.body()), self.n_w)
                if spec.name == "values"
                else _function(spec, self.printer, tables=True)
            )
            for spec in specs[1:]
        ]
        texts[0] += "\n" + "\n".join(_data(plan, self.callbacks))  # (after every unit's call-backs are known)
        # statements, not lines, against the optimiser's limit: a table entry counts as one
        hot = [spec.name != "values" and len(spec.body) + len(spec.results) <= build.OPTIMISE_LINES for spec in specs]
        return [Unit(_unit(text, self.static), h) for text, h in zip(texts, hot[1:], strict=True)]


def _data(plan: Plan, callbacks: list) -> list[str]:
    """The library's data: the Jacobian's pattern, the names of the outputs and of the call-backs."""
    pattern = plan.pattern()
    return [
        "bondsim_cb bondsim_cb_python = 0;",
        "void bondsim_set_callback(bondsim_cb f) { bondsim_cb_python = f; }",
        f"static const int jac_colptr[] = {{{', '.join(map(str, pattern.colptr))}}};",
        f"static const int jac_rowind[] = {{{', '.join(map(str, pattern.rowind)) or '0'}}};",
        f"int bondsim_jacobian_nnz(void) {{ return {len(pattern.rowind)}; }}",
        "const int *bondsim_jacobian_colptr(void) { return jac_colptr; }",
        "const int *bondsim_jacobian_rowind(void) { return jac_rowind; }",
        "static const char *output_names[] = {" + "".join(f"{_c_string(o)}, " for o in plan.outputs) + "0};",
        "const char *bondsim_output_name(int k) { return output_names[k]; }",
        "static const char *cb_names[] = {" + "".join(f"{_c_string(c)}, " for c in callbacks) + "0};",
        "const char *bondsim_callback_name(int k) { return cb_names[k]; }",
    ]


def _unit(body: str, static: dict) -> str:
    """A translation unit: the head, the static functions ``body`` calls (directly
    or through each other; a large EOS function is compiled only where it is used), ``body``."""
    used, text = [], body
    for cname in reversed(static):  # (a function is entered after the ones its body calls)
        if re.search(rf"\b{cname}\(", text):
            used.append(cname)
            text += static[cname]
    head = _HEAD + "#include <stdlib.h>\n" if "malloc(" in body else _HEAD  # (each header costs gcc time)
    return head + "\n" + "".join(static[c] for c in reversed(used)) + "\n" + body + "\n"
