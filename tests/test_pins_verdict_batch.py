"""Pins of checking many designs through the verdict's face (`ppc_verify.verdict.check_inputs`):
in turn in this process with one job or one file, in worker processes (which leave Ctrl-C to the
parent) with ``jobs > 1``, reports in input order with the invalid inputs in their place, a worker
that dies is an ``error`` report of its file (fail closed), and closing the generator early stops
the workers (docs/cli.md, 'Inputs: files, directories, globs': ``--jobs``, Ctrl-C).

The designs' prover (``CheckOptions.prover``, called where the design is checked) reports the
facts of the process it runs in: its id and its SIGINT handler."""

from __future__ import annotations

import json
import os
import signal
import time
from collections.abc import Generator, Iterator, Mapping
from pathlib import Path
from typing import Any, cast

import pytest

import ppc_verify as pv
from ppc_verify.verdict import CheckOptions, InputItem, check_inputs
from tests.test_pins_verdict import _data  # the two-agent compatible design

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="the workers are forked (POSIX)")

PARENT = os.getpid()
_PIDS = "PPC_TEST_PID_DIR"


def _facts(design: pv.Design, *, horizon: float, budget_seconds: float) -> Mapping[str, Any]:
    """A prover that proves nothing and says where it ran; ``die`` ends a worker abruptly and
    ``slow`` writes its process id and sleeps, ``nap`` sleeps half a second (all only in a
    worker: never this process)."""
    if os.getpid() != PARENT and design.name == "die":
        os._exit(3)
    if os.getpid() != PARENT and design.name == "nap":
        time.sleep(0.5)
    if os.getpid() != PARENT and design.name == "slow":
        Path(os.environ[_PIDS], f"{os.getpid()}").write_text("", encoding="utf-8")
        time.sleep(60)
    return {"status": "undecided", "horizon": horizon, "margins": None, "pid": os.getpid(),
            "sigint_ignored": signal.getsignal(signal.SIGINT) == signal.SIG_IGN}


def _files(tmp_path: Path, *names: str) -> list[InputItem]:
    items = []
    for name in names:
        path = tmp_path / f"{name}.json"
        if not path.exists():
            path.write_text(json.dumps(_data(name=name)), encoding="utf-8")
        items.append(InputItem(str(path)))
    return items


def _options(jobs: int) -> CheckOptions:
    return CheckOptions(simulate=False, prove=True, prover=_facts, jobs=jobs)


def _pid(report: pv.CheckReport) -> Any:
    assert report.proof is not None
    return report.proof["pid"]


def test_one_job_or_one_file_runs_here_in_input_order(tmp_path: Path) -> None:
    a, b = _files(tmp_path, "a", "b")
    bad = InputItem(str(tmp_path / "none.json"), "no design file matches 'x'")
    reports = list(check_inputs([b, bad, a], _options(jobs=1)))
    assert [(r.file, r.name, r.verdict) for r in reports] == [
        (b.path, "b", "fail"), (bad.path, "", "error"), (a.path, "a", "fail")]
    assert reports[1].failures == ["no design file matches 'x'"]
    assert [_pid(r) for r in (reports[0], reports[2])] == [PARENT, PARENT]
    # more jobs than files to check: still here (one file, and an invalid input)
    alone = list(check_inputs([bad, a], _options(jobs=4)))
    assert [r.verdict for r in alone] == ["error", "fail"] and _pid(alone[1]) == PARENT
    # no options: CheckOptions() (simulated, no proof asked)
    assert next(iter(check_inputs([bad]))).failures == ["no design file matches 'x'"]


@pytest.fixture
def ctrl_c_handled() -> Iterator[None]:
    """Python's own SIGINT handler here while the test runs (a process started in the background
    inherits SIGINT ignored, and so would its workers, whatever the pool does)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.usefixtures("ctrl_c_handled")
def test_jobs_run_in_workers_that_ignore_ctrl_c_and_keep_the_input_order(tmp_path: Path) -> None:
    a, b, c = _files(tmp_path, "a", "b", "c")
    bad = InputItem(str(tmp_path / "none.json"), "cannot read folder x")
    reports = list(check_inputs([c, bad, a, b], _options(jobs=2)))
    assert [(r.file, r.name, r.verdict) for r in reports] == [
        (c.path, "c", "fail"), (bad.path, "", "error"), (a.path, "a", "fail"), (b.path, "b", "fail")]
    assert reports[1].failures == ["cannot read folder x"]
    workers = {_pid(r) for r in reports if r.proof is not None}
    assert PARENT not in workers and 1 <= len(workers) <= 2
    assert all(r.proof["sigint_ignored"] is True for r in reports if r.proof is not None)
    # the same designs in this process: the same verdicts, and SIGINT is still handled here
    here = list(check_inputs([c, bad, a, b], _options(jobs=1)))
    assert [r.failures for r in here] == [r.failures for r in reports]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert all(r.proof["sigint_ignored"] is False for r in here if r.proof is not None)


def test_a_worker_that_dies_is_an_error_report_of_its_file(tmp_path: Path) -> None:
    die, a = _files(tmp_path, "die", "a")
    reports = list(check_inputs([die, a], _options(jobs=2)))
    assert [r.file for r in reports] == [die.path, a.path]
    dead = reports[0]
    assert dead.verdict == "error"
    assert dead.failures == ["the worker process checking this file ended abruptly (out of memory, or killed); "
                             "check it alone to see why"]
    # a broken pool fails every design still in it: never a pass
    assert reports[1].verdict in ("error", "fail")


def test_closing_early_stops_the_running_workers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pids = tmp_path / "pids"
    pids.mkdir()
    monkeypatch.setenv(_PIDS, str(pids))
    items = _files(tmp_path, "a", "slow", "slow")
    results = cast("Generator[pv.CheckReport, None, None]", check_inputs(items, _options(jobs=2)))  # a generator
    first = next(results)
    assert first.name == "a" and _pid(first) != PARENT
    deadline = time.monotonic() + 60
    while not list(pids.iterdir()) and time.monotonic() < deadline:
        time.sleep(0.05)
    started = [int(p.name) for p in pids.iterdir()]
    assert started
    start = time.monotonic()
    results.close()   # as Ctrl-C in the caller's loop does
    assert time.monotonic() - start < 30   # not waiting for the minute the workers sleep
    for pid in started:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)   # terminated and reaped, not left sleeping for a minute


def test_no_more_workers_than_jobs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(os, "cpu_count", lambda: 8)   # a pool of the default size would have 8
    reports = list(check_inputs(_files(tmp_path, "nap", "nap", "nap", "nap"), _options(jobs=2)))
    assert [r.name for r in reports] == ["nap"] * 4
    assert len({_pid(r) for r in reports}) <= 2 and PARENT not in {_pid(r) for r in reports}
