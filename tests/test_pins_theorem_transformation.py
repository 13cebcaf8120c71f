"""Pins of the qualification of a transformation ε (docs/theory.md, 'The transformation ε';
docs/design-format.md, 'transformation'): the whole reason of each refusal, the message and JSON
path of `check`'s refusal, the constants of a scaled ε and the method of a named one.

The expected reasons are solved by hand from ε (its value and slope at 0, its limits at ±1); the
ζ of ``c ε`` follow from those of ε by a law: ``ŝ (cε)'/(cε) = ŝ ε'/ε`` and
``(cε)' (cε)/ŝ = c² ε' ε/ŝ``, so ζ1 is unchanged and ζ2 is multiplied by c²."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ppc_verify import InputError
from ppc_verify.closed_loop import NUMPY, RATIONAL, TRANSFORMATIONS, transformation_of
from ppc_verify.design import Design, design_from_data
from ppc_verify.theorem import Inadmissible, qualify, transformation_reports

COMPATIBLE = Path(__file__).resolve().parent.parent / "examples" / "hou-cheng-2024-compatible.json"
HAND = "hand-derived (docs/theory.md)"


def with_transformation(spec: dict[str, Any]) -> Design:
    data = json.loads(COMPATIBLE.read_text())
    data["transformation"] = spec
    return design_from_data(data)


def reason(expr: str, budget: float | None = None) -> str:
    t = transformation_of({"expr": expr})
    result = qualify(t) if budget is None else qualify(t, budget_seconds=budget)
    assert isinstance(result, Inadmissible), result
    return result.reason


@pytest.mark.parametrize(("expr", "expected"), [
    # sup of s on (0, 1) is 1 (approached at 1)
    ("s", "eps is not onto R: it stays below 1 on (0, 1)"),
    # s/(1 − s) → +∞ at 1, but on (−1, 0) it decreases to −1/2 at −1
    ("s/(1 - s)", "eps is not onto R: it stays above -0.5 on (-1, 0)"),
    # ε'(0) = −1: −s/(1 − s²) has derivative −(1 + s²)/(1 − s²)²
    ("-s/(1 - s**2)", "eps is not increasing: eps'(0) = -1 < 0"),
    # ε(0) = 0/1 + 1 = 1
    ("s/(1 - s**2) + 1", "eps(0) = 1, not 0"),
    # ε'(0) = 0 (a triple zero)
    ("s**3/(1 - s**2)", "eps'(0) = 0, so s J eps >= zeta2 s^2 holds for no zeta2 > 0 (zeta2 <= eps'(0)^2)"),
    ("sqrt(s**2)*s/(1 - s**2)", "eps is not smooth (it contains |s|)"),
])
def test_the_whole_reason_of_a_refusal(expr: str, expected: str) -> None:
    assert reason(expr) == expected


def test_check_refuses_at_the_transformations_path_with_the_reason() -> None:
    # both ε refused: one problem each, y first, the reason after the documented prefix
    with pytest.raises(InputError) as info:
        transformation_reports(with_transformation({"y": {"expr": "s"}, "z": {"expr": "s/(1 - s**2) + 1"}}))
    assert [(p.path, p.message) for p in info.value.problems] == [
        ("transformation.y", "not an admissible transformation: eps is not onto R: it stays below 1 on (0, 1)"),
        ("transformation.z", "not an admissible transformation: eps(0) = 1, not 0")]
    # one refused: the other is not reported as a problem
    with pytest.raises(InputError) as info:
        transformation_reports(with_transformation({"y": "rational", "z": {"expr": "-s/(1 - s**2)"}}))
    assert [(p.path, p.message) for p in info.value.problems] == [
        ("transformation.z", "not an admissible transformation: eps is not increasing: eps'(0) = -1 < 0")]


def test_the_reports_of_an_admissible_pair() -> None:
    reports = transformation_reports(with_transformation({"y": "rational", "z": "tan"}))
    assert set(reports) == {"y", "z"}
    y, z = reports["y"], reports["z"]
    # docs/theory.md's table: rational ζ = (1, 1), tan ζ = (1, π²/4)
    assert (y.name, y.zeta1, y.zeta2, y.method) == ("rational", "1", "1", HAND)
    assert (z.name, z.zeta1, z.zeta2, z.method) == ("tan", "1", "pi**2/4", HAND)
    assert z.zeta2_value == pytest.approx(np.pi**2 / 4, rel=1e-15) and y.epsilon == RATIONAL.text


def test_an_expression_equal_to_a_named_one_says_which() -> None:
    for name in ("log", "rational", "tan"):
        named = TRANSFORMATIONS[name]
        report = qualify(transformation_of({"expr": named.text}))
        assert not isinstance(report, Inadmissible)
        assert report.method == f"{HAND}: the expression is {name!r}"
        assert (report.name, report.epsilon) == ("expr", named.text)
        assert (report.zeta1, report.zeta2) == (qualify(named).zeta1, qualify(named).zeta2)  # type: ignore[union-attr]


def test_a_scaled_rational_epsilon_keeps_zeta1_and_multiplies_zeta2() -> None:
    # ε = 2 s/(1 − s²) = 2 · rational: ζ1 = 1, ζ2 = 2² · 1 = 4, proven by the engine (not a named ε)
    report = qualify(transformation_of({"expr": "2*s/(1 - s**2)"}))
    assert not isinstance(report, Inadmissible)
    assert (report.zeta1, report.zeta2, report.zeta1_value, report.zeta2_value) == ("1", "4", 1.0, 4.0)
    assert report.method != HAND and "exact" in report.method
    # c = 1/2: ζ2 = 1/4
    report = qualify(transformation_of({"expr": "s/(2*(1 - s**2))"}))
    assert not isinstance(report, Inadmissible)
    assert (report.zeta1, report.zeta2) == ("1", "1/4")


def test_a_non_monotone_epsilon_has_no_zeta1() -> None:
    # ε = s/(1 − s²) + 3 s − 8 s³: odd, ε(0) = 0, ε'(0) = 4, onto; ε'(1/2) = 20/9 + 3 − 6 < 0 while
    # ε(1/2) = 2/3 + 3/2 − 1 > 0: ŝ ε'/ε < 0 there, so no ζ1 > 0
    expr = "s/(1 - s**2) + 3*s - 8*s**3"
    text = reason(expr, budget=60.0)  # a rational ε is decided well within it; a loaded machine needs room
    prefix = "s J eps >= zeta1 eps^2 holds for no zeta1 > 0 (the infimum is "
    assert text.startswith(prefix) and text.endswith(")")
    infimum = float(text[len(prefix):-1])
    # a second implementation: the quotient on a fine grid of (0, 1); the engine's value is an
    # upper bound of the infimum printed to 6 digits
    s = np.linspace(1e-4, 0.9999, 400001)
    t = transformation_of({"expr": expr})
    q = s * t.jacobian(NUMPY, s) / t.epsilon(NUMPY, s)
    assert q.min() < 0
    assert infimum == pytest.approx(q.min(), rel=1e-5)


def test_a_budget_too_small_for_the_limits_is_a_reason() -> None:
    # a transcendental ε (not a named one): with 1/100 s the engine cannot prove ε → +∞ at 1;
    # each of the extrema gets half the budget (1/200 s)
    text = reason("tan(pi*s/2) + s", budget=0.01)
    assert text.startswith("could not prove eps -> +oo as s -> 1 (could not be proven within the time budget "
                           "of 0.005 s"), text


def test_checks_budget_reaches_the_qualification() -> None:
    # the same ε in a design: `check`'s budget (1/100 s) is the one the qualification splits
    with pytest.raises(InputError) as info:
        transformation_reports(with_transformation({"z": {"expr": "tan(pi*s/2) + s"}}), budget_seconds=0.01)
    (problem,) = info.value.problems
    assert problem.path == "transformation.z"
    assert problem.message.startswith("not an admissible transformation: could not prove eps -> +oo as s -> 1 "
                                      "(could not be proven within the time budget of 0.005 s"), problem.message
