"""No call path of the bounds engine reports a finite sup of an unbounded function.

The tail argument "ρ' ≥ 0 on [T, ∞) and ρ > 0, so α = −ρ'/ρ ≤ 0 there" is true of ᾱ's objective
only; applied to an `extremum`'s own objective f (where ρ' is f') it read "f increases on the
tail" as "f ≤ 0 on the tail", and a function rising to +∞ got a finite sup. Whether the route was
reached depended on sympy's limit at infinity (none, or out of its share of the budget), so the
theorem's transformation qualification, which gives each extremum half its budget, reached it
where `pv.extremum` with the full budget did not. Every expected answer here is derived by hand.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest
from flint import arb, ctx

import ppc_verify as pv
from ppc_verify.design import design_from_data
from ppc_verify.theorem import transformation_reports

ROOT = Path(__file__).resolve().parents[1]
COMPATIBLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"


def not_a_finite_bound(e: pv.Extremum, infinity: float) -> bool:
    """Fail closed: undecided, or the right infinity."""
    return not e.valid or (e.lower == e.upper == infinity)


# f(t) = t (3 + sin log(1 + t)) >= 2t → +oo. f' = 3 + sin L + t cos L/(1 + t) >= 1 > 0, and
# sympy's limit at infinity is no number (oo*sign(AccumBounds(2, 4))): the route that read
# f' >= 0 as f <= 0 reported sup f = f(1) = 3 + sin(log 2) ~ 3.64, though f(10) >= 20.
RISING = ("t*(3 + sin(log(t + 1)))", "t*(3 + cos(log(t + 1)))", "sqrt(t)*(3 + sin(log(t + 1)))")


@pytest.mark.parametrize("text", RISING)
def test_a_function_rising_to_infinity_has_no_finite_sup(text: str) -> None:
    assert not_a_finite_bound(pv.extremum(text, kind="sup"), float("inf"))


@pytest.mark.parametrize("text", RISING)
def test_its_negative_has_no_finite_inf(text: str) -> None:
    assert not_a_finite_bound(pv.extremum(f"-({text})", kind="inf"), float("-inf"))


# The halves the transformation qualification builds (ŝ = t/(1 + t)): ε(ŝ) = log((1 + ŝ)/(1 − ŝ))
# is log(1 + 2t) there, ε(ŝ) = ŝ/sqrt(1 − ŝ²) is t/sqrt(1 + 2t); both → +oo as t → oo. The
# short budgets are those a qualification's share leaves (the finite sup appeared at 2 s).
HALVES = ("log(-1/(t/(t+1) - 1)) + log(t/(t+1) + 1)", "t/((t + 1)*sqrt(-t**2/(t + 1)**2 + 1))")


@pytest.mark.parametrize("budget", [1.0, 2.0, 3.0, 10.0])
@pytest.mark.parametrize("text", HALVES)
def test_a_transformation_half_is_never_bounded(text: str, budget: float) -> None:
    assert not_a_finite_bound(pv.extremum(text, kind="sup", budget_seconds=budget), float("inf"))


def f_at(t: int) -> arb:
    """t (3 + sin log(1 + t)) in arb, written here (a second evaluator, not the engine's)."""
    x = arb(t)
    return x * (3 + (x + 1).log().sin())


def test_the_hand_bound_refutes_the_old_answer() -> None:
    """The law every finite answer must obey: sup f >= f(t) at every t (here f(10) >= 20)."""
    old = Fraction(72077053845722857781585312489, 19807040628566084398385987584)  # ~ 3.639
    ctx.prec = 96
    assert f_at(10) > 20 > old
    assert f_at(1).contains(arb(3) + arb(2).log().sin())


@pytest.mark.parametrize(("text", "sup"), [
    ("t/(1 + t)", arb(1)),                 # increasing to its limit 1, never attained
    ("atan(t)", arb.pi() / 2),             # increasing to pi/2
    ("2 - exp(-t)", arb(2)),               # increasing to 2
    ("t*exp(-t)", arb(1).exp() ** -1),      # f' = (1 - t) e^-t: the maximum 1/e at t = 1
])
def test_bounded_functions_keep_their_exact_sup(text: str, sup: arb) -> None:
    """The fix does not refuse what was right: a bounded sup is still enclosed."""
    e = pv.extremum(text, kind="sup")
    assert e.valid and e.lower is not None and e.upper is not None
    ctx.prec = 96
    lower, upper = ball(Fraction(e.lower)), ball(Fraction(e.upper))
    assert not lower > sup and not upper < sup      # lower <= sup <= upper (not refuted)
    assert upper - lower < arb(10) ** -8             # and a tight enclosure


def ball(q: Fraction) -> arb:
    """An arb ball holding the rational q."""
    return arb(q.numerator) / q.denominator


def test_check_never_calls_an_unbounded_transformation_bounded() -> None:
    """ε(ŝ) = ŝ/sqrt(1 − ŝ²) → +oo as ŝ → 1 (and −oo at −1): the qualification may fail to
    decide it, never refuse it as "not onto R" (the old answer at a 4 s budget: "it stays below
    2.78524 on (0, 1)")."""
    data = json.loads(COMPATIBLE.read_text())
    data["transformation"] = {"y": {"expr": "s/sqrt(1 - s**2)"}}
    design = design_from_data(data)
    for budget in (3.0, 4.0, 5.0):
        try:
            reports = transformation_reports(design, budget_seconds=budget)
        except pv.InputError as exc:
            assert "not onto" not in str(exc), (budget, str(exc))
        else:
            assert Fraction(reports["y"].zeta1) > 0
