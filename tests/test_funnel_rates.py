"""Funnel repair (synthesize --funnel-rates) and synthesis with validation: hand-derived rates,
the sufficient condition for F1 against the exact decision, candidates tried in turn."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest

import ppc_verify
from ppc_verify.design import Design, PerformanceFunction, design_from_data, load_design
from ppc_verify.synthesis import F1_MARGIN, Candidate, candidates, choose_rates, search, sufficient_f1, with_rates
from ppc_verify.theorem import compatibility

F = Fraction
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
NO_GAINS = EXAMPLES / "hou-cheng-2024-no-gains.json"


def family(rho0: object, rho_inf: object, rate: object) -> dict[str, object]:
    return {"family": "exponential", "rho0": rho0, "rho_inf": rho_inf, "rate": rate}


def design_with(y: dict[str, object], z: dict[str, object], edges: dict[str, object] | None = None) -> Design:
    data = json.loads(NO_GAINS.read_text())
    data["performance"] = {"y": y, "z": z, **({"edges": edges} if edges else {})}
    data.pop("alpha_bar", None)
    return design_from_data(data)


def pair(design: Design) -> tuple[PerformanceFunction, PerformanceFunction]:
    from ppc_verify.design import signal_of
    from ppc_verify.theorem import active_edge_pairs

    fy, fz, _ = next(iter(active_edge_pairs(design, signal_of(design)).values()))
    return fy, fz


# --------------------------------------------------------------------------- the sufficient condition


@pytest.mark.parametrize(
    ("rate_y", "proven"),
    [
        (F(1), True),          # 1 * 4.9 < 5 and alpha_z = 0.8 * 4.9/5 = 0.784 <= 1
        (F(3, 2), False),      # 1.5 * 4.9 = 7.35 > 5 = rho_z(0)
        (F(7, 10), False),     # alpha_z = 0.784 > 0.7
        (F(101, 100), True),   # just below rho_z0/A = 50/49: 1.01 * 4.9 = 4.949 < 5
        (F(50, 49), False),    # g_y A = rho_z(0): equality is not enough
    ],
)
def test_sufficient_condition_by_hand(rate_y: Fraction, proven: bool) -> None:
    d = design_with(family(5, F(1, 10), rate_y), family(5, F(1, 10), F(4, 5)))
    fy, fz = pair(d)
    proof = sufficient_f1(fy, fz)
    assert (proof is not None) == proven
    if proven:
        assert compatibility(d).holds is True          # the exact decision agrees


def test_sufficient_condition_is_sharper_than_g_z_below_g_y() -> None:
    # g_z = 1.2 > g_y = 1, but alpha_z = 1.2 * (5 - 2)/5 = 0.72 <= 1: proven (and true)
    d = design_with(family(5, F(1, 10), 1), family(5, 2, F(6, 5)))
    fy, fz = pair(d)
    assert sufficient_f1(fy, fz) is not None
    assert compatibility(d).holds is True


def test_sufficient_condition_for_an_expression_rho_z_and_a_rising_rho_y() -> None:
    d = design_with(family(5, F(1, 10), 1), {"expr": "(5 - 0.1)*exp(-0.8*t) + 0.1"})
    fy, fz = pair(d)
    assert sufficient_f1(fy, fz) is not None and "rho_z(0)" in sufficient_f1(fy, fz)  # type: ignore[operator]
    rising = design_with(family(1, 2, 3), family(5, F(1, 10), 50))
    assert "nondecreasing" in (sufficient_f1(*pair(rising)) or "")


# --------------------------------------------------------------------------- the rates chosen


def test_paper_rate_is_the_hand_derived_optimum() -> None:
    # only rho_y is of the family: the slowest rate is limited by m g_y (5 - 0.1) <= rho_z(0) = 5
    result = choose_rates(load_design(NO_GAINS))
    optimum = 5 / (float(F1_MARGIN) * 4.9)
    assert result.outcome == "chosen", result.message
    assert result.solver_value == pytest.approx(optimum, rel=1e-6)
    assert result.rates == {"performance.y": F(101, 100)}             # rounded down to 3 digits
    assert result.slowest == F(101, 100) <= F(str(optimum))
    assert any("performance.z is an expression" in n for n in result.notes)


def test_both_rates_chosen_with_the_tie_broken_towards_faster() -> None:
    # slowest = g_y* = 5/(1.01 * 4.9); g_z is then pushed to m alpha_z <= g_y*, i.e.
    # g_z <= g_y* * 5/(1.01 * 4.9) (alpha_z = g_z 4.9/5)
    d = design_with(family(5, F(1, 10), F(3, 2)), family(5, F(1, 10), F(4, 5)))
    result = choose_rates(d)
    assert result.outcome == "chosen", result.message
    gy = 5 / (1.01 * 4.9)
    assert result.solver_value == pytest.approx(gy, rel=1e-6)
    assert float(result.rates["performance.z"]) > gy * gy * 0.99
    assert result.rates["performance.z"] <= F(str(gy * gy))
    assert result.design is not None and compatibility(result.design).holds is True


def test_per_edge_override_gets_its_own_rate() -> None:
    edges = {"1-2": {"y": family(2, F(1, 10), 3)}}
    d = design_with(family(5, F(1, 10), F(3, 2)), {"expr": "(5 - 0.1)*exp(-0.8*t) + 0.1"}, edges)
    result = choose_rates(d)
    assert result.outcome == "chosen", result.message
    # the override's own limit: g (2 - 0.1) * 1.01 <= 5
    limit = 5 / (1.01 * 1.9)
    rate = result.rates["performance.edges.1-2.y"]
    assert limit * 0.99 < float(rate) and rate <= F(str(limit))     # rounded down to 3 digits
    assert len(result.proofs) == 2
    assert result.design is not None and compatibility(result.design).holds is True


def test_rates_for_a_design_whose_gains_are_all_given() -> None:
    # every gain fixed: C1, C4, C5 are numbers (no rate changes them), C2 and C3 still bound the rate
    # through alpha; with the paper's gains they do not bind, so the optimum is the one derived above
    result = choose_rates(load_design(EXAMPLES / "hou-cheng-2024.json"))
    assert result.outcome == "chosen", result.message
    assert result.solver_value == pytest.approx(5 / (float(F1_MARGIN) * 4.9), rel=1e-6)
    assert result.rates == {"performance.y": F(101, 100)}
    assert result.design is not None
    assert ppc_verify.check(result.design, simulate=False).verdict == "pass"


def test_rate_bounds_that_exclude_the_sufficient_condition_are_reported() -> None:
    result = choose_rates(load_design(NO_GAINS), rate_bounds={"rate_y": (F(1, 10), F(1, 2))})
    assert result.outcome == "failed" and "not a proof" in result.message


def test_with_rates_changes_only_the_rate() -> None:
    d = load_design(NO_GAINS)
    new = with_rates(d, {"performance.y": F(1)})
    assert new.performance.y.rate == 1 and new.performance.y.rho0 == d.performance.y.rho0  # type: ignore[union-attr]
    assert new.performance.z == d.performance.z and d.performance.y.rate == F(3, 2)  # type: ignore[union-attr]


def test_funnel_rates_on_the_paper_design_passes_check() -> None:
    result = search(load_design(NO_GAINS), funnel_rates=True, simulate=False)
    assert result.flies and result.f1 == "holds" and result.design is not None
    assert result.design.certificate is not None
    assert result.design.certificate.funnel_rates == {"performance.y": "101/100"}
    report = ppc_verify.check(result.design, simulate=False)
    assert report.verdict == "pass", report.failures
    assert report.compatibility is not None and report.compatibility.holds is True


# --------------------------------------------------------------------------- candidates until one flies


def test_candidates_start_with_the_request_and_never_repeat() -> None:
    plan = candidates("balanced", None, None)
    assert plan[0] == Candidate("balanced")
    assert len({c.key for c in plan}) == len(plan)
    assert [c.objective for c in plan].count("balanced") == 4
    repair = candidates("repair", None, F(3, 2))
    assert [c.margin for c in repair] == [F(3, 2), F(2)]


def test_gains_f1_failure_is_said_and_is_not_a_guarantee() -> None:
    result = search(load_design(NO_GAINS), simulate=False)
    assert result.certificate.feasible and result.f1 == "fails" and not result.flies
    assert result.certificate.notes[0].startswith("F1 (funnel compatibility, beyond the paper) fails")
    assert result.design is not None and result.design.certificate is not None
    assert result.design.certificate.compatibility == "fails"


def test_a_rejected_certificate_is_followed_by_the_next_candidate() -> None:
    # max-margin at the default bounds gives h1 = 1000, h4 = 1/1000, phi = 641: the validation
    # simulation fails Assumption 3 at t = 4/5; the balanced candidate after it flies
    result = search(load_design(NO_GAINS), objective="max-margin")
    first, last = result.attempts[0], result.attempts[-1]
    assert first.objective == "max-margin" and first.validation == "assumption3-violated"
    assert last.validation == "ok" and result.certificate.objective == last.objective == "balanced"
    assert result.validation is not None and result.validation["status"] == "ok"
    assert result.design is not None and result.design.certificate is not None
    assert [a.validation for a in result.design.certificate.attempts] == [a.validation for a in result.attempts]


# --------------------------------------------------------------------------- claims, fallbacks, the rate box


def _faster_design() -> Design:
    # rho_z(0) = 10 lets g_y rise to 10/(1.01 * 4.9) = 2.0206: the new alpha_y = g_y 4.9/5 = 4949/2500
    # (g_y = 101/50 after rounding down) is above the claimed 3/2, alpha_z = 0.5 * 9.9/10 rises too
    data = json.loads(NO_GAINS.read_text())
    data["performance"] = {"y": family(5, F(1, 10), 1), "z": family(10, F(1, 10), F(1, 2))}
    data["alpha_bar"] = {"y": "3/2", "z": 1}
    return design_from_data(data)


def test_funnel_rates_replace_an_alpha_claim_below_the_new_supremum() -> None:
    result = search(_faster_design(), funnel_rates=True, simulate=False)
    assert result.rates is not None and result.rates.rates["performance.y"] == F(101, 50)
    assert result.design is not None and result.design.alpha_bar is not None
    # the claims are the new exact suprema g (rho0 - rho_inf)/rho0, by hand
    assert result.design.alpha_bar.y == F(101, 50) * F(49, 50) == F(4949, 2500)
    assert result.design.alpha_bar.z == result.rates.rates["performance.z"] * F(99, 100)
    report = ppc_verify.check(result.design, simulate=False)
    assert report.verdict == "pass", report.failures


def test_funnel_rates_keep_a_design_without_claims_without_claims() -> None:
    d = design_with(family(5, F(1, 10), 1), family(10, F(1, 10), F(1, 2)))
    result = search(d, funnel_rates=True, simulate=False)
    assert result.design is not None and result.design.alpha_bar is None


@pytest.mark.parametrize(
    ("make", "options"),
    [
        (lambda: load_design(NO_GAINS), {}),
        (lambda: load_design(NO_GAINS), {"objective": "min-phi"}),
        (lambda: load_design(EXAMPLES / "hou-cheng-2024.json"), {}),
        (_faster_design, {}),
        (_faster_design, {"objective": "max-margin"}),
        (lambda: load_design(NO_GAINS), {"fixed": {"h2": 1, "h3": 6, "h5": F(8, 5)}}),
    ],
)
def test_every_written_design_that_flies_passes_check(make: object, options: dict[str, object]) -> None:
    # what `synthesize --funnel-rates -o` writes: when the result says it flies, `check` passes it
    result = search(make(), funnel_rates=True, simulate=False, **options)  # type: ignore[operator, arg-type]
    assert result.flies, result.certificate.message
    assert result.design is not None
    report = ppc_verify.check(result.design, simulate=False)
    assert report.verdict == "pass", report.failures


def test_the_rate_program_widens_the_gain_box_as_the_gain_program_does() -> None:
    # h2 = 1, h3 = 6, h5 = 8/5 fixed: C1 needs 4 h1 h4 > 25 * 1.01 and C5 h4 < 8/5, so h1 > 3.9: nothing
    # fits the balanced box [1/3, 3]; the gain program then tries [1/10, 10], and so must the rates
    fixed = {"h2": 1, "h3": 6, "h5": F(8, 5)}
    result = choose_rates(load_design(NO_GAINS), fixed=fixed)
    assert result.outcome == "chosen", result.message
    assert result.rates == {"performance.y": F(101, 100)}
    assert any("[1/10, 10]" in n for n in result.notes)
    assert result.design is not None
    # and the synthesis that follows certifies gains for those rates (h1 beyond 3)
    found = search(load_design(NO_GAINS), funnel_rates=True, simulate=False, fixed=fixed)
    assert found.flies and found.certificate.gains["h1"] > 3


def test_an_inapplicable_fallback_is_skipped_and_said() -> None:
    # phi = 3/10 fixed: the balanced certificate fails its validation, and the fallback min-phi
    # (which chooses phi) cannot apply: it is skipped, not an invalid input
    result = search(load_design(NO_GAINS), fixed={"phi": F(3, 10)})
    assert all(a.objective != "min-phi" for a in result.attempts)
    assert any(n.startswith("candidate min-phi skipped") for n in result.certificate.notes)
    assert result.skipped and "phi" in result.skipped[0]
    assert any(n.startswith("candidate min-phi skipped") for n in result.to_json()["notes"])
    # asked for itself, it is still refused
    with pytest.raises(ppc_verify.InputError, match="min-phi minimises phi"):
        search(load_design(NO_GAINS), fixed={"phi": F(3, 10)}, objective="min-phi")
