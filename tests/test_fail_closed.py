"""Fail-closed verdicts: F1 failing after t = 0 or undecided fails ``check``
unless a proof of the initial state covers F1's window; ``--allow-f1-warning`` restores the
warning; ``--prove`` asks a prover through the hook of ``verdict._proof``; every format states the
level of a PASS. The provers here are fakes injected through the interface.

White-box test: it calls the prover hook of `verdict._proof` (`default_prover`, `run_prover`,
`proof_covers`) and replaces `default_prover` where `verdict._check` looks it up.
"""

from __future__ import annotations

import json
import math
import sys
import types
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify import CheckReport
from ppc_verify.cli import main
from ppc_verify.verdict import _proof, failure_records
from ppc_verify.verdict._proof import NO_PROVER, proof_covers, proof_horizon

from .conftest import CASES, COMPATIBLE

LATE = CASES / "pass-f1-fails-later-warning" / "design.json"
WINDOW_END = 7.565462314880325  # F1 fails on [0.0712505, 7.56546] there (the outward-rounded float)


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


class FakeProver:
    """Answers with a fixed block (or raises) and records the horizons it was asked for."""

    def __init__(self, status: str = "proven", horizon: float | None = 8.0, *, raises: bool = False) -> None:
        self.status, self.horizon, self.raises = status, horizon, raises
        self.asked: list[float] = []

    def __call__(self, design: pv.Design, *, horizon: float, budget_seconds: float) -> Mapping[str, Any]:
        self.asked.append(horizon)
        if self.raises:
            raise RuntimeError("enclosure blew up")
        block: dict[str, Any] = {"status": self.status, "horizon": self.horizon, "margins": {"y": 0.01, "z": 0.02}}
        if self.status == "refuted":
            block["breach"] = {"t": [1.82, 1.84], "edge": [1, 2], "which": "z"}
        return block


@pytest.fixture(scope="module")
def late() -> pv.Design:
    return pv.load_design(LATE)


@pytest.fixture(scope="module")
def compatible() -> pv.Design:
    return pv.load_design(COMPATIBLE)


def rules(report: CheckReport) -> list[tuple[str, str]]:
    return [(f.id, f.rule) for f in report.failure_records]


def test_f1_late_fails_closed_by_default(late: pv.Design) -> None:
    report = pv.check(late, simulate=False)
    assert report.verdict == "fail" and report.assurance is None and report.warnings == []
    assert rules(report) == [("F1", "F1-UNPROVEN")]
    (line,) = report.failures
    assert "fails for t in [0.0712505, 7.56546], and no proof covers it" in line
    assert "--allow-f1-warning" in line and "check --prove" in line
    # the conditions themselves hold: only the missing proof fails it
    assert all(c.holds for c in report.conditions)


def test_opt_out_restores_the_warning(late: pv.Design) -> None:
    report = pv.check(late, simulate=False, allow_f1_warning=True)
    assert report.verdict == "pass" and report.failures == [] and report.allow_f1_warning
    assert report.assurance == "conditions-and-simulation"
    (warning,) = report.warnings
    assert warning.startswith("F1 (funnel compatibility, not part of the paper) fails for t in")


def test_strict_is_unchanged_and_wins_over_the_opt_out(late: pv.Design) -> None:
    for allow in (False, True):
        report = pv.check(late, simulate=False, strict=True, allow_f1_warning=allow)
        assert report.verdict == "fail" and rules(report) == [("F1", "F1")]
        assert report.failures[0].endswith("(--strict fails it)")


def test_a_proof_covering_the_window_passes(late: pv.Design) -> None:
    prover = FakeProver("proven", 8.0)
    report = pv.check(late, simulate=False, prove=True, prover=prover)
    assert report.verdict == "pass" and report.assurance == "proven" and report.failures == []
    assert report.proof is not None and report.proof["status"] == "proven" and report.proof["margins"]
    # asked for the window's end rounded up, and at least the simulation's horizon (5 s)
    assert prover.asked == [8.0] == [proof_horizon(late, [(0.07, WINDOW_END)])]
    assert len(report.warnings) == 1  # F1 still fails on its window: said, not hidden


def test_a_proof_shorter_than_the_window_fails(late: pv.Design) -> None:
    report = pv.check(late, simulate=False, prove=True, prover=FakeProver("proven", 7.0))
    assert report.verdict == "fail" and rules(report) == [("F1", "F1-UNPROVEN")]
    assert "the proof covers only [0, 7.0]" in report.failures[0]


@pytest.mark.parametrize(("prover", "expect"), [
    (FakeProver("undecided"), "proof: undecided"),
    (FakeProver("refuted"), "proof: refuted"),
    (FakeProver(raises=True), "the prover failed: RuntimeError: enclosure blew up"),
], ids=["undecided", "refuted", "raising"])
def test_no_proof_fails_closed(late: pv.Design, compatible: pv.Design, prover: FakeProver, expect: str) -> None:
    report = pv.check(late, simulate=False, prove=True, prover=prover)
    assert report.verdict == "fail" and rules(report) == [("F1", "F1-UNPROVEN"), ("proof", "PROOF")]
    assert expect in report.failures[1] and report.assurance is None
    # with F1 holding, --prove still passes only with a proof
    report = pv.check(compatible, simulate=False, prove=True, prover=prover)
    assert report.verdict == "fail" and rules(report) == [("proof", "PROOF")]


def test_refuted_gives_the_breach(late: pv.Design) -> None:
    report = pv.check(late, simulate=False, prove=True, prover=FakeProver("refuted"))
    assert "provably leaves a funnel" in report.failures[1] and "1.82" in report.failures[1]


def test_compatible_design_proven_passes_at_the_proven_level(compatible: pv.Design) -> None:
    prover = FakeProver("proven", 5)
    report = pv.check(compatible, simulate=False, prove=True, prover=prover)
    assert report.verdict == "pass" and report.assurance == "proven" and prover.asked == [5.0]
    plain = pv.check(compatible, simulate=False)
    assert plain.verdict == "pass" and plain.assurance == "conditions-and-simulation" and plain.proof is None


def test_without_a_prover_prove_says_so_and_fails(
    late: pv.Design, compatible: pv.Design, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(_proof, "default_prover", lambda: None)
    import ppc_verify.verdict._check as check_module

    monkeypatch.setattr(check_module, "default_prover", lambda: None)
    for design in (late, compatible):
        report = pv.check(design, simulate=False, prove=True)
        assert report.verdict == "fail" and report.proof is not None
        assert report.proof["status"] == "unavailable" and report.proof["reason"] == NO_PROVER
        assert ("proof", "PROOF") in rules(report)


def test_the_prover_is_looked_up_in_ppc_verify_proof(late: pv.Design, monkeypatch: pytest.MonkeyPatch) -> None:
    fake = types.ModuleType("ppc_verify.proof")
    prover = FakeProver("proven", 8)
    fake.prove_initial_state = prover  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "ppc_verify.proof", fake)
    monkeypatch.setattr(pv, "proof", fake, raising=False)
    assert _proof.default_prover() is prover
    report = pv.check(late, simulate=False, prove=True)
    assert report.verdict == "pass" and report.assurance == "proven" and prover.asked == [8.0]
    del fake.prove_initial_state  # a proof package without the entry point: no prover
    assert _proof.default_prover() is None


def test_the_shipped_tree_proves_with_its_own_prover() -> None:
    """``check --prove`` asks ``ppc_verify.proof.prove_initial_state`` (the prover is shipped)."""
    import ppc_verify.proof as proof_face

    assert _proof.default_prover() is proof_face.prove_initial_state


def _with_proof(horizon: Any, window: list[tuple[float, float | None]], status: str = "proven") -> CheckReport:
    data = json.loads(LATE.read_text())
    report = pv.check(pv.Design.model_validate(data), simulate=False, allow_f1_warning=True)
    assert report.compatibility is not None
    report.compatibility.window = window
    report.proof = {"status": status, "horizon": horizon, "margins": None}
    return report


def test_coverage_is_decided_exactly() -> None:
    assert proof_covers(_with_proof(WINDOW_END, [(0.07, WINDOW_END)]))
    assert not proof_covers(_with_proof(math.nextafter(WINDOW_END, 0), [(0.07, WINDOW_END)]))
    assert proof_covers(_with_proof("757/100", [(0.07, WINDOW_END)]))       # an exact string horizon
    assert not proof_covers(_with_proof(100, [(0.07, None)]))                # unbounded: never covered
    assert not proof_covers(_with_proof(100, [(0.07, 1.0)], "undecided"))
    for bad in (None, True, "soon", float("nan"), float("inf"), -1, 0):
        assert not proof_covers(_with_proof(bad, [(0.07, 1.0)]))
    assert proof_covers(_with_proof(1, []))                                  # F1 holds: any proof covers


def test_an_unbounded_window_is_not_sent_to_the_prover(late: pv.Design) -> None:
    assert proof_horizon(late, [(0.0, None)]) == math.inf
    prover = FakeProver()
    block = _proof.run_prover(prover, late, horizon=math.inf, budget_seconds=1)
    assert block["status"] == "unavailable" and prover.asked == []
    assert _proof.run_prover(lambda d, **kw: {"horizon": 1}, late, horizon=1, budget_seconds=1)["status"] == (
        "unavailable")


def test_read_back_from_json_gives_the_same_failures(late: pv.Design) -> None:
    for report in (pv.check(late, simulate=False),
                   pv.check(late, simulate=False, prove=True, prover=FakeProver("proven", 7.0)),
                   pv.check(late, simulate=False, prove=True, prover=FakeProver("refuted")),
                   pv.check(late, simulate=False, prove=True, prover=FakeProver("proven", 8.0))):
        back = CheckReport.model_validate_json(report.model_dump_json())
        assert back == report and failure_records(back) == report.failure_records


def test_every_format_fails_the_late_design_by_default(capsys: pytest.CaptureFixture[str]) -> None:
    base = ["check", "--no-simulate"]
    code, out, _ = run([*base, str(LATE)], capsys)
    assert code == 1 and "\n  FAIL\n" in out and "no proof covers it" in out and "level:" not in out
    code, out, _ = run([*base, "-q", str(LATE)], capsys)
    assert code == 1 and out.startswith("FAIL") and "(F1)" in out
    code, out, _ = run([*base, "--format", "json", str(LATE)], capsys)
    assert code == 1 and json.loads(out)["assurance"] is None
    code, out, _ = run([*base, "--format", "junit", str(LATE)], capsys)
    case = ET.fromstring(out).find("testcase")
    assert code == 1 and case is not None and case.find("failure") is not None
    code, out, _ = run([*base, "--format", "github", str(LATE)], capsys)
    assert code == 1 and "::error file=" in out and "no proof covers it" in out
    code, out, _ = run([*base, "--format", "sarif", str(LATE)], capsys)
    run_ = json.loads(out)["runs"][0]
    assert code == 1 and [r["ruleId"] for r in run_["results"]] == ["F1-UNPROVEN"]
    assert "F1-UNPROVEN" in [rule["id"] for rule in run_["tool"]["driver"]["rules"]]
    assert "properties" not in run_  # no PASS, no level


def test_every_format_states_the_level_of_a_pass(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    base = ["check", "--no-simulate"]
    code, out, _ = run([*base, str(COMPATIBLE)], capsys)
    assert code == 0 and "\n  level: conditions and F1 (not a proof; simulation skipped)\n  PASS\n" in out
    code, out, _ = run([*base, "--allow-f1-warning", str(LATE)], capsys)
    assert code == 0 and "\n  level: conditions (not a proof; F1 only a warning; simulation skipped)\n" in out
    code, out, _ = run([*base, "--format", "json", str(COMPATIBLE)], capsys)
    assert code == 0 and json.loads(out)["assurance"] == "conditions-and-simulation"
    code, out, _ = run([*base, "--format", "junit", str(COMPATIBLE)], capsys)
    props = ET.fromstring(out).find("testcase/properties")
    assert props is not None and [(p.get("name"), p.get("value")) for p in props] == [
        ("assurance", "conditions and F1 (not a proof; simulation skipped)")]
    code, out, _ = run([*base, "--format", "github", str(COMPATIBLE)], capsys)
    assert code == 0 and "  level: conditions and F1" in out
    code, out, _ = run([*base, "--format", "sarif", str(COMPATIBLE)], capsys)
    (level,) = json.loads(out)["runs"][0]["properties"]["ppcVerifyPasses"]
    assert level["assurance"] == "conditions-and-simulation" and level["file"] == str(COMPATIBLE)
    page = tmp_path / "r.html"
    code, _, _ = run([*base, "--format", "html", "--output", str(page), str(COMPATIBLE)], capsys)
    html = page.read_text()
    assert code == 0 and 'data-assurance="conditions-and-simulation"' in html and "not a proof" in html


def test_text_and_html_state_a_proven_pass(late: pv.Design) -> None:
    from ppc_verify.report import TextReporter, check_report_html

    report = pv.check(late, simulate=False, prove=True, prover=FakeProver("proven", 8.0))
    text = TextReporter().render_one(report)
    assert "  ✓ proof proven on [0, 8.0]" in text
    assert text.endswith("  level: proven on [0, 8.0] for the initial state\n  PASS")
    assert 'data-assurance="proven"' in check_report_html(report)


def test_config_and_help_name_the_opt_out(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(SystemExit):
        main(["check", "--help"])
    out, _ = capsys.readouterr()
    assert "--allow-f1-warning" in out and "--prove" in out
    (tmp_path / "pyproject.toml").write_text('[tool.ppc-verify]\nallow-f1-warning = true\nno-simulate = true\n')
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(["check", str(LATE)], capsys)
    assert code == 0 and "warning: F1" in out
    code, out, _ = run(["check", "--no-config", "--no-simulate", str(LATE)], capsys)
    assert code == 1


def test_the_action_fails_closed_and_its_input_opts_out(tmp_path: Path) -> None:
    import shutil
    import subprocess

    from .test_action import run_action

    repo = tmp_path / "repo"
    (repo / "designs").mkdir(parents=True)
    shutil.copy(LATE, repo / "designs" / "late.json")
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    given = {"paths": "designs/", "args": "--no-simulate", "junit": "", "sarif": ""}
    for name in ("default", "opt-out"):
        (tmp_path / name).mkdir()
    closed = run_action(repo, given, tmp_path / "default")
    assert closed["outputs"]["check"]["exit-code"] == "1" and closed["steps"][-1]["code"] == 1
    assert "title=ppc-verify F1::" in closed["steps"][1]["stdout"]
    opened = run_action(repo, {**given, "allow-f1-warning": "true"}, tmp_path / "opt-out")
    assert opened["runs"][-1].endswith("--no-simulate --allow-f1-warning designs/")
    assert opened["outputs"]["check"]["exit-code"] == "0" and opened["steps"][-1]["code"] == 0
    assert "::warning file=designs/late.json" in opened["steps"][1]["stdout"]
