"""Pins of funnel compatibility F1 (theorem/_compatibility) and its counterexample: answers derived
by hand in exact Fractions or from laws (docs/theory.md, 'Funnel compatibility (beyond the paper)')."""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Any

from ppc_verify.design import Design
from ppc_verify.theorem import compatibility

Q = Fraction
GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
WIDTH = Q(1, 2**42)
"""The documented accuracy of a window's ends (relative to max(1, t); docs/theory.md)."""


def design(y: dict[str, Any], z: dict[str, Any]) -> Design:
    return Design.model_validate({
        "schema_version": 1, "agents": 2, "graphs": {"G": [[1, 2]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": y, "z": z}, "gains": GAINS,
    })


def test_a_window_from_the_infimum_has_ends_within_2_to_the_minus_42() -> None:
    # ρ_y = 2 + 2/(1 + t), ρ_z = 1/4 + 2/(1 + t)³: with u = 1/(1 + t) the margin is
    # m = 1/4 − 2u² + 2u³ = (2u − 1)(4u² − 2u − 1)/4, negative exactly for u in (1/2, (1 + √5)/4),
    # i.e. t in (√5 − 2, 1) (1/u − 1 = 4/(1 + √5) − 1 = √5 − 2); smallest at u = 2/3 (t = 1/2):
    # 1/4 − 8/9 + 16/27 = −5/108. A rational margin: decided by the bounds engine's infimum.
    report = compatibility(design({"expr": "2 + 2/(1 + t)"}, {"expr": "1/4 + 2/(1 + t)**3"}), budget_seconds=300)
    assert report.holds is False
    ((lo, hi),) = report.window
    assert hi is not None
    low, high = Q(lo), Q(hi)
    # an outer enclosure: lo ≤ √5 − 2 ⟺ (lo + 2)² ≤ 5, and hi ≥ 1 (m(1) = 0 is in the window)
    assert (low + 2) ** 2 <= 5 and high >= 1
    # and as tight as documented: √5 − 2 − lo ≤ 2⁻⁴² ⟺ (lo + 2⁻⁴² + 2)² ≥ 5; hi − 1 ≤ 2⁻⁴²
    assert (low + WIDTH + 2) ** 2 >= 5 and high - 1 <= WIDTH
    worst = report.worst
    assert worst is not None and worst.t == 0.5
    a, b = (Q(x) for x in re.findall(r"-?[0-9.]+(?:e-?[0-9]+)?", worst.margin))
    assert a <= Q(-5, 108) <= b
    assert worst.margin_value is not None and a <= Q(worst.margin_value) <= b  # the enclosure's midpoint


def _closed(text: str) -> Any:
    from ppc_verify.expressions import parse_expression
    from ppc_verify.theorem import decide_exponential, exponential_sum

    f = exponential_sum(parse_expression(text))
    assert f is not None
    return decide_exponential(f)


def test_no_constant_the_slowest_exponential_decides_the_tail() -> None:
    # m = 2e^{−t} − e^{−2t}: m(0) = 1, m' = 2e^{−2t}(1 − e^t) < 0 for t > 0, and m → 0⁺ (the slow
    # term 2e^{−t} dominates): positive for every t, infimum 0 as t → ∞
    d = _closed("2*exp(-t) - exp(-2*t)")
    assert d.holds is True and d.window == [] and d.worst_t is None and d.margin == "0"
    # m = −2e^{−t} + e^{−2t}: m(0) = −1 and negative for ever: [0, ∞)
    d = _closed("-2*exp(-t) + exp(-2*t)")
    assert d.holds is False and d.window == [(Q(0), None)]


def test_a_margin_that_turns_negative_for_good() -> None:
    # m = −1 + 2e^{−t}: m(0) = 1, 0 at t = ln 2, then negative with limit −1: the window is
    # [≤ ln 2, ∞), its left end within 2⁻⁵⁶ (relative) of ln 2
    import math

    d = _closed("-1 + 2*exp(-t)")
    ((lo, hi),) = d.window
    assert d.holds is False and hi is None
    assert lo <= Q(math.log(2)) + Q(1, 2**52) and Q(math.log(2)) - lo < Q(1, 2**50)
    assert d.worst_t is None and d.margin == "-1"
