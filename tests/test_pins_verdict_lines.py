"""Pins of the F1 counterexample line and of the claimed-ᾱ line in the forms no shipped design
reaches, and of what check hands the falsifier and the prover, through the
verdict's face: a report read back from its JSON has no failure records, and
`ppc_verify.verdict.failure_records` computes them from its results (docs/api.md), so the
paper's report with its counterexample, or its worst margin, changed field by field gives
each form of the line. The line's format is docs/cli.md's (the F1 line of the paper's
example): "… the closed loop {leaves its y funnel at t = …|must leave a funnel}[, provably
before t = … whatever the control][; min rho_z + d/dt rho_y = … at {t = …|t -> inf}] (funnel
compatibility, not part of the paper)". The claimed-ᾱ line is docs/theory.md's (a claim below
the supremum, or undecided: "claim a value further from the bound … or retry with a larger
--budget …")."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
import ppc_verify.falsification as falsification_face  # what the verdict calls
from ppc_verify import CheckReport
from ppc_verify.design import design_from_data
from ppc_verify.verdict import check, check_file, failure_records
from tests.test_pins_verdict import _data  # the two-agent compatible design

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "tests" / "cases" / "fail-f1-paper-counterexample" / "design.json"

_HEAD = ("F1 fails: the conditions of Theorem 1 hold, its conclusion does not: from an initial state inside "
         "both funnels (edge [1, 2] at y^ = 1 - 0.01, z^ = 0; see compatibility.counterexample), the closed loop ")
_TAIL = " (funnel compatibility, not part of the paper)"
_WORST = "; min rho_z + d/dt rho_y = -47/20 at t = 0"   # ρ_z(0) + ρ̇_y(0) = 5 − 7.35 (docs/paper-example.md)


@pytest.fixture(scope="module")
def paper() -> dict[str, Any]:
    report = check(pv.load_design(PAPER), simulate=False)
    data: dict[str, Any] = json.loads(report.model_dump_json())
    return data


def _f1(data: dict[str, Any], counterexample: dict[str, Any], worst: Any = "keep") -> list[str]:
    changed = json.loads(json.dumps(data))
    changed["compatibility"]["counterexample"].update(counterexample)
    if worst != "keep":
        changed["compatibility"]["worst"] = worst
    report = CheckReport.model_validate(changed)
    return [f.text for f in failure_records(report) if f.id == "F1"]


def test_the_read_back_line_is_the_line_check_wrote(paper: dict[str, Any]) -> None:
    t_bound = paper["compatibility"]["counterexample"]["t_bound"]
    assert 0 < t_bound < 0.1
    line = _HEAD + f"must leave a funnel, provably before t = {t_bound:.4g} whatever the control" + _WORST + _TAIL
    assert paper["failures"] == [line]
    assert _f1(paper, {}) == [line]


def test_a_simulated_breach_names_its_funnel_and_time(paper: dict[str, Any]) -> None:
    breach = {"status": "funnel-breach", "t_event": 0.0123456, "which": "z", "t_bound": None}
    assert _f1(paper, breach) == [_HEAD + "leaves its z funnel at t = 0.01235" + _WORST + _TAIL]
    bound = {**breach, "which": "y", "t_bound": 0.0262621}
    assert _f1(paper, bound) == [
        _HEAD + "leaves its y funnel at t = 0.01235, provably before t = 0.02626 whatever the control" + _WORST + _TAIL]


@pytest.mark.parametrize("counterexample", [
    {"status": "funnel-breach", "t_event": 0.5, "which": None},        # no funnel named
    {"status": "funnel-breach", "t_event": None, "which": "y"},        # no time
    {"status": "assumption3-violated", "t_event": 0.5, "which": "y"},  # another ending
    {"status": "error", "t_event": 0.5, "which": "z"},
])
def test_without_a_simulated_breach_the_loop_must_leave_a_funnel(
    paper: dict[str, Any], counterexample: dict[str, Any]
) -> None:
    line = _HEAD + "must leave a funnel, provably before t = 0.5 whatever the control" + _WORST + _TAIL
    assert _f1(paper, {**counterexample, "t_bound": 0.5}) == [line]


def test_the_worst_margin_at_a_time_at_infinity_or_none(paper: dict[str, Any]) -> None:
    cx = {"status": "funnel-breach", "t_event": 0.25, "which": "y", "t_bound": None}
    lead = _HEAD + "leaves its y funnel at t = 0.25"
    at = {"t": 1.23456789, "margin": "-1/3", "margin_value": -1 / 3}
    assert _f1(paper, cx, worst=at) == [lead + "; min rho_z + d/dt rho_y = -1/3 at t = 1.23457" + _TAIL]
    assert _f1(paper, cx, worst={**at, "t": None}) == [lead + "; min rho_z + d/dt rho_y = -1/3 at t -> inf" + _TAIL]
    assert _f1(paper, cx, worst=None) == [lead + _TAIL]


def test_a_counterexample_neither_simulated_nor_bounded_is_not_demonstrated(paper: dict[str, Any]) -> None:
    # F1 fails at t = 0 but nothing shows the breach: the fail-closed F1 line (no proof covers it)
    lines = _f1(paper, {"status": "skipped", "t_bound": None})
    assert len(lines) == 1 and lines[0].startswith(
        "F1 (funnel compatibility, not part of the paper) fails for t in [0, 0.535187], and no proof covers it")


@pytest.fixture(scope="module")
def low_claim() -> dict[str, Any]:
    # ᾱ_y = g (ρ0 − ρ∞)/ρ0 = 1·(5 − 4.5)/5 = 1/10 at t = 0 (exponential family): a claim of 0 is below it
    report = check(design_from_data(_data(alpha_bar={"y": 0, "z": 100})), simulate=False)
    data: dict[str, Any] = json.loads(report.model_dump_json())
    assert data["alpha_bar"]["y"]["sup"] == "1/10" and data["alpha_bar"]["y"]["claim_ok"] is False
    return data


def _alpha_lines(data: dict[str, Any], **bar: Any) -> list[str]:
    changed = json.loads(json.dumps(data))
    changed["alpha_bar"]["y"].update(bar)
    return [f.text for f in failure_records(CheckReport.model_validate(changed)) if f.id == "alpha_bar.y"]


def test_a_claim_below_the_supremum_names_it_else_the_upper_bound(low_claim: dict[str, Any]) -> None:
    assert low_claim["failures"] == ["alpha_bar.y: claimed 0 is below the supremum 1/10"]
    assert _alpha_lines(low_claim) == ["alpha_bar.y: claimed 0 is below the supremum 1/10"]
    assert _alpha_lines(low_claim, sup=None, upper_bound="3/20") == [
        "alpha_bar.y: claimed 0 is below the supremum 3/20"]


@pytest.mark.parametrize(("sup", "value", "shown"), [
    ("1/10", 0.1, "1/10"),                                  # the exact supremum when there is one
    (None, 0.12345678901234567, "≈ 0.123456789012346"),     # else its float, 15 digits
    (None, None, "(unknown)"),
])
def test_an_undecided_claim_says_how_to_decide_it(
    low_claim: dict[str, Any], sup: str | None, value: float | None, shown: str
) -> None:
    lines = _alpha_lines(low_claim, claim_undecided=True, sup=sup, value=value, upper_bound="1/8")
    assert lines == [
        f"alpha_bar.y: claimed 0 could not be compared with the supremum {shown} (too close to decide; treated as "
        "failing): claim a value further from the bound (any claim >= the certified upper bound 1/8 is decided), "
        "or retry with a larger --budget (it helps when refining the enclosure ran out of time)"]


def test_the_falsifier_is_asked_about_the_design_itself(monkeypatch: pytest.MonkeyPatch) -> None:
    asked: list[str] = []

    class _Result:
        def to_json(self) -> dict[str, Any]:
            return {"status": "none-found", "simulations": 1, "seconds": 0.5, "message": "m"}

    def fake(design: pv.Design, *, budget: float, seed: int) -> _Result:
        asked.append(design.name)
        return _Result()

    monkeypatch.setattr(falsification_face, "falsify", fake)
    check(design_from_data(_data(name="the one")), simulate=False, falsify_seconds=1.0)
    assert asked == ["the one"]


def test_check_file_hands_its_budget_to_the_prover() -> None:
    asked: list[float] = []

    def prover(design: pv.Design, *, horizon: float, budget_seconds: float) -> dict[str, Any]:
        asked.append(budget_seconds)
        return {"status": "undecided", "horizon": horizon, "margins": None}

    check_file(ROOT / "tests" / "cases" / "pass-f1-fails-later-warning" / "design.json", simulate=False,
               budget_seconds=123.0, prove=True, prover=prover)
    assert asked == [123.0]
