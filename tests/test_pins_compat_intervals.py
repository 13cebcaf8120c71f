"""Pins of F1's branch-and-bound route (`ppc_verify.theorem.decide_by_intervals`): the decision,
window, worst point and reason for margins whose answer is derived by hand (docs/theory.md,
'Funnel compatibility (beyond the paper)'; the method text is fixed by docs/report-format.md)."""

from __future__ import annotations

import re
from fractions import Fraction

import sympy

from ppc_verify.bounds import Deadline
from ppc_verify.expressions import T
from ppc_verify.theorem import decide_by_intervals

Q = Fraction
METHOD = "interval branch-and-bound with a proven tail"
"""docs/report-format.md: an edge's `method` is `closed form (exponential sum)` or this."""
BOX = Q(1, 2**42)
"""docs/theory.md: boxes where m may be <= 0 are split down to width 2^-42 (relative)."""
NUMBER = r"-?[0-9.]+(?:[eE][-+]?[0-9]+)?"


def enclosure(text: str) -> tuple[Fraction, Fraction]:
    """``[lo, hi]`` (decimals) as exact Fractions."""
    found = re.fullmatch(rf"\[({NUMBER}), ({NUMBER})\]", text)
    assert found is not None, text
    return Q(found.group(1)), Q(found.group(2))


def test_a_margin_positive_with_a_provable_tail_holds() -> None:
    # m = 1 + e^{-t} > 1 everywhere, and >= 1 on any tail [T, ∞): proven, nothing in the window;
    # the infimum 1 (as t -> ∞) lies in the reported enclosure
    d = decide_by_intervals(1 + sympy.exp(-T), Deadline(60.0))
    assert d.holds is True and d.window == [] and d.reason is None and d.method == METHOD
    lo, hi = enclosure(d.margin)
    assert lo <= 1 <= hi and d.margin_value is not None and lo <= Q(d.margin_value) <= hi
    assert d.worst_t is not None and d.worst_t >= 0


def test_a_linear_margin_negative_before_1_fails_with_its_window() -> None:
    # m = t - 1: m(0) = -1 < 0 proven, m > 0 for t > 1: the window is [0, 1] enlarged by at most
    # one box; the smallest value is m(0) = -1, at t = 0
    d = decide_by_intervals(T - 1, Deadline(60.0))
    assert d.holds is False and d.reason is None and d.method == METHOD
    ((lo, hi),) = d.window
    assert lo == 0 and hi is not None and 1 <= hi <= 1 + BOX
    assert d.worst_t == 0
    low, high = enclosure(d.margin)
    assert low <= -1 <= high and high - low < Q(1, 10**12)
    assert d.margin_value is not None and abs(Q(d.margin_value) + 1) < Q(1, 10**12)


def test_a_margin_tending_to_zero_has_no_provable_tail() -> None:
    # m = 1/(1 + t) > 0 everywhere, but no tail [T, ∞) has a positive lower bound (m -> 0): the
    # window is that unbounded tail, F1 undecided; m decreases, so the infimum over [0, T] is
    # 1/(1 + T), inside the reported enclosure
    d = decide_by_intervals(1 / (1 + T), Deadline(60.0))
    assert d.holds is None and d.method == METHOD
    ((end, right),) = d.window
    assert right is None and end >= 1 and end.denominator == 1
    assert d.reason == (f"rho_z + d/dt rho_y could not be shown positive on [{float(end):.6g}, inf] "
                        f"(no tail beyond t = {end} proven positive); smallest enclosure {d.margin}")
    lo, hi = enclosure(d.margin)
    assert lo <= 1 / (1 + end) <= hi and d.margin_value is not None and lo <= Q(d.margin_value) <= hi
    assert d.worst_t is not None and 0 < d.worst_t <= end


def test_four_tangent_zeros_are_four_suspects_and_the_reason_names_three() -> None:
    # m = (t² − 2)²(t² − 3)²(t² − 5)²(t² − 6)² >= 0 with (irrational) zeros √2, √3, √5, √6 that
    # intervals cannot tell from a sign change: four suspect intervals, one around each zero,
    # no point proven <= 0; the tail (a polynomial, positive beyond √6) is proven; the reason
    # lists the first three intervals to 6 digits (√2 = 1.41421…, √3 = 1.73205…, √5 = 2.23607…)
    m = (T**2 - 2) ** 2 * (T**2 - 3) ** 2 * (T**2 - 5) ** 2 * (T**2 - 6) ** 2
    d = decide_by_intervals(m, Deadline(60.0))
    assert d.holds is None and d.method == METHOD
    assert len(d.window) == 4
    for (lo, hi), square in zip(d.window, (2, 3, 5, 6), strict=True):
        assert hi is not None and lo * lo <= square <= hi * hi and hi - lo <= 4 * BOX * max(Q(1), hi)
    assert d.reason == ("rho_z + d/dt rho_y could not be shown positive on [1.41421, 1.41421], "
                        f"[1.73205, 1.73205], [2.23607, 2.23607]; smallest enclosure {d.margin}")
    lo, hi = enclosure(d.margin)
    assert lo <= 0 <= hi  # the infimum is 0 (at the zeros)


def test_an_expired_budget_is_undecided_with_the_reason() -> None:
    d = decide_by_intervals(1 + sympy.exp(-T), Deadline(0.0))
    assert d.holds is None and d.window == [] and d.method == METHOD and d.margin == ""
    assert d.reason == "time budget exhausted before F1 was decided"


def test_an_unknown_function_is_undecided_with_the_reason() -> None:
    d = decide_by_intervals(sympy.exp(-T) + sympy.Function("f")(T), Deadline(5.0))
    assert d.holds is None and d.window == [] and d.method == METHOD and d.margin == ""
    assert d.reason is not None and d.reason.startswith("F1 cannot be decided for this expression: ")
    assert "f" in d.reason.removeprefix("F1 cannot be decided for this expression: ")


def test_a_margin_defined_nowhere_on_the_searched_range_is_unbounded_below() -> None:
    # m = √(t − 2²⁵) + 1 has no value on [0, 2²⁵): nothing is proven, the whole half-line is the
    # window, and the smallest enclosure is unbounded (no margin value)
    d = decide_by_intervals(sympy.sqrt(T - 2**25) + 1, Deadline(120.0))
    assert d.holds is None and d.window == [(Q(0), None)]
    assert d.margin == "[-inf, inf]" and d.margin_value is None
    assert d.reason is not None and d.reason.startswith("rho_z + d/dt rho_y could not be shown positive on [0, inf] ")
    assert d.reason.endswith(" proven positive); smallest enclosure [-inf, inf]")
