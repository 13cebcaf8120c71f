"""Rigorous enclosures: arb balls and half-infinite ExtIntervals contain every true value."""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import pytest
import sympy
from flint import arb, ctx
from hypothesis import given, settings
from hypothesis import strategies as st

from ppc_verify.bounds import (
    ArbFunction,
    ExtInterval,
    T,
    Undefined,
    UnsupportedExpression,
    arb_to_fraction,
    const_arb,
    eval_ext,
    fraction_to_arb,
    sign_of_constant,
    working_precision,
)

t = T
R = sympy.Rational

# expressions defined (and real) for every t >= 0
EXPRESSIONS = [
    R(49, 10) * sympy.exp(-t**2) + R(1, 10),
    (5 - R(1, 10)) * sympy.exp(-R(3, 2) * t) + R(1, 10),
    1 / (t + 1) + R(1, 10),
    t * sympy.exp(-t),
    sympy.sqrt(t + 1) - t ** R(3, 2),
    (t - 1) ** 2 * (t - 3) ** 3,
    sympy.sin(3 * t) * sympy.cos(t) + sympy.tan(t / 4),
    sympy.atan(t - 2) + sympy.tanh(t - 1) + sympy.sinh(t / 2) - sympy.cosh(t - 1),
    sympy.log(t + R(1, 3)) * sympy.pi + sympy.E ** (-t),
    (t + 2) ** (t / 3) + 2**t,
    sympy.Piecewise((R(49, 10) * (1 - t / 2) ** 2 + R(1, 10), t < 2), (R(1, 10), True)),
]


def _mp_value(expr: sympy.Expr, x: Fraction) -> mpmath.mpf:
    """expr at the exact point x, to 35 digits."""
    with mpmath.workdps(40):
        value = expr.evalf(40, subs={t: R(x.numerator, x.denominator)})
        return mpmath.mpf(str(value))


def _frac_mp(q: Fraction) -> mpmath.mpf:
    with mpmath.workdps(40):
        return mpmath.mpf(q.numerator) / q.denominator


def _inside(v: mpmath.mpf, ball: arb) -> bool:
    with mpmath.workdps(40):
        lo = _frac_mp(arb_to_fraction(ball.lower()))
        hi = _frac_mp(arb_to_fraction(ball.upper()))
        slack = mpmath.mpf(10) ** -25 * (1 + abs(v))
        return bool(lo - slack <= v <= hi + slack)


@settings(max_examples=60, deadline=None)
@given(
    k=st.integers(0, len(EXPRESSIONS) - 1),
    lo=st.fractions(min_value=0, max_value=6, max_denominator=64),
    width=st.fractions(min_value=0, max_value=2, max_denominator=64),
    u=st.floats(0, 1),
)
def test_arb_enclosure_contains_values(k: int, lo: Fraction, width: Fraction, u: float) -> None:
    expr = EXPRESSIONS[k]
    f = ArbFunction(expr)
    box = fraction_to_arb(lo).union(fraction_to_arb(lo + width))
    try:
        enclosure = f(box)
    except Undefined:
        return  # no information is allowed; a wrong finite ball is not
    x = lo + width * Fraction(u)
    assert _inside(_mp_value(expr, x), enclosure)


@settings(max_examples=40, deadline=None)
@given(
    k=st.sampled_from([0, 1, 2, 3, 7, 9, 10]),
    lo=st.fractions(min_value=0, max_value=5, max_denominator=16),
    offsets=st.lists(st.floats(0, 50), min_size=1, max_size=5),
)
def test_ext_enclosure_contains_tail_values(k: int, lo: Fraction, offsets: list[float]) -> None:
    expr = EXPRESSIONS[k]
    try:
        r = eval_ext(expr, lo)
    except Undefined:
        return
    for off in offsets:
        v = _mp_value(expr, lo + Fraction(off))
        with mpmath.workdps(40):
            slack = mpmath.mpf(10) ** -25 * (1 + abs(v))
            assert r.lo == -math.inf or _frac_mp(r.lo) <= v + slack
            assert r.hi == math.inf or _frac_mp(r.hi) >= v - slack


def test_ext_infinite_endpoint_rules() -> None:
    # exp on (-inf, 0] is within [0, 1]
    r = eval_ext(sympy.exp(-t), 0)
    assert r.lo == 0 and r.hi == 1
    # t*exp(-t) on [1, inf): true range (0, 1/e]; natural extension must contain it
    r = eval_ext(t * sympy.exp(-t), 1)
    assert r.lo <= 0 and r.hi >= Fraction(3678794411714423, 10**16)
    # 0 * inf = 0 (closed-interval convention), signs of infinite products
    one, zero, inf = Fraction(1), Fraction(0), math.inf
    assert ExtInterval(zero, one) * ExtInterval(one, inf) == ExtInterval(zero, inf)
    assert ExtInterval(-one, zero) * ExtInterval(one, inf) == ExtInterval(-inf, zero)
    assert ExtInterval(Fraction(2), inf).reciprocal() == ExtInterval(zero, Fraction(1, 2))
    assert ExtInterval(-math.inf, Fraction(-2)).reciprocal() == ExtInterval(
        Fraction(-1, 2), Fraction(0)
    )
    # even powers of intervals containing 0, odd powers of unbounded ones
    assert ExtInterval(Fraction(-2), Fraction(1)).ipow(2) == ExtInterval(Fraction(0), Fraction(4))
    assert ExtInterval(-math.inf, Fraction(1)).ipow(3) == ExtInterval(-math.inf, Fraction(1))
    # monotone functions at infinity
    assert eval_ext(sympy.tanh(t), 0).hi == 1
    atan = eval_ext(sympy.atan(t), 0)
    assert atan.hi >= Fraction(314159265358979, 2 * 10**14) and atan.lo == 0
    assert eval_ext(sympy.sin(t), 0) == ExtInterval(Fraction(-1), Fraction(1))
    cosh = eval_ext(sympy.cosh(t - 3), 1)
    assert cosh.lo == 1 and cosh.hi == math.inf
    assert eval_ext(1 / (t + 1) + R(1, 10), 0).lo == Fraction(1, 10)
    assert eval_ext(sympy.sqrt(t), 4).lo == 2


@pytest.mark.parametrize(
    ("expr", "lo", "hi"),
    [
        (sympy.log(t - 1), Fraction(1, 2), Fraction(3, 2)),
        (sympy.log(t), Fraction(0), Fraction(1)),
        (1 / (t - 1), Fraction(0), Fraction(2)),
        (sympy.sqrt(t - 1), Fraction(0), Fraction(2)),
        ((t - 1) ** R(1, 3), Fraction(0), Fraction(2)),
        (sympy.tan(t), Fraction(1), Fraction(2)),
        (t ** R(-1, 2), Fraction(0), Fraction(1)),
    ],
)
def test_domain_violations_are_flagged(expr: sympy.Expr, lo: Fraction, hi: Fraction) -> None:
    box = fraction_to_arb(lo).union(fraction_to_arb(hi))
    with pytest.raises(Undefined):
        ArbFunction(expr)(box)
    with pytest.raises(Undefined):
        eval_ext(expr, lo, hi)


def test_ext_domain_violations_on_tails() -> None:
    for expr in (sympy.log(t - 1), 1 / (t - 3), sympy.tan(t), sympy.sqrt(2 - t)):
        with pytest.raises(Undefined):
            eval_ext(expr, 0)


def test_exact_points_and_tight_values() -> None:
    with working_precision(96):
        v = ArbFunction(R(49, 10) * sympy.exp(-R(3, 2) * t) + R(1, 10))(arb(0))
        assert v.contains(5) and v.rad() < 1e-25
        assert ArbFunction(sympy.sqrt(t))(arb(0)) == 0
        s = ArbFunction(t**2)(fraction_to_arb(Fraction(-3)).union(fraction_to_arb(Fraction(-1))))
        # box radii are stored with 30 bits: relative widening ~1e-9 of the radius
        assert s.lower() >= 1 - 1e-7 and s.upper() <= 9 + 1e-7


def test_piecewise_enclosure_uses_both_branches() -> None:
    pw = EXPRESSIONS[-1]
    v = ArbFunction(pw)(fraction_to_arb(Fraction(1)).union(fraction_to_arb(Fraction(3))))
    assert arb_to_fraction(v.lower()) <= Fraction(1, 10)
    assert arb_to_fraction(v.upper()) >= Fraction(49, 40) + Fraction(1, 10)
    assert eval_ext(pw, 2) == ExtInterval(Fraction(1, 10), Fraction(1, 10))


def test_unsupported_nodes() -> None:
    x = sympy.Symbol("x")
    with pytest.raises(UnsupportedExpression):
        ArbFunction(sympy.gamma(t))(arb(1))
    with pytest.raises(UnsupportedExpression):
        ArbFunction(x + t)(arb(1))


def test_working_precision_is_restored() -> None:
    before = ctx.prec
    with working_precision(300):
        assert ctx.prec == 300
        const_arb(sympy.pi)
    assert ctx.prec == before


def test_conversions_are_exact() -> None:
    q = Fraction(3, 8)
    assert arb_to_fraction(fraction_to_arb(q)) == q
    third = fraction_to_arb(Fraction(1, 3))
    assert arb_to_fraction(third.lower()) < Fraction(1, 3) < arb_to_fraction(third.upper())
    with pytest.raises(ValueError):
        arb_to_fraction(third)


def test_sign_of_constant() -> None:
    assert sign_of_constant(sympy.sqrt(2) - R(141421356, 10**8)) == 1
    assert sign_of_constant(sympy.pi - R(314159266, 10**8)) == -1
    assert sign_of_constant(R(-3, 7)) == -1
    assert sign_of_constant(sympy.Integer(0)) == 0
    # not simplified automatically; balls overlap at every precision, sympy proves the zero
    assert sign_of_constant(sympy.log(6) - sympy.log(2) - sympy.log(3)) == 0
    assert sign_of_constant(sympy.log(-1 + 0 * sympy.pi)) is None


# --------------------------------------------------------------------------- outward rounding
# Containment checked exactly, with no slack: an upper end rounded down (or a lower end up)
# fails these at point boxes and at rationals too long for the working precision.

LONG = [
    Fraction(10**40 + 7, 3**80),
    Fraction(-(2**200) - 1, 7**61),
    Fraction(1, 3) + Fraction(1, 2**300),
    Fraction(123456789123456789123456789, 10**26 + 1),
]


@pytest.mark.parametrize("a", LONG)
@pytest.mark.parametrize("b", LONG)
def test_ext_add_and_mul_contain_the_exact_result(a: Fraction, b: Fraction) -> None:
    s = ExtInterval.point(a) + ExtInterval.point(b)
    assert s.lo <= a + b <= s.hi
    d = ExtInterval.point(a) - ExtInterval.point(b)
    assert d.lo <= a - b <= d.hi
    p = ExtInterval.point(a) * ExtInterval.point(b)
    assert p.lo <= a * b <= p.hi
    r = ExtInterval.point(b).reciprocal()
    assert r.lo <= 1 / b <= r.hi


@pytest.mark.parametrize("q", [x for x in LONG if x > 0] + [Fraction(2), Fraction(1, 10**30)])
@pytest.mark.parametrize("power", [R(1, 2), R(3, 2), R(-1, 2), R(5, 3), R(-7, 4)])
def test_real_powers_contain_the_exact_value(q: Fraction, power: sympy.Rational) -> None:
    """lo <= q**(p/n) <= hi decided exactly: lo**n <= q**p <= hi**n (signs handled)."""
    num, den = int(power.p), int(power.q)
    exact = q**num  # compare x**den with q**num, x > 0
    ext = eval_ext(t**power, q, q)
    assert isinstance(ext.lo, Fraction) and isinstance(ext.hi, Fraction)
    assert ext.lo**den <= exact <= ext.hi**den
    with working_precision(64):
        ball = ArbFunction(t**power)(fraction_to_arb(q))
        lo, hi = arb_to_fraction(ball.lower()), arb_to_fraction(ball.upper())
    assert lo**den <= exact <= hi**den
    ext_tail = eval_ext(t**power, q)  # [q, oo): monotone, the end at q is exact-outward too
    end = ext_tail.lo if num > 0 else ext_tail.hi
    assert isinstance(end, Fraction)
    assert (end**den <= exact) if num > 0 else (exact <= end**den)


def test_extreme_endpoints_are_rounded_outward_not_expanded() -> None:
    """e^{-10^6} as an endpoint: a short rational above it, 0 below (never a million-bit one)."""
    r = eval_ext(sympy.exp(-t), 10**6, 10**6)
    assert r.lo == 0 < r.hi and r.hi.denominator.bit_length() <= 5000
    with working_precision(64):
        v = const_arb(sympy.exp(-(10**6)))
    assert v < fraction_to_arb(r.hi)
    big = eval_ext(sympy.exp(t), 10**6, 10**6)
    assert big.hi == math.inf and isinstance(big.lo, Fraction) and big.lo > 2**4000


def test_failure_messages_name_the_function_through_the_template() -> None:
    """`extremum` renders the engine's outcomes with "the function" for rho (preparation) or
    alpha (the numeric route); the other name and the values stay as they are."""
    from ppc_verify.bounds import Outcome, extremum, failure

    near = failure(Outcome.not_enclosable_near, t="3")
    assert near.message.startswith("alpha could not be enclosed near t = 3 (is rho C^1")
    assert near.render(alpha="the function") == (
        "the function could not be enclosed near t = 3 (is rho C^1 there, with rho' and rho'' finite?)"
    )
    result = extremum(sympy.Abs(sympy.Symbol("t", real=True, nonnegative=True) - 1))
    assert not result.valid and result.problem == (
        "the function contains a non-smooth function (Abs, sign, min/max, ...; sqrt(x**2) becomes "
        "Abs(x)): cannot prove that the function is C^1; write the pieces with Piecewise"
    )
