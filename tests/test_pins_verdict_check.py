"""Pins of ``check`` through the verdict's face (`ppc_verify.verdict`): missing gains, claimed ᾱ
at, above and below the supremum, the order of the failed items, the report of a file that
cannot be checked, the falsifier's seed, the proof hook's horizon and blocks, and many inputs
in order."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
import ppc_verify.falsification as falsification_face  # what the verdict calls
from ppc_verify import CheckReport
from ppc_verify.design import design_from_data
from ppc_verify.verdict import (
    CheckOptions,
    check,
    check_design,
    check_file,
    check_files,
    expand_inputs,
    failure_items,
    failure_records,
    failures_of,
)

ROOT = Path(__file__).resolve().parent.parent
LATE = ROOT / "tests" / "cases" / "pass-f1-fails-later-warning" / "design.json"
GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
# a compatible pair (ρ_z ≡ 5 ≥ −ρ̇_y = 0.5 e^{−t}: F1 holds)
Y = {"family": "exponential", "rho0": 5, "rho_inf": 4.5, "rate": 1}
Z = {"family": "exponential", "rho0": 5, "rho_inf": 5, "rate": 1}


def _data(**fields: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": 2, "graphs": {"G": [[1, 2]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": Y, "z": Z}, "gains": GAINS,
    }
    data.update(fields)
    return data


def test_missing_gains_are_input_errors_naming_each() -> None:
    gains = {k: v for k, v in GAINS.items() if k not in ("h3", "phi")}
    with pytest.raises(pv.InputError) as info:
        check(design_from_data(_data(gains=gains)), simulate=False)
    paths = [p.path for p in info.value.problems]
    assert paths == ["gains.h3", "gains.phi"]
    assert all("required by check" in p.message for p in info.value.problems)


def test_claims_at_above_and_below_the_supremum() -> None:
    plain = check(design_from_data(_data()), simulate=False)
    assert plain.alpha_bar is not None
    bar = plain.alpha_bar["y"]
    assert bar.claimed is None and bar.claim_ok is None and bar.functions == 1
    upper = bar.upper_bound
    assert upper is not None
    # a claim at the certified upper bound is decided without comparing (≥ the bound passes)
    at = check(design_from_data(_data(alpha_bar={"y": upper, "z": "100"})), simulate=False)
    assert at.alpha_bar is not None and at.alpha_bar["y"].claim_ok is True and at.alpha_bar["z"].claim_ok is True
    assert at.alpha_bar["y"].claimed == upper and not at.alpha_bar["y"].claim_undecided
    # ᾱ_y = sup −ρ̇_y/ρ_y > 0 here: a claim of 0 is below it
    low = check(design_from_data(_data(alpha_bar={"y": 0, "z": "100"})), simulate=False)
    assert low.alpha_bar is not None and low.alpha_bar["y"].claim_ok is False
    assert low.verdict == "fail"
    assert failure_items(low)[0] == ("alpha_bar.y", f"alpha_bar.y: claimed 0 is below the supremum "
                                                    f"{low.alpha_bar['y'].sup or upper}")


def test_failed_items_in_their_fixed_order() -> None:
    # C0 (h1 = 0 ≤ 0) and A3 (|x1 − x2| = 6 > ρ_y(0) = 5) and a claim below the sup: ᾱ first,
    # then the conditions, then the assumptions
    gains = dict(GAINS, h1=0)
    report = check(design_from_data(_data(gains=gains, alpha_bar={"y": 0, "z": 100},
                                          initial_state={"x": [0, 6], "v": [0, 0]})), simulate=False)
    ids = [i for i, _ in failure_items(report)]
    assert ids[0] == "alpha_bar.y" and ids[-1] == "A3" and "C0" in ids
    assert ids.index("alpha_bar.y") < ids.index("C0") < ids.index("A3")
    assert failures_of(report) == [line for _, line in failure_items(report)]
    assert next(line for i, line in failure_items(report) if i == "A3").startswith("A3 fails: ")
    c0 = next(line for i, line in failure_items(report) if i == "C0")
    assert c0.startswith("C0 fails: ") and "(slack " in c0
    # a report read back from its JSON has no records: they are computed again, the same
    again = CheckReport.model_validate(json.loads(report.model_dump_json()))
    assert [f.id for f in failure_records(again)] == ids
    assert [f.rule for f in failure_records(report)][-1] == "A3"


def test_a_file_that_cannot_be_checked_is_an_error_report_with_its_name(tmp_path: Path) -> None:
    gains = {k: v for k, v in GAINS.items() if k != "h1"}
    path = tmp_path / "named.json"
    path.write_text(json.dumps(_data(gains=gains, name="my design")), encoding="utf-8")
    report = check_file(path, simulate=False)
    assert report.verdict == "error" and report.name == "my design" and report.file == str(path)
    assert [e.path for e in report.errors] == ["gains.h1"]
    assert report.failures == [str(p) for p in [pv.InputError([pv.Problem("gains.h1", "required by check "
                                                                         "(ppc-verify synthesize can fill it)")])
                                                .problems[0]]]
    big = tmp_path / "big.json"
    big.write_text(json.dumps(_data()), encoding="utf-8")
    too_big = check_file(big, simulate=False, max_file_bytes=10)
    assert too_big.verdict == "error" and too_big.name == ""


def test_the_falsifier_gets_the_seed_modulo_2_to_the_32(monkeypatch: pytest.MonkeyPatch) -> None:
    asked: dict[str, Any] = {}

    class _Result:
        def to_json(self) -> dict[str, Any]:
            return {"status": "none-found", "simulations": 3, "seconds": 0.5, "message": "m", "extra": 1}

    def fake(design: pv.Design, **kw: Any) -> _Result:
        asked.update(kw)
        return _Result()

    monkeypatch.setattr(falsification_face, "falsify", fake)
    report = check(design_from_data(_data(simulation={"seed": 2**32 + 5})), simulate=False, falsify_seconds=2.5)
    assert asked == {"budget": 2.5, "seed": 5}
    assert report.falsification is not None and report.falsification.simulations == 3
    assert report.verdict == "pass"


class _Prover:
    def __init__(self, block: Mapping[str, Any] | None = None, raises: bool = False) -> None:
        self.block, self.raises = block, raises
        self.asked: list[tuple[float, float]] = []

    def __call__(self, design: pv.Design, *, horizon: float, budget_seconds: float) -> Mapping[str, Any]:
        self.asked.append((horizon, budget_seconds))
        if self.raises:
            raise RuntimeError("blew up")
        assert self.block is not None
        return self.block


@pytest.fixture(scope="module")
def late() -> pv.Design:
    return pv.load_design(LATE)  # F1 fails on [0.0712505, 7.56546] (after t = 0); horizon 5


def _proved(design: pv.Design, prover: _Prover, **kw: Any) -> CheckReport:
    return check_design(design, CheckOptions(simulate=False, prove=True, prover=prover, budget_seconds=600.0, **kw))


def test_the_proof_is_asked_for_the_window_rounded_up(late: pv.Design) -> None:
    prover = _Prover({"status": "proven", "horizon": 8, "margins": None})
    report = _proved(late, prover)
    assert prover.asked == [(8.0, 600.0)]  # ⌈7.565⌉ = 8 > the simulation's horizon 5
    assert report.verdict == "pass" and report.assurance == "proven" and report.warnings


@pytest.mark.parametrize(("horizon", "covers"), [
    (8, True), ("8", True), (7.5, False), ("7.565462314880325", True), (0, False), (True, False), ("x", False),
    (None, False), (math.inf, False),
])
def test_a_proven_block_covers_the_window_only_up_to_its_horizon(late: pv.Design, horizon: Any, covers: bool) -> None:
    # the window ends at the float 7.565462314880325 (compared exactly with the written horizon)
    if isinstance(horizon, int | float) and not isinstance(horizon, bool) and 0 < horizon < math.inf:
        assert (Fraction(horizon) >= Fraction(late_window_end(late))) is covers  # the law the gate applies
    report = _proved(late, _Prover({"status": "proven", "horizon": horizon, "margins": None}))
    assert (report.verdict == "pass") is covers
    if not covers:
        f1 = [f for f in failure_records(report) if f.id == "F1"]
        assert [f.rule for f in f1] == ["F1-UNPROVEN"]


def late_window_end(design: pv.Design) -> float:
    report = check(design, simulate=False, allow_f1_warning=True, budget_seconds=600)
    assert report.compatibility is not None
    ends = [b for _, b in report.compatibility.window]
    assert all(b is not None for b in ends)
    return max(b for b in ends if b is not None)


def test_proof_blocks_that_are_no_proof(late: pv.Design) -> None:
    refuted = _proved(late, _Prover({"status": "refuted", "horizon": 8, "margins": None, "reason": "breach"}))
    proof_lines = [f.text for f in failure_records(refuted) if f.id == "proof"]
    assert proof_lines == ["proof: refuted (breach): the closed loop provably leaves a funnel from the initial state"]
    assert refuted.assurance is None
    raised = _proved(late, _Prover(raises=True))
    assert raised.proof == {"status": "unavailable", "horizon": None, "margins": None,
                            "reason": "the prover failed: RuntimeError: blew up"}
    assert [f.text for f in failure_records(raised) if f.id == "proof"] == [
        "proof: unavailable (the prover failed: RuntimeError: blew up): check --prove passes only with a proof "
        "(fails closed)"]
    silent = _proved(late, _Prover({"horizon": 8}))
    assert silent.proof is not None and silent.proof["reason"] == "the prover returned no status"
    undecided = _proved(late, _Prover({"status": "undecided", "horizon": 8, "margins": None}))
    assert [f.text for f in failure_records(undecided) if f.id == "proof"] == [
        "proof: undecided: check --prove passes only with a proof (fails closed)"]
    f1 = next(f.text for f in failure_records(undecided) if f.id == "F1")
    assert "there is no proof (check --prove: undecided)" in f1


def test_f1_after_zero_fails_closed_a_warning_when_allowed_and_strict_fails_it(late: pv.Design) -> None:
    closed = check(late, simulate=False, budget_seconds=600)
    assert closed.verdict == "fail" and [f.rule for f in failure_records(closed)] == ["F1-UNPROVEN"]
    assert "no proof covers it" in failures_of(closed)[0] and closed.warnings == []
    allowed = check(late, simulate=False, allow_f1_warning=True, budget_seconds=600)
    assert allowed.verdict == "pass" and len(allowed.warnings) == 1 and allowed.assurance == "conditions-and-simulation"
    assert allowed.warnings[0].startswith("F1 (funnel compatibility, not part of the paper) fails for t in [0.07")
    strict = check(late, simulate=False, allow_f1_warning=True, strict=True, budget_seconds=600)
    assert strict.verdict == "fail" and [f.rule for f in failure_records(strict)] == ["F1"]
    assert strict.warnings == []


def test_many_inputs_in_order_with_a_missing_one(tmp_path: Path) -> None:
    good = tmp_path / "a.json"
    good.write_text(json.dumps(_data()), encoding="utf-8")
    bad = tmp_path / "b.json"
    bad.write_text(json.dumps(_data(initial_state={"x": [0, 6], "v": [0, 0]})), encoding="utf-8")
    missing = str(tmp_path / "none.json")
    reports = check_files([str(bad), missing, str(good)], CheckOptions(simulate=False))
    assert [r.verdict for r in reports] == ["fail", "error", "pass"]
    assert [r.file for r in reports] == [str(bad), missing, str(good)]
    assert [i.path for i in expand_inputs([str(tmp_path)])] == [str(good), str(bad)]
