"""Is ρ a usable performance function: defined, C¹ at the Piecewise breaks, ρ > 0, inf ρ > 0.

Proven rigorously whatever the route of the engine (see docs/theory.md, "Computing ᾱ"): ρ > 0
on the bounded pieces by arb bisection, inf ρ > 0 on the tail by the sign and limit arguments of
``_tail``; a failure is a problem (a message), never a guess.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import sympy
import sympy as sp
from flint import arb

from ._alpha_result import short_below
from ._arb_eval import interval_ball, sign_of_constant
from ._expression_nodes import Undefined
from ._flint_exact import arb_to_fraction, fraction_to_arb, working_precision
from ._outcomes import Failure, Outcome, failure
from ._pieces import PREC, Analysis, Piece, frac_of, num_text
from ._tail import limit_at_infinity, tail_range, tail_sign

__all__ = ["check_c1", "check_validity"]


def check_c1(an: Analysis) -> Failure | None:
    """ρ and ρ' continuous at every break between pieces (exact jumps). A problem or None."""

    def jump(left: sympy.Expr, right: sympy.Expr, c: sympy.Expr) -> int | None:
        lv, rv = an.subs_exact(left, c), an.subs_exact(right, c)
        if lv.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or rv.has(
            sp.zoo, sp.nan, sp.oo, -sp.oo
        ):
            return None
        return sign_of_constant(lv - rv, exact_seconds=min(2.0, an.deadline.remaining()))

    for left, right in itertools.pairwise(an.pieces):
        c = right.a
        an.check(f"C^1 check at t = {c}")
        s = jump(left.rho, right.rho, c)
        if s is None:
            return failure(Outcome.continuity_undecided, t=c, which="rho")
        if s != 0:
            left_value, right_value = left.rho.subs(an.t, c), right.rho.subs(an.t, c)
            return failure(
                Outcome.rho_jumps, t=c, left=num_text(left_value), right=num_text(right_value)
            )
        s = jump(left.d1, right.d1, c)
        if s is None:
            return failure(Outcome.continuity_undecided, t=c, which="rho'")
        if s != 0:
            left_value, right_value = left.d1.subs(an.t, c), right.d1.subs(an.t, c)
            return failure(
                Outcome.slope_jumps, t=c, left=num_text(left_value), right=num_text(right_value)
            )
    for ex, c in an.points:
        for p in an.pieces:
            if p.a == c or (p.b is not None and p.b == c):
                s = jump(ex, p.rho, c)
                if s != 0:
                    return failure(Outcome.isolated_branch, t=c)
    return None


def point_problem(an: Analysis, p: Piece, x: arb) -> Failure | None:
    """A definite problem at the exact point x (value <= 0 or undefined), else None."""
    tx = arb_to_fraction(x)
    try:
        v = p.f0(x)
    except Undefined:
        exact = an.subs_exact(p.rho, sp.Rational(tx.numerator, tx.denominator))
        return failure(Outcome.undefined_at, t=num_text(tx), value=exact)
    if v <= 0:
        return failure(Outcome.nonpositive_at, t=num_text(tx), value=num_text(v.mid()))
    return None


def find_nonpositive(an: Analysis, p: Piece, upto: Fraction, n: int = 2048) -> Failure | None:
    """Search sample points of [start of p, upto] for a point where ρ <= 0 (certainly)."""
    a = arb_to_fraction(p.lo_in)
    for i in range(1, n + 1):
        if i % 64 == 0:
            an.check("searching rho <= 0")
        x = fraction_to_arb(a + (upto - a) * Fraction(i, n) ** 2).mid()
        problem = point_problem(an, p, x) if p.inside(x) else None
        if problem:
            return problem
    return None


def prove_positive(an: Analysis, p: Piece, lo: arb, hi: arb) -> Failure | None:
    """Prove ρ > 0 on [lo, hi] by bisection; a problem otherwise."""
    for x in (lo, hi):
        problem = point_problem(an, p, x)
        if problem:
            return problem
    stack = [(lo, hi, 0)]
    while stack:
        an.check("proving rho > 0")
        a, b, depth = stack.pop()
        box = interval_ball(a, b)
        m = ((a + b) / 2).mid()
        try:
            if p.f0(box) > 0:
                continue
            # mean-value form: rho(m) + rho'(box)(box - m)
            if (p.f0(m) + p.f1(box) * (box - m)) > 0:
                continue
        except Undefined:
            pass
        problem = point_problem(an, p, m)
        if problem:
            return problem
        if depth > 60 or not (a < m < b):
            return failure(Outcome.positivity_unproven, t=num_text(m))
        stack.append((m, b, depth + 1))
        stack.append((a, m, depth + 1))
    return None


def check_validity(an: Analysis) -> Failure | None:
    """ρ defined, > 0 everywhere, inf ρ > 0. Returns a problem or None."""
    rho0 = an.subs_exact(an.pieces[0].rho, sp.Integer(0))
    if rho0.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I) or rho0.is_real is False:
        return failure(Outcome.undefined_at_zero, value=rho0)
    d0 = an.subs_exact(an.pieces[0].d1, sp.Integer(0))
    if d0.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I) or d0.is_real is False:
        return failure(Outcome.slope_undefined_at_zero, value=d0)
    with working_precision(PREC):
        first = an.pieces[0]
        problem = point_problem(an, first, first.lo)
        if problem:
            return problem
        bounded = an.pieces if an.periodic is not None else an.pieces[:-1]
        for p in bounded:
            hi = p.hi if p.hi is not None else fraction_to_arb(Fraction(0))
            problem = prove_positive(an, p, p.lo, hi)
            if problem:
                return problem
        if an.periodic is not None:
            return None
        last = an.pieces[-1]
        rho_limit: sympy.Expr | None = None
        floor = positive_floor(an, last)
        for full, t0 in [(f, t) for f in (False, True) for t in an.tail_thresholds()]:
            an.check("proving inf rho > 0")
            lo, _hi = tail_range(an, "rho", last.rho, t0)
            ok = lo > 0
            if not ok and floor is not None and not full:
                # rho - c >= 0 on [t0, oo) for a c > 0 (sign argument, no limit needed)
                ok = tail_sign(an, "rho - c", last.rho - floor, t0, full=False) == 1
            if not ok:
                s = tail_sign(an, "rho'", last.d1, t0, full=full)
                if s == 1:
                    ok = True  # increasing on the tail: inf there is rho(t0)
                elif s == -1:
                    rho_limit = limit_at_infinity(an, "rho", last.rho)
                    if rho_limit is not None and rho_limit != -sp.oo:
                        sgn = 1 if rho_limit == sp.oo else sign_of_constant(rho_limit)
                        if sgn == 1:
                            ok = True
                        elif sgn == 0:
                            return failure(Outcome.infimum_zero)
                        elif sgn == -1:
                            return failure(Outcome.nonpositive_far, limit=rho_limit)
            if ok:
                return prove_positive(an, last, last.lo, fraction_to_arb(t0))
        rho_limit = limit_at_infinity(an, "rho", last.rho)
        if rho_limit == -sp.oo:
            return failure(Outcome.minus_infinity_far)
        if rho_limit is not None and rho_limit != sp.oo:
            sgn = sign_of_constant(rho_limit)
            if sgn == 0:
                return failure(Outcome.infimum_zero)
            if sgn == -1:
                return failure(Outcome.nonpositive_far, limit=rho_limit)
        t_last = an.tail_thresholds()[-1]
        witness = find_nonpositive(an, last, t_last)
        if witness:
            return witness
        return failure(Outcome.infimum_unproven, t=t_last, note=an.budget_note())


def positive_floor(an: Analysis, p: Piece) -> sympy.Expr | None:
    """A short rational c > 0 below rho far out (half of rho at the last tail threshold)."""
    try:
        v = p.f0(fraction_to_arb(an.tail_thresholds()[-1]))
    except Undefined:
        return None
    if not v > 0:
        return None
    c = short_below(frac_of(v.lower()) / 2)
    return sp.Rational(c.numerator, c.denominator) if c > 0 else None


