"""Every design under tests/cases/<case>/ through the real CLI, against its expect.json."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ppc_verify.cli import main

from .conftest import CASES

CASE_DIRS = sorted(p for p in CASES.iterdir() if p.is_dir())


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("case", CASE_DIRS, ids=[p.name for p in CASE_DIRS])
def test_case(case: Path, capsys: pytest.CaptureFixture[str]) -> None:
    expect = json.loads((case / "expect.json").read_text())
    design = str(case / "design.json")
    args = expect.get("args", [])  # e.g. --allow-f1-warning
    code, out, _ = run_cli(["check", "--no-simulate", *args, "--format", "json", design], capsys)
    assert code == expect["exit"], out
    report = json.loads(out)
    assert report["verdict"] == {0: "pass", 1: "fail", 2: "error"}[expect["exit"]]
    for fragment in expect["contains"]:
        assert fragment in out, f"{fragment!r} not in the report"
    if expect["exit"] == 2:
        assert report["errors"], "an invalid design must say why"
        assert all(e["message"] for e in report["errors"])
        return
    holding = {c["id"] for c in report["conditions"] if c["holds"]}
    failing = {c["id"] for c in report["conditions"] if not c["holds"]}
    if expect["exit"] == 1 and expect["failed"]:
        assert failing == set(expect["failed"]), report["failures"]
    for cid in expect["passed"]:
        assert cid in holding
    if expect["exit"] == 0:
        assert not failing and not report["failures"]
        assert report["assurance"] in ("proven", "conditions-and-simulation")  # a PASS states its level
    else:
        assert report["assurance"] is None
    # the text report of the same design agrees on the verdict
    code_text, text, _ = run_cli(["check", "--no-simulate", *args, design], capsys)
    assert code_text == code
    assert ("PASS" in text) == (code == 0)
    assert ("\n  level: " in text) == (code == 0)
