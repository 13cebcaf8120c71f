"""Pins of the verdict (`ppc_verify.verdict`): ``check --falsify`` on a search that
found only Assumption 3 violations, a counterexample found by it, and the exit code of a run in
which one design fails and another is invalid (in either order)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

import ppc_verify.falsification as falsification_face  # what the verdict calls
from ppc_verify.design import Design
from ppc_verify.verdict import check

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
# a compatible pair (ρ_z ≡ 5 + ρ̇_y ≥ 5 − 0.5: F1 holds), so only the falsifier's answer matters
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


class _Found:
    def __init__(self, status: str) -> None:
        self.status = status

    def to_json(self) -> dict[str, Any]:
        found = None if self.status == "none-found" else {"x": [0, 1], "v": [0, 0]}
        return {"status": self.status, "simulations": 7, "seconds": 0.5, "min_robustness": -0.25,
                "initial_state": found, "t_event": 0.0 if found else None, "edge": [1, 2] if found else None,
                "which": "y" if found else None, "message": "m", "stopped": "max-sims"}


@pytest.mark.parametrize("status", ["assumption3-violation", "none-found"])
def test_check_falsify_with_only_assumption3_violations_does_not_fail(
    status: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(falsification_face, "falsify", lambda design, **kw: _Found(status))
    report = check(Design.model_validate(_data()), simulate=False, falsify_seconds=1.0)
    assert report.falsification is not None and report.falsification.status == status
    assert report.falsification.simulations == 7
    assert not any(f.startswith("falsify") for f in report.failures)
    assert report.verdict == "pass", report.failures


def test_check_falsify_with_a_counterexample_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(falsification_face, "falsify", lambda design, **kw: _Found("counterexample"))
    report = check(Design.model_validate(_data()), simulate=False, falsify_seconds=1.0)
    assert report.verdict == "fail"
    assert report.failures == ["falsify: counterexample: edge [1, 2] leaves its y funnel at t = 0 from "
                               "initial_state {'x': [0.0, 1.0], 'v': [0.0, 0.0]}"]


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> int:
    from ppc_verify.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    capsys.readouterr()
    return code


@pytest.mark.parametrize("invalid_first", [False, True])
def test_one_design_failing_and_another_invalid_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], invalid_first: bool
) -> None:
    failing = tmp_path / "fails.json"  # |x1 − x2| = 6 > ρ_y(0) = 5: Assumption 3 fails
    failing.write_text(json.dumps(_data(initial_state={"x": [0, 6], "v": [0, 0]})))
    invalid = tmp_path / "invalid.json"
    invalid.write_text('{"schema_version": 1, "agents": "two"}')
    passing = tmp_path / "passes.json"
    passing.write_text(json.dumps(_data(initial_state={"x": [0, 1], "v": [0, 0]})))
    assert _run(["check", "--no-simulate", str(failing)], capsys) == 1
    assert _run(["check", "--no-simulate", str(passing)], capsys) == 0
    files = [str(invalid), str(failing)] if invalid_first else [str(failing), str(invalid)]
    assert _run(["check", "--no-simulate", *files], capsys) == 2
    assert _run(["check", "--no-simulate", str(passing), str(failing)], capsys) == 1
