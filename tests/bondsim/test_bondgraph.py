"""Bond-graph elements, SCAP causality and drawings, against closed forms and domain models."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.components import Damper, Fixed, Force, Mass, RigidLink, Spring

import bondsim as bs
from bondsim.bondgraph import (
    GENERIC,
    GY,
    MECHANICAL,
    TF,
    C,
    FlangeBond,
    I,
    OneJunction,
    R,
    Se,
    Sf,
    ZeroJunction,
    bond_graph,
    causality,
    draw,
    draw_word,
)

TIGHT = {"rtol": 1e-12, "atol": 1e-14}
L_, C_, R_, V_ = 0.5, 2e-3, 3.0, 12.0  # series RLC: inductance, capacitance, resistance, source


def series_rlc():
    """Se -> 1-junction -> I, C, R: the textbook series circuit (and mass-spring-damper)."""
    s = bs.System("rlc")
    src, j = s.add(Se("source", E=V_)), s.add(OneJunction("loop", inputs=1, outputs=3))
    ind, cap, res = s.add(I("L", I=L_)), s.add(C("C", C=C_)), s.add(R("R", R=R_))
    s.connect(src.p, j.in1)
    s.connect(j.out1, ind.p)
    s.connect(j.out2, cap.p)
    s.connect(j.out3, res.p)
    return s


def mechanical_rlc():
    """The same circuit from domain components: force V, mass L, spring 1/C, damper R to ground."""
    s = bs.System("msd")
    g, k, d = s.add(Fixed("ground")), s.add(Spring("spring", k=1 / C_)), s.add(Damper("damper", d=R_))
    m, f = s.add(Mass("body", m=L_)), s.add(Force("push", F=V_))
    s.connect(g.flange, k.flange_a, d.flange_a)
    s.connect(k.flange_b, d.flange_b, m.flange, f.flange)
    return s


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


def quarter_car_domain(ms=400.0, mu=40.0, ks=2e4, cs=1500.0, kt=2e5):
    s = bs.System("quarter_car")
    body, wheel = s.add(Mass("body", m=ms, s_start=0.05)), s.add(Mass("wheel", m=mu))
    susp, damp, tyre = s.add(Spring("susp", k=ks)), s.add(Damper("damp", d=cs)), s.add(Spring("tyre", k=kt))
    road = s.add(Fixed("road"))
    s.connect(road.flange, tyre.flange_a)
    s.connect(tyre.flange_b, wheel.flange, susp.flange_a, damp.flange_a)
    s.connect(susp.flange_b, damp.flange_b, body.flange)
    return s


def quarter_car_bonds(ms=400.0, mu=40.0, ks=2e4, cs=1500.0, kt=2e5):
    """1-junctions for the body, wheel and suspension-stretch velocities, 0-junctions for the forces."""
    s = bs.System("quarter_car_bg")
    add = s.add
    v_body, v_wheel = add(OneJunction("v_body", 0, 2, MECHANICAL)), add(OneJunction("v_wheel", 1, 2, MECHANICAL))
    body, wheel = add(I("body", I=ms, bond=MECHANICAL)), add(I("wheel", I=mu, bond=MECHANICAL))
    f_susp, v_rel = add(ZeroJunction("f_susp", 1, 2, MECHANICAL)), add(OneJunction("v_rel", 1, 2, MECHANICAL))
    susp, damp = add(C("susp", C=1 / ks, q_start=0.05, bond=MECHANICAL)), add(R("damp", R=cs, bond=MECHANICAL))
    f_tyre, road = add(ZeroJunction("f_tyre", 2, 1, MECHANICAL)), add(Sf("road", F=0.0, bond=MECHANICAL))
    tyre = add(C("tyre", C=1 / kt, bond=MECHANICAL))
    s.connect(v_body.out1, body.p)
    s.connect(v_body.out2, f_susp.in1)  # v_body = v_wheel + v_stretch at the suspension force
    s.connect(f_susp.out1, v_wheel.in1)
    s.connect(f_susp.out2, v_rel.in1)
    s.connect(v_rel.out1, susp.p)  # q = stretch, e = k·stretch (tension)
    s.connect(v_rel.out2, damp.p)
    s.connect(v_wheel.out1, wheel.p)
    s.connect(v_wheel.out2, f_tyre.in1)
    s.connect(road.p, f_tyre.in2)  # a road at rest
    s.connect(f_tyre.out1, tyre.p)
    return s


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
