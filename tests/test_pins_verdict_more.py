"""More pins of ``check`` through the verdict's face (`ppc_verify.verdict`): the F1 counterexample
line in each of its forms (premises of Theorem 1 holding or not, simulated or not; docs/cli.md),
the proof failure line's detail (reason, message, breach), the prover's arguments and the block
without a prover (docs/theory.md, 'Levels of a PASS'), and ``check_file``'s keyword defaults,
which are ``ppc-verify check``'s (`CheckOptions`)."""

from __future__ import annotations

import json
import math
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
import ppc_verify.falsification as falsification_face  # what the verdict calls
import ppc_verify.proof as proof_face  # where the verdict looks for its prover
from ppc_verify import CheckReport
from ppc_verify.verdict import CheckOptions, check, check_design, check_file, check_files, failure_records

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "tests" / "cases" / "fail-f1-paper-counterexample" / "design.json"
LATE = ROOT / "tests" / "cases" / "pass-f1-fails-later-warning" / "design.json"

# The paper's counterexample (docs/paper-example.md): edge (1, 2) of G1 starts at
# ŷ = (4.95 − 0)/ρ_y(0) = 4.95/5 = 1 − 0.01, ẑ = 0; F1's worst margin is at t = 0:
# ρ_z(0) + ρ̇_y(0) = 5 − 1.5·(5 − 0.1) = 5 − 7.35 = −47/20.
_START = ("from an initial state inside both funnels (edge [1, 2] at y^ = 1 - 0.01, z^ = 0; "
          "see compatibility.counterexample), the closed loop ")
_WORST = "; min rho_z + d/dt rho_y = -47/20 at t = 0 (funnel compatibility, not part of the paper)"
_HOLD = "F1 fails: the conditions of Theorem 1 hold, its conclusion does not: "
_AS_WELL = "F1 fails: the design's conclusion fails as well: "


def _f1_line(report: CheckReport) -> str:
    lines = [f.text for f in failure_records(report) if f.id == "F1"]
    assert len(lines) == 1
    return lines[0]


def _bound(report: CheckReport) -> str:
    assert report.compatibility is not None and report.compatibility.counterexample is not None
    t_bound = report.compatibility.counterexample.t_bound
    assert t_bound is not None and 0 < t_bound < 0.1   # test_counterexample.py checks it by quadrature
    return f", provably before t = {t_bound:.4g} whatever the control"


def _paper(**changes: Any) -> pv.Design:
    data = json.loads(PAPER.read_text(encoding="utf-8"))
    for key, value in changes.items():
        data[key] = value
    return pv.Design.model_validate(data)


def test_the_counterexample_line_not_simulated() -> None:
    report = check(_paper(), simulate=False)
    assert report.compatibility is not None and report.compatibility.counterexample is not None
    assert report.compatibility.counterexample.message == "not simulated (--no-simulate)"
    assert _f1_line(report) == _HOLD + _START + "must leave a funnel" + _bound(report) + _WORST


def test_the_counterexample_line_simulated() -> None:
    report = check(_paper())
    assert report.compatibility is not None
    found = report.compatibility.counterexample
    assert found is not None and found.status == "funnel-breach" and found.which == "y"
    assert found.t_event is not None and 0 < found.t_event < 0.1
    when = f"leaves its y funnel at t = {found.t_event:.4g}"
    assert _f1_line(report) == _HOLD + _START + when + _bound(report) + _WORST


@pytest.mark.parametrize("change", [
    # C0 fails (φ ≤ 0), A2 and A3 hold
    {"gains": {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1,
               "phi": -1}},
    # A2 fails: no edge ever joins agent 5 to the others; the conditions hold
    {"graphs": {"G1": [[1, 2], [3, 4]], "G2": [[2, 3]], "G3": [[1, 4], [2, 4]]}},
])
def test_the_counterexample_line_when_a_premise_of_theorem_1_fails(change: Mapping[str, Any]) -> None:
    report = check(_paper(**change), simulate=False)
    assert report.assumptions is not None and report.assumptions.A3_initial.holds is True
    premises = all(c.holds for c in report.conditions) and report.assumptions.A2.holds
    assert premises is False
    assert _f1_line(report) == _AS_WELL + _START + "must leave a funnel" + _bound(report) + _WORST


class _Prover:
    """Answers a fixed proof block and records what it was asked."""

    def __init__(self, block: Mapping[str, Any]) -> None:
        self.block = dict(block)
        self.asked: list[tuple[str, float]] = []

    def __call__(self, design: pv.Design, *, horizon: float, budget_seconds: float) -> Mapping[str, Any]:
        self.asked.append((design.name, horizon))
        return self.block


@pytest.fixture(scope="module")
def late() -> pv.Design:
    return pv.load_design(LATE)   # F1 fails on [0.0712505, 7.56546]; the proof is asked for [0, 8]


def _proof_line(design: pv.Design, block: Mapping[str, Any]) -> str:
    report = check_design(design, CheckOptions(simulate=False, prove=True, prover=_Prover(block)))
    lines = [f.text for f in failure_records(report) if f.id == "proof"]
    assert len(lines) == 1
    return lines[0]


def test_the_proof_line_names_the_reason_else_the_message_else_the_breach(late: pv.Design) -> None:
    tail = ": check --prove passes only with a proof (fails closed)"
    base = {"status": "undecided", "horizon": 8, "margins": None}
    assert _proof_line(late, {**base, "message": "m"}) == "proof: undecided (m)" + tail
    assert _proof_line(late, {**base, "breach": "b"}) == "proof: undecided (b)" + tail
    assert _proof_line(late, {**base, "message": "m", "breach": "b"}) == "proof: undecided (m)" + tail
    assert _proof_line(late, {**base, "reason": "r", "message": "m"}) == "proof: undecided (r)" + tail
    refuted = {"status": "refuted", "horizon": 8, "margins": None, "breach": "edge [1, 2] at t = 1"}
    assert _proof_line(late, refuted) == (
        "proof: refuted (edge [1, 2] at t = 1): the closed loop provably leaves a funnel from the initial state")


def test_the_prover_is_asked_about_the_design_itself(late: pv.Design) -> None:
    prover = _Prover({"status": "proven", "horizon": 8, "margins": None})
    report = check_design(late, CheckOptions(simulate=False, prove=True, prover=prover))
    assert prover.asked == [(late.name, 8.0)] and report.verdict == "pass"


def test_without_a_prover_the_block_says_so(late: pv.Design, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(proof_face, "prove_initial_state", None)   # as if ppc_verify.proof had none
    report = check_design(late, CheckOptions(simulate=False, prove=True))
    # docs/cli.md, --prove: "says `no prover is available` and fails closed"
    assert report.proof == {"status": "unavailable", "horizon": None, "margins": None,
                            "reason": "no prover is available: ppc_verify.proof is not installed in this version"}
    assert report.verdict == "fail"


def test_the_default_prover_is_the_proof_subpackages(late: pv.Design, monkeypatch: pytest.MonkeyPatch) -> None:
    # CheckOptions.prover None: ppc_verify.proof's prove_initial_state (docs/cli.md, --prove)
    prover = _Prover({"status": "proven", "horizon": 8, "margins": None})
    monkeypatch.setattr(proof_face, "prove_initial_state", prover)
    report = check_design(late, CheckOptions(simulate=False, prove=True))
    assert prover.asked == [(late.name, 8.0)] and report.verdict == "pass" and report.assurance == "proven"
    no_prover = {"status": "unavailable", "horizon": None, "margins": None,
                 "reason": "no prover is available: ppc_verify.proof is not installed in this version"}
    # something there that is not callable is no prover (never called)
    monkeypatch.setattr(proof_face, "prove_initial_state", "not a prover")
    assert check_design(late, CheckOptions(simulate=False, prove=True)).proof == no_prover
    # a proof subpackage without the entry at all
    monkeypatch.setattr(pv, "proof", types.ModuleType("ppc_verify.proof"))
    assert check_design(late, CheckOptions(simulate=False, prove=True)).proof == no_prover


def test_check_files_passes_its_options_on(tmp_path: Path) -> None:
    path = tmp_path / "late.json"
    path.write_text(LATE.read_text(encoding="utf-8"), encoding="utf-8")
    reports = check_files([str(path)], CheckOptions(simulate=False, allow_f1_warning=True))
    assert [(r.verdict, r.simulation.status) for r in reports] == [("pass", "skipped")]
    assert reports[0].warnings


def test_check_file_defaults_are_the_defaults_of_check(late: pv.Design) -> None:
    report = check_file(LATE)
    # simulate=True, strict=False, allow_f1_warning=False, prove=False, no falsifier
    assert report.simulation.status != "skipped" and report.proof is None and report.falsification is None
    assert [f.rule for f in failure_records(report) if f.id == "F1"] == ["F1-UNPROVEN"] and report.warnings == []
    assert report.verdict == "fail"


def test_check_file_passes_each_option_on() -> None:
    strict = check_file(LATE, simulate=False, strict=True)
    assert strict.simulation.status == "skipped"
    assert [f.rule for f in failure_records(strict) if f.id == "F1"] == ["F1"]
    allowed = check_file(LATE, simulate=False, allow_f1_warning=True)
    assert allowed.verdict == "pass" and allowed.warnings and allowed.proof is None
    prover = _Prover({"status": "proven", "horizon": 8, "margins": None})
    proved = check_file(LATE, simulate=False, prove=True, prover=prover)
    assert prover.asked and proved.verdict == "pass" and proved.assurance == "proven"
    small = check_file(LATE, simulate=False, max_file_bytes=100)
    assert small.verdict == "error" and LATE.stat().st_size > 100



def test_check_file_passes_the_falsifier_its_time(monkeypatch: pytest.MonkeyPatch) -> None:
    asked: list[float] = []

    class _Result:
        def to_json(self) -> dict[str, Any]:
            return {"status": "none-found", "simulations": 1, "seconds": 0.5, "message": "m"}

    def fake(design: pv.Design, *, budget: float, seed: int) -> _Result:
        asked.append(budget)
        return _Result()

    monkeypatch.setattr(falsification_face, "falsify", fake)
    report = check_file(LATE, simulate=False, falsify_seconds=0.5)
    assert asked == [0.5] and report.falsification is not None


def test_an_unbounded_f1_window_is_never_asked_of_the_prover() -> None:
    # ρ_y = 3 + sin 2t, ρ_z ≡ 1: ρ_z + ρ̇_y = 1 + 2 cos 2t < 0 for t in (π/3, 2π/3) + kπ, for
    # every k ≥ 0: F1 holds at t = 0 (margin 3) and fails on a window without end (docs/theory.md:
    # "an unbounded window is never covered")
    data = json.loads(LATE.read_text(encoding="utf-8"))
    data["performance"] = {"y": {"expr": "3 + sin(2*t)"},
                           "z": {"family": "exponential", "rho0": 1, "rho_inf": 1, "rate": 1}}
    design = pv.Design.model_validate(data)
    prover = _Prover({"status": "proven", "horizon": 10**6, "margins": None})
    # a large budget: the bound on ᾱ of 3 + sin 2t must not run out of time on a loaded machine
    report = check_design(design, CheckOptions(simulate=False, prove=True, prover=prover, budget_seconds=600.0))
    assert report.compatibility is not None and report.compatibility.holds is False
    first = report.compatibility.window[0]
    assert first[0] == pytest.approx(math.pi / 3, abs=1e-6) and first[1] == pytest.approx(2 * math.pi / 3, abs=1e-6)
    assert any(end is None for _, end in report.compatibility.window)
    assert prover.asked == []
    assert report.proof == {"status": "unavailable", "horizon": None, "margins": None,
                            "reason": "F1's window is unbounded: no proof over a finite horizon covers it"}
    assert report.verdict == "fail"
