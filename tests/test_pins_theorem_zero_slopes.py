"""Pins of two zero slopes: C2 when its ᾱ coefficient 2 h5 is zero or negative (the report's
every field, by hand), and a transformation ε whose slope has a double zero, so that the infimum
of ŝ ε'/ε is exactly 0 and no ζ1 > 0 exists (docs/theory.md, 'The transformation ε')."""

from __future__ import annotations

from fractions import Fraction

from ppc_verify.bounds import alpha_bar_exponential
from ppc_verify.closed_loop import transformation_of
from ppc_verify.theorem import THEOREM_1, Condition, Inadmissible, qualify, term

Q = Fraction
GAINS = {"h1": Q(10), "h2": Q(1), "h3": Q(6), "h4": Q(3, 2), "h5": Q(8, 5), "h6": Q(3, 2), "a2": Q(1, 10),
         "a3": Q(1, 2), "a4": Q(1, 10), "phi": Q(1)}


def c2(h5: int, h2: int | Fraction, h3: int) -> tuple[bool, str | None, float | None, bool, str | None]:
    half = alpha_bar_exponential(2, 1, 1)  # ᾱ_y = 1 · (2 − 1)/2 = 1/2, exact
    r = THEOREM_1["C2"].evaluate({**GAINS, "h5": Q(h5), "h2": Q(h2), "h3": Q(h3)}, {"y": half, "z": half})
    return r.holds, r.slack, r.slack_value, r.exact, r.message


def test_c2_with_a_zero_or_negative_alpha_coefficient_reports_every_field() -> None:
    # slack d − 2 h5 ᾱ_y, exact (ᾱ_y rational): h5 = 0 gives d; h5 = −1 gives d + 1
    assert c2(0, 1, 3) == (True, "2", 2.0, True, None)
    assert c2(0, 1, 1) == (False, "0", 0.0, True, None)
    assert c2(-1, 1, 1) == (True, "1", 1.0, True, None)
    assert c2(-1, 4, 1) == (False, "-2", -2.0, True, None)
    # h5 = −1, d = −1/2: ᾱ_y = 1/2 > −d/2 = 1/4, so d + 2 ᾱ_y = 1/2 > 0 holds
    assert c2(-1, Q(3, 2), 1) == (True, "1/2", 0.5, True, None)


class Undecided:
    """ᾱ ≤ 2, and a comparison that always gives up."""

    upper_bound = Q(2)
    problem = None
    sup = None
    rational = None

    def compare(self, q: Fraction) -> int | None:
        return None


def test_a_negative_alpha_coefficient_with_an_undecided_comparison_fails() -> None:
    # X: h1 − h2 ᾱ_y > 0 with h2 = −1: 1 + ᾱ_y > 0 needs compare(1/(−1)); it gives up: failing,
    # with the repair, the slack's lower bound 1 − (−1) · 2 = 3
    cond = Condition("X", "h1 - h2 alpha_y > 0", "", positive=term(1, "h1"), negative=(term(1, "alpha_y", "h2"),),
                     suggest=lambda g, a: "fix")
    r = cond.evaluate({"h1": Q(1), "h2": Q(-1), "h3": Q(2)}, {"y": Undecided()})
    assert (r.holds, r.slack, r.slack_value, r.exact, r.suggestion) == (False, ">= 3", 3.0, False, "fix")


def test_a_double_zero_of_the_slope_leaves_no_zeta1() -> None:
    # ε = s/(1 − s²) − 8 s/27 − 208 s³/81 (odd, onto, ε(0) = 0, ε'(0) = 1 − 8/27 = 19/27 > 0):
    # ε' = (1 + s²)/(1 − s²)² − 8/27 − 208 s²/27 is 20/9 − 8/27 − 52/27 = 0 at s = 1/2, and so is
    # ε'' = 2 s (3 + s²)/(1 − s²)³ − 416 s/27 (208/27 − 208/27); ε''' > 0 there, ε(1/2) = 16/81 > 0:
    # ŝ ε'/ε ≥ 0 with the value 0 at ±1/2, the infimum is exactly 0
    result = qualify(transformation_of({"expr": "s/(1 - s**2) - 8*s/27 - 208*s**3/81"}), budget_seconds=60.0)
    assert isinstance(result, Inadmissible)
    assert result.reason == "s J eps >= zeta1 eps^2 holds for no zeta1 > 0 (the infimum is 0)"


def test_a_proven_method_names_each_route_once() -> None:
    # both halves and both quotients of a rational ε are decided by the same exact route: the
    # method is that route's name, not repeated
    for expr in ("2*s/(1 - s**2)", "s*(2 + s)/(2*(1 - s**2))"):
        report = qualify(transformation_of({"expr": expr}), budget_seconds=60.0)
        assert not isinstance(report, Inadmissible)
        parts = report.method.split("; ")
        assert len(parts) == len(set(parts)) == 1, report.method
        assert parts[0].startswith("exact")
