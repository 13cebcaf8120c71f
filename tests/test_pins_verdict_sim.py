"""Pins of the counterexample's simulation in ``check`` through the faces (`ppc_verify.verdict`,
`ppc_verify.simulation.simulate`, which the verdict asks): the construction's design is simulated
over the first graph's dwell time with the theorem's wall time, the run's ending is copied into
``compatibility.counterexample``, an integrator that raises is an outcome (status ``error``), and
an input error is still raised (docs/report-format.md, the counterexample block). Also: the
validation simulation is of the design checked, ``check`` hands ``prove``, ``prover`` and
``budget_seconds`` on, and the F1 line names at most four windows of F1 failing, an open one
ending at ``inf`` (a report read back from JSON computes its lines again, docs/api.md)."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
import ppc_verify.simulation as simulation_face  # what the verdict calls
from ppc_verify import CheckReport
from ppc_verify.theorem import SIMULATION_SECONDS
from ppc_verify.verdict import check, failure_records

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "tests" / "cases" / "fail-f1-paper-counterexample" / "design.json"
LATE = ROOT / "tests" / "cases" / "pass-f1-fails-later-warning" / "design.json"


class _Run:
    def __init__(self, edge: list[int] | None) -> None:
        self.status, self.t_event, self.which, self.edge, self.message = "funnel-breach", 0.0175, "z", edge, "left"


@pytest.fixture(scope="module")
def paper() -> pv.Design:
    return pv.load_design(PAPER)


def _patched(monkeypatch: pytest.MonkeyPatch, outcome: Any) -> list[dict[str, Any]]:
    asked: list[dict[str, Any]] = []

    def fake(design: pv.Design, **kw: Any) -> Any:
        asked.append({"x": getattr(design.initial_state, "x", None), **kw})
        if isinstance(outcome, BaseException):
            raise outcome
        return outcome

    monkeypatch.setattr(simulation_face, "simulate", fake)
    # the validation simulation is not what these tests are about: the block of a run without it
    skipped = check(pv.load_design(PAPER), simulate=False).simulation

    def validation(design: pv.Design) -> Any:
        asked.append({"validated": design.name})
        return skipped

    monkeypatch.setattr(simulation_face, "validation_report", validation)
    return asked


def test_the_construction_is_simulated_over_the_first_dwell(paper: pv.Design, monkeypatch: pytest.MonkeyPatch) -> None:
    asked = _patched(monkeypatch, _Run(edge=[2, 3]))
    report = check(paper, simulate=True)
    # agent 1 at (1 − 0.01)·ρ_y(0) = 0.99·5 = 4.95 (docs/paper-example.md); G1 is active for the
    # dwell time 0.1 < the horizon 5, and the wall time is the theorem's
    first = asked[0]   # the counterexample's run, then the validation simulation of the design itself
    assert asked[1:] == [{"validated": paper.name}]
    assert [float(v) for v in first["x"]] == [4.95, 0, 0, 0, 0]
    assert first["horizon"] == Fraction(1, 10) and first["wall_time"] == SIMULATION_SECONDS
    assert report.compatibility is not None and report.compatibility.counterexample is not None
    found = report.compatibility.counterexample
    assert (found.status, found.t_event, found.which, found.edge, found.message) == (
        "funnel-breach", 0.0175, "z", [2, 3], "left")
    f1 = next(f.text for f in report.failure_records if f.id == "F1")
    assert "the closed loop leaves its z funnel at t = 0.0175, provably before t = " in f1


def test_a_run_without_an_edge_keeps_the_constructed_one(paper: pv.Design, monkeypatch: pytest.MonkeyPatch) -> None:
    _patched(monkeypatch, _Run(edge=None))
    report = check(paper, simulate=True)
    assert report.compatibility is not None and report.compatibility.counterexample is not None
    assert report.compatibility.counterexample.edge == [1, 2]


def test_an_integrator_that_raises_is_an_outcome(paper: pv.Design, monkeypatch: pytest.MonkeyPatch) -> None:
    _patched(monkeypatch, RuntimeError("boom"))
    report = check(paper, simulate=True)
    assert report.compatibility is not None and report.compatibility.counterexample is not None
    found = report.compatibility.counterexample
    assert (found.status, found.message) == ("error", "simulation failed: RuntimeError: boom")
    # still demonstrated by its proven bound: F1 fails
    f1 = next(f.text for f in report.failure_records if f.id == "F1")
    assert "the closed loop must leave a funnel, provably before t = " in f1


def test_an_input_error_of_the_simulation_is_raised(paper: pv.Design, monkeypatch: pytest.MonkeyPatch) -> None:
    _patched(monkeypatch, pv.InputError([pv.Problem("simulation", "refused")]))
    with pytest.raises(pv.InputError):
        check(paper, simulate=True)


def test_check_hands_prove_prover_and_budget_on() -> None:
    asked: list[float] = []

    def prover(design: pv.Design, *, horizon: float, budget_seconds: float) -> dict[str, Any]:
        asked.append(budget_seconds)
        return {"status": "undecided", "horizon": horizon, "margins": None}

    report = check(pv.load_design(LATE), simulate=False, prove=True, prover=prover, budget_seconds=77.0)
    assert asked == [77.0]
    assert report.proof == {"status": "undecided", "horizon": 8.0, "margins": None}   # ⌈7.565⌉ = 8


def test_the_f1_line_names_at_most_four_windows() -> None:
    data = json.loads(check(pv.load_design(LATE), simulate=False, budget_seconds=600).model_dump_json())
    data["compatibility"]["window"] = [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, None], [0.9, 1.0]]
    lines = [f.text for f in failure_records(CheckReport.model_validate(data)) if f.id == "F1"]
    assert len(lines) == 1 and lines[0].startswith(
        "F1 (funnel compatibility, not part of the paper) fails for t in [0.1, 0.2], [0.3, 0.4], [0.5, 0.6], "
        "[0.7, inf], and no proof covers it: ")
