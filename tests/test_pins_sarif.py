"""Pins of the SARIF log (`ppc_verify.report._sarif`): levels, rule ids (also of an
unusable ρ), rule indices, line numbers in JSON, YAML and TOML designs, URIs, fingerprints and
the interrupted invocation — on hand-built reports, so each expected value is read off them.

White-box test: it calls the private helpers of `report._sarif` (`_rule_json`, `_uri`, `_line_of`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import pytest

from ppc_verify._check_report import CheckReport, ErrorReport, Failure
from ppc_verify.report._sarif import RULES, _line_of, _rule_json, _uri, rule_of, sarif_log


def _report(file: str | None, failures: list[Failure], warnings: list[str] | None = None,
            name: str = "d") -> CheckReport:
    report = CheckReport(file=file, name=name, verdict="fail" if failures else "pass", warnings=warnings or [])
    report.record_failures(failures)
    return report


def _results(log: dict[str, Any]) -> list[dict[str, Any]]:
    results: list[dict[str, Any]] = log["runs"][0]["results"]
    return results


@pytest.mark.parametrize(("item", "rule"), [
    ("C2", "C2"), ("A3", "A3"), ("alpha_bar.y", "ALPHA"), ("rho_z", "ALPHA"), ("rho_y", "ALPHA"),
    ("simulation", "SIM"), ("falsify", "falsify"), ("F1", "F1"), ("INPUT", "INPUT"),
])
def test_rule_of(item: str, rule: str) -> None:
    assert rule_of(item) == rule


def test_the_rules_are_in_a_fixed_order() -> None:
    assert list(RULES) == ["C0", "C1", "C2", "C3", "C4", "C5", "A2", "A3", "ALPHA", "F1", "SIM", "UMAX", "CONS",
                           "INPUT", "F1-UNPROVEN", "PROOF"]


def test_a_rule_json() -> None:
    rule = _rule_json("A3")
    assert rule["id"] == "A3" and rule["name"] == "Assumption3AtT0"
    assert rule["shortDescription"]["text"] == "Assumption 3 at t = 0"
    assert rule["help"]["text"] == rule["help"]["markdown"] == RULES["A3"][2]
    assert rule["defaultConfiguration"] == {"level": "error"}
    unknown = _rule_json("falsify")
    assert unknown["name"] == "Falsify" and unknown["fullDescription"]["text"] == "falsify"
    assert unknown["help"]["text"] == "See the report."
    assert _rule_json("--")["name"] == "--"  # nothing left of the name: the id


def test_levels_rule_ids_and_indices(tmp_path: Path) -> None:
    design = tmp_path / "d.json"
    design.write_text('{\n  "schema_version": 1,\n  "gains": {},\n  "performance": {},\n  "switching": 1\n}\n')
    report = _report(str(design), [
        Failure("rho_z", "ALPHA", "rho_z: unusable"), Failure("C2", "C2", "C2 fails"),
        Failure("A2", "A2", "A2 fails"), Failure("falsify", "falsify", "falsify: counterexample"),
    ], warnings=["F1 undecided"])
    log = sarif_log([report])
    results = _results(log)
    assert [(r["ruleId"], r["level"]) for r in results] == [
        ("ALPHA", "error"), ("C2", "error"), ("A2", "error"), ("falsify", "error"), ("F1", "warning")]
    rules = log["runs"][0]["tool"]["driver"]["rules"]
    assert [r["ruleIndex"] for r in results] == [8, 2, 6, len(RULES), 9]  # falsify: appended after the known rules
    assert [r["id"] for r in rules][len(RULES):] == ["falsify"] and all(
        rules[r["ruleIndex"]]["id"] == r["ruleId"] for r in results)
    lines = [r["locations"][0]["physicalLocation"]["region"]["startLine"] for r in results]
    assert lines == [4, 3, 5, 1, 4]  # performance, gains, switching, none (line 1), performance
    keys = [r["locations"][0]["logicalLocations"][0]["fullyQualifiedName"] for r in results]
    assert keys == ["performance", "gains", "switching", "design", "performance"]
    assert {r["locations"][0]["logicalLocations"][0]["kind"] for r in results} == {"member"}
    assert log["runs"][0]["tool"]["driver"]["name"] == "ppc-verify"
    assert "invocations" not in log["runs"][0]
    assert log["version"] == "2.1.0" and log["runs"][0]["columnKind"] == "unicodeCodePoints"


def test_a_fingerprint_is_file_rule_and_message() -> None:
    (result,) = _results(sarif_log([_report("a/b.json", [Failure("C1", "C1", "C1 fails")])]))
    expected = hashlib.sha256(b"a/b.json\0C1\0C1 fails").hexdigest()[:32]
    assert result["partialFingerprints"] == {"ppcVerifyResult/v1": expected}
    assert result["properties"] == {"design": "d"} and result["message"] == {"text": "C1 fails"}


def test_a_report_without_a_file_is_named_by_its_design() -> None:
    (result,) = _results(sarif_log([_report(None, [Failure("C1", "C1", "x")], name="ring")]))
    assert result["locations"][0]["physicalLocation"]["artifactLocation"]["uri"] == "ring"
    assert result["locations"][0]["physicalLocation"]["region"]["startLine"] == 1
    (result,) = _results(sarif_log([_report(None, [Failure("C1", "C1", "x")], name="")]))
    assert result["locations"][0]["physicalLocation"]["artifactLocation"]["uri"] == "design"


def test_uris() -> None:
    assert _uri("dir with space/a#b.json") == "dir%20with%20space/a%23b.json"
    assert _uri("/abs/x y.json") == "file:///abs/x%20y.json"


@pytest.mark.parametrize(("text", "key", "line"), [
    ('schema_version = 1\n\n[gains]\nh1 = 1\n[performance.y]\nfamily = "exponential"\n', "gains", 3),
    ('schema_version = 1\n[gains]\n[performance.y]\nfamily = "exponential"\n', "performance", 3),
    ('schema_version = 1\ninitial_state = { x = [1], v = [0] }\n', "initial_state", 2),
    ('schema_version = 1\n[switching]\nsequence = ["G"]\n', "switching", 2),
    ("schema_version: 1\ngains:\n  h1: 1\n", "gains", 2),
    ("schema_version: 1\n'gains': {}\n", "gains", 2),
    ('\ufeff{"gains": {}}\n', "gains", 1),
    ('{\n  "my_gains": 1,\n  "gains": {}\n}\n', "gains", 3),  # not the key with a prefix
    ('{\n  "schema_version": 1\n}\n', "gains", 1),  # absent: line 1
    ('[gainsx]\n[gains]\n', "gains", 2),
])
def test_line_of_a_top_level_key(tmp_path: Path, text: str, key: str, line: int) -> None:
    path = tmp_path / "d.toml"
    path.write_text(text, encoding="utf-8")
    assert _line_of(str(path), key) == line


def test_line_of_without_a_file_or_a_key(tmp_path: Path) -> None:
    assert _line_of(None, "gains") == 1 and _line_of(str(tmp_path / "d.json"), "") == 1
    assert _line_of(str(tmp_path / "missing.json"), "gains") == 1


def test_an_invalid_design_is_one_input_result_per_problem(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text('schema_version = 1\n[gains]\nh1 = "x"\n[graphs]\n', encoding="utf-8")
    report = CheckReport(file=str(path), name="", verdict="error", errors=[
        ErrorReport(path="gains.h1", message="not a number"), ErrorReport(path="graphs[0]", message="bad"),
        ErrorReport(path="", message="unreadable")])
    results = _results(sarif_log([report]))
    assert [(r["ruleId"], r["level"], r["message"]["text"]) for r in results] == [
        ("INPUT", "error", "gains.h1: not a number"), ("INPUT", "error", "graphs[0]: bad"),
        ("INPUT", "error", "unreadable")]
    assert [r["locations"][0]["physicalLocation"]["region"]["startLine"] for r in results] == [2, 4, 1]
    bare = CheckReport(file=None, name="", verdict="error", failures=["a", "b"])
    (result,) = _results(sarif_log([bare]))
    assert (result["ruleId"], result["level"], result["message"]["text"]) == ("INPUT", "error", "a; b")
    assert result["locations"][0]["logicalLocations"][0]["fullyQualifiedName"] == "design"
    empty = CheckReport(file=None, name="", verdict="error")
    assert [r["message"]["text"] for r in _results(sarif_log([empty]))] == ["invalid input"]


def test_an_interrupted_run_is_an_unsuccessful_invocation() -> None:
    log = sarif_log([], unchecked=3)
    (invocation,) = log["runs"][0]["invocations"]
    assert invocation["executionSuccessful"] is False
    (note,) = invocation["toolExecutionNotifications"]
    assert note["level"] == "error" and "3" in note["message"]["text"]
    assert _results(log) == []


def test_line_of_a_file_that_is_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "d.yaml"
    path.write_bytes(b"name: \xff\xfe caf\xe9\nagents: 2\ngains:\n  h1: 1\n")
    assert _line_of(str(path), "gains") == 3  # undecodable bytes are replaced, not an error


def test_line_of_reads_at_most_the_file_size_limit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ppc_verify.report import _sarif

    path = tmp_path / "d.json"
    path.write_text('{\n  "schema_version": 1,\n  "gains": {}\n}\n')  # "gains" starts at byte 27
    assert _line_of(str(path), "gains") == 3
    monkeypatch.setattr(_sarif, "MAX_FILE_BYTES", 20)
    assert _line_of(str(path), "gains") == 1  # beyond what is read: line 1
