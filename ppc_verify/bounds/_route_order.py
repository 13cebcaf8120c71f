"""ᾱ of an expression ρ(t): the routes of the rigorous sup engine, in order.

Preparation and validity first (``_pieces``, ``_validity``: a failure is the outcome), then the
exact rational route (``_exact_routes``), then the interval branch-and-bound with its tail proof
(``_branch_and_bound``, ``_tail``), then sympy's exact candidate (``_symbolic``), accepted only
as proven by the numeric enclosure (see docs/theory.md, "Computing ᾱ"). An unproven candidate
is never returned as a bound.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Literal

import sympy

from .._budget import Deadline, time_limit
from .._errors import BudgetExceeded
from .._numbers import format_exact
from ._alpha_result import AlphaBar, invalid_bar, rational_bar, short_above, short_below
from ._arb_eval import sign_of_constant
from ._branch_and_bound import Numeric, numeric
from ._expression_nodes import UnsupportedExpression
from ._outcomes import Failure, Outcome, failure
from ._pieces import PREC, Analysis, num_text
from ._symbolic import Candidate4, exact_bounds, prove_interior_max, symbolic
from ._validity import check_c1, check_validity

__all__ = ["Route", "run"]

Route = Literal["auto", "symbolic", "numeric"]
Refine = Callable[[float], tuple[Fraction, Fraction] | None]

SYMBOLIC_SHARE = 1.0  # seconds for sympy once the numeric route has an enclosure
PERIODIC_SYMBOLIC_SHARE = 3.0  # ... for a periodic rho (sympy is the only exact route there)


def run(e: sympy.Expr, deadline: Deadline, route: Route, budget: float) -> AlphaBar:
    """ᾱ of the prepared expression e by ``route``; raises `BudgetExceeded` when out of time."""
    an = Analysis(e, deadline)
    early = _validated(an, e, route)
    if early is not None:
        return early

    def refine(tol: float) -> tuple[Fraction, Fraction] | None:
        an.deadline = Deadline(max(1.0, budget / 2))
        try:
            with time_limit(max(1.0, budget / 2) + 0.5, "refining alpha_bar"):
                r = numeric(an, tol, prec=PREC + int(-math.log2(tol)))
        except BudgetExceeded:
            return None
        return None if isinstance(r, Failure) else (r.lower, r.upper)

    # 1. the rigorous numeric route (it is exact already when the max is at a piece end); with
    # route "symbolic" it still runs, as the proof of sympy's candidate (never as the answer)
    num = _numeric_step(an, deadline, route, budget)
    if isinstance(num, Failure) and num.outcome is Outcome.unbounded_above:
        return invalid_bar(num.message, "interval branch-and-bound")
    if route == "numeric" or (
        route == "auto" and isinstance(num, Numeric) and num.exact is not None
    ):
        if isinstance(num, Failure):
            return invalid_bar(num.message, "interval branch-and-bound")
        return _from_numeric(an, num, refine)
    return _with_symbolic(an, num, deadline, route, budget, refine)


def _validated(an: Analysis, e: sympy.Expr, route: Route) -> AlphaBar | None:
    """The result when preparation, an exact route or the validity of ρ decides it, else None."""
    try:
        problem = an.prepare()
    except UnsupportedExpression as exc:
        return invalid_bar(f"unsupported expression: {exc}", "validity check")
    if problem is not None:
        return invalid_bar(problem.message, "validity check")
    if route == "auto" and not an.points:
        from ._exact_routes import rational_pieces, sympy_rational_pieces

        pieces_q = sympy_rational_pieces(an)
        exact_bar = None if pieces_q is None else rational_pieces(pieces_q)
        if exact_bar is not None:
            return exact_bar
    if not e.has(an.t):
        s = sign_of_constant(e)
        if s == 1:
            return rational_bar(Fraction(0), "constant rho: alpha = 0", 0.0, exact=sympy.S.Zero)
        if s is None:
            return invalid_bar("could not decide the sign of the constant rho", "validity check")
        return invalid_bar(f"rho(t) <= 0 at t = 0 (rho = {e})", "validity check")
    try:
        problem = check_c1(an)
        if problem is not None:
            return invalid_bar(problem.message, "validity check (C^1 at the Piecewise breaks)")
        an.detect_period()
        problem = check_validity(an)
        if problem is not None:
            return invalid_bar(problem.message, "validity check (rho > 0, inf rho > 0)")
    except UnsupportedExpression as exc:
        return invalid_bar(f"unsupported expression: {exc}", "validity check")
    return None


def _numeric_step(
    an: Analysis, deadline: Deadline, route: Route, budget: float
) -> Numeric | Failure:
    """The branch-and-bound with its share of the budget (a failure when it fails)."""
    an.deadline = deadline.sub(0.6 * budget) if route != "numeric" else deadline
    try:
        return numeric(an)
    except BudgetExceeded:
        if deadline.expired():
            raise
        return failure(Outcome.numeric_out_of_share, seconds=0.6 * budget)
    finally:
        an.deadline = deadline


def _with_symbolic(
    an: Analysis, num: Numeric | Failure, deadline: Deadline, route: Route, budget: float,
    refine: Refine,
) -> AlphaBar:
    """sympy's exact candidate, accepted only as proven by the numeric enclosure ``num``."""
    # when the numeric route has proven a tight enclosure already, sympy only gets a short share
    if isinstance(num, Numeric) and route == "auto":
        share = SYMBOLIC_SHARE if an.periodic is None else PERIODIC_SYMBOLIC_SHARE
        an.deadline = deadline.sub(min(share, 0.3 * budget))
    sym: Candidate4 | Failure
    try:
        sym = symbolic(an)
    except UnsupportedExpression as exc:
        sym = failure(Outcome.symbolic_unsupported, error=exc)
    except BudgetExceeded:
        if deadline.expired() or not isinstance(num, Numeric):
            raise
        sym = failure(Outcome.symbolic_out_of_share)
    finally:
        an.deadline = deadline
    if isinstance(sym, Failure):
        if sym.outcome is Outcome.unbounded_above:
            return invalid_bar(sym.message, "symbolic: limit at infinity")
        if route == "symbolic":
            return invalid_bar(f"symbolic route failed: {sym.message}", "symbolic")
        if isinstance(num, Numeric):
            return _from_numeric(an, num, refine, note=f"symbolic route: {sym.message}")
        return invalid_bar(num.message, "interval branch-and-bound")
    exact, where, method, interior = sym
    lo, hi, val = exact_bounds(exact)
    if not isinstance(num, Numeric):
        # sympy's candidate is not a proof (its critical points and limit are not certified):
        # an unproven bound never decides a condition
        return invalid_bar(
            f"could not prove alpha_bar: the symbolic candidate {num_text(val)} was not confirmed "
            f"by the rigorous route ({num.message})",
            method + "; not proven",
        )
    if hi < num.lower:
        # a certified value of alpha beats the "exact" sup: sympy missed a critical point
        return _from_numeric(an, num, refine, note="symbolic result rejected by the check")
    if lo > num.upper:
        return invalid_bar("internal inconsistency of the symbolic and numeric routes", method)
    return _proven_candidate(an, num, deadline, sym, (lo, hi, val), refine)


def _proven_candidate(
    an: Analysis,
    num: Numeric,
    deadline: Deadline,
    sym: Candidate4,
    bounds: tuple[Fraction, Fraction, float],
    refine: Refine,
) -> AlphaBar:
    """sympy's candidate inside the numeric enclosure: exact when proven, else enclosed."""
    exact, where, method, interior = sym
    lo, hi, val = bounds
    rational = Fraction(int(exact.p), int(exact.q)) if exact.is_Rational else None
    upper = rational if rational is not None else short_above(hi)
    lower = rational if rational is not None else short_below(lo)
    proven = False
    if interior is not None:
        try:
            proven = prove_interior_max(an, interior[0], interior[1], exact)
        except BudgetExceeded:
            if deadline.expired():
                raise
    if proven:
        method += (
            "; proven: alpha'(t*) = 0 exactly, alpha'' < 0 around t*, alpha < sup elsewhere "
            f"by {num.method}"
        )
    else:
        # an unproven candidate is never used (docs/theory.md, "rigorous numeric"): the result is
        # the numeric enclosure alone, and the candidate is only named in the method
        method += f"; sympy's candidate {_sup_string(exact)} not proven exact (bounds from {num.method})"
        return AlphaBar(
            None, val, short_above(num.upper), short_below(num.lower), method, True, where, _refine=refine,
        )
    return AlphaBar(
        _sup_string(exact), val, upper, lower, method, True, where, exact=exact, _refine=refine,
    )


def _from_numeric(an: Analysis, num: Numeric, refine: Refine, note: str | None = None) -> AlphaBar:
    """The numeric route's enclosure as the result (exact when it found the sup exactly)."""
    method = num.method + (f" ({note})" if note else "")
    if num.exact is not None:
        exact = num.exact
        try:
            with time_limit(min(SYMBOLIC_SHARE / 2, an.deadline.remaining() * 0.2), "simplify"):
                exact = sympy.simplify(exact)
        except BudgetExceeded:
            an.check("simplify")
        lo, hi, val = exact_bounds(exact)
        if exact.is_Rational:
            q = Fraction(int(exact.p), int(exact.q))
            return AlphaBar(_sup_string(exact), val, q, q, method, True, num.argmax, exact=exact)
        return AlphaBar(
            _sup_string(exact), val, short_above(hi), short_below(lo), method, True,
            num.argmax, exact=exact,
        )
    upper = short_above(num.upper)
    lower = short_below(num.lower)
    value = float((num.upper + num.lower) / 2)
    return AlphaBar(None, value, upper, lower, method, True, num.argmax, _refine=refine)


def _sup_string(e: sympy.Expr) -> str:
    """The exact sup as the report writes it (``p/q`` for a rational)."""
    if isinstance(e, sympy.Rational):
        return format_exact(Fraction(int(e.p), int(e.q)))
    return str(e)
