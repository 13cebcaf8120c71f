"""Pins of what a failing condition of Theorem 1 says would fix it (docs/cli.md: "A failing
condition says by how much, and what would fix it"; docs/api.md, `ConditionReport.suggestion`).

Each threshold is solved by hand from the condition's text (docs/theory.md) at the gains of the
case and written beside it; the wording is the one docs/cli.md shows for C4 ("reduce a2 below
2 h6 (phi - a4)/(phi |h3 - h2|) = …"), a repair per gain, joined by ", or ". The cases include the
degenerate gains (a zero or negative gain, ᾱ = 0, |h3 − h2| = 0) where a threshold would divide
by zero and is left out."""

from __future__ import annotations

from fractions import Fraction

import pytest

from ppc_verify.bounds import AlphaBar, alpha_bar_exponential
from ppc_verify.theorem import THEOREM_1

Q = Fraction
BASE = {"h1": Q(10), "h2": Q(1), "h3": Q(6), "h4": Q(3, 2), "h5": Q(8, 5), "h6": Q(3, 2), "a2": Q(1, 10),
        "a3": Q(1, 2), "a4": Q(1, 10), "phi": Q(1)}


def bar(rho0: int, rho_inf: int, rate: int) -> AlphaBar:
    """ᾱ = g (ρ0 − ρ∞)/ρ0 when ρ0 ≥ ρ∞, else 0 (docs/theory.md)."""
    return alpha_bar_exponential(rho0, rho_inf, rate)


HALF = bar(2, 1, 1)  # 1 · (2 − 1)/2 = 1/2
ZERO = bar(1, 2, 1)  # ρ0 < ρ∞: 0


def suggestion(cid: str, alpha: AlphaBar = HALF, /, **gains: Fraction | int) -> str | None:
    g = {**BASE, **{k: Q(v) for k, v in gains.items()}}
    report = THEOREM_1[cid].evaluate(g, {"y": alpha, "z": alpha})
    assert report.holds is False, (cid, gains)
    return report.suggestion


def test_the_alpha_bars_of_the_cases() -> None:
    assert (HALF.upper_bound, ZERO.upper_bound) == (Q(1, 2), Q(0))


def test_c0_names_the_gains_that_are_not_positive() -> None:
    g = {**BASE, "h2": Q(0), "a3": Q(-1, 2)}
    report = THEOREM_1["C0"].evaluate(g, {})
    assert report.holds is False
    assert report.message == "not positive: h2 = 0, a3 = -1/2"  # in the order of the text: h1…phi, a1, a3
    assert report.suggestion == "every gain must be > 0"
    assert report.slack == "-1/2" and report.slack_value == -0.5  # the smallest gain
    good = THEOREM_1["C0"].evaluate(BASE, {})
    assert good.holds is True and good.message is None and good.suggestion is None
    assert good.slack == "1/10"  # min(h1 … phi, a3) = a2 = a4 = 1/10


# C1: 4 h1 h4 > (h3 − h2)²: h1 > d²/(4 h4), h4 > d²/(4 h1), |d| < 2 √(h1 h4)
@pytest.mark.parametrize(("gains", "expected"), [
    # d = 4: 4 · 1 · 2 = 8 ≤ 16; h1 > 16/8 = 2, h4 > 16/4 = 4
    ({"h1": 1, "h2": 1, "h3": 5, "h4": 2},
     "increase h1 above (h3 - h2)^2/(4 h4) = 2, or h4 above (h3 - h2)^2/(4 h1) = 4, "
     "or reduce h3 - h2 below 2 sqrt(h1 h4)"),
    # d = 3 (h3 < h2 squares alike): h1 > 9/(4 · 3) = 3/4 with h4 = 3 and h1 = 1/2: 6 ≤ 9; h4 > 9/2
    ({"h1": Q(1, 2), "h2": 4, "h3": 1, "h4": 3},
     "increase h1 above (h3 - h2)^2/(4 h4) = 3/4, or h4 above (h3 - h2)^2/(4 h1) = 9/2, "
     "or reduce h3 - h2 below 2 sqrt(h1 h4)"),
    # h4 = 1/2 (below 1), d = 3: 4 · 1 · 1/2 = 2 ≤ 9; h1 > 9/2, h4 > 9/4
    ({"h1": 1, "h2": 1, "h3": 4, "h4": Q(1, 2)},
     "increase h1 above (h3 - h2)^2/(4 h4) = 9/2, or h4 above (h3 - h2)^2/(4 h1) = 9/4, "
     "or reduce h3 - h2 below 2 sqrt(h1 h4)"),
    # h4 = 0: no threshold for h1 (it would divide by 0)
    ({"h1": 1, "h2": 1, "h3": 5, "h4": 0},
     "or h4 above (h3 - h2)^2/(4 h1) = 4, or reduce h3 - h2 below 2 sqrt(h1 h4)"),
    # h1 = 0 and h4 = 0: neither
    ({"h1": 0, "h2": 1, "h3": 5, "h4": 0}, "or reduce h3 - h2 below 2 sqrt(h1 h4)"),
    # h1 = −1: no threshold for h4; h1 > 16/(4 · 2) = 2
    ({"h1": -1, "h2": 1, "h3": 5, "h4": 2},
     "increase h1 above (h3 - h2)^2/(4 h4) = 2, or reduce h3 - h2 below 2 sqrt(h1 h4)"),
])
def test_c1_repairs(gains: dict[str, int], expected: str) -> None:
    assert suggestion("C1", **gains) == expected


# C2: h3 − h2 − 2 h5 ᾱ_y > 0: d > 2 h5 ᾱ_y (h3 > h2 + 2 h5 ᾱ_y), h5 < d/(2 ᾱ_y)
def test_c2_repairs() -> None:
    # d = 1, h5 = 2, ᾱ_y = 1/2: 1 ≤ 2; h3 > 1 + 2 = 3; h5 < 1/(2 · 1/2) = 1
    assert suggestion("C2", h2=1, h3=2, h5=2) == (
        "increase h3 - h2 = 1 above 2 h5 alpha_y = 2 (e.g. h3 > 3), "
        "or reduce h5 below (h3 - h2)/(2 alpha_y) = 1 while keeping h5 > h4")
    # d = −1, h5 = 3, ᾱ_y = 1/2: need 3, h3 > 2 + 3 = 5; h5 < −1/1 = −1
    assert suggestion("C2", h2=2, h3=1, h5=3) == (
        "increase h3 - h2 = -1 above 2 h5 alpha_y = 3 (e.g. h3 > 5), "
        "or reduce h5 below (h3 - h2)/(2 alpha_y) = -1 while keeping h5 > h4")
    # ᾱ_y = 3/4 (ρ0 = 4, ρ∞ = 1, g = 1): d = 1, h5 = 2: need 3, h3 > 4; h5 < 1/(3/2) = 2/3
    assert suggestion("C2", bar(4, 1, 1), h2=1, h3=2, h5=2) == (
        "increase h3 - h2 = 1 above 2 h5 alpha_y = 3 (e.g. h3 > 4), "
        "or reduce h5 below (h3 - h2)/(2 alpha_y) = 2/3 while keeping h5 > h4")
    # ᾱ_y = 0 and d = 0: 0 ≤ 0; no threshold for h5 (it would divide by 0)
    assert suggestion("C2", ZERO, h2=1, h3=1) == "increase h3 - h2 = 0 above 2 h5 alpha_y = 0 (e.g. h3 > 1)"


# C3: h4 φ − h6 ᾱ_z > 0: φ > h6 ᾱ_z/h4, h6 < h4 φ/ᾱ_z, h4 > h6 ᾱ_z/φ
@pytest.mark.parametrize(("alpha", "gains", "expected"), [
    # h4 = 2, φ = 3, h6 = 16, ᾱ_z = 1/2: 6 ≤ 8; φ > 8/2 = 4; h6 < 6/(1/2) = 12; h4 > 8/3
    (HALF, {"h4": 2, "phi": 3, "h6": 16},
     "increase phi above h6 alpha_z / h4 = 4, or reduce h6 below h4 phi / alpha_z = 12, "
     "or increase h4 above h6 alpha_z / phi = 8/3 (keeping h5 > h4)"),
    # h4 = 0: 0 ≤ h6/2: no threshold for φ
    (HALF, {"h4": 0, "phi": 3, "h6": 1},
     "reduce h6 below h4 phi / alpha_z = 0, or increase h4 above h6 alpha_z / phi = 1/6 (keeping h5 > h4)"),
    # φ = 0: h4 = 1, h6 = 1: 0 ≤ 1/2; φ > 1/2; h6 < 0; no threshold for h4
    (HALF, {"h4": 1, "phi": 0, "h6": 1},
     "increase phi above h6 alpha_z / h4 = 1/2, or reduce h6 below h4 phi / alpha_z = 0"),
    # ᾱ_z = 0, h4 = −1, φ = 1: −1 ≤ 0; no threshold for h6; h4 > 0
    (ZERO, {"h4": -1, "phi": 1, "h6": 1}, "increase h4 above h6 alpha_z / phi = 0 (keeping h5 > h4)"),
    # ᾱ_z = 0, h4 = 0, φ = 0: 0 ≤ 0 and no threshold at all
    (ZERO, {"h4": 0, "phi": 0, "h6": 1}, "choose positive gains"),
])
def test_c3_repairs(alpha: AlphaBar, gains: dict[str, int], expected: str) -> None:
    assert suggestion("C3", alpha, **gains) == expected


# C4: 2 h6 φ − a2 φ |d| − 2 h6 a4 > 0: a2 < 2 h6 (φ − a4)/(φ |d|), a4 < φ (2 h6 − a2 |d|)/(2 h6),
# h6 > a2 φ |d|/(2 (φ − a4))
@pytest.mark.parametrize(("gains", "expected"), [
    # the case of docs/cli.md (tests/cases/fail-c4): h6 = 3/2, φ = 1, a4 = 1/10, |d| = 5, a2 = 1:
    # a2 < 3 · (9/10)/5 = 27/50; a4 < (3 − 5)/3 < 0: none; h6 > 5/(2 · 9/10) = 25/9
    ({"a2": 1},
     "reduce a2 below 2 h6 (phi - a4)/(phi |h3 - h2|) = 27/50, "
     "or increase h6 above a2 phi |h3 - h2|/(2 (phi - a4)) = 25/9"),
    # |d| = 1, h6 = 2, φ = 1, a2 = 3, a4 = 1/2: 4 − 3 − 2 < 0; a2 < 4 · (1/2) = 2;
    # a4 < (4 − 3)/4 = 1/4; h6 > 3/(2 · 1/2) = 3
    ({"h2": 1, "h3": 2, "h6": 2, "phi": 1, "a2": 3, "a4": Q(1, 2)},
     "reduce a2 below 2 h6 (phi - a4)/(phi |h3 - h2|) = 2, "
     "or reduce a4 below phi (2 h6 - a2 |h3 - h2|)/(2 h6) = 1/4, "
     "or increase h6 above a2 phi |h3 - h2|/(2 (phi - a4)) = 3"),
    # the same with h3 < h2: |d| = 1 again
    ({"h2": 2, "h3": 1, "h6": 2, "phi": 1, "a2": 3, "a4": Q(1, 2)},
     "reduce a2 below 2 h6 (phi - a4)/(phi |h3 - h2|) = 2, "
     "or reduce a4 below phi (2 h6 - a2 |h3 - h2|)/(2 h6) = 1/4, "
     "or increase h6 above a2 phi |h3 - h2|/(2 (phi - a4)) = 3"),
    # |d| = 2, h6 = 1, φ = 2, a2 = 1, a4 = 1: 4 − 4 − 2 < 0; a2 < 2 · 1/4 = 1/2; the a4 bound is
    # 2 (2 − 2)/2 = 0: none; h6 > 4/2 = 2
    ({"h2": 1, "h3": 3, "h6": 1, "phi": 2, "a2": 1, "a4": 1},
     "reduce a2 below 2 h6 (phi - a4)/(phi |h3 - h2|) = 1/2, "
     "or increase h6 above a2 phi |h3 - h2|/(2 (phi - a4)) = 2"),
    # φ = a4 = 1, h6 = 1, a2 = 1, |d| = 1: 2 − 1 − 2 < 0; neither a2 nor h6 (φ − a4 = 0); a4 < 1/2
    ({"h2": 1, "h3": 2, "h6": 1, "phi": 1, "a2": 1, "a4": 1},
     "reduce a4 below phi (2 h6 - a2 |h3 - h2|)/(2 h6) = 1/2"),
    # d = 0, φ = 1 < a4 = 2, h6 = 1: 2 − 0 − 4 < 0; a4 < 1 · 2/2 = 1 only
    ({"h2": 1, "h3": 1, "h6": 1, "phi": 1, "a2": 1, "a4": 2},
     "reduce a4 below phi (2 h6 - a2 |h3 - h2|)/(2 h6) = 1"),
    # h6 = 0, |d| = 1, φ = 1, a2 = 1, a4 = 0: −1 < 0; a2 < 0; no a4 bound (h6 = 0); h6 > 1/2
    ({"h2": 1, "h3": 2, "h6": 0, "phi": 1, "a2": 1, "a4": 0},
     "reduce a2 below 2 h6 (phi - a4)/(phi |h3 - h2|) = 0, "
     "or increase h6 above a2 phi |h3 - h2|/(2 (phi - a4)) = 1/2"),
    # h6 = −1, d = 0, φ = 1, a4 = 0: −2 < 0 and no threshold applies
    ({"h2": 1, "h3": 1, "h6": -1, "phi": 1, "a2": 1, "a4": 0}, "make a2 and a4 small relative to h6 and phi"),
    # φ = a4 = 0, h6 = 1, |d| = 1: 0 − 0 − 0 ≤ 0; a2 needs φ > 0, the a4 bound is 0 · (2 − 1)/2 = 0
    # (not above 0), h6 needs φ > a4: none applies
    ({"h2": 1, "h3": 2, "h6": 1, "phi": 0, "a2": 1, "a4": 0}, "make a2 and a4 small relative to h6 and phi"),
])
def test_c4_repairs(gains: dict[str, int], expected: str) -> None:
    assert suggestion("C4", **gains) == expected


def test_c4_with_a_negative_phi_names_no_a2_threshold() -> None:
    # φ = −1 > a4 = −3/2, |d| = 1, h6 = 1, a2 = −2 (C0 fails): −2 − 2 + 3 = −1 ≤ 0. a2's threshold
    # needs φ > 0: none; the a4 bound −1 · (2 + 2)/2 = −2: none; h6 > a2 φ |d|/(2 (φ − a4)) = 2/1 = 2
    assert suggestion("C4", h2=1, h3=2, h6=1, phi=-1, a2=-2, a4=Q(-3, 2)) == (
        "increase h6 above a2 phi |h3 - h2|/(2 (phi - a4)) = 2")


def test_c4_with_phi_zero_and_a_negative_a4_names_nothing() -> None:
    # φ = 0 > a4 = −1, h6 = −1, |d| = 1, a2 = 1: 0 − 0 − 2 · (−1)(−1) = −2 ≤ 0. a2's threshold needs
    # φ > 0 (it divides by φ |d|); the a4 bound needs h6 > 0; h6's needs a2 φ |d| > 0: none applies
    assert suggestion("C4", h2=1, h3=2, h6=-1, phi=0, a2=1, a4=-1) == "make a2 and a4 small relative to h6 and phi"


def test_c5_repair() -> None:
    # h5 = 1 ≤ h4 = 3/2
    assert suggestion("C5", h4=Q(3, 2), h5=1) == "increase h5 above h4 = 3/2 (or lower h4)"


def test_a_holding_condition_suggests_nothing() -> None:
    for cid in ("C1", "C2", "C3", "C4", "C5"):
        # the paper's gains with ᾱ = 1/2: every condition holds (C2: 5 − 1.6 > 0, C3: 1.5 − 0.75 > 0)
        report = THEOREM_1[cid].evaluate(BASE, {"y": HALF, "z": HALF})
        assert report.holds is True and report.suggestion is None, cid
