"""Block-lower-triangular ordering, tearing, and per-block symbolic solving.

The matched equation–unknown graph is sorted into strongly connected
components (Tarjan via networkx).  Each block is solved with sympy if it is
linear in its unknowns and small; otherwise it is torn: tear variables become
unknowns of the numeric solver, the rest of the block is solved explicitly.
A linear block whose coefficients depend on discrete modes is solved once per
mode combination, and a coefficient that vanishes in some mode is refused with
a StructureError rather than divided by.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import networkx as nx
import numpy as np
import sympy

from ..errors import StructureError
from ..expressions import contains, negative, product, total
from .state import Assign, ModeValues, SequenceItem, TornBlock

if TYPE_CHECKING:
    from .relations import Relation
    from .state import SystemStructure

__all__ = ["Assign", "TornBlock", "sort_and_tear"]

MAX_SYMBOLIC_LINEAR_BLOCK = 4
SINGULARITY_PROBES = 3  # random points at which a linear block's matrix is evaluated
MAX_CHECKED_MODES = 8  # a coefficient is checked in all 2^8 combinations of at most this many modes


def _factor_of(term: sympy.Expr, var: sympy.Symbol) -> sympy.Expr | None:
    """c where ``term`` = c·var with c free of var (as sympy's as_independent gives it), else None."""
    if term == var:
        return sympy.S.One
    if isinstance(term, sympy.Mul):
        depend = [a for a in term.args if var in a.free_symbols]
        if depend == [var]:
            return product(*[a for a in term.args if a is not var])
    return None


def _linear_split(expr: sympy.Expr, var: sympy.Symbol) -> tuple[sympy.Expr, sympy.Expr]:
    """(∂expr/∂var, expr at var = 0).  Fast path for a sum whose terms contain var
    only as a factor (most equations); anything else through diff and subs."""
    if isinstance(expr, sympy.Add):
        coeffs, rest = [], []
        for term in expr.args:
            if var not in term.free_symbols:
                rest.append(term)
                continue
            c = _factor_of(term, var)
            if c is None:
                break
            coeffs.append(c)
        else:
            return total(*coeffs), total(*rest)
    return sympy.diff(expr, var), expr.subs(var, 0)


def _linear_solution(var: sympy.Symbol, coeff: sympy.Expr, rest: sympy.Expr) -> sympy.Expr | None:
    """var from expr = 0, given ``coeff`` = ∂expr/∂var and ``rest`` = expr at var = 0, if expr is linear in var."""
    if coeff == 0 or contains(coeff, var):
        return None
    if contains(rest, sympy.zoo, sympy.nan):
        return None
    if coeff is sympy.S.One:  # (x/1 is x itself)
        return negative(rest)
    return product(negative(rest), sympy.Pow(coeff, -1))


def _numerically_singular(jac: sympy.Matrix) -> bool | None:
    """Whether the symbolic matrix ``jac`` is singular, judged at random points of its
    free symbols (an identically singular matrix is singular at every point; a regular
    one is singular only on a set of measure zero); None if it cannot be evaluated there.

    A symbolic determinant is not an option: with the coefficients of a real-gas
    equation of state, sympy's fraction-free elimination (cancel at every step) runs
    for minutes on a 4 x 4 block.
    """
    symbols = sorted(jac.free_symbols, key=str)
    rng = random.Random(len(symbols))  # deterministic: the sequence keys the code cache
    for _ in range(SINGULARITY_PROBES):
        point = {x: sympy.Float(rng.uniform(0.5, 2.0)) for x in symbols}
        try:
            a = np.array(jac.xreplace(point).evalf(), dtype=complex)
        except (TypeError, ValueError):
            continue
        if not np.all(np.isfinite(a)):
            continue
        scale = float(np.prod(np.linalg.norm(a, axis=1)))
        return bool(scale == 0.0 or abs(np.linalg.det(a)) <= 1e-10 * scale)
    return None


def _solve_linear(residuals: list[sympy.Expr], vars_: list[sympy.Symbol]) -> list[sympy.Expr] | None:
    """Symbolic solution of residuals linear in vars_, or None if singular (or not
    decidably regular: the block is then torn and solved numerically)."""
    jac = sympy.Matrix([[sympy.diff(r, v) for v in vars_] for r in residuals])
    rest = sympy.Matrix([r.xreplace({v: 0 for v in vars_}) for r in residuals])
    if _numerically_singular(jac) is not False:
        return None
    try:
        return list(jac.LUsolve(-rest))
    except ValueError:  # sympy found a zero pivot after all
        return None


def _solve_torn_linear(torn: TornBlock) -> list[SequenceItem] | None:
    """A linear torn block made explicit: eliminate the explicit part, solve the small tear system symbolically."""
    inner: dict[sympy.Symbol, sympy.Expr] = {}
    for a in torn.assigns:
        inner[a.var] = a.expr.xreplace(inner)
    solved = _solve_linear([r.xreplace(inner) for r in torn.residuals], torn.tears)
    if solved is None:
        return None
    tears: list[SequenceItem] = [Assign(v, x, o) for v, x, o in zip(torn.tears, solved, torn.origins, strict=True)]
    return tears + torn.assigns


def _ordered(cond: Any) -> Iterator[int]:
    """Topological order of the condensed graph, ties broken by equation index."""
    order: Iterator[int] = nx.lexicographical_topological_sort(cond, key=lambda c: min(cond.nodes[c]["members"]))
    return order


def _mode_cases(modes: list[sympy.Symbol], values: ModeValues) -> Iterator[dict[sympy.Symbol, float]]:
    for combo in itertools.product(*(values[m] for m in modes)):
        yield dict(zip(modes, combo, strict=True))


@dataclass
class _BlockSolver:
    """Solves the blocks of one matched system: equation i determines unknown ``e2v[i]``."""

    exprs: list[sympy.Expr]
    origins: list[str]
    descriptions: Sequence[str]
    unknowns: list[sympy.Symbol]
    e2v: dict[int, int]
    inc: list[set[int]]
    mode_values: ModeValues
    relations: dict[sympy.Symbol, Relation]
    # explicit solutions that divide by a coefficient vanishing in a mode, with that mode
    suspects: list[tuple[Assign, int, dict[sympy.Symbol, float]]] = field(default_factory=list)

    def solve(self, block: list[int]) -> list[SequenceItem]:
        """The items that compute the unknowns of one block (equation indices, sorted)."""
        if len(block) == 1:
            return [self._single(block[0])]
        vars_ = [self.unknowns[self.e2v[i]] for i in block]
        linear = self._is_linear(block, vars_)
        if linear:
            split = self._mode_split(block, vars_)
            if split is not None:
                return split
        if linear and len(block) <= MAX_SYMBOLIC_LINEAR_BLOCK:
            solved = _solve_linear([self.exprs[i] for i in block], vars_)
            if solved is not None:
                return [Assign(v, x, self.origins[i]) for v, x, i in zip(vars_, solved, block, strict=True)]
        torn = self._tear(block)
        if linear and len(torn.tears) <= MAX_SYMBOLIC_LINEAR_BLOCK:
            explicit = _solve_torn_linear(torn)
            if explicit is not None:
                return explicit
        return [torn]

    def _is_linear(self, block: list[int], vars_: list[sympy.Symbol]) -> bool:
        return all(
            not sympy.diff(self.exprs[i], v).has(*vars_)
            for i in block
            for v in vars_
            if v in self.exprs[i].free_symbols
        )

    def _single(self, i: int) -> SequenceItem:
        var = self.unknowns[self.e2v[i]]
        coeff, rest = _linear_split(self.exprs[i], var)
        sol = _linear_solution(var, coeff, rest)
        if sol is not None:
            assign = Assign(var, sol, self.origins[i])
            case = self._vanishing_mode(coeff)
            if case is not None:
                self.suspects.append((assign, i, case))
            return assign
        return TornBlock([var], [], [self.exprs[i]], [self.origins[i]])

    def _modes_in(self, expr: sympy.Expr) -> list[sympy.Symbol]:
        return sorted(expr.free_symbols & self.mode_values.keys(), key=str)

    def _vanishing_mode(self, coeff: sympy.Expr) -> dict[sympy.Symbol, float] | None:
        """A combination of relation modes in which the coefficient ``coeff`` is
        identically zero, if any.

        Only the modes of event-generating relations count: they follow the
        continuous state, so each of their combinations can occur.  A mode a
        component declares is switched by the component's own event logic, which
        may never enter the singular value (friction under prescribed motion never
        sticks); there the division stays, and a run that enters such a mode
        stops with a non-finite value.
        """
        modes = [m for m in self._modes_in(coeff) if m in self.relations]
        if not modes or len(modes) > MAX_CHECKED_MODES:
            return None
        return next((case for case in _mode_cases(modes, self.mode_values) if coeff.xreplace(case) == 0), None)

    def mode_singular_error(self, sequence: list[SequenceItem]) -> StructureError | None:
        """The error for the first explicit solution left in ``sequence`` that divides
        by a coefficient vanishing in some mode (in that mode nothing determines
        its variable); None if there is none.  Solutions that a later symbolic
        solve of the whole block replaced are not in the sequence."""
        final = {id(a) for item in sequence for a in ([item] if isinstance(item, Assign) else item.assigns)}
        for assign, i, case in self.suspects:
            if id(assign) in final:
                var = assign.var
                return StructureError(
                    f"equation '{self.descriptions[i]}' is the only one that determines {var}, but {var} drops "
                    f"out of it when {self._describe(case)}: in that mode no equation determines {var} "
                    "(e.g. a connection with no mass between elements whose force depends on velocity in "
                    "some modes only; add a Mass or a Damper there)",
                    [self.descriptions[i]],
                    [var.name],
                )
        return None

    def _describe(self, case: dict[sympy.Symbol, float]) -> str:
        """A combination of relation modes in words: which zero-crossing tests hold."""
        parts = []
        for mode, value in case.items():
            rel = self.relations[mode]
            op = ">" if rel.strict else ">="
            parts.append(f"'{rel.indicator} {op} 0' ({rel.origin}) is {'true' if value else 'false'}")
        return " and ".join(parts)

    def _mode_split(self, block: list[int], vars_: list[sympy.Symbol]) -> list[SequenceItem] | None:
        """A linear block whose coefficients depend on discrete modes (stick/slip)
        is solved once per mode combination and the solutions joined by Piecewise,
        so no mode ever divides by a coefficient that vanishes in another mode."""
        coefficients = [sympy.diff(self.exprs[i], v) for i in block for v in vars_]
        coeff_modes = sorted({m for c in coefficients for m in self._modes_in(c)}, key=str)
        if not coeff_modes:
            return None
        cases = []
        for case in _mode_cases(coeff_modes, self.mode_values):
            case_exprs = list(self.exprs)
            for i in block:
                case_exprs[i] = self.exprs[i].xreplace(case)
            items = replace(self, exprs=case_exprs).solve(block)
            if any(isinstance(it, TornBlock) for it in items):
                return None
            explicit: dict[sympy.Symbol, sympy.Expr] = {}
            for a in items:
                assert isinstance(a, Assign)
                explicit[a.var] = a.expr.xreplace(explicit)
            cond = sympy.And(*[sympy.Lt((m - val) ** 2, sympy.Rational(1, 4)) for m, val in case.items()])
            cases.append((cond, explicit))
        out: list[SequenceItem] = []
        for v, i in zip(vars_, block, strict=True):
            pieces = [(explicit[v], cond) for cond, explicit in cases[:-1]] + [(cases[-1][1][v], True)]
            out.append(Assign(v, sympy.Piecewise(*pieces), self.origins[i]))
        return out

    def _tear(self, block: list[int]) -> TornBlock:
        """Greedy tearing: tear the most-connected variable, order the rest, recurse."""
        torn = TornBlock([])
        block_vars = {self.e2v[i] for i in block}
        degree = {j: sum(1 for i in block if j in self.inc[i]) for j in block_vars}
        tear_var = max(sorted(block_vars), key=degree.__getitem__)
        v2e = {self.e2v[i]: i for i in block}
        res_eq = v2e[tear_var]
        torn.tears.append(self.unknowns[tear_var])
        torn.residuals.append(self.exprs[res_eq])
        torn.origins.append(self.origins[res_eq])
        rest = sorted(set(block) - {res_eq})
        dg = nx.DiGraph()
        dg.add_nodes_from(rest)
        for i in rest:
            for j in sorted(self.inc[i]):
                if j in block_vars and j != tear_var and v2e[j] != i:
                    dg.add_edge(v2e[j], i)
        cond = nx.condensation(dg)
        for c in _ordered(cond):
            for item in self.solve(sorted(cond.nodes[c]["members"])):
                if isinstance(item, Assign):
                    torn.assigns.append(item)
                else:  # nested nonlinear part: its tears join this block's
                    torn.assigns.extend(item.assigns)
                    torn.tears.extend(item.tears)
                    torn.residuals.extend(item.residuals)
                    torn.origins.extend(item.origins)
        return torn


def _blocks(e2v: dict[int, int], inc: list[set[int]]) -> Iterator[list[int]]:
    """The strongly connected blocks of the matched graph, in evaluation order."""
    v2e = {v: e for e, v in e2v.items()}
    dg = nx.DiGraph()
    dg.add_nodes_from(range(len(inc)))
    for i, vs in enumerate(inc):
        for j in sorted(vs):  # sorted: the order must not depend on hash seeds (code cache keys)
            if v2e[j] != i:
                dg.add_edge(v2e[j], i)
    cond = nx.condensation(dg)
    for c in _ordered(cond):
        yield sorted(cond.nodes[c]["members"])


def _check_finite(sequence: list[SequenceItem], s: SystemStructure) -> None:
    """No solved expression may hold a division by zero (zoo) or nan."""
    for item in sequence:
        assigns = [item] if isinstance(item, Assign) else item.assigns
        for a in assigns:
            if contains(a.expr, sympy.zoo, sympy.nan):
                raise StructureError(
                    f"solving the equations of {a.origin} for {a.var} divides by zero in some mode "
                    "(structurally singular there)",
                    [d for d, o in zip(s.descriptions, s.origins, strict=True) if o == a.origin],
                    [a.var.name],
                )


def sort_and_tear(s: SystemStructure) -> SystemStructure:
    """Pass 7: the evaluation sequence of Assign and TornBlock items.

    Reads the final ``matching`` over ``unknowns``; returns the structure with
    ``sequence`` (which computes every algebraic unknown and every state
    derivative, in BLT order).  Raises StructureError if an unknown would be
    computed by dividing by a coefficient that vanishes in some mode.
    """
    unknowns = [s.variables[j] for j in s.unknowns]
    local = {j: k for k, j in enumerate(s.unknowns)}
    e2v = {e: local[v] for e, v in s.matching.items()}
    inc = [{local[j] for j in vs if j in local} for vs in s.incidence]  # (the integer graph: no walk of the equations)
    solver = _BlockSolver(
        s.equations, s.origins, s.descriptions, unknowns, e2v, inc, s.mode_values, {r.mode: r for r in s.relations}
    )
    sequence = [item for block in _blocks(e2v, inc) for item in solver.solve(block)]
    error = solver.mode_singular_error(sequence)
    if error is not None:
        raise error
    _check_finite(sequence, s)
    return replace(s, sequence=sequence)
