"""LaTeX export (bondsim.latex): readable names, grouping, tables, and a pdflatex build."""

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
        assert r"\subsection*{Component \texttt{%s}}" % comp in tex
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
