"""The adversarial corpus (tests/adversarial/<case>/) through the real CLI, in-process and by subprocess.

Each case holds ``design.json`` (``check``) or ``input.txt`` (the expression of ``alpha``, read
verbatim) and ``expect.json``: ``{"exit", "contains", "command", "args", "note"}`` and, for a
known bug, ``"xfail": "BUG: ..."`` (a strict xfail: the test starts failing once it is fixed).
The expected exit codes are derived from the documentation in docs/, not recorded from the tool. Inputs too large to
commit (a 10 MB file, 10⁵-digit expressions) are generated into ``tmp_path`` below.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import pytest

from ppc_verify.cli import main
from ppc_verify.theorem import DESIGN_BUDGET_FACTOR

from .conftest import COMPATIBLE, ROOT

CORPUS = Path(__file__).resolve().parent / "adversarial"
CASE_DIRS = sorted(p for p in CORPUS.iterdir() if p.is_dir())
VERDICT = {0: "pass", 1: "fail", 2: "error"}
DEFAULT_BUDGET = 10.0
"""``--budget``'s default, seconds of symbolic and interval work per performance function."""
SECONDS_PER_INPUT = (DESIGN_BUDGET_FACTOR + 1) * DEFAULT_BUDGET + 15.0
"""Wall-time ceiling for one input, derived from the budgets it may legitimately use: ᾱ's budget
per design (``DESIGN_BUDGET_FACTOR`` × the budget), F1's (one budget), and 15 s for start-up and
the rest on a loaded CI machine. Past it the input is a hang."""


def run_main(argv: list[str]) -> tuple[int, str, str]:
    """``main(argv)`` with captured output; argparse's SystemExit becomes its exit code."""
    out, err = io.StringIO(), io.StringIO()
    unraisable: list[Any] = []
    previous_hook = sys.unraisablehook
    with redirect_stdout(out), redirect_stderr(err):
        # what Python cannot raise (an exception in a finalizer) it prints as "Exception ignored ...
        # Traceback" through this hook: record it as the user would see it
        sys.unraisablehook = unraisable.append
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse usage errors only
            code = exc.code if isinstance(exc.code, int) else 2
        finally:
            sys.unraisablehook = previous_hook
    printed = "".join(
        f"Exception ignored in: {u.object!r}\nTraceback: {u.exc_type.__name__}: {u.exc_value}\n"
        for u in unraisable
    )
    return code, out.getvalue(), err.getvalue() + printed


def case_argv(case: Path) -> tuple[list[str], dict[str, Any]]:
    expect = json.loads((case / "expect.json").read_text(encoding="utf-8"))
    if expect["command"] == "alpha":
        expr = (case / "input.txt").read_bytes().decode("utf-8")
        return ["alpha", *expect["args"], expr], expect
    return ["check", *expect["args"], str(case / "design.json")], expect


def assert_outcome(argv: list[str], expect: dict[str, Any], code: int, out: str, err: str) -> None:
    """The law (exit code in {0, 1, 2}, a message, no traceback) plus the case's expectation."""
    assert "Traceback" not in out + err, err
    allowed = expect["exit"] if isinstance(expect["exit"], list) else [expect["exit"]]
    assert code in allowed, f"exit {code}, expected {expect['exit']} ({expect['note']})\n{out}\n{err}"
    assert (out + err).strip(), "every outcome must come with a message"
    for fragment in expect["contains"]:
        assert fragment in out + err, f"{fragment!r} not in the output:\n{out}\n{err}"
    if argv[:1] == ["check"] and "json" in argv and "--format" in argv:
        report = json.loads(out)
        assert report["verdict"] == VERDICT[code]
        if code == 2:
            assert report["errors"] and all(e["message"] for e in report["errors"])
        if code == 1:
            assert report["failures"], "a failing design must say why"
    if argv[:1] == ["check"] and "junit" in argv:
        ElementTree.fromstring(out)  # the JUnit report is well-formed XML whatever the name holds
    if argv[:1] == ["check"] and "github" in argv:
        injected = [line for line in out.splitlines() if line.startswith("::error::injected")]
        assert not injected, "a newline in a name must not start a new workflow command"


def _params() -> list[Any]:
    params = []
    for case in CASE_DIRS:
        expect = json.loads((case / "expect.json").read_text(encoding="utf-8"))
        marks = [pytest.mark.xfail(strict=True, reason=expect["xfail"])] if "xfail" in expect else []
        if expect.get("slow"):
            marks.append(pytest.mark.slow)
        params.append(pytest.param(case, id=case.name, marks=marks))
    return params


@pytest.mark.parametrize("case", _params())
def test_case_in_process(case: Path) -> None:
    argv, expect = case_argv(case)
    if expect.get("subprocess"):
        run_subprocess(argv, expect, timeout=SECONDS_PER_INPUT)
        return
    start = time.monotonic()
    code, out, err = run_main(argv)
    elapsed = time.monotonic() - start
    assert_outcome(argv, expect, code, out, err)
    assert elapsed < SECONDS_PER_INPUT, f"{elapsed:.1f} s for one input"


def test_corpus_covers_the_issue() -> None:
    """Each kind of hostile input has at least one case."""
    names = {p.name for p in CASE_DIRS}
    for needle in (
        "import",
        "subclasses",
        "exec",
        "eval",
        "lambda",
        "fstring",
        "walrus",
        "dict",
        "unicode",
        "nan",
        "infinity",
        "huge",
        "nesting",
        "latin1",
        "bom",
        "zero-agents",
        "one-agent",
        "graphs-empty",
        "dwell",
        "schedule",
        "below-initial",
        "negative",
        "unbounded",
        "kink",
    ):
        assert any(needle in n for n in names), needle


# ------------------------------------------------------------------ inputs generated at test time


def _example_text() -> str:
    return COMPATIBLE.read_text(encoding="utf-8")  # a passing design


def test_ten_megabyte_file_is_refused_quickly(tmp_path: Path) -> None:
    """A 10 MB design (valid JSON, padded with whitespace) is over the file-size limit: exit 2."""
    path = tmp_path / "big.json"
    text = _example_text()
    path.write_text(text[:-2] + " " * 10_000_000 + text[-2:], encoding="utf-8")
    assert path.stat().st_size > 10_000_000
    start = time.monotonic()
    code, out, err = run_main(["check", "--no-simulate", "--format", "json", str(path)])
    assert time.monotonic() - start < SECONDS_PER_INPUT
    assert_outcome([], {"exit": 2, "contains": ["bytes"], "note": "file-size limit"}, code, out, err)
    assert json.loads(out)["verdict"] == "error"


def test_ten_megabyte_string_is_refused(tmp_path: Path) -> None:
    """A 10 MB expression string inside a design: refused (file size or expression length), exit 2."""
    data = json.loads(_example_text())
    data["performance"]["z"] = {"expr": "1 + " + "0*t + " * 1_700_000 + "exp(-t)"}
    path = tmp_path / "bigexpr.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    code, out, err = run_main(["check", "--no-simulate", "--format", "json", str(path)])
    assert_outcome([], {"exit": 2, "contains": [], "note": "oversized"}, code, out, err)


@pytest.mark.parametrize(
    "expr",
    [
        "1" + "0" * 100_000,
        "0." + "3" * 100_000 + " + exp(-t)",
        "1e" + "9" * 100_000,
        "(" * 100_000 + "t" + ")" * 100_000,
        "-" * 100_000 + "t",
        "exp(" * 5_000 + "t" + ")" * 5_000,
        " + ".join(["t"] * 30_000),
        "t" + "**t" * 10_000,
    ],
    ids=[
        "int-1e5-digits",
        "decimal-1e5-digits",
        "exponent-1e5-digits",
        "parens-1e5",
        "signs-1e5",
        "exp-nested-5000",
        "sum-30000-terms",
        "power-tower-10000",
    ],
)
def test_oversized_expression_is_refused(expr: str) -> None:
    """docs/design-format.md: oversized expressions are refused with a clear error instead of hanging (exit 2)."""
    start = time.monotonic()
    code, out, err = run_main(["alpha", expr])
    assert time.monotonic() - start < SECONDS_PER_INPUT
    assert_outcome([], {"exit": 2, "contains": [], "note": "oversized expression"}, code, out, err)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    """Unreadable inputs are invalid input (exit 2) with the path in the message."""
    for target in (tmp_path / "nope.json", tmp_path, tmp_path / "*.json"):
        code, out, err = run_main(["check", "--no-simulate", "--format", "json", str(target)])
        assert_outcome([], {"exit": 2, "contains": [], "note": "unreadable"}, code, out, err)


def test_file_that_is_a_directory_named_json(tmp_path: Path) -> None:
    """A directory called ``x.json`` with one design inside is expanded, not read as a file."""
    folder = tmp_path / "x.json"
    folder.mkdir()
    (folder / "design.json").write_text(_example_text(), encoding="utf-8")
    code, out, err = run_main(["check", "--no-simulate", "--format", "json", str(folder)])
    assert_outcome([], {"exit": 0, "contains": [], "note": "directory"}, code, out, err)


# ------------------------------------------------------------------ a handful through a subprocess

SUBPROCESS_CASES = [
    "alpha-refused-import-os-system",
    "alpha-refused-unicode-math-bold-t",
    "alpha-leading-minus-option-like",
    "lone-surrogate-in-name",
    "xml-specials-in-name-junit",
    "control-chars-in-name-github",
    "latin1-byte-in-name",
    "utf8-bom-accepted",
    "deep-object-nesting",
    "alpha-unbounded-sin-t-squared",
    "one-agent-with-state",
]


def run_subprocess(argv: list[str], expect: dict[str, Any], *, timeout: float = 60) -> None:
    """Run the CLI as a user does; a timeout is a failure (a hang), never a blocked suite."""
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "ppc_verify", *argv], capture_output=True, timeout=timeout, cwd=ROOT
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"no answer within {timeout} s (a hang): {expect['note']}")
    out = proc.stdout.decode("utf-8", "replace")
    err = proc.stderr.decode("utf-8", "replace")
    assert "Traceback" not in err, err
    assert_outcome(argv, expect, proc.returncode, out, err)


@pytest.mark.parametrize("name", SUBPROCESS_CASES)
def test_case_by_subprocess(name: str) -> None:
    """The same cases as a user runs them: no traceback on stderr, the expected exit code."""
    argv, expect = case_argv(CORPUS / name)
    if "xfail" in expect:
        pytest.xfail(expect["xfail"])
    run_subprocess(argv, expect)


def test_ten_megabyte_file_by_subprocess(tmp_path: Path) -> None:
    path = tmp_path / "big.json"
    text = _example_text()
    path.write_bytes(text[:-2].encode() + b" " * 10_000_000 + text[-2:].encode())
    proc = subprocess.run(
        [sys.executable, "-m", "ppc_verify", "check", "--no-simulate", str(path)],
        capture_output=True,
        timeout=60,
        cwd=ROOT,
    )
    assert "Traceback" not in proc.stderr.decode("utf-8", "replace")
    assert proc.returncode == 2
    assert b"bytes" in proc.stdout + proc.stderr


def test_several_files_worst_outcome_wins() -> None:
    """docs/report-format.md on several files: one report each, in order; invalid input dominates a failure."""
    passing = str(COMPATIBLE)
    failing = str(CORPUS / "all-graphs-empty" / "design.json")
    invalid = str(CORPUS / "nan-rate" / "design.json")
    for files, expected in (
        ([passing, failing], 1),
        ([failing, invalid, passing], 2),
        ([passing, passing], 0),
    ):
        code, out, err = run_main(["check", "--no-simulate", "--format", "json", *files])
        assert "Traceback" not in out + err
        assert code == expected, (files, code)
        reports = json.loads(out)
        reports = reports if isinstance(reports, list) else [reports]
        assert [r["file"] for r in reports] == list(dict.fromkeys(files))
