"""Pins of the arb and Fraction helpers of F1 and its counterexample, each answer derived by hand.

White-box test: the helpers (`_sign`, the outward decimals of an enclosure, the precision
ladder of `_ExpSum.sign_at`, `_bisect`'s stopping width and short midpoints, and the
counterexample's `_short_below`, `_rational_below`, `_exact_point`, `_prove_bound`) are private
to theorem/_compatibility.py and theorem/_counterexample.py and are not reachable through the
face with inputs small enough to pin them (a bisection midpoint with a 2^64 denominator, a value
2^-300 from 0).
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

import mpmath as mp
from flint import arb

from ppc_verify.bounds import working_precision
from ppc_verify.theorem._compatibility import (
    _bisect,
    _ExpSum,
    _float_down,
    _float_up,
    _sign,
    enclosure_text,
    lower_end,
    upper_end,
)
from ppc_verify.theorem._counterexample import _exact_point, _prove_bound, _rational_below, _short_below

Q = Fraction


def test_sign_of_a_ball() -> None:
    assert _sign(arb(2)) == 1 and _sign(arb(-2)) == -1
    assert _sign(arb(0)) == 0  # an exact zero
    assert _sign(arb(0, 1)) is None and _sign(arb(1, 2)) is None  # balls containing 0


def test_enclosure_text_rounds_outward_to_16_digits() -> None:
    with working_precision(128):
        x = arb(1) / 3  # a ball around 1/3 whose ends are not 16-digit decimals
    text = enclosure_text(x)
    found = re.fullmatch(r"\[([0-9.]+), ([0-9.]+)\]", text)
    assert found is not None
    a, b = Q(found.group(1)), Q(found.group(2))
    assert a <= lower_end(x) < Q(1, 3) < upper_end(x) <= b  # outward
    assert b - a <= Q(2, 10**16)
    assert text == "[0.3333333333333333, 0.3333333333333334]"  # 1/3 = 0.333…: floor and ceiling
    assert enclosure_text(arb("inf")) == "[-inf, inf]" and enclosure_text(arb("nan")) == "[-inf, inf]"


def test_float_ends_of_a_window_move_outward_by_half_an_ulp() -> None:
    assert _float_down(Q(0)) == 0.0 and _float_up(Q(0)) == 0.0  # 0 stays 0
    assert _float_down(Q(1)) == math.nextafter(1.0, 0.0) and _float_up(Q(1)) == math.nextafter(1.0, 2.0)
    # float(1/10) is above 1/10: one step down is below it, and one more clears half an ulp
    assert _float_down(Q(1, 10)) == math.nextafter(math.nextafter(0.1, 0.0), 0.0)
    assert _float_up(Q(1, 10)) == math.nextafter(0.1, 1.0)
    # float(1/3) is below 1/3
    assert _float_down(Q(1, 3)) == math.nextafter(1 / 3, 0.0) and _float_up(Q(1, 3)) == math.nextafter(
        math.nextafter(1 / 3, 1.0), 1.0)


def _tiny(k: int, sign: int) -> _ExpSum:
    """m(t) = (1/3 + sign·2^-k) − e^{−t}/3: m(0) = sign·2^-k, next to two non-dyadic terms."""
    return _ExpSum(Q(1, 3) + sign * Q(1, 2**k), ((Q(-1, 3), Q(1)),))


def test_sign_at_climbs_the_precision_ladder_to_2048_bits() -> None:
    # 1/3 is a ball of relative width ~2^-p at p bits: 2^-300 needs the 512-bit rung, 2^-1000
    # the 2048-bit one, and 2^-2100 is beyond the ladder (128, 512, 2048 bits): undecided
    for k in (300, 1000):
        assert _tiny(k, 1).sign_at(Q(0)) == 1 and _tiny(k, -1).sign_at(Q(0)) == -1
    assert _tiny(2100, 1).sign_at(Q(0)) is None and _tiny(2100, -1).sign_at(Q(0)) is None


def ln2_bracket(width_log2: int) -> tuple[Fraction, Fraction]:
    """The dyadic interval of width 2^-w holding ``ln 2`` (mpmath at 50 digits)."""
    with mp.workdps(50):
        k = int(mp.floor(mp.log(2) * 2**width_log2))
    return Q(k, 2**width_log2), Q(k + 1, 2**width_log2)


def test_bisect_stops_at_2_to_the_minus_56_relative() -> None:
    # m = 1 − 2e^{−t}: negative before ln 2, positive after. Bisecting [0, 1] halves dyadic
    # intervals until the width is 2^-56 (relative to max(1, hi) = 1): the dyadic interval of
    # width 2^-56 around ln 2
    f = _ExpSum(Q(1), ((Q(-2), Q(1)),))
    assert _bisect(f, Q(0), Q(1), -1) == ln2_bracket(56)
    # m = 1 − 2e^{−t/4}: zero at 4 ln 2 ≈ 2.77 in [2, 4]; the width stops at 2^-55 (≤ 2^-56·hi
    # for hi ≥ 2, while 2^-54 is not), the dyadic interval of that width around 4 ln 2
    g = _ExpSum(Q(1), ((Q(-2), Q(1, 4)),))
    lo, hi = _bisect(g, Q(2), Q(4), -1)
    assert hi - lo == Q(1, 2**55)
    assert (lo / 4, hi / 4) == ln2_bracket(57)


def test_bisect_midpoints_are_exact_unless_their_denominator_passes_2_to_the_64() -> None:
    f = _ExpSum(Q(1), ((Q(-2), Q(1)),))
    # from [1/3, 1]: every midpoint is exact, 1/3 + j·(2/3)/2^k
    lo, hi = _bisect(f, Q(1, 3), Q(1), -1)
    for x in (lo, hi):
        assert ((x - Q(1, 3)) * Q(3, 2) * 2**60).denominator == 1
    assert lo <= Q(math.log(2)) + Q(1, 2**52) and Q(math.log(2)) - Q(1, 2**52) <= hi
    # from [3^-41, 1] (3^41 > 2^64): the midpoints are rounded down to multiples of 2^-64
    lo, hi = _bisect(f, Q(1, 3**41), Q(1), -1)
    assert lo.denominator <= 2**64 and hi.denominator <= 2**64
    assert lo < hi and hi - lo <= Q(1, 2**56)


def test_short_below_is_a_power_of_ten_not_above() -> None:
    assert _short_below(0.05) == Q(1, 100) and _short_below(123.0) == 100 and _short_below(1.0) == 1
    assert _short_below(1e-310) == Q(1, 10**300)  # no smaller than 10^-300
    for odd in (0.0, -1.0, math.inf, math.nan):
        assert _short_below(odd) == Q(1, 10)  # MAX_DELTA


def test_rational_below_has_8_significant_digits() -> None:
    with working_precision(128):
        third = arb(1) / 3
    assert _rational_below(third) == Q(33333333, 10**8)
    assert _rational_below(arb("12345.6789")) == Q(12345678, 1000)
    assert _rational_below(arb(2)) == 2
    assert _rational_below(arb(0)) is None and _rational_below(arb(-1)) is None
    assert _rational_below(arb(1, 2)) is None and _rational_below(arb("inf")) is None


def test_exact_point() -> None:
    assert _exact_point(arb(2)) == 2 and _exact_point(arb(Q(3, 4).numerator) / 4) == Q(3, 4)
    assert _exact_point(arb(1, 1)) is None


def test_prove_bound_starts_at_the_first_order_estimate() -> None:
    # m = −2 everywhere, deficit 1, gap 2: t0 = (1/2)·51/50 = 0.51, and 0.51·2 ≥ 1
    assert _prove_bound(lambda t: arb(-2), arb(1), arb(2), None) == Q(51, 100)
    # gap 3 (a ball): its upper end is above 1/3, so t0 = ceil(10^6·1.02·(1/3)⁺)/10^6 = 0.340001
    with working_precision(128):
        three = arb(3)
    assert _prove_bound(lambda t: arb(-3), arb(1), three, None) == Q(340001, 10**6)


def test_prove_bound_grows_by_a_tenth_per_try() -> None:
    # m = −1.9, deficit 1, gap 2: 0.51·1.9 < 1, then t = 0.51·1.1 = 0.561 and 0.561·1.9 ≥ 1
    assert _prove_bound(lambda t: arb("-1.9"), arb(1), arb(2), None) == Q(561, 1000)
    # m = −1/2 (|m| < 1): 2.04·1/2 ≥ 1 at once
    assert _prove_bound(lambda t: arb("-0.5"), arb(1), arb("0.5"), None) == Q(204, 100)


def test_prove_bound_gives_up_after_40_tries_or_at_the_limit() -> None:
    # m = −1/44, deficit 1, gap 1: t_k ≈ 1.02·1.1^k needs t ≥ 44, first reached at k = 40 (t_39 ≈
    # 42.1 < 44 < t_40 ≈ 46.3): the 40 tries k = 0…39 do not reach it
    assert _prove_bound(lambda t: arb(-1) / 44, arb(1), arb(1), None) is None
    # a bound at the end of the first segment is not inside it
    assert _prove_bound(lambda t: arb(-2), arb(1), arb(2), Q(51, 100)) is None
    assert _prove_bound(lambda t: arb(-2), arb(1), arb(2), Q(52, 100)) == Q(51, 100)
    # no enclosure of m: no bound; m >= 0 on [0, t]: never proven
    assert _prove_bound(lambda t: None, arb(1), arb(2), None) is None
    assert _prove_bound(lambda t: arb(0), arb(1), arb(2), None) is None
