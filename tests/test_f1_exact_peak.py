"""F1's closed form at a maximum without arb (theorem/_compatibility, `_peak_is_exact`).

When ``m = c0 + c1 e^{-λ1 t} + c2 e^{-λ2 t}`` has its one critical point at a strict maximum and
both ends ``m(0)``, ``c0`` are positive, ``m >= min(m(0), c0) > 0`` exactly: F1 holds with no
arb ball (so a small exponential design's ``check`` never loads python-flint, tests/test_startup.py).
Laws: that decision is the arb route's (``exact_peak=False``) field for field, and hand-derived
cases report the smaller end.
"""

from __future__ import annotations

from fractions import Fraction

import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from ppc_verify.expressions import T
from ppc_verify.theorem import decide_exponential, exponential_sum


def _q(x: Fraction) -> sympy.Expr:
    return sympy.Rational(x.numerator, x.denominator)


def _margin(c0: Fraction, a: Fraction, c: Fraction, d: Fraction, g: Fraction) -> sympy.Expr:
    """``c0 + a e^{-ct} - d e^{-gt}``, the shape of ρ_z + ρ̇_y for two exponential funnels."""
    return _q(c0) + _q(a) * sympy.exp(-_q(c) * T) - _q(d) * sympy.exp(-_q(g) * T)


@settings(max_examples=60, deadline=None)
@given(
    c0=st.fractions(Fraction(-1, 2), 2, max_denominator=100),
    a=st.fractions(Fraction(1, 10), 10, max_denominator=20),
    c=st.fractions(Fraction(1, 10), 3, max_denominator=10),
    d=st.fractions(Fraction(-3, 1), 10, max_denominator=20),
    g=st.fractions(Fraction(1, 10), 3, max_denominator=10),
)
def test_the_exact_peak_decides_as_the_arb_route(c0: Fraction, a: Fraction, c: Fraction, d: Fraction,
                                                 g: Fraction) -> None:
    closed = exponential_sum(_margin(c0, a, c, d, g))
    if closed is None:  # c = g and a = d: fewer terms than the law is about
        return
    assert decide_exponential(closed) == decide_exponential(closed, exact_peak=False)


def test_a_maximum_with_the_limit_as_the_smaller_end() -> None:
    # m = 1/10 + e^{-t/2} - (3/4) e^{-t}: m'(0) = -1/2 + 3/4 > 0, so increasing, one maximum,
    # then down to 1/10 < m(0) = 7/20: the infimum is the limit t -> inf, never attained
    closed = exponential_sum(_margin(Fraction(1, 10), Fraction(1), Fraction(1, 2), Fraction(3, 4), Fraction(1)))
    assert closed is not None
    decision = decide_exponential(closed)
    assert decision.holds is True and decision.window == []
    assert decision.worst_t is None and decision.margin == "1/10"
    assert decision == decide_exponential(closed, exact_peak=False)


def test_a_maximum_with_t0_as_the_smaller_end() -> None:
    # m = 1 + e^{-t/2} - (3/2) e^{-t}: m(0) = 1/2 < 1 = the limit, m'(0) = -1/2 + 3/2 > 0, so
    # increasing, one maximum (at t* = 2 ln 3), then down to 1: the smallest value is m(0)
    closed = exponential_sum(_margin(Fraction(1), Fraction(1), Fraction(1, 2), Fraction(3, 2), Fraction(1)))
    assert closed is not None
    decision = decide_exponential(closed)
    assert decision.holds is True and decision.window == []
    assert decision.worst_t == 0 and decision.margin == "1/2"
    assert decision == decide_exponential(closed, exact_peak=False)


def test_a_minimum_is_still_decided_by_its_value() -> None:
    # m = 1/10 + 4 e^{-t} - 4 e^{-t/2} (sorted terms: the negative one decays slower): m(0) = 1/10,
    # m'(0) = -4 + 2 < 0, a minimum below 0 (at e^{-t/2} = 1/2: 1/10 + 1 - 2 < 0): F1 fails
    closed = exponential_sum(_margin(Fraction(1, 10), Fraction(4), Fraction(1), Fraction(4), Fraction(1, 2)))
    assert closed is not None
    decision = decide_exponential(closed)
    assert decision.holds is False and decision.window
    assert decision == decide_exponential(closed, exact_peak=False)
