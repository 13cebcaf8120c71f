"""Pins of a condition with ᾱ decided through the `Bound` protocol (docs/theory.md: ᾱ enters a
condition linearly, so it is decided by comparing ᾱ with a rational threshold, never by a float):
the certified upper bound alone, the rigorous comparison alone, neither (treated as failing), no
bound at all, and the sign of the ᾱ coefficient (zero or negative gains, which C0 refuses anyway).
Each slack is computed by hand beside its case."""

from __future__ import annotations

from fractions import Fraction

from ppc_verify.bounds import AlphaBar, alpha_bar_exponential
from ppc_verify.theorem import THEOREM_1, Condition, term

Q = Fraction
GAINS = {"h1": Q(10), "h2": Q(1), "h3": Q(6), "h4": Q(3, 2), "h5": Q(8, 5), "h6": Q(3, 2), "a2": Q(1, 10),
         "a3": Q(1, 2), "a4": Q(1, 10), "phi": Q(1)}
UNDECIDED = "the sign of the slack could not be decided within the budget; treated as failing"


class Known:
    """ᾱ known only by a certified upper bound and a comparison that may give up (None)."""

    def __init__(self, upper: Fraction | None, sign: int | None, problem: str | None = None) -> None:
        self._upper, self._sign, self._problem = upper, sign, problem
        self.asked: list[Fraction] = []

    @property
    def upper_bound(self) -> Fraction | None:
        return self._upper

    @property
    def problem(self) -> str | None:
        return self._problem

    @property
    def sup(self) -> str | None:
        return None

    @property
    def rational(self) -> Fraction | None:
        return None

    def compare(self, q: Fraction) -> int | None:
        self.asked.append(q)
        return self._sign


# X: h1 − h2 ᾱ_y > 0, i.e. ᾱ_y < h1/h2
X = Condition("X", "h1 - h2 alpha_y > 0", "", positive=term(1, "h1"), negative=(term(1, "alpha_y", "h2"),),
              suggest=lambda g, a: "fix")


def evaluate(alpha: Known, h1: int, h2: int = 1) -> tuple[bool, str | None, float | None, bool, str | None, str | None]:
    r = X.evaluate({"h1": Q(h1), "h2": Q(h2), "h3": Q(2)}, {"y": alpha})
    return r.holds, r.slack, r.slack_value, r.exact, r.message, r.suggestion


def test_an_upper_bound_below_the_threshold_decides_without_comparing() -> None:
    # ᾱ ≤ 1 < 3 = h1/h2: holds, the slack at least 3 − 1 = 2, even though the comparison gives up
    alpha = Known(Q(1), None)
    assert evaluate(alpha, 3) == (True, ">= 2", 2.0, False, None, None)
    assert alpha.asked == []


def test_the_comparison_decides_when_the_upper_bound_does_not() -> None:
    # ᾱ ≤ 2, h1 = 3, h2 = 2: threshold 3/2, the bound does not decide; compare(3/2) = −1 (ᾱ
    # below): holds, the slack at least 3 − 2 · 2 = −1
    alpha = Known(Q(2), -1)
    r = X.evaluate({"h1": Q(3), "h2": Q(2), "h3": Q(2)}, {"y": alpha})
    assert (r.holds, r.slack, r.message, r.suggestion) == (True, ">= -1", None, None)
    assert alpha.asked == [Q(3, 2)]
    # compare(1) = +1 (ᾱ above 1 = h1/h2): fails, decided, with the repair
    assert evaluate(Known(Q(2), 1), 1) == (False, ">= -1", -1.0, False, None, "fix")
    # compare = 0 (ᾱ is exactly the threshold): the slack is 0, not > 0
    assert evaluate(Known(Q(2), 0), 1) == (False, ">= -1", -1.0, False, None, "fix")


def test_an_undecided_sign_is_treated_as_failing() -> None:
    alpha = Known(Q(2), None)
    assert evaluate(alpha, 1) == (False, ">= -1", -1.0, False, UNDECIDED, "fix")
    assert alpha.asked == [Q(1)]


def test_no_certified_bound() -> None:
    # no problem reported but no bound either: cannot be evaluated, no slack, not exact
    assert evaluate(Known(None, None), 3) == (
        False, None, None, False, "cannot be evaluated: no certified bound on alpha", None)
    # a problem with a bound: the problem wins
    assert evaluate(Known(Q(1), -1, problem="rho_y(0) <= 0"), 3) == (
        False, None, None, False, "cannot be evaluated: rho_y(0) <= 0", None)


def half() -> AlphaBar:
    return alpha_bar_exponential(2, 1, 1)  # ᾱ = 1 · (2 − 1)/2 = 1/2


def c2(**gains: int) -> tuple[bool, str | None, str | None, str | None]:
    r = THEOREM_1["C2"].evaluate({**GAINS, **{k: Q(v) for k, v in gains.items()}}, {"y": half(), "z": half()})
    return r.holds, r.slack, r.message, r.suggestion


def test_c2_with_h5_zero_is_the_sign_of_d() -> None:
    # C2 = d − 2 h5 ᾱ_y with h5 = 0: the slack is d
    assert c2(h5=0, h2=1, h3=2) == (True, "1", None, None)
    holds, slack, message, suggestion = c2(h5=0, h2=1, h3=1)
    assert (holds, slack, message) == (False, "0", None)
    assert suggestion == "increase h3 - h2 = 0 above 2 h5 alpha_y = 0 (e.g. h3 > 1), " \
                         "or reduce h5 below (h3 - h2)/(2 alpha_y) = 0 while keeping h5 > h4"


def test_c2_with_a_negative_h5_holds_for_a_large_alpha() -> None:
    # h5 = −1: C2 = d + 2 ᾱ_y = d + 1 with ᾱ_y = 1/2
    assert c2(h5=-1, h2=1, h3=1)[:3] == (True, "1", None)      # d = 0: 1 > 0
    assert c2(h5=-1, h2=2, h3=1)[:3] == (False, "0", None)     # d = −1: 0, not > 0
    assert c2(h5=-1, h2=3, h3=1)[:3] == (False, "-1", None)    # d = −2: −1
