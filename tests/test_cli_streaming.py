"""The CLI's standard output and its streaming: a closed or full stdout is one line and exit 2,
``check`` prints each design as it finishes (input order kept with ``--jobs``), and Ctrl-C keeps
what finished (exit 130) — tested with a real SIGINT.

White-box test: it replaces `verdict._batch.check_path` to watch the order of the workers.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ppc_verify.cli import main
from ppc_verify.verdict import expand_inputs

from .test_cli_robustness import EXAMPLE, ROOT, design, run, write

# -------------------------------------------------------------------------- standard output


class FailingStdout:
    def __init__(self, error: OSError) -> None:
        self.error = error
        self.encoding = "utf-8"

    def write(self, text: str) -> int:
        raise self.error

    def flush(self) -> None:
        raise self.error


@pytest.mark.parametrize(("error", "reason"), [
    (OSError(errno.ENOSPC, "No space left on device"), "No space left on device"),
    (BrokenPipeError(errno.EPIPE, "Broken pipe"), "it was closed"),
])
def test_stdout_that_cannot_be_written_is_exit_2(
    error: OSError, reason: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(sys, "stdout", FailingStdout(error))
    code = main(["check", "--no-simulate", str(EXAMPLE)])
    assert code == 2     # a pass that was never shown is not a pass
    assert capsys.readouterr().err == f"ppc-verify check: cannot write to standard output: {reason}\n"


@pytest.mark.parametrize("command", [
    ["check", "--no-simulate", str(EXAMPLE)],
    ["check", "--no-simulate", "--format", "json", str(EXAMPLE)],
    ["schema", "design"],
    ["alpha", "4.9*exp(-1.5*t) + 0.1"],
])
def test_stdout_on_a_full_device_is_one_line_and_exit_2(command: list[str]) -> None:
    with open("/dev/full", "w") as full:
        result = subprocess.run(
            [sys.executable, "-m", "ppc_verify", *command], stdout=full, stderr=subprocess.PIPE,
            text=True, timeout=120, check=False, cwd=ROOT,
        )
    assert result.returncode == 2
    assert result.stderr == (
        f"ppc-verify {command[0]}: cannot write to standard output: No space left on device\n"
    )


# ------------------------------------------------------------------------- streaming and Ctrl-C


def test_check_prints_each_design_before_checking_the_next(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from ppc_verify.verdict import _batch

    files = [str(write(tmp_path / f"d{k}.json", design(f"d{k}"))) for k in range(3)]
    events: list[str] = []
    real_check = _batch.check_path

    def recording_check(path: str, **kwargs: Any) -> Any:
        events.append(f"check {Path(path).stem}")
        return real_check(path, **kwargs)

    class RecordingStdout:
        encoding = "utf-8"

        def write(self, text: str) -> int:
            events.extend(f"print {line.split()[0]}" for line in text.splitlines() if line.startswith("d"))
            events.extend("print summary" for line in text.splitlines() if line.startswith("3 designs"))
            return len(text)

        def flush(self) -> None:
            pass

    monkeypatch.setattr(_batch, "check_path", recording_check)
    monkeypatch.setattr(sys, "stdout", RecordingStdout())
    assert main(["check", "--no-simulate", *files]) == 0
    assert events == [
        "check d0", "print d0", "check d1", "print d1", "check d2", "print d2", "print summary",
    ]


def test_streamed_text_equals_the_whole_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from ppc_verify.report import reporter_named
    from ppc_verify.verdict import CheckOptions, check_files

    files = [str(write(tmp_path / "a.json", design("a"))), str(write(tmp_path / "b.json", design("b", h3=3))),
             str(tmp_path / "missing.json")]
    reports = check_files(files, CheckOptions(simulate=False))
    for fmt in ("text", "github"):
        code, out, _ = run(["check", "--no-simulate", "--format", fmt, "--ascii", *files], capsys)
        assert code == 2 and out == reporter_named(fmt, ascii_only=True).render(reports)
    assert out.index("::error file=" + files[1]) < out.index("b  [" + files[1])


def test_jobs_keep_the_input_order_although_the_first_design_finishes_last(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The first design waits (in its worker) until every other one has finished."""
    from ppc_verify.verdict import CheckOptions, _batch, check_inputs

    files = [str(write(tmp_path / f"d{k}.json", design(f"d{k}"))) for k in range(4)]
    finished = tmp_path / "finished.log"
    real_check = _batch.check_path

    def ordered_check(path: str, **kwargs: Any) -> Any:
        import time

        if path == files[0]:
            for _ in range(600):     # at most 60 s, then the test fails on the order below
                done = finished.read_text().split() if finished.exists() else []
                if len(done) == len(files) - 1:
                    break
                time.sleep(0.1)
        report = real_check(path, **kwargs)
        with open(finished, "a") as log:
            log.write(Path(path).stem + "\n")
        return report

    monkeypatch.setattr(_batch, "check_path", ordered_check)   # the forked workers inherit it
    reports = list(check_inputs(expand_inputs(files), CheckOptions(simulate=False, jobs=2)))
    assert [r.name for r in reports] == ["d0", "d1", "d2", "d3"]
    assert finished.read_text().split() == ["d1", "d2", "d3", "d0"]


def _interrupted_run(tmp_path: Path, extra: list[str], count: int = 300) -> tuple[int, str, str]:
    folder = tmp_path / "many"
    for k in range(count):
        write(folder / f"d{k:03d}.json", design(f"d{k:03d}"))
    with subprocess.Popen(
        [sys.executable, "-m", "ppc_verify", "check", "--no-simulate", "--ascii", *extra, str(folder)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    ) as process:
        assert process.stdout is not None and process.stderr is not None
        seen = []
        for line in process.stdout:
            seen.append(line)
            if line.strip() == "PASS":
                break
        process.send_signal(signal.SIGINT)
        rest, err = process.stdout.read(), process.stderr.read()   # read() keeps what the loop read ahead
        return process.wait(timeout=120), "".join(seen) + rest, err


def test_ctrl_c_prints_what_finished_and_exits_130(tmp_path: Path) -> None:
    code, out, err = _interrupted_run(tmp_path, [])
    assert code == 130, err
    assert "Traceback" not in err and err.endswith("ppc-verify check: interrupted\n")
    finished = out.count("\n  PASS\n")
    summary = out.splitlines()[-1]
    assert 1 <= finished < 300
    noun = "design" if finished == 1 else "designs"
    interrupted = f"(interrupted: {300 - finished} not checked)"
    assert summary == f"{finished} {noun}: {finished} pass, 0 fail, 0 invalid {interrupted}"


def test_ctrl_c_with_jobs_and_an_output_file_keeps_the_finished_reports(tmp_path: Path) -> None:
    report = tmp_path / "report.json"
    code, out, err = _interrupted_run(tmp_path, ["--jobs", "2", "--format", "json", "--output", str(report)])
    assert code == 130 and "Traceback" not in err, err
    written = json.loads(report.read_text())[:-1]      # the last element marks the interruption
    assert 1 <= len(written) < 300 and all(r["verdict"] == "pass" for r in written)
    assert [r["name"] for r in written] == [f"d{k:03d}" for k in range(len(written))]
    assert out.count("\n  PASS\n") == len(written)
    assert f"(interrupted: {300 - len(written)} not checked)" in out.splitlines()[-1]


def test_ctrl_c_marks_junit_and_sarif_files_as_interrupted(tmp_path: Path) -> None:
    # a CI that reads only these files must not see a partial run as a complete pass
    junit, sarif = tmp_path / "report.xml", tmp_path / "report.sarif"
    code, out, err = _interrupted_run(tmp_path, ["--write", f"junit={junit}", "--write", f"sarif={sarif}"])
    assert code == 130 and "Traceback" not in err, err
    finished = out.count("\n  PASS\n")
    import xml.etree.ElementTree as ET

    suite = ET.parse(junit).getroot()
    cases = suite.findall("testcase")
    assert len(cases) == finished + 1 and suite.get("tests") == str(finished + 1)
    assert suite.get("errors") == "1" and suite.get("failures") == "0"
    error = cases[-1].find("error")
    assert cases[-1].get("name") == "(interrupted)" and error is not None
    assert error.get("message") == f"interrupted: {300 - finished} design(s) not checked"
    log = json.loads(sarif.read_text())
    invocation = log["runs"][0]["invocations"][0]
    assert invocation["executionSuccessful"] is False
    assert invocation["toolExecutionNotifications"][0]["message"]["text"] == error.get("message")


def test_a_complete_run_has_no_interruption_marks(tmp_path: Path) -> None:
    junit, sarif = tmp_path / "report.xml", tmp_path / "report.sarif"
    path = write(tmp_path / "d.json", design("d"))
    assert main(["check", "--no-simulate", "--write", f"junit={junit}", "--write", f"sarif={sarif}", str(path)]) == 0
    assert "(interrupted)" not in junit.read_text()
    assert "invocations" not in json.loads(sarif.read_text())["runs"][0]


def test_a_worker_that_dies_fails_its_design_closed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ppc_verify.verdict import CheckOptions, _batch, check_inputs

    files = [str(write(tmp_path / f"d{k}.json", design(f"d{k}"))) for k in range(3)]
    real_check = _batch.check_path

    def dying_check(path: str, **kwargs: Any) -> Any:
        if path == files[1]:
            os._exit(9)          # the worker is killed (out of memory, a signal)
        return real_check(path, **kwargs)

    monkeypatch.setattr(_batch, "check_path", dying_check)
    reports = list(check_inputs(expand_inputs(files), CheckOptions(simulate=False, jobs=2)))
    assert [r.file for r in reports] == files
    assert reports[1].verdict == "error" and "ended abruptly" in reports[1].errors[0].message
    assert all(r.verdict == "pass" or "ended abruptly" in r.errors[0].message for r in reports)


def test_ctrl_c_inside_a_time_limit_stays_ctrl_c() -> None:
    """A budget that expired (and whose interrupt some library swallowed) must not turn a later
    Ctrl-C into a budget verdict: the run stops instead of reporting the design."""
    import time

    from ppc_verify.bounds import time_limit

    with pytest.raises(KeyboardInterrupt):
        with time_limit(0.02):
            end = time.monotonic() + 5
            try:
                while time.monotonic() < end:
                    pass
            except Exception:  # noqa: BLE001 - library code that swallows everything
                pass
            raise KeyboardInterrupt


# ------------------------------------------------- closed standard streams, cut-off machine output


def _shell(command: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``command`` under bash (for ``>&-`` and ``2>&-``), with ``ppc-verify`` the module."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(["bash", "-c", command], capture_output=True, text=True, timeout=300, check=False,
                          cwd=cwd, env=env)


def test_closed_stdout_is_one_line_exit_2_and_the_files_are_still_written(tmp_path: Path) -> None:
    report, junit = tmp_path / "report.json", tmp_path / "report.xml"
    done = _shell(f"{sys.executable} -m ppc_verify check --no-simulate --format json --output {report} "
                  f"--write junit={junit} {EXAMPLE} >&-", tmp_path)
    assert done.returncode == 2
    assert done.stderr == "ppc-verify check: cannot write to standard output: it is closed\n"
    assert json.loads(report.read_text())["verdict"] == "pass"
    import xml.etree.ElementTree as ET

    assert ET.parse(junit).getroot().get("tests") == "1"


def test_closed_stderr_is_exit_2_with_the_report_printed(tmp_path: Path) -> None:
    done = _shell(f"{sys.executable} -m ppc_verify check -v --no-simulate {EXAMPLE} 2>&-", tmp_path)
    assert done.returncode == 2      # the -v lines asked for could not be written
    assert done.stdout.endswith("  PASS\n") and "Traceback" not in done.stdout
    done = _shell(f"{sys.executable} -m ppc_verify check --no-simulate {EXAMPLE} 2>&-", tmp_path)
    assert done.returncode == 0      # nothing was to be written there


def test_falsify_with_closed_stderr_is_not_a_counterexample(tmp_path: Path) -> None:
    compatible = ROOT / "examples" / "hou-cheng-2024-compatible.json"
    done = _shell(f"{sys.executable} -m ppc_verify falsify --max-sims 8 --format json {compatible} 2>&-", tmp_path)
    assert done.returncode == 2      # exit 1 would say "counterexample found"
    assert json.loads(done.stdout)["simulations"] >= 1


@pytest.mark.parametrize("fmt", ["json", "junit"])
def test_machine_output_cut_off_by_its_reader_is_exit_2(fmt: str, tmp_path: Path) -> None:
    folder = tmp_path / "many"
    for k in range(160):     # long file names: the JUnit document is over 64 kB too
        write(folder / f"d{k:03d}{'x' * 200}.json", design(f"d{k:03d}"))
    with subprocess.Popen(
        [sys.executable, "-m", "ppc_verify", "check", "--no-simulate", "--format", fmt, str(folder)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT,
    ) as process:      # `| head -c 100`: read 100 bytes of a document of 100s of kB, then close
        assert process.stdout is not None and process.stderr is not None
        head = process.stdout.read(100)
        process.stdout.close()
        err = process.stderr.read().decode()
        code = process.wait(timeout=300)
    assert len(head) == 100
    assert code == 2
    assert err == "ppc-verify check: cannot write to standard output: it was closed\n"


def _marker(reports: Any) -> dict[str, Any]:
    assert isinstance(reports, list)
    last: dict[str, Any] = reports[-1]
    return last


@pytest.mark.parametrize("how", ["write", "output"])
def test_ctrl_c_marks_the_json_report_as_interrupted(how: str, tmp_path: Path) -> None:
    report = tmp_path / "report.json"
    extra = ["--write", f"json={report}"] if how == "write" else ["--format", "json", "--output", str(report)]
    code, out, err = _interrupted_run(tmp_path, extra)
    assert code == 130 and "Traceback" not in err, err
    finished = out.count("\n  PASS\n")
    written = json.loads(report.read_text())
    assert isinstance(written, list) and len(written) == finished + 1     # always a list when interrupted
    assert all(r["verdict"] == "pass" for r in written[:-1])
    message = f"interrupted: {300 - finished} design(s) not checked"
    mark = _marker(written)
    assert mark["verdict"] == "error" and mark["name"] == "(interrupted)" and mark["file"] is None
    assert mark["errors"] == [{"path": "", "message": message}] and mark["failures"] == [message]
    from ppc_verify import CheckReport

    CheckReport.model_validate(mark)       # the mark is a report of the documented shape
