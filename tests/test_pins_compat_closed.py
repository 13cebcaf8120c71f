"""Pins of F1's closed form (`ppc_verify.theorem.decide_exponential` on
`ppc_verify.theorem.exponential_sum`): margins ``c0 + a e^{-λ1 t} + b e^{-λ2 t}`` whose crossings,
critical point and smallest value are derived by hand (docs/theory.md, 'Funnel compatibility
(beyond the paper)': each crossing isolated to about 2^-56 relative)."""

from __future__ import annotations

import math
import re
from fractions import Fraction
from typing import Any

import sympy

from ppc_verify.expressions import T, parse_expression
from ppc_verify.theorem import decide_exponential, exponential_sum

Q = Fraction
METHOD = "closed form (exponential sum)"
"""docs/report-format.md: an edge's `method`."""
CLOSE = Q(1, 2**50)
"""Well within the documented 2^-56 (relative) of a crossing, and beyond float rounding of the root."""


def closed(text: str) -> Any:
    f = exponential_sum(parse_expression(text) if "10**" not in text else sympy.sympify(text, locals={"t": T}))
    assert f is not None
    return decide_exponential(f)


def near(x: Fraction | None, root: float) -> bool:
    return x is not None and abs(x - Q(root)) <= CLOSE * max(Q(1), abs(Q(root)))


def test_a_dip_below_zero_between_two_crossings_with_rates_2_and_4() -> None:
    # m = 41/20 − 5e^{−2t} + 3e^{−4t}; with u = e^{−2t}: m = 3u² − 5u + 41/20, m(0) = 1/20 > 0,
    # smallest at u* = 5/6 (t* = ln(6/5)/2, λ2 − λ1 = 2): m* = 41/20 − 25/12 = −1/30 < 0; zeros at
    # u = (5 ± √(25 − 24.6))/6 = (5 ± √0.4)/6: the window is [t1, t2], t = −ln(u)/2
    d = closed("41/20 - 5*exp(-2*t) + 3*exp(-4*t)")
    t1, t2 = (-math.log((5 + s * math.sqrt(0.4)) / 6) / 2 for s in (1, -1))
    assert d.holds is False and d.method == METHOD and d.reason is None
    ((lo, hi),) = d.window
    assert near(lo, t1) and near(hi, t2)
    assert d.worst_t is not None and near(d.worst_t, math.log(6 / 5) / 2)
    a, b = (Q(x) for x in re.findall(r"-?[0-9.]+(?:E-?[0-9]+)?", d.margin))
    assert a <= Q(-1, 30) <= b and b - a < Q(1, 10**15)
    assert d.margin_value is not None and abs(Q(d.margin_value) + Q(1, 30)) < Q(1, 10**15)


def test_a_late_maximum_above_zero_between_two_negative_stretches() -> None:
    # m = −1/200 + 2e^{−t} − 100e^{−2t}; u = e^{−t}: m = −100u² + 2u − 1/200, largest at u* = 1/100
    # (t* = ln 100 ≈ 4.6): m* = 1/200 > 0; m(0) = −19601/200, m → −1/200: negative on [0, t1] and
    # [t2, ∞) with u = (2 ± √2)/200 (t1 = ln(200/(2 + √2)) ≈ 4.07, t2 = ln(200/(2 − √2)) ≈ 5.83);
    # the smallest value is m(0)
    d = closed("-1/200 + 2*exp(-t) - 100*exp(-2*t)")
    assert d.holds is False and d.method == METHOD
    (lo1, hi1), (lo2, hi2) = d.window
    assert lo1 == 0 and near(hi1, math.log(200 / (2 + math.sqrt(2))))
    assert near(lo2, math.log(200 / (2 - math.sqrt(2)))) and hi2 is None
    assert d.worst_t == 0 and d.margin == "-19601/200"


def test_a_tangent_zero_with_rational_rates() -> None:
    # m = (1 − 2e^{−t/2})² = 1 − 4e^{−t/2} + 4e^{−t} >= 0, exactly 0 at t = 2 ln 2 (the critical
    # point, rates 1/2 and 1): F1 fails there only, and the window is a tiny interval around it
    d = closed("1 - 4*exp(-t/2) + 4*exp(-t)")
    assert d.holds is False and d.method == METHOD
    ((lo, hi),) = d.window
    assert hi is not None and lo <= Q(2 * math.log(2)) + CLOSE and Q(2 * math.log(2)) - CLOSE <= hi
    assert hi - lo < Q(1, 10**15)


def test_a_crossing_between_2_to_the_39_and_2_to_the_40_is_bracketed() -> None:
    # m = −1 + 2e^{−t/2⁴⁰}: m(0) = 1, zero at t = 2⁴⁰ ln 2 ≈ 7.6e11 (between 2³⁹ and 2⁴⁰), then
    # negative with limit −1: the window is [≈ 2⁴⁰ ln 2, ∞)
    d = closed("-1 + 2*exp(-t/1099511627776)")
    assert d.holds is False
    ((lo, hi),) = d.window
    assert hi is None and near(lo, 2**40 * math.log(2))
    assert d.worst_t is None and d.margin == "-1"


def test_a_crossing_beyond_2_to_the_40_is_not_searched_for() -> None:
    # m = −1 + 2e^{−t/2⁴¹}: its zero 2⁴¹ ln 2 lies beyond 2⁴⁰, where the bracket search stops:
    # undecided, never a guess
    d = closed("-1 + 2*exp(-t/2199023255552)")
    assert d.holds is None and d.window == [] and d.method == METHOD
    assert d.reason == "a crossing time could not be bracketed"


def test_a_dip_with_a_small_curvature_is_not_taken_for_a_peak() -> None:
    # the first margin divided by 20: m = 41/400 − e^{−2t}/4 + 3e^{−4t}/20; its critical point is
    # a minimum (f''(t*) has the sign of c1 (λ1 − λ2) = (−1/4)(2 − 4) = 1/2 > 0, below 1), with
    # m(0) = 1/400 > 0 and the constant 41/400 > 0: the same window as above
    d = closed("41/400 - exp(-2*t)/4 + 3*exp(-4*t)/20")
    t1, t2 = (-math.log((5 + s * math.sqrt(0.4)) / 6) / 2 for s in (1, -1))
    assert d.holds is False
    ((lo, hi),) = d.window
    assert near(lo, t1) and near(hi, t2)


C = 10**400
"""Beyond the float range (the margins below are given to sympy directly: the parser limits literals):
margins are ranked by their floats (±inf there), and reports carry none."""


def test_beyond_the_float_range_the_smallest_margin_is_still_at_the_minimum() -> None:
    # C·(1/2 − e^{−2t}/4 + 3e^{−4t}/20): u = e^{−2t}, smallest at u* = 5/6 (t* = ln(6/5)/2) with
    # value C·(1/2 − 5/48) = 19C/48 > 0 (m(0) = 2C/5, m -> C/2): F1 holds, the worst point is t*
    d = closed("10**400/2 - 10**400/4*exp(-2*t) + 3*10**400/20*exp(-4*t)")
    assert d.holds is True and d.window == [] and d.margin_value is None
    assert d.worst_t is not None and near(d.worst_t, math.log(6 / 5) / 2)
    a, b = (Q(x) for x in re.findall(r"-?[0-9.]+(?:E[-+]?[0-9]+)?", d.margin))
    assert a <= Q(19 * C, 48) <= b
    # and C·(41/400 − …): the minimum −C/1200 is negative, F1 fails around it
    d = closed("41*10**400/400 - 10**400/4*exp(-2*t) + 3*10**400/20*exp(-4*t)")
    assert d.holds is False and d.margin_value is None
    assert d.worst_t is not None and near(d.worst_t, math.log(6 / 5) / 2)


def test_a_huge_constant_margin_value_is_not_a_float() -> None:
    # m = 10^400 + e^{−t}: positive, but no float holds its value
    d = closed("10**400 + exp(-t)")
    assert d.holds is True and d.window == [] and d.margin_value is None


def test_a_huge_negative_limit_is_the_smallest_margin() -> None:
    # m = −10^400 + 2·10^400 e^{−t}: m(0) = 10^400, zero at ln 2, limit −10^400 (t -> ∞): both
    # beyond the float range, yet the limit is the smallest
    d = closed("-10**400 + 2*10**400*exp(-t)")
    assert d.holds is False and d.worst_t is None and d.margin_value is None
    ((lo, hi),) = d.window
    assert hi is None and near(lo, math.log(2))


def test_a_critical_point_before_t0_does_not_count() -> None:
    # m = 1 − 3e^{−t} + e^{−2t} = 1 − 3u + u² (u = e^{−t} in (0, 1]): its vertex u = 3/2 lies at
    # t = −ln(3/2) < 0, so m increases on [0, ∞) from m(0) = −1 to 1; zero at u = (3 − √5)/2:
    # the window is [0, ln(2/(3 − √5))], the worst point t = 0
    d = closed("1 - 3*exp(-t) + exp(-2*t)")
    assert d.holds is False and d.worst_t == 0 and d.margin == "-1"
    ((lo, hi),) = d.window
    assert lo == 0 and near(hi, math.log(2 / (3 - math.sqrt(5))))


def test_two_positive_exponentials_have_no_critical_point() -> None:
    # m = 1 + 2e^{−t} + e^{−2t} = (1 + u)² > 1 (u = e^{−t} > 0), decreasing to its limit 1
    d = closed("1 + 2*exp(-t) + exp(-2*t)")
    assert d.holds is True and d.window == [] and d.worst_t is None and d.margin == "1"


def test_no_constant_and_a_small_slow_coefficient() -> None:
    # m = e^{−t}/2 − e^{−2t}/4 = u(2 − u)/4 > 0 for u in (0, 1], decreasing to 0 (the slow term
    # e^{−t}/2 > 0 decides the tail)
    d = closed("exp(-t)/2 - exp(-2*t)/4")
    assert d.holds is True and d.window == [] and d.worst_t is None and d.margin == "0"


def test_constant_margins() -> None:
    for text, value in (("1/2", Q(1, 2)), ("1", Q(1)), ("-3", Q(-3))):
        d = closed(text)
        assert d.margin == str(value) and d.worst_t == 0
        assert d.holds is (value > 0) and d.window == ([] if value > 0 else [(Q(0), None)])
    assert exponential_sum(sympy.Integer(0)) is None  # m ≡ 0: no sum of that shape


def test_three_exponentials_are_not_a_closed_form() -> None:
    for text in ("1 + exp(-t) + exp(-2*t) + exp(-3*t)", "exp(-t) - exp(-2*t) + exp(-3*t)"):
        assert exponential_sum(parse_expression(text)) is None
