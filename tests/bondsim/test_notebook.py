"""Notebook display: HTML views of System and Result, mapping behaviour of Result."""

from __future__ import annotations


def test_result_behaves_as_a_mapping_of_its_series(msd):
    model, _ = msd
    res = model.simulate(0.1, initial={"body.s": 0.01}, output=11)
    assert len(res) == len(res.names) and list(res) == res.names
    assert "body.s" in res and "nothing.here" not in res
    html = res._repr_html_()
    assert "<table>" in html and "body.s" in html and "11 points" in html


def test_system_html_lists_the_component_tree(build_msd):
    system, _ = build_msd()
    html = system._repr_html_()
    for child in ("ground", "spring", "damper", "body"):
        assert f"<code>{child}</code>" in html
    assert "flange_a (translational)" in html


def test_result_is_indexed_by_the_components_own_symbols(build_msd):
    system, parts = build_msd()
    model = system.compile()
    res = model.simulate(0.05, initial={"body.s": 0.01}, output=6)
    body = parts["body"]
    assert res[body.s] is res["body.s"] and res[body.v] is res["body.v"]
    assert body.s in res


def test_compiled_model_shows_its_reduced_equations_in_a_notebook(msd):
    model, _ = msd
    assert model._repr_latex_() == model.latex()
