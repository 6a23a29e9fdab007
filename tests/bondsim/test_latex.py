"""LaTeX export (bondsim.latex): readable names, grouping, tables, and a pdflatex build."""

import functools
import re
import shutil
import subprocess

import numpy as np
import pytest
import sympy
from bondsim.components.mechanical import Damper, Fixed, Mass, Spring
from bondsim.components.sources import Position

import bondsim as bs
from bondsim import Component, Translational, der
from bondsim.latex import LatexNamer, escape_text, latex_names, to_latex, unit_latex


def msd():
    sys = bs.System("msd")
    ground, spring = sys.add(Fixed("ground")), sys.add(Spring("spring", k=4e4))
    damper, body = sys.add(Damper("damper", d=200.0)), sys.add(Mass("body", m=10.0))
    sys.connect(ground.flange, spring.flange_a, damper.flange_a)
    sys.connect(spring.flange_b, damper.flange_b, body.flange)
    return sys.compile()


def driven_mass(s):
    sys = bs.System("driven")
    body, drive = sys.add(Mass("body", m=3.0)), sys.add(Position("drive", s=s))
    sys.connect(drive.flange, body.flange)
    return sys.compile()


class Awkward(Component):
    """Everything a LaTeX export can trip over: special characters in descriptions and units,
    a relation (event), a nonlinear torn block, der(m) next to m_flow, a long sum, Greek names."""

    def __init__(self, name):
        super().__init__(name)
        self.flange = self.port("flange", Translational)
        self.alpha = self.parameter("alpha", 2.5e-7, "kg/m^3", "50% of a & b, #1, my_param^2, ρ in µm²")
        self.k3 = self.parameter("k3", 1e5, "N/m^3", "cubic stiffness {braces} ~tilde \\backslash")
        self.m = self.variable("m", "kg", "mass", start=1.0)
        self.m_flow = self.variable("m_flow", "kg/s", "mass flow rate")
        self.x = self.variable("x", "m", "torn")
        self.y = self.variable("y", "m", "torn too")
        self.rho_l = self.variable("rho_l", "kg/m^3", "long sum")

    def equations(self):
        f, s, x, y, a = self.flange.f, self.flange.s, self.x, self.y, self.alpha
        return [
            sympy.Eq(der(self.m), self.m_flow),
            sympy.Eq(self.m_flow, -1e3 * a * self.m),
            sympy.Eq(x + 0.1 * sympy.sin(x) + 1e-2 * y**3, s),
            sympy.Eq(y + 0.1 * sympy.cos(y), 0.5 * x),
            sympy.Eq(self.rho_l, 1000 * self.m + sum(a * x**n for n in range(2, 16))),
            sympy.Eq(f, -sympy.Piecewise((self.k3 * s**3, s > 0), (0, True))),
        ]


def awkward():
    sys = bs.System("awkward_model")
    body, w = sys.add(Mass("body", m=1.0)), sys.add(Awkward("w_1"))
    ground, spring = sys.add(Fixed("ground")), sys.add(Spring("spring", k=100.0))
    sys.connect(ground.flange, spring.flange_a)
    sys.connect(spring.flange_b, body.flange, w.flange)
    return sys.compile(check_units=False)


def math_regions(tex):
    """Contents of the displayed (align*) and inline ($...$) math, with \\tag*/\\text removed."""
    parts = re.findall(r"\\begin\{align\*\}(.*?)\\end\{align\*\}", tex, flags=re.S)
    parts += re.findall(r"(?<!\\)\$(.+?)(?<!\\)\$", tex)
    return [re.sub(r"\\(tag\*|text)\{[^{}]*(\{[^{}]*\}[^{}]*)*\}", "", m) for m in parts]


def assert_clean_math(tex):
    for m in math_regions(tex):
        assert not re.search(r"[A-Za-z]\.[A-Za-z]", m), f"raw dotted name in math: {m}"
        assert not re.search(r"(?<!\\)_(?!\{)", m), f"bare underscore in math: {m}"
        assert "der(" not in m and "__rel" not in m, m


# -- names -------------------------------------------------------------------------------------


def test_msd_reduced_has_dots_and_readable_names():
    model = msd()
    tex = model.latex()
    assert r"\dot{s}_{\mathrm{body}} &= v_{\mathrm{body}}" in tex
    assert r"\dot{v}_{\mathrm{body}} &= " in tex
    assert r"f_{\mathrm{spring}} &= k_{\mathrm{spring}}" in tex
    assert r"\mathbf{x} = \left(s_{\mathrm{body}},\ v_{\mathrm{body}}\right)" in tex
    assert r"d_{\mathrm{damper}} \dot{s}_{\mathrm{body}}" in tex  # damper force uses the state derivative
    assert "spring_f" not in tex and "spring.f" not in "".join(math_regions(tex))
    assert "body.s" not in "".join(math_regions(tex))
    assert_clean_math(tex)
    # eliminated aliases are listed compactly: the three positions of the moving connection set
    assert (
        r"s_{\mathrm{body,flange}} = s_{\mathrm{damper,flange\_b}} = s_{\mathrm{spring,flange\_b}} "
        r"&= s_{\mathrm{body}}"
    ) in tex


def test_naming_rule():
    names = latex_names(msd())
    assert names["body.s"] == r"s_{\mathrm{body}}"
    assert names["der(body.s)"] == r"\dot{s}_{\mathrm{body}}"
    assert names["body.flange.s"] == r"s_{\mathrm{body,flange}}"  # ports keep their owner
    assert names["spring.flange_a.f"] == r"f_{\mathrm{spring,flange\_a}}"
    assert names["ground.s0"] == r"s_{0,\mathrm{ground}}"
    assert names["spring.s_rel0"] == r"s_{\mathrm{rel0},\mathrm{spring}}"
    assert len(set(names.values())) == len(names)

    n = LatexNamer(
        [
            "strut.primary.p",
            "strut.secondary.p",
            "strut.primary.gas.T",
            "a.gas.T",
            "q.m",
            "q.m_flow",
            "p.Q_flow",
            "h.alpha",
            "h.Omega",
            "x",
        ],
        der_orders={"q.m": 1, "x": 2, "strut.primary.p": 1},
    )
    assert n.name("strut.primary.p") == r"p_{\mathrm{primary}}"  # last component name
    assert n.name("der(strut.primary.p)") == r"\dot{p}_{\mathrm{primary}}"
    assert n.name("strut.primary.gas.T") == r"T_{\mathrm{primary,gas}}"  # lengthened: gas.T twice
    assert n.name("a.gas.T") == r"T_{\mathrm{a,gas}}"
    assert n.name("p.Q_flow") == r"\dot{Q}_{\mathrm{p}}"
    assert n.name("h.alpha") == r"\alpha_{\mathrm{h}}" and n.name("h.Omega") == r"\Omega_{\mathrm{h}}"
    assert n.name("der(der(x))") == r"\ddot{x}"
    assert n.name("__rel3") == "z_{3}"
    # der(m) and m_flow of one component must not both print as \dot{m}
    assert n.name("der(q.m)") == r"\dot{m}_{\mathrm{q}}"
    assert n.name("q.m_flow") != n.name("der(q.m)")
    assert LatexNamer(["gas.m_flow"]).name("gas.m_flow") == r"\dot{m}_{\mathrm{gas}}"
    assert len(set(n.mapping.values())) == len(n.mapping)


def test_escaping():
    assert unit_latex("m^3") == r"$\mathrm{m^{3}}$"
    assert unit_latex("N*s/m") == r"$\mathrm{N\cdot s/m}$"
    assert unit_latex("J/(kg*K)") == r"$\mathrm{J/(kg\cdot K)}$"
    assert unit_latex("%") == r"$\mathrm{\%}$"
    assert unit_latex("1") == "1" and unit_latex("") == ""
    assert escape_text("50% & #1 a_b x^2") == r"50\% \& \#1 a\_b x\textasciicircum{}2"
    assert escape_text("ρ") == r"$\rho$"


# -- flat ---------------------------------------------------------------------------------------


def test_flat_grouped_by_component_with_every_equation():
    model = msd()
    tex = model.latex(flat=True)
    for comp in ("ground", "spring", "damper", "body"):
        assert rf"\subsection*{{Component \texttt{{{comp}}}}}" in tex
    assert r"\subsection*{Connections}" in tex
    # 18 = 12 component equations (ground 1, spring 4, damper 4, body 3; a compliant element has
    # x = s_b - s_a, its law for f and the two flange forces) + 6 of the two connection sets
    assert len(re.findall(r"(?<!\\)&=", tex)) == len(model.flat.equations) == 18
    assert r"m_{\mathrm{body}} \dot{v}_{\mathrm{body}} &= " in tex
    assert r"f_{\mathrm{body,flange}} + f_{\mathrm{damper,flange\_b}} + f_{\mathrm{spring,flange\_b}} &= 0" in tex
    assert_clean_math(tex)
    # the flat export also works on the FlatModel alone
    assert to_latex(model.flat, flat=True) == tex


def test_parameter_table_has_values_and_units():
    model = msd()
    for tex in (model.latex(), model.latex(flat=True)):
        table = tex[tex.index(r"\subsection*{Parameters}") :]
        assert r"$k_{\mathrm{spring}}$ & $40000$ & $\mathrm{N/m}$ & stiffness" in table
        assert r"$d_{\mathrm{damper}}$ & $200$ & $\mathrm{N\cdot s/m}$" in table
        assert r"$m_{\mathrm{body}}$ & $10$ & $\mathrm{kg}$ & mass" in table
        assert r"$g_{\mathrm{body}}$ & $0$ & $\mathrm{m/s^{2}}$" in table
        rows = [ln for ln in table.splitlines() if ln.startswith("$")]
        assert len(rows) == len(model.flat.parameters) == 6
    tex = awkward().latex()
    assert r"$\alpha_{\mathrm{w\_1}}$ & $2.5 \times 10^{-7}$ & $\mathrm{kg/m^{3}}$" in tex
    assert r"50\% of a \& b, \#1, my\_param\textasciicircum{}2" in tex


# -- index reduction, tables, events, torn blocks --------------------------------------------------


def test_position_source_expression_and_table():
    tex = driven_mass(0.1 * sympy.sin(5 * bs.t)).latex()
    assert r"\ddot{s}_{\mathrm{body}} &= - 2.5 \sin{\left(5 t \right)}" in tex
    assert r"\subsection*{Index reduction}" in tex
    assert r"s_{\mathrm{ref},\mathrm{drive}} &= 0.1 \sin{\left(5 t \right)}" in tex  # differentiated
    assert "Dummy derivatives" in tex and "No states" in tex
    assert_clean_math(tex)

    tt = np.linspace(0, 1, 50)
    model = driven_mass((tt, 0.1 * tt**3))
    tex = model.latex()
    assert r"s_{\mathrm{body}} &= \mathrm{drive\_s\_value}\left(t\right)" in tex
    assert r"\ddot{s}_{\mathrm{body}} &= \mathrm{drive\_s\_value}''\left(t\right)" in tex
    assert r"F_{\mathrm{drive}} &= " in tex
    assert_clean_math(tex)
    assert_clean_math(model.latex(flat=True))


def test_torn_block_relations_and_long_sums():
    model = awkward()
    assert model.reduced.tears and model.reduced.relations
    tex = model.latex()
    assert r"\paragraph{Torn block}" in tex
    assert r"$x_{\mathrm{w\_1}}$, $y_{\mathrm{w\_1}}$" in tex
    assert re.search(r"^0 &= ", tex, flags=re.M)
    assert r"z_{0} &= \left[\, s_{\mathrm{body}} > 0 \,\right]" in tex
    assert r"\dot{m}_{\mathrm{w\_1}} &= " in tex and r"m_{\mathrm{flow},\mathrm{w\_1}}" in tex
    assert r"&\quad + " in tex  # the 15-term sum is broken over lines
    assert_clean_math(tex)
    assert_clean_math(model.latex(flat=True))


# -- complete document --------------------------------------------------------------------------


def test_document_wrapper():
    tex = msd().latex(document=True)
    assert tex.startswith(r"\documentclass")
    assert r"\title{Model msd: reduced system}" in tex and tex.rstrip().endswith(r"\end{document}")
    body = msd().latex()
    assert r"\documentclass" not in body and body in tex


@pytest.mark.skipif(
    shutil.which("pdflatex") is None, reason="pdflatex not on PATH (Debian: apt-get install texlive-latex-base)"
)
@pytest.mark.parametrize("case", ["msd", "msd-flat", "position-table", "awkward", "awkward-flat"])
def test_document_compiles_with_pdflatex(case, tmp_path):
    tt = np.linspace(0, 1, 50)
    tex = {
        "msd": lambda: msd().latex(document=True),
        "msd-flat": lambda: msd().latex(flat=True, document=True),
        "position-table": lambda: driven_mass((tt, 0.1 * tt**3)).latex(document=True),
        "awkward": lambda: awkward().latex(document=True),
        "awkward-flat": lambda: awkward().latex(flat=True, document=True),
    }[case]()
    (tmp_path / "model.tex").write_text(tex, encoding="utf-8")
    run = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "model.tex"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout[-3000:]
    assert (tmp_path / "model.pdf").stat().st_size > 0
    log = (tmp_path / "model.log").read_text(errors="replace")
    assert "Missing character" not in log


# -- issue 14: a document fit for a report ----------------------------------------------------

needs_pdflatex = pytest.mark.skipif(
    shutil.which("pdflatex") is None, reason="pdflatex not on PATH (Debian: apt-get install texlive-latex-base)"
)


def slider():
    """A block pushed against stick-slip friction: its linear block is split per mode."""
    from bondsim.components import Force
    from bondsim.components.friction import KarnoppFriction

    sys = bs.System("slider")
    ground, seal = sys.add(Fixed("ground")), sys.add(KarnoppFriction("seal", F_S=100.0, F_C=80.0))
    block, push = sys.add(Mass("block", m=2.0)), sys.add(Force("push", F=50.0))
    sys.connect(ground.flange, seal.flange_a)
    sys.connect(seal.flange_b, block.flange, push.flange)
    return sys


def overfull_hboxes(log):
    """Widths [pt] of the overfull \\hbox warnings in a pdflatex log."""
    return [float(w) for w in re.findall(r"Overfull \\hbox \(([\d.]+)pt too wide\)", log)]


def test_mode_split_conditions_print_as_named_states():
    from bondsim.latex.document import document_of

    model = slider().compile()
    pieces = [item.expr for item in model.reduced.sequence if isinstance(getattr(item, "expr", None), sympy.Piecewise)]
    assert pieces, "the stick/slip block is expected to be solved per mode"
    encoded = [c for pw in pieces for _, c in pw.args if c.has(sympy.Rational(1, 4))]
    assert encoded, "blt encodes the mode case as (m - c)^2 < 1/4"
    tex = model.latex()
    assert r"\frac{1}{4}" not in tex and "^{2} <" not in tex
    assert r"\text{if } \neg\,\mathit{stuck}_{\mathrm{seal}}" in tex  # slipping: not stuck
    assert "explicit, per mode" in tex  # the BLT table names the mode split
    assert model.latex(document=True) == document_of(slider())  # API and export give one document


def test_logic_of_modes_and_relations():
    from bondsim.latex.printer import Printer
    from bondsim.structure import Relation

    stuck, dirn, z0 = sympy.Symbol("f.stuck"), sympy.Symbol("f.direction"), sympy.Symbol("__rel0")
    x, x_min = sympy.Symbol("s.x"), sympy.Symbol("s.x_min")
    namer = LatexNamer(["f.stuck", "f.direction", "s.x", "s.x_min"])
    p = Printer(
        namer,
        [Relation(z0, x_min - x, True, "s")],
        {stuck: (0.0, 1.0), dirn: (-1.0, 1.0), z0: (0.0, 1.0)},
        parameters=["s.x_min"],
    )
    half, quarter = sympy.Rational(1, 2), sympy.Rational(1, 4)
    s, d, xt, xm = (namer.name(n) for n in ("f.stuck", "f.direction", "s.x", "s.x_min"))
    assert p.logic(sympy.Lt((stuck - 1) ** 2, quarter)) == s
    assert p.logic(sympy.Lt(stuck**2, quarter)) == rf"\neg\,{s}"
    assert p.logic(sympy.Lt((dirn + 1) ** 2, quarter)) == f"{d} = -1"
    assert p.logic(z0 > half) == f"{xt} < {xm}"  # x_min - x > 0 reads x < x_min
    assert p.logic(z0 <= half) == rf"{xt} \geq {xm}"
    both = sympy.And(sympy.Lt((stuck - 1) ** 2, quarter), sympy.Lt((dirn - 1) ** 2, quarter))
    assert p.logic(both) in (rf"{s} \wedge {d} = 1", rf"{d} = 1 \wedge {s}")
    # ITE of relations simplifies to plain logic
    cond = sympy.ITE(x <= 0, sympy.false, x >= 1)
    assert p.logic(cond) == rf"{xt} \geq 1"


def test_numbers_print_as_integers_or_rounded():
    m, d, y = sympy.symbols("q.m q.direction q.y", real=True)
    expr = sympy.Float(1.0) * m - sympy.Float(1.0) * d + sympy.Float(2.0) * y**2 + 0.000355418520801335 * y
    from bondsim.latex.printer import Printer, tidy

    p = Printer(LatexNamer(["q.m", "q.direction", "q.y"]))
    tex = p.doprint(tidy(expr + 742.007630098453))
    assert "1.0" not in tex and r"1 \mathit" not in tex
    assert r"- \mathit{direction}_{\mathrm{q}}" in tex and r"2 y_{\mathrm{q}}^{2}" in tex
    assert "0.000355419 y" in tex and "742.008" in tex and "742.0076" not in tex  # 6 significant digits
    assert p.doprint(sympy.Float(2.5e-7) * y) == r"2.5 \times 10^{-7} y_{\mathrm{q}}"


def test_long_expressions_are_broken_within_the_budget():
    from bondsim.latex.layout import Breaker, tex_width
    from bondsim.latex.printer import Printer

    xs = sympy.symbols("w.x0:30", real=True)
    p = Printer(LatexNamer([s.name for s in xs]))
    br = Breaker(p)
    total = sum(xs[k] * xs[k + 1] for k in range(29))
    lines = br.fit(total, 30.0)
    assert len(lines) > 2 and all(tex_width(ln) <= 30.0 for ln in lines)
    assert all(ln.startswith("+ ") for ln in lines[1:])  # broken at top-level +
    long_case = sympy.Piecewise((total, xs[0] > 0), (-total, True))
    cases = br.fit(long_case, 30.0)[0]
    assert cases.startswith(r"\begin{cases}") and r"\begin{array}" in cases  # values stacked inside the cases
    assert tex_width(cases) <= 30.0 + 1.5


@functools.cache
def strut_document(eos, flat):
    from bondsim.models.params import load_strut

    from bondsim.latex.document import document_of

    return document_of(load_strut("naval_two_stage", eos=eos), flat=flat, title="naval_two_stage")


@needs_pdflatex
@pytest.mark.parametrize("flat", [False, True], ids=["reduced", "flat"])
@pytest.mark.parametrize("eos", ["pr", "span"])
def test_strut_documents_fit_the_page(tmp_path, eos, flat):
    """PR prints inline, Span as opaque functions; neither may run off the page."""
    from bondsim.latex import compile_pdf

    tex = strut_document(eos, flat)
    if eos == "span":
        assert r"^{\mathrm{eos}}" in tex  # opaque property functions
    else:
        assert r"^{\mathrm{eos}}" not in tex and r"\log" in tex  # the Peng-Robinson terms inline
    (tmp_path / "strut.tex").write_text(tex, encoding="utf-8")
    pdf = compile_pdf(tmp_path / "strut.tex")
    assert pdf.stat().st_size > 10000
    log = (tmp_path / "strut.log").read_text(errors="replace")
    assert max(overfull_hboxes(log), default=0.0) <= 5.0, [ln for ln in log.splitlines() if "Overfull" in ln]
    assert "Missing character" not in log


def test_strut_document_traceability():
    from bondsim.models.params import load_strut

    from bondsim.flatten import flatten
    from bondsim.structure import reduce

    tex = strut_document("pr", flat=True)
    root = bs.System("naval_two_stage")
    root.add(load_strut("naval_two_stage", eos="pr"))
    flat = flatten(root)
    # every equation numbered (one unnumbered-free row each) and described
    rows = [
        r for body in re.findall(r"\\begin\{align\}(.*?)\\end\{align\}", tex, flags=re.S) for r in body.split("\\\\\n")
    ]
    numbered = [r for r in rows if r"\notag" not in r]
    n_eq = len(flat.equations) + len(flat.initial_equations) + len(flat.events)
    assert len(numbered) == n_eq == tex.count(r"\eqdesc{")
    assert r"\eqdesc{first law (internal energy)" in tex or r"\eqdesc{first law" in tex
    assert "Seed paper: eq.~42--43" in tex  # EndStop cites the seed's end-stop equations
    assert r"pressure dynamics (eq. 8)" in tex
    # the nomenclature: every variable, mode and parameter with its unit
    nomen = tex[tex.index(r"\section*{Nomenclature}") :]
    assert nomen.count(r"\allowbreak") > 0
    for name in list(flat.variables) + list(flat.parameters) + list(flat.modes):
        assert texttt_path(name) in nomen, name
    # the reduced document: states, the BLT order (one row per block), the relations
    red = strut_document("pr", flat=False)
    reduced = reduce(flat)
    blt = red[red.index("Block-lower-triangular order") : red.index("Evaluation sequence")]
    assert len(re.findall(r"^\d+ & ", blt, flags=re.M)) == len(reduced.sequence)
    assert r"\subsection*{States}" in red and str(len(reduced.states)) + " states" in red
    assert r"\mathit{stuck}_{\mathrm{seals}}" in red


def texttt_path(name):
    from bondsim.latex.sections import texttt_path as tp

    return tp(name)


def test_strut_on_its_own_has_no_hidden_rig():
    tex = strut_document("pr", flat=True)
    assert r"\title{Model naval\_two\_stage: flattened equations}" in tex
    for hidden in ("rod", "load", "ground"):
        assert rf"\subsection*{{Component \texttt{{{hidden}}}}}" not in tex
    assert "unconnected port " + texttt_path("strut.flange_a") in tex
    assert "Unconnected: " + texttt_path("strut.flange_a") + " (cylinder (aircraft side))" in tex


def test_pdf_export_without_pdflatex_says_so(tmp_path, monkeypatch):
    from bondsim.latex import PdflatexError, export_latex

    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    with pytest.raises(PdflatexError, match="pdflatex not found on PATH"):
        export_latex(slider(), tmp_path / "slider.tex", pdf=True)
    assert (tmp_path / "slider.tex").read_text().startswith(r"\documentclass")


def test_mode_weighted_equation_is_written_per_mode():
    """stuck·dv/dt + (1 − stuck)·(f − F_slip) = 0 reads as one equation per named state."""
    from bondsim.flatten import flatten
    from bondsim.latex.sections import mode_cases

    flat = flatten(slider())
    eq = next(e for e in flat.equations if e.origin == "seal" and e.lhs.has(flat.symbol("seal.stuck")))
    stuck = flat.symbol("seal.stuck")
    cases = mode_cases(eq.lhs, eq.rhs, {stuck})
    (when_stuck, c1), (when_slipping, c2) = cases.args
    v, f = flat.symbol("seal.v"), flat.symbol("seal.f")
    assert when_stuck.lhs == der(v) and when_stuck.rhs == 0
    slip = (eq.lhs - eq.rhs).xreplace({stuck: 0})  # f - F_slip
    assert when_slipping.lhs == f and sympy.simplify(when_slipping.rhs - (f - slip)) == 0
    assert c2 is sympy.true
    tex = to_latex(flat, flat=True)
    assert r"\dot{v}_{\mathrm{seal}} = 0" in tex and r"\text{if } \mathit{stuck}_{\mathrm{seal}}" in tex
    block = tex[tex.index("stick (dv/dt") :].split(r"\eqdesc", 1)[0]
    assert r"\mathit{stuck}_{\mathrm{seal}} \dot{v}" not in block and r"1 - \mathit{stuck}" not in block


@needs_pdflatex
def test_width_estimate_against_tex(tmp_path):
    """The line breaker's width estimate against the widths TeX typesets (\\wd of an \\hbox):
    never more than 10 % narrower than TeX's, so a line fitted to the budget fits the page."""
    from bondsim.models.params import load_strut

    from bondsim.flatten import flatten
    from bondsim.latex.layout import Breaker, tex_width
    from bondsim.latex.printer import make_printer, tidy

    root = bs.System("n")
    root.add(load_strut("naval_two_stage", eos="pr"))
    flat = flatten(root)
    br = Breaker(make_printer(flat, None))
    lines = [ln for eq in flat.equations for ln in br.fit(tidy(eq.rhs), 40.0) if tex_width(ln) > 3.0]
    boxes = "\n".join(rf"\setbox0\hbox{{$\displaystyle {ln}$}}\typeout{{W{k}:\the\wd0}}" for k, ln in enumerate(lines))
    src = r"\documentclass[10pt]{article}\usepackage{amsmath,amssymb}\begin{document}" + boxes + r"\end{document}"
    (tmp_path / "w.tex").write_text(src)
    subprocess.run(["pdflatex", "-interaction=nonstopmode", "w.tex"], cwd=tmp_path, capture_output=True, timeout=120)
    widths = {int(k): float(w) for k, w in re.findall(r"W(\d+):([\d.]+)pt", (tmp_path / "w.log").read_text())}
    assert len(widths) == len(lines) > 50
    ratios = sorted((widths[k] / (10.0 * tex_width(ln)), ln) for k, ln in enumerate(lines))  # 1 em = 10 pt
    assert ratios[-1][0] <= 1.1, [r for r in ratios if r[0] > 1.1]
    assert 0.8 <= ratios[len(ratios) // 2][0] <= 1.05  # and not wastefully wide either
