"""Example models built twice, as bond graphs and from domain components (docs, tests, gallery).

* :func:`series_rlc` — Se → 1-junction → I, C, R: the series RLC circuit on generic bonds;
  :func:`mechanical_rlc` is its twin from Force, Mass, Spring and Damper (V→F, L→m, 1/C→k, R→d);
* :func:`quarter_car_bonds` — a quarter car on mechanical bonds; :func:`quarter_car_domain` its twin.
"""

from __future__ import annotations

import bondsim as bs
from bondsim.components import Damper, Fixed, Force, Mass, Spring

from .elements import MECHANICAL, C, I, OneJunction, R, Se, Sf, ZeroJunction

L_, C_, R_, V_ = 0.5, 2e-3, 3.0, 12.0  # series RLC: inductance [H], capacitance [F], resistance [Ω], source [V]


def series_rlc(L_=L_, C_=C_, R_=R_, V_=V_) -> bs.System:
    """Se -> 1-junction -> I, C, R: the textbook series circuit (and mass-spring-damper)."""
    s = bs.System("rlc")
    src, j = s.add(Se("source", E=V_)), s.add(OneJunction("loop", inputs=1, outputs=3))
    ind, cap, res = s.add(I("L", I=L_)), s.add(C("C", C=C_)), s.add(R("R", R=R_))
    s.connect(src.p, j.in1)
    s.connect(j.out1, ind.p)
    s.connect(j.out2, cap.p)
    s.connect(j.out3, res.p)
    return s


def mechanical_rlc(L_=L_, C_=C_, R_=R_, V_=V_) -> bs.System:
    """The same circuit from domain components: force V, mass L, spring 1/C, damper R to ground."""
    s = bs.System("msd")
    g, k, d = s.add(Fixed("ground")), s.add(Spring("spring", k=1 / C_)), s.add(Damper("damper", d=R_))
    m, f = s.add(Mass("body", m=L_)), s.add(Force("push", F=V_))
    s.connect(g.flange, k.flange_a, d.flange_a)
    s.connect(k.flange_b, d.flange_b, m.flange, f.flange)
    return s


def quarter_car_domain(ms=400.0, mu=40.0, ks=2e4, cs=1500.0, kt=2e5, lift=0.05) -> bs.System:
    s = bs.System("quarter_car")
    body, wheel = s.add(Mass("body", m=ms, s_start=lift)), s.add(Mass("wheel", m=mu))
    susp, damp, tyre = s.add(Spring("susp", k=ks)), s.add(Damper("damp", d=cs)), s.add(Spring("tyre", k=kt))
    road = s.add(Fixed("road"))
    s.connect(road.flange, tyre.flange_a)
    s.connect(tyre.flange_b, wheel.flange, susp.flange_a, damp.flange_a)
    s.connect(susp.flange_b, damp.flange_b, body.flange)
    return s


def quarter_car_bonds(ms=400.0, mu=40.0, ks=2e4, cs=1500.0, kt=2e5, lift=0.05) -> bs.System:
    """1-junctions for the body, wheel and suspension-stretch velocities, 0-junctions for the forces."""
    s = bs.System("quarter_car_bg")
    add = s.add
    v_body, v_wheel = add(OneJunction("v_body", 0, 2, MECHANICAL)), add(OneJunction("v_wheel", 1, 2, MECHANICAL))
    body, wheel = add(I("body", I=ms, bond=MECHANICAL)), add(I("wheel", I=mu, bond=MECHANICAL))
    f_susp, v_rel = add(ZeroJunction("f_susp", 1, 2, MECHANICAL)), add(OneJunction("v_rel", 1, 2, MECHANICAL))
    susp, damp = add(C("susp", C=1 / ks, q_start=lift, bond=MECHANICAL)), add(R("damp", R=cs, bond=MECHANICAL))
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
