"""media.base.derivative (SymEngine's differentiation, written back in the caller's symbols) against
sympy's own diff: the same function of (T, v), in the same (positive) symbols."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from bondsim.components.media.base import T_SYM, V_SYM, derivative
from bondsim.components.media.cubic import PengRobinson
from bondsim.components.media.span import SpanNitrogen

#: (T [K], v [m^3/kg]): gas states from the strut's precharge to its hottest drop
STATES = [(250.0, 3e-3), (300.0, 1e-3), (700.0, 5e-4), (400.0, 2.5e-3)]


@pytest.mark.parametrize("eos", [SpanNitrogen(), PengRobinson()], ids=["span", "pr"])
@pytest.mark.parametrize("key", ["p", "u"])
@pytest.mark.parametrize("wrt", [T_SYM, V_SYM], ids=["T", "v"])
def test_derivative_is_sympys_diff(eos, key, wrt):
    expr = eos._expressions[key]
    ours, theirs = derivative(expr, wrt), sp.diff(expr, wrt)
    assert ours.free_symbols <= {T_SYM, V_SYM}  # the caller's symbols, assumptions kept
    f_ours, f_theirs = (sp.lambdify((T_SYM, V_SYM), e) for e in (ours, theirs))
    for T, v in STATES:
        np.testing.assert_allclose(f_ours(T, v), f_theirs(T, v), rtol=1e-12)


def test_derivative_of_a_closed_form():
    """d/dT of T^2 log(v) + exp(-T/v) by hand."""
    T, v = T_SYM, V_SYM
    got = derivative(T**2 * sp.log(v) + sp.exp(-T / v), T)
    assert sp.simplify(got - (2 * T * sp.log(v) - sp.exp(-T / v) / v)) == 0
