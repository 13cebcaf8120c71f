"""The symbolic route: sympy's exact candidate for sup α, and its proof by the interval route.

The candidates are α at the piece ends, at the critical points (``solveset`` of α's slope
numerator) and the limit at infinity; the largest is decided rigorously with arb balls. sympy's
answer is only a candidate: `prove_interior_max` proves it (α'(c) = 0 exactly, α'' < 0 around c,
α below it elsewhere by branch-and-bound), else the numeric enclosure stays the bound (see
docs/theory.md, "Computing ᾱ").
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import sympy
import sympy as sp
from flint import arb

from .._errors import BudgetExceeded
from ._arb_eval import ArbFunction, const_arb, interval_ball, sign_of_constant
from ._branch_and_bound import all_below
from ._expression_nodes import Undefined, UnsupportedExpression
from ._flint_exact import arb_to_fraction, working_precision
from ._outcomes import Failure, Outcome, failure
from ._pieces import PREC, Analysis, Piece, float_or
from ._tail import limit_at_infinity

__all__ = ["exact_bounds", "prove_interior_max", "symbolic"]

Candidate = tuple[sympy.Expr, float | str, tuple[int, Any] | None]  # value, where, (piece, point)
Candidate4 = tuple[sympy.Expr, float | str, str, tuple[int, Any] | None]  # ... with the method


def symbolic(an: Analysis) -> Candidate4 | Failure:
    """(exact sup, argmax, method, interior point) from critical points, ends and the limit;
    or why not."""
    candidates: list[Candidate] = []
    for k, p in enumerate(an.pieces):
        an.check("symbolic route")
        found = _piece_candidates(an, k, p)
        if isinstance(found, Failure):
            return found
        candidates += found
    best = largest(an, candidates)
    if isinstance(best, Failure):
        return best
    value, where, interior = best
    simple = value
    if not value.is_Rational:
        try:
            with an.sub_limit(0.2, "simplify"):
                simple = sp.simplify(value)
            with working_precision(64):
                const_arb(simple)  # keep the simplified form only if it can be enclosed
        except BudgetExceeded:
            an.check("simplify")
            simple = value
        except (Undefined, UnsupportedExpression):
            simple = value
    if an.periodic is not None:
        method = f"symbolic: critical points over one period {an.periodic}"
    elif where == "inf":
        method = "symbolic: critical points + limit at infinity (sup approached as t -> oo)"
    else:
        method = "symbolic: critical points + limit at infinity"
    return simple, where, method, interior


def _piece_candidates(an: Analysis, k: int, p: Piece) -> list[Candidate] | Failure:
    """α at the start, the critical points and the end (or the limit) of piece k; or why not."""
    alpha = an.alpha_expr(p)
    numer = sp.expand(an.slope_numerator(p))
    if numer.has(sp.sin, sp.cos, sp.tan) and an.periodic is None:
        # sympy's solveset is unreliable on trigonometric equations over [0, oo)
        return failure(Outcome.trigonometric_unbounded)
    candidates: list[Candidate] = [(alpha.subs(an.t, p.a), float_or(p.a), None)]
    end = p.b
    if numer == 0:
        crit: list[sympy.Expr] = []
    else:
        domain = sp.Interval(p.a, sp.oo if end is None else end)
        try:
            with an.sub_limit(0.3, "solveset"):
                sol = sp.solveset(numer, an.t, domain)
        except BudgetExceeded:
            an.check("solveset")
            return failure(Outcome.solveset_timeout)
        except Exception as exc:  # solveset raises NotImplementedError and others
            return failure(Outcome.solveset_failed, error=type(exc).__name__)
        if sol is sp.S.EmptySet:
            crit = []
        elif isinstance(sol, sp.FiniteSet):
            crit = list(sol.args)
        else:
            return failure(Outcome.critical_points_implicit, kind=type(sol).__name__)
        if len(crit) > 50 or not all(c.is_number and c.is_real is True for c in crit):
            return failure(Outcome.critical_points_not_real)
    for c in crit:
        candidates.append((alpha.subs(an.t, c), float_or(c), (k, c)))
    if end is not None:
        candidates.append((alpha.subs(an.t, end), float_or(end), None))
    elif an.periodic is None:
        L = limit_at_infinity(an, "alpha", alpha)
        if L is None:
            return failure(Outcome.no_limit)
        if L == sp.oo:
            return failure(Outcome.unbounded_above)
        if L != -sp.oo:
            candidates.append((L, "inf", None))
    return candidates


def largest(an: Analysis, candidates: list[Candidate]) -> Candidate | Failure:
    """The candidate with the largest value, decided rigorously (exact ties via sympy)."""
    alive = list(range(len(candidates)))
    prec = 64
    while True:
        an.check("comparing candidates")
        with working_precision(prec):
            try:
                balls = {i: const_arb(candidates[i][0]) for i in alive}
            except (Undefined, UnsupportedExpression) as exc:
                return failure(Outcome.candidate_not_evaluable, error=exc)
            best = balls[alive[0]].lower()
            for i in alive[1:]:
                if balls[i].lower() > best:
                    best = balls[i].lower()
            alive = [i for i in alive if not balls[i].upper() < best]
        if len(alive) == 1:
            break
        if prec >= 1024:
            first = alive[0]
            for i in alive[1:]:
                diff = candidates[i][0] - candidates[first][0]
                same = sign_of_constant(diff, exact_seconds=min(2.0, an.deadline.remaining()))
                if same != 0:
                    return failure(Outcome.candidates_undecided)
            # all equal: prefer a point where the value is attained
            finite = [i for i in alive if candidates[i][1] != "inf"]
            alive = [finite[0] if finite else first]
            break
        prec *= 4
    return candidates[alive[0]]


def exact_bounds(e: sympy.Expr) -> tuple[Fraction, Fraction, float]:
    """(lower, upper, float) of an exact constant (rigorous, tight to ~1e-25)."""
    with working_precision(128):
        v = const_arb(e)
        return arb_to_fraction(v.lower()), arb_to_fraction(v.upper()), float(v.mid())


def prove_interior_max(an: Analysis, k: int, c: sympy.Expr, value: sympy.Expr) -> bool:
    """Prove sup α = α(c) = value, c an interior critical point of piece k.

    α'(c) = 0 exactly (sympy identity), α'' < 0 on a box B around c (so α <= α(c) on B by
    concavity), α <= value on the rest of the bounded search (target branch-and-bound) and
    on the tail (from the numeric route's tail proof).
    """
    if an.regions is None or not an.proves_interior_max:
        return False
    p = an.pieces[k]
    zero = sign_of_constant(
        an.slope_numerator(p).subs(an.t, c),
        exact_seconds=min(2.0, an.deadline.remaining()),
    )
    if zero != 0:
        return False
    try:
        with an.sub_limit(0.1, "third derivative"):
            f3 = ArbFunction(sp.diff(p.d2, an.t))
    except BudgetExceeded:
        an.check("third derivative")
        return False
    with working_precision(PREC):
        try:
            s_ball = const_arb(value)
            cb = const_arb(c)
        except (Undefined, UnsupportedExpression):
            return False
        target = s_ball.lower()
        if an.tail is not None and an.tail.limit is not None:
            lim = const_arb(an.tail.limit)
            if not lim.upper() <= target and sign_of_constant(an.tail.limit - value) != 0:
                return False
        region = next(((lo, hi) for kk, lo, hi in an.regions if kk == k), None)
        if region is None:
            return False
        found = _concave_box(p, f3, cb, region)
        if found is None:
            return False
        blo, bhi = found
        rest: list[tuple[int, arb, arb]] = []
        for kk, rlo, rhi in an.regions:
            if kk == k:
                if rlo < blo:
                    rest.append((kk, rlo, blo))
                if bhi < rhi:
                    rest.append((kk, bhi, rhi))
            else:
                rest.append((kk, rlo, rhi))
        return all_below(an, rest, target)


def _concave_box(
    p: Piece, f3: ArbFunction, cb: arb, region: tuple[arb, arb]
) -> tuple[arb, arb] | None:
    """A box around the ball cb, inside the region, where α'' < 0 (shrinking); None if none."""
    lo, hi = region
    delta = abs(cb.mid()) / 256 + const_arb(sp.Rational(1, 256))
    for _ in range(30):
        blo, bhi = (cb - delta).lower(), (cb + delta).upper()
        blo = lo if blo < lo else blo
        bhi = hi if bhi > hi else bhi
        if not (blo <= cb.lower() and cb.upper() <= bhi):
            return None  # c is not inside the bounded search
        try:
            box = interval_ball(blo, bhi)
            r0 = p.f0(box)
            if r0 > 0:
                r1, r2, r3 = p.f1(box) / r0, p.f2(box) / r0, f3(box) / r0
                second = -(r3 - 3 * r1 * r2 + 2 * r1 * r1 * r1)
                if second < 0:
                    return blo, bhi
        except Undefined:
            pass
        delta = delta / 4
    return None
