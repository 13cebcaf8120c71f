"""``check --format sarif``: a SARIF 2.1.0 log validated against the official OASIS schema
(tests/data/sarif-schema-2.1.0.json, the errata01 schema of the SARIF 2.1.0 standard), one
result per failed item with the right rule id, line and help text."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from ppc_verify.cli import main
from ppc_verify.report import RULES

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
SCHEMA = json.loads((ROOT / "tests" / "data" / "sarif-schema-2.1.0.json").read_text(encoding="utf-8"))
CASES = "tests/cases"


def sarif(args: list[str], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> tuple[int, Any]:
    monkeypatch.chdir(ROOT)
    code = main(["check", "--no-simulate", "--format", "sarif", *args])
    log = json.loads(capsys.readouterr().out)
    jsonschema.Draft4Validator(SCHEMA, format_checker=jsonschema.FormatChecker()).validate(log)
    return code, log


def test_official_schema_is_the_sarif_2_1_0_schema() -> None:
    assert SCHEMA["title"] == "Static Analysis Results Format (SARIF) Version 2.1.0 JSON Schema"
    jsonschema.Draft4Validator.check_schema(SCHEMA)
    with pytest.raises(jsonschema.ValidationError):  # the validator really rejects bad logs
        jsonschema.Draft4Validator(SCHEMA).validate({"version": "2.1.0", "runs": [{"results": []}]})


def test_every_rule_has_help(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    code, log = sarif(["examples/hou-cheng-2024-compatible.json"], capsys, monkeypatch)
    run = log["runs"][0]
    assert code == 0 and run["results"] == []
    ids = [rule["id"] for rule in run["tool"]["driver"]["rules"]]
    assert ids[:11] == ["C0", "C1", "C2", "C3", "C4", "C5", "A2", "A3", "ALPHA", "F1", "SIM"]
    assert set(ids) == set(RULES)
    for rule in run["tool"]["driver"]["rules"]:
        assert rule["help"]["text"] and rule["fullDescription"]["text"].startswith(rule["id"] + ":")


@pytest.mark.parametrize(
    ("case", "rules"),
    [
        ("fail-c4", ["C4"]),
        ("fail-c1-zero-slack", ["C1"]),
        ("fail-a2-union-disconnected", ["A2"]),
        ("fail-a3-on-boundary", ["A3"]),
        ("invalid-gain-typo", ["INPUT"]),
    ],
)
def test_one_result_per_failed_item(
    case: str, rules: list[str], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    path = f"{CASES}/{case}/design.json"
    code, log = sarif([path], capsys, monkeypatch)
    run = log["runs"][0]
    results = run["results"]
    assert [r["ruleId"] for r in results] == rules
    assert code == (2 if rules == ["INPUT"] else 1)
    lines = (ROOT / path).read_text(encoding="utf-8").splitlines()
    for result in results:
        location = result["locations"][0]["physicalLocation"]
        assert location["artifactLocation"]["uri"] == path
        assert run["tool"]["driver"]["rules"][result["ruleIndex"]]["id"] == result["ruleId"]
        key = result["locations"][0]["logicalLocations"][0]["fullyQualifiedName"]
        assert f'"{key}"' in lines[location["region"]["startLine"] - 1]


def test_several_files_and_an_alpha_claim(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    data = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text(encoding="utf-8"))
    data["alpha_bar"]["y"] = 0.9                      # below the supremum 49/50
    data["gains"]["h5"] = 1.4                         # C5 now fails too (h5 > h4 = 1.5 is false)
    bad = tmp_path / "my design.json"
    bad.write_text(json.dumps(data, indent=2), encoding="utf-8")
    code, log = sarif([str(bad), "tests/cases/fail-c4/design.json"], capsys, monkeypatch)
    results = log["runs"][0]["results"]
    assert code == 1
    assert [r["ruleId"] for r in results] == ["ALPHA", "C5", "C4"]
    assert results[0]["locations"][0]["physicalLocation"]["artifactLocation"]["uri"] == bad.as_uri()
    assert "%20" in bad.as_uri()
    assert "slack -1/10" in results[1]["message"]["text"]
    assert len({r["partialFingerprints"]["ppcVerifyResult/v1"] for r in results}) == 3


def test_sarif_to_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    out = tmp_path / "results.sarif"
    code = main(["check", "--no-simulate", "--format", "sarif", "--output", str(out), f"{CASES}/fail-c4/design.json"])
    assert code == 1 and "FAIL" in capsys.readouterr().out
    jsonschema.Draft4Validator(SCHEMA).validate(json.loads(out.read_text(encoding="utf-8")))


def test_write_gives_several_formats_from_one_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)
    sarif_path, junit_path = tmp_path / "r.sarif", tmp_path / "r.xml"
    code = main(["check", "--no-config", "--no-simulate", "--format", "github", "--write", f"sarif={sarif_path}",
                 "--write", f"junit={junit_path}", f"{CASES}/fail-c4/design.json"])
    out = capsys.readouterr().out
    assert code == 1 and out.startswith("::error file=tests/cases/fail-c4/design.json,title=ppc-verify C4::")
    log = json.loads(sarif_path.read_text(encoding="utf-8"))
    assert [r["ruleId"] for r in log["runs"][0]["results"]] == ["C4"]
    assert 'failures="1"' in junit_path.read_text(encoding="utf-8")
    refused = ((f"xml={tmp_path}/x", "expected FORMAT=OUT"), (f"html={tmp_path}/x", "must end in .html or .htm"),
               (f"sarif={sarif_path}", "already an output"))
    for bad, message in refused:
        args = ["check", "--no-config", "--write", f"sarif={sarif_path}", "--write", bad, str(EXAMPLE)]
        assert main(args) == 2 and message in capsys.readouterr().err


def test_counterexample_onto_another_output_of_the_run_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the paper's example has a counterexample at t = 0: writing it over the report (or a --write
    # file) of the same run would silently replace the report; refused before the work, nothing written
    for extra in (["--output", str(tmp_path / "r.json")], ["--write", f"sarif={tmp_path / 'r.json'}"]):
        args = ["check", "--no-config", "--no-simulate", "--format", "json", *extra,
                "--counterexample", str(tmp_path / "." / "r.json"), str(EXAMPLE)]
        assert main(args) == 2
        assert "already an output of the run" in capsys.readouterr().err
        assert not (tmp_path / "r.json").exists()


def test_an_interrupted_run_is_a_valid_unsuccessful_invocation() -> None:
    from ppc_verify.report import sarif_log

    log = sarif_log([], unchecked=3)
    jsonschema.Draft4Validator(SCHEMA, format_checker=jsonschema.FormatChecker()).validate(log)
    assert log["runs"][0]["invocations"] == [{
        "executionSuccessful": False,
        "toolExecutionNotifications": [{"level": "error", "message": {"text": "interrupted: 3 design(s) not checked"}}],
    }]


def test_warnings_are_warning_results(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from .test_counterexample import late_design

    path = late_design(tmp_path)
    code, log = sarif(["--no-config", "--allow-f1-warning", str(path)], capsys, monkeypatch)
    assert code == 0     # with the opt-out a warning does not fail the design, and the text report shows it
    (result,) = log["runs"][0]["results"]
    assert result["level"] == "warning" and result["ruleId"] == "F1"
    assert result["message"]["text"].startswith("F1 (funnel compatibility, not part of the paper) fails for t in")
    rules = log["runs"][0]["tool"]["driver"]["rules"]
    assert rules[result["ruleIndex"]]["id"] == "F1"
    code, log = sarif(["--no-config", "--strict", str(path)], capsys, monkeypatch)
    assert code == 1 and [r["level"] for r in log["runs"][0]["results"]] == ["error"]
