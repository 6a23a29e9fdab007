"""Bond-graph elements, SCAP causality and drawings, against closed forms and domain models."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.components import Fixed, Mass, RigidLink, Spring

import bondsim as bs
from bondsim.bondgraph import (
    GENERIC,
    GY,
    MECHANICAL,
    TF,
    C,
    FlangeBond,
    I,
    MSe,
    R,
    Se,
    Sf,
    ZeroJunction,
    bond_graph,
    causality,
    draw,
    draw_word,
)
from bondsim.bondgraph.examples import C_, L_, V_, mechanical_rlc, quarter_car_bonds, quarter_car_domain, series_rlc

TIGHT = {"rtol": 1e-12, "atol": 1e-14}


def test_series_rlc_matches_its_domain_component_twin():
    t_out = np.linspace(0, 0.2, 201)
    bg = series_rlc().compile().simulate(0.2, output=t_out, **TIGHT)
    dom = mechanical_rlc().compile().simulate(0.2, output=t_out, **TIGHT)
    current, charge = bg["L.momentum"] / L_, bg["C.q"]
    assert np.max(np.abs(charge - dom["body.s"])) <= 1e-9 * np.max(np.abs(dom["body.s"]))
    assert np.max(np.abs(current - dom["body.v"])) <= 1e-9 * np.max(np.abs(dom["body.v"]))
    # and the charge settles at C·V (closed form of the steady state)
    late = series_rlc().compile().simulate(10.0, **TIGHT)  # transient exp(−R·t/2L) = e^−30
    assert late["C.q"][-1] == pytest.approx(C_ * V_, rel=1e-8)


def test_textbook_mass_spring_damper_causality_table():
    table = causality(series_rlc())
    assert table.to_dict("records") == [
        {"element": "C", "kind": "C", "causality": "integral", "dummy_derivative": ""},
        {"element": "L", "kind": "I", "causality": "integral", "dummy_derivative": ""},
    ]
    assert table.attrs["loops"] == []


def test_domain_components_are_read_as_elements():
    table = causality(mechanical_rlc()).set_index("element")
    assert table.loc["body", "kind"] == "I" and table.loc["spring", "kind"] == "C"
    assert set(table["causality"]) == {"integral"}
    kinds = dict(bond_graph(mechanical_rlc()).graph.nodes(data="kind"))
    assert kinds["damper"] == "R" and kinds["push"] == "Se" and kinds["ground"] == "Sf"


def test_rigidly_linked_masses_put_one_mass_in_derivative_causality():
    s = bs.System("linked")
    a, b, link = s.add(Mass("a", m=1.0)), s.add(Mass("b", m=2.0)), s.add(RigidLink("link"))
    k, g = s.add(Spring("k", k=100.0)), s.add(Fixed("g"))
    s.connect(a.flange, link.flange_a)
    s.connect(link.flange_b, b.flange, k.flange_b)
    s.connect(g.flange, k.flange_a)
    table = causality(s).set_index("element")
    assert sorted(table["causality"]) == ["derivative", "integral", "integral"]
    derivative = table[table["causality"] == "derivative"]
    assert derivative.index[0] in ("a", "b") and derivative["kind"].iloc[0] == "I"
    assert derivative["dummy_derivative"].iloc[0]  # index reduction chose dummy derivatives for it


def test_parallel_capacitors_are_flagged_and_still_simulate():
    C1, C2, Rp, F = 1e-3, 3e-3, 50.0, 0.2
    s = bs.System("parallel")
    src, node = s.add(Sf("supply", F=F)), s.add(ZeroJunction("node", inputs=1, outputs=3))
    c1, c2, r = s.add(C("C1", C=C1)), s.add(C("C2", C=C2)), s.add(R("leak", R=Rp))
    s.connect(src.p, node.in1)
    s.connect(node.out1, c1.p)
    s.connect(node.out2, c2.p)
    s.connect(node.out3, r.p)
    table = causality(s).set_index("element")
    assert sorted(table["causality"]) == ["derivative", "integral"]
    res = s.compile().simulate(0.5, rtol=1e-10, atol=1e-13)
    tau = Rp * (C1 + C2)
    e_exact = F * Rp * (1 - np.exp(-res.t / tau))  # (C1 + C2)·de/dt = F − e/R
    assert np.max(np.abs(res["C1.q"] / C1 - e_exact)) <= 1e-6 * F * Rp
    assert np.max(np.abs(res["C2.q"] / C2 - e_exact)) <= 1e-6 * F * Rp


def test_quarter_car_bond_graph_matches_domain_model():
    t_out = np.linspace(0, 1.0, 101)
    dom = quarter_car_domain().compile().simulate(1.0, output=t_out, **TIGHT)
    bg = quarter_car_bonds().compile().simulate(1.0, output=t_out, **TIGHT)
    # suspension deflection: the domain spring's stretch is s_body − s_wheel; the C's q is its compression
    stretch = dom["body.s"] - dom["wheel.s"]
    assert np.max(np.abs(bg["susp.q"] - stretch)) <= 1e-9 * 0.05
    assert np.max(np.abs(bg["tyre.q"] - dom["wheel.s"])) <= 1e-9 * 0.05
    assert np.max(np.abs(bg["body.momentum"] / 400.0 - dom["body.v"])) <= 1e-9 * np.max(np.abs(dom["body.v"]))


def test_flange_adapter_joins_a_domain_mass_to_a_bond_graph_spring():
    k, m, x0 = 900.0, 4.0, 0.02
    s = bs.System("adapted")
    body, adapter = s.add(Mass("body", m=m, s_start=x0)), s.add(FlangeBond("to_bonds"))
    spring = s.add(C("spring", C=1 / k, q_start=x0, bond=MECHANICAL))  # q = s − s_unstretched
    s.connect(body.flange, adapter.flange)
    s.connect(adapter.bond, spring.p)
    res = s.compile().simulate(1.0, rtol=1e-11, atol=1e-14)
    omega = np.sqrt(k / m)
    assert np.max(np.abs(res["body.s"] - x0 * np.cos(omega * res.t))) <= 1e-7 * x0


def test_drawings_are_written(tmp_path):
    assert draw(series_rlc(), tmp_path / "rlc.png").stat().st_size > 5000
    assert draw_word(quarter_car_domain(), tmp_path / "car.svg").read_text().count("<svg") == 1


def test_generic_bond_cannot_connect_to_a_mechanical_bond():
    s = bs.System("mixed")
    a, b = s.add(C("a", bond=GENERIC)), s.add(R("b", bond=MECHANICAL))
    with pytest.raises(bs.ConnectionError, match="cannot connect"):
        s.connect(a.p, b.p)


def test_transformer_scales_effort_and_gyrator_swaps_effort_and_flow():
    E, n, r, m = 6.0, 3.0, 2.0, 1.5
    s = bs.System("tf_gy")
    src, tf, mass = s.add(Se("E", E=E)), s.add(TF("lever", ratio=n)), s.add(I("m", I=m))
    src2, gy, cap = s.add(Se("E2", E=E)), s.add(GY("motor", ratio=r)), s.add(C("c", C=1.0))
    s.connect(src.p, tf.p1)
    s.connect(tf.p2, mass.p)
    s.connect(src2.p, gy.p1)
    s.connect(gy.p2, cap.p)
    res = s.compile().simulate(2.0, rtol=1e-10, atol=1e-12)
    assert res["m.momentum"][-1] == pytest.approx(E / n * 2.0, rel=1e-9)  # e2 = e1/n drives the I
    # the gyrator makes the flow into the C equal to e1/r; with e2 = r·f1 the source's flow follows
    assert res["c.q"][-1] == pytest.approx(E / r * 2.0, rel=1e-9)
    assert res["E2.p.f"][-1] == pytest.approx(-res["c.q"][-1] / r, rel=1e-9)


def test_nonlinear_capacitor_and_resistor_follow_their_laws():
    F, a, b = 0.3, 5.0, 7.0
    s = bs.System("nonlinear")
    supply, node = s.add(Sf("supply", F=F)), s.add(ZeroJunction("node", 1, 1))
    hard = s.add(C("hard", law=lambda q: a * q**3))
    drive, res_el = s.add(Sf("drive", F=F)), s.add(R("quad", law=lambda f: b * f * abs(f)))
    s.connect(supply.p, node.in1)
    s.connect(node.out1, hard.p)
    s.connect(drive.p, res_el.p)
    res = s.compile().simulate(1.0, rtol=1e-10, atol=1e-13)
    assert np.allclose(res["hard.p.e"], a * (F * res.t) ** 3, rtol=1e-8, atol=1e-12)
    assert np.allclose(res["quad.p.e"], b * F * F, rtol=1e-12)


def test_word_bond_graph_and_causality_of_the_two_stage_strut(tmp_path):
    from bondsim.models import load_strut

    from bondsim.bondgraph.draw import word_graph
    from bondsim.bondgraph.graph import leaves

    system = bs.System("naval_two_stage")
    system.add(load_strut("naval_two_stage", eos="ideal"))
    graph = word_graph(system)
    components = {n for n, kind in graph.nodes(data="kind") if kind == "component"}
    assert components == {leaf.path for leaf in leaves(system)}
    assert {d["label"] for _, _, d in graph.edges(data=True)} == {"F, v", "p, Q", "T, Q̇"}
    assert draw_word(system, tmp_path / "strut.png").stat().st_size > 20000
    # SCAP and index reduction are independent: no storage element of the strut is in derivative
    # causality, and index reduction chose no dummy derivative
    table = causality(system)
    assert set(table["causality"]) == {"integral"} and {"strut.primary", "strut.lower"} <= set(table["element"])
    assert system.compile().reduced.dummies == []


def test_modulated_source_follows_its_time_expression():
    import sympy

    s = bs.System("modulated")
    src, res_el = s.add(MSe("drive", E=2.0 * sympy.sin(3 * bs.t))), s.add(R("load", R=4.0))
    s.connect(src.p, res_el.p)
    res = s.compile().simulate(1.0, output=21)
    assert np.allclose(res["load.p.e"], 2.0 * np.sin(3 * res.t), rtol=1e-12, atol=1e-12)
    assert np.allclose(res["load.p.f"], 0.5 * np.sin(3 * res.t), rtol=1e-12, atol=1e-12)  # f = e/R
