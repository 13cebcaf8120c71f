"""``ppc-verify prove``: exit codes, the text and JSON outputs, the published schema (cli/_prove.py)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import pytest

from ppc_verify.cli import main
from ppc_verify.report import schema_of, shipped_schema_text

ROOT = Path(__file__).resolve().parents[1]
COMPATIBLE = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())


def _write(tmp_path: Path, data: dict[str, object]) -> str:
    path = tmp_path / "design.json"
    path.write_text(json.dumps(data))
    return str(path)


def test_proven_exits_0_and_the_json_follows_the_schema(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "proof.json"
    code = main(["prove", _write(tmp_path, COMPATIBLE), "--horizon", "1/20", "--format", "json", "-o", str(out)])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(out.read_text())
    jsonschema.validate(printed, schema_of("proof"))
    assert printed["status"] == "proven" and printed["margins"]["y"] > 0 and printed["breach"] is None


def test_refuted_exits_1_with_the_text_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = copy.deepcopy(COMPATIBLE)
    data["initial_state"]["x"][0] = 7  # edge [1, 2] starts outside its y funnel (|y| = 6 > ρ_y(0) = 5)
    code = main(["prove", _write(tmp_path, data), "--horizon", "1"])
    assert code == 1
    text = capsys.readouterr().out
    assert "refuted" in text and "Assumption 3 fails at t = 0" in text


def test_undecided_exits_3_and_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, COMPATIBLE)
    assert main(["prove", path, "--horizon", "5", "--budget", "0.2", "--format", "json"]) == 3
    result = json.loads(capsys.readouterr().out)
    jsonschema.validate(result, schema_of("proof"))
    assert result["status"] == "undecided" and result["margins"] == {"y": None, "z": None}
    assert main(["prove", path, "--horizon", "-1"]) == 2
    assert main(["prove", path, "--radius", "x"]) == 2


def test_box_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    state = COMPATIBLE["initial_state"]
    box = tmp_path / "box.json"
    box.write_text(json.dumps({"lower": {"x": [v - 0.001 for v in state["x"]], "v": state["v"]},
                               "upper": {"x": [v + 0.001 for v in state["x"]], "v": state["v"]}}))
    code = main(["prove", _write(tmp_path, COMPATIBLE), "--horizon", "1/20", "--box", str(box), "--format", "json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["initial_set"]["kind"] == "box" and result["shares"]["proven"] == 1.0


def test_schema_command_prints_the_shipped_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema", "proof"]) == 0
    assert capsys.readouterr().out == shipped_schema_text("proof")
