"""Registries instead of strings: the reporter registry and the command line made from it, the
status enumerations and their JSON spellings, the falsify text, the one counterexample writer."""

from __future__ import annotations

import argparse
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify.cli import build_parser, main
from ppc_verify.design import InitialState, design_with_initial_state, write_counterexample_design
from ppc_verify.falsification import (
    KIND_OF_STATUS,
    FalsifyResult,
    FalsifyStatus,
    Found,
    RegionResult,
    RunKind,
    StopReason,
    evaluate,
)
from ppc_verify.report import (
    DEFAULT_FORMAT,
    FORMATS,
    REPORTERS,
    HtmlReporter,
    SarifReporter,
    VerdictReporter,
    format_help,
    render_falsify,
    render_region,
    reporter_named,
)
from ppc_verify.simulation import SimulationResult, SimulationStatus, ValidationOutcome

from .conftest import COMPATIBLE, EXAMPLE

ROOT = Path(__file__).resolve().parent.parent


def _check_action(option: str) -> argparse.Action:
    commands = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    check: argparse.ArgumentParser = commands.choices["check"]
    action: argparse.Action = next(a for a in check._actions if option in a.option_strings)
    return action


# ---------------------------------------------------------------------------------------------
# the reporter registry and the CLI


def test_registry_lists_the_six_formats_each_under_its_own_name() -> None:
    assert FORMATS == ("text", "json", "junit", "github", "sarif", "html")
    assert all(cls.name == name and cls.help for name, cls in REPORTERS.items())
    assert REPORTERS["sarif"] is SarifReporter and REPORTERS["html"] is HtmlReporter
    assert VerdictReporter.name not in REPORTERS  # -q's one-line form is not a --format
    assert {name for name, cls in REPORTERS.items() if cls.streams} == {"text", "github"}


def test_check_format_and_write_come_from_the_registry() -> None:
    fmt, write = _check_action("--format"), _check_action("--write")
    assert list(fmt.choices or []) == list(REPORTERS) and fmt.default == DEFAULT_FORMAT == "text"
    assert (fmt.help, write.help) == format_help()
    for name, cls in REPORTERS.items():
        assert name in (write.help or "")
        if name != DEFAULT_FORMAT:
            assert f"{name} ({cls.help})" in (fmt.help or "")


def test_generated_help_keeps_the_hand_written_text() -> None:
    """The text before the registry, with the html member added at the end."""
    fmt, write = format_help()
    assert fmt == ("output format (default: text): json (one object per design), junit (JUnit XML), "
                   "github (GitHub Actions ::error commands plus the text report), sarif (SARIF 2.1.0), "
                   "html (one self-contained HTML page)")
    assert write == "also write FORMAT (json, junit, github, sarif, html, text) to OUT, from the same run (repeatable)"


@pytest.fixture(scope="module")
def reports() -> list[pv.CheckReport]:
    return [pv.check_file(str(EXAMPLE), simulate=False), pv.check_file(str(COMPATIBLE), simulate=False)]


@pytest.mark.parametrize("name", list(REPORTERS))
def test_every_registered_reporter_renders_the_examples(name: str, reports: list[pv.CheckReport]) -> None:
    reporter = reporter_named(name)
    text = reporter.render(reports)
    assert [r.verdict for r in reports] == ["fail", "pass"]  # the paper's design fails F1 only
    if reporter.streams:
        assert text == reporter.render_item(reports[0], 0) + reporter.render_item(reports[1], 1) + \
            reporter.render_end(reports)
    if name in ("text", "github"):
        assert "  FAIL\n" in text and "  PASS\n" in text and "2 designs: 1 pass, 1 fail, 0 invalid" in text
    if name == "github":
        assert text.count("::error ") == 1 and "title=ppc-verify F1" in text
    if name == "json":
        assert [d["verdict"] for d in json.loads(text)] == ["fail", "pass"]
    if name == "junit":
        suite = ET.fromstring(text)
        assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("2", "1", "0")
    if name == "sarif":
        log = json.loads(text)
        assert log["version"] == "2.1.0" and [r["ruleId"] for r in log["runs"][0]["results"]] == ["F1"]
    if name == "html":
        assert text.startswith("<!DOCTYPE html>") and '<p id="summary">2 designs: 1 pass, 1 fail, 0 invalid</p>' in text
        assert 'data-verdict="fail"' in text and 'data-verdict="pass"' in text


@pytest.mark.parametrize("name", list(REPORTERS))
def test_check_writes_every_format_as_its_reporter_renders_it(
    name: str, reports: list[pv.CheckReport], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    suffix = REPORTERS[name].suffixes[0] if REPORTERS[name].suffixes else ".out"
    out, also = tmp_path / f"o{suffix}", tmp_path / f"w{suffix}"
    files = [str(EXAMPLE), str(COMPATIBLE)]
    code = main(["check", "--no-simulate", "--format", name, "--output", str(out), "--write", f"{name}={also}", *files])
    capsys.readouterr()
    expected = reporter_named(name).render([pv.check_file(f, simulate=False) for f in files])
    assert code == 1 and out.read_text() == expected and also.read_text() == expected
    assert expected == reporter_named(name).render(reports)


def test_a_format_with_suffixes_refuses_another_file_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["--format", "html", "--output", str(tmp_path / "r.json")], ["--write", f"html={tmp_path / 'r.txt'}"]):
        assert main(["check", "--no-simulate", *argv, str(EXAMPLE)]) == 2
        assert "the file name must end in .html or .htm" in capsys.readouterr().err
    assert main(["check", "--no-simulate", "--write", f"xml={tmp_path / 'r.xml'}", str(EXAMPLE)]) == 2
    assert "FORMAT one of text, json, junit, github, sarif, html" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_report_command_page_is_the_html_reporters(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``report --no-plots`` of a design without a certificate is the page of ``check --format html``."""
    page, checked = tmp_path / "r.html", tmp_path / "c.html"
    assert main(["report", "--no-plots", "--no-simulate", "-o", str(page), str(EXAMPLE)]) == 1
    assert main(["check", "--no-simulate", "--format", "html", "--output", str(checked), str(EXAMPLE)]) == 1
    capsys.readouterr()
    # check's page says where the funnel plots are (it draws none); report --no-plots was asked not to
    note = re.compile(r'<p id="no-plots">.*?</p>')
    assert note.search(checked.read_text()) and not note.search(page.read_text())
    assert page.read_text() == note.sub("", checked.read_text(), count=1)


# ---------------------------------------------------------------------------------------------
# statuses: one enumeration each, str-valued so the JSON is unchanged


ENUMS = [SimulationStatus, RunKind, FalsifyStatus, StopReason]


@pytest.mark.parametrize("member", [m for enum in ENUMS for m in enum], ids=str)
def test_each_status_round_trips_through_json(member: Any) -> None:
    text = json.dumps({"status": member, "counts": {member: 1}})
    assert text == json.dumps({"status": member.value, "counts": {member.value: 1}})
    back = json.loads(text)
    assert type(member)(back["status"]) is member and f"{member}" == member.value


def test_spellings_are_the_report_schemas() -> None:
    schema = json.loads((ROOT / "ppc_verify" / "schemas" / "report.schema.json").read_text())
    defs = schema["$defs"]
    assert set(defs["FalsificationReport"]["properties"]["status"]["enum"]) == {m.value for m in FalsifyStatus}
    assert set(defs["SimulationReport"]["properties"]["status"]["enum"]) == {m.value for m in SimulationStatus} | {
        "skipped"}
    # one concept, two spellings (kept for compatibility; see RunKind)
    assert KIND_OF_STATUS[SimulationStatus.ASSUMPTION3_VIOLATED] is RunKind.ASSUMPTION3_VIOLATION
    assert set(KIND_OF_STATUS) == set(SimulationStatus) and set(KIND_OF_STATUS.values()) == set(RunKind)


def _result(status: str, **fields: Any) -> SimulationResult:
    return SimulationResult(status=status, message="m", horizon=2.0, t_final=1.0, jacobian="printed",  # type: ignore[arg-type]
                            **fields)


def test_results_hold_members_whatever_spelling_they_were_given() -> None:
    for member in SimulationStatus:
        r = _result(member.value, max_abs_yhat=0.5, value=1.5, t_event=1.0)
        assert r.status is member and r.ok is (member is SimulationStatus.OK)
        assert r.to_json()["status"] == member.value and json.loads(json.dumps(r.to_json()))["status"] == member.value
        v = ValidationOutcome(member.value, 0.0, 0.0, None, None, None, 1, "m")
        assert v.status is member
        assert evaluate(r).kind is KIND_OF_STATUS[member]
    with pytest.raises(ValueError):
        _result("assumption3-violation")  # the falsifier's spelling is not a simulation status


# ---------------------------------------------------------------------------------------------
# the falsify text, rendered in report/


def _found(kind: RunKind, t_event: float | None) -> Found:
    return Found(kind, 0.0 if kind is RunKind.COUNTEREXAMPLE else 0.25, [[1.0], [0.0]], [[0.0], [0.0]], t_event,
                 [1, 2] if t_event is not None else None, "y" if t_event is not None else None, "g",
                 "msg", 3)


def _falsify_result(status: FalsifyStatus, **fields: Any) -> FalsifyResult:
    counts = {RunKind.OK: 5, RunKind.COUNTEREXAMPLE: 2, RunKind.ASSUMPTION3_VIOLATION: 1, RunKind.ERROR: 0}
    return FalsifyResult(status=status, min_robustness=0.0, simulations=8, seconds=1.23456, stopped=StopReason.BUDGET,
                         dimension=1, region=0.9, seed=7, population=4, workers=1, engine="this process",
                         search_space="space S", counts=counts, **fields)


def test_falsify_text_of_a_counterexample() -> None:
    result = _falsify_result(FalsifyStatus.COUNTEREXAMPLE, counterexamples=[_found(RunKind.COUNTEREXAMPLE, 0.5)])
    assert render_falsify("d.json", result, written="ce.json") == (
        # seconds as in the JSON: 1.23456 rounded to 1.235, shown to 3 digits
        "falsify d.json: counterexample after 8 simulations (1.24 s, stopped: budget)\n"
        f"  {result.message()}\n"
        "  initial state: x = [1.0, 0.0], v = [0.0, 0.0]\n"
        "  edge [1, 2] leaves its y funnel at t = 0.5\n"
        "  min robustness 0\n"
        "  runs: 5 inside, 2 counterexamples, 1 assumption-3 violations, 0 not completed\n"
        "  search: space S; seed 7, population 4, this process\n"
        "  wrote ce.json (check fails on it)\n"
    )


def test_falsify_text_of_none_found_and_of_an_assumption3_violation() -> None:
    none = _falsify_result(FalsifyStatus.NONE_FOUND, worst=_found(RunKind.OK, None))
    lines = render_falsify("d.json", none).splitlines()
    assert lines[0] == "falsify d.json: none-found after 8 simulations (1.24 s, stopped: budget)"
    assert lines[2] == "  least robust initial state: x = [1.0, 0.0], v = [0.0, 0.0]"
    assert not any(line.startswith("  edge") for line in lines) and "evidence, not a proof" in lines[1]
    a3 = _falsify_result(FalsifyStatus.ASSUMPTION3_VIOLATION,
                         assumption3_violations=[_found(RunKind.ASSUMPTION3_VIOLATION, 0.75)])
    assert "  edge [1, 2] switches in outside its y funnel at t = 0.75" in render_falsify("d.json", a3).splitlines()


def test_region_text() -> None:
    region = RegionResult(0.45, [{"region": 0.9, "status": FalsifyStatus.ASSUMPTION3_VIOLATION, "simulations": 4},
                                 {"region": 0.45, "status": FalsifyStatus.NONE_FOUND, "simulations": 6}], 10, 1.0, None)
    lines = render_region(region).splitlines()
    assert lines[0] == "empirical safe region: c = 0.45"
    assert lines[2:] == ["  c = 0.9: assumption3-violation (4 simulations)", "  c = 0.45: none-found (6 simulations)"]
    empty = RegionResult(None, [], 0, 0.0, None)
    assert render_region(empty).splitlines()[0] == "empirical safe region: none found (a violation at every probed c)"


# ---------------------------------------------------------------------------------------------
# one counterexample writer


def test_the_one_writer_writes_what_check_counterexample_writes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cx.json"
    assert main(["check", str(EXAMPLE), "--counterexample", str(out)]) == 1
    capsys.readouterr()
    found = pv.check_file(str(EXAMPLE), simulate=False).compatibility
    assert found is not None and found.counterexample is not None
    assert out.read_text() == design_with_initial_state(pv.load_design(EXAMPLE), found.counterexample.initial_state)


def test_the_writers_file_rechecks_as_failing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A state on the edge's y funnel boundary side (ŷ = 0.99 on edge (1, 2) of the paper's
    first graph) written by the writer: the file loads with exactly that state and fails check."""
    design = pv.load_design(EXAMPLE)
    state: dict[str, list[Any]] = {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    out = tmp_path / "ce.json"
    write_counterexample_design(design, state, out)
    written = pv.load_design(out)
    assert isinstance(written.initial_state, InitialState)
    assert [float(a) for a in written.initial_state.x] == state["x"]  # type: ignore[arg-type]
    assert written.gains == design.gains and written.switching == design.switching
    assert main(["check", "--format", "json", str(out)]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "fail" and data["simulation"]["status"] == SimulationStatus.FUNNEL_BREACH
    assert not math.isnan(data["simulation"]["t_event"])
    assert [p.name for p in tmp_path.iterdir()] == ["ce.json"]  # atomic: no temporary left
