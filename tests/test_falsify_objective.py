"""The falsifier's second objective, ``control``: a search for the start that maximizes peak |u|
(robustness ``u_max − peak |u|``), registered beside the funnels' (docs/falsify.md,
"Objectives"). Expected values come from ``check``'s own simulation of the written start."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest

import ppc_verify as pv
from ppc_verify.cli import main
from ppc_verify.design import design_from_data
from ppc_verify.falsification import OBJECTIVES, RunKind

ROOT = Path(__file__).resolve().parents[1]
LIMITED = ROOT / "examples" / "input-limit.json"

# u_max = 1: the design's own start already peaks near 13 (the example's report), so the
# search's first runs exceed it; the funnels are the example's (they hold).
TIGHT = 1


def tight_design(tmp_path: Path) -> Path:
    data = json.loads(LIMITED.read_text())
    data["limits"] = {"u_max": TIGHT}
    data["simulation"].pop("consensus", None)
    path = tmp_path / "tight.json"
    path.write_text(json.dumps(data))
    return path


def test_the_objectives_are_a_registry_the_cli_offers() -> None:
    assert list(OBJECTIVES) == ["funnels", "control"]
    assert all(o.name == name for name, o in OBJECTIVES.items())


def test_a_design_without_u_max_is_refused_naming_the_limit() -> None:
    data = json.loads(LIMITED.read_text())
    del data["limits"]
    with pytest.raises(pv.InputError, match=r"limits\.u_max"):
        pv.falsify(design_from_data(data), objective="control", max_sims=2, population=2)


def test_an_unknown_objective_is_refused() -> None:
    with pytest.raises(pv.InputError, match="funnels, control"):
        pv.falsify(pv.load_design(LIMITED), objective="peak", max_sims=2, population=2)


def test_the_counterexample_file_reproduces_umax(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    design, out = tight_design(tmp_path), tmp_path / "ce.json"
    code = main(["falsify", str(design), "--objective", "control", "--max-sims", "2", "--population", "2",
                 "-q", "-o", str(out), "--format", "json"])
    found = json.loads(capsys.readouterr().out)
    assert code == 1 and found["status"] == "counterexample" and found["objective"] == "control"
    first = found["counterexamples"][0]
    assert first["kind"] == RunKind.COUNTEREXAMPLE
    # check simulates the written start itself: it fails rule UMAX, with the same peak
    assert main(["check", str(out), "--format", "json"]) == 1
    report = json.loads(capsys.readouterr().out)
    control = report["simulation"]["control"]
    assert control["within"] is False and Fraction(control["peak"]) > TIGHT
    assert any(f.startswith("limits.u_max:") for f in report["failures"])
    assert first["robustness"] == pytest.approx(TIGHT - control["peak"], rel=1e-9)
    assert json.loads(out.read_text())["initial_state"] == first["initial_state"]


def test_the_default_objective_leaves_the_result_as_it_was() -> None:
    """No ``objective`` key for the funnels (the default's JSON is byte-identical)."""
    result = pv.falsify(pv.load_design(LIMITED), max_sims=2, population=2)
    assert result.objective == "funnels" and "objective" not in result.to_json()


def test_the_cli_refuses_control_without_u_max(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = json.loads(LIMITED.read_text())
    del data["limits"]
    path = tmp_path / "no-limit.json"
    path.write_text(json.dumps(data))
    assert main(["falsify", str(path), "--objective", "control", "--max-sims", "2", "-q"]) == 2
    assert "limits.u_max" in capsys.readouterr().err


def test_the_text_of_a_control_counterexample_names_no_edge(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A control counterexample has no edge and no funnel: the text says the peak, not 'edge None'."""
    code = main(["falsify", str(tight_design(tmp_path)), "--objective", "control", "--max-sims", "2",
                 "--population", "2"])
    text = capsys.readouterr().out
    assert code == 1 and "peak |u|" in text
    assert "None" not in text
