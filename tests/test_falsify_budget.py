"""`falsify` on a slow machine, interrupted, and its ``-o`` file.

A slow machine is a clock that runs fast: every ``time.monotonic()`` call advances it by a fixed
tick, so how much "time" a search takes depends only on the work it does (the numpy integrator,
``PPC_VERIFY_NUMBA=0``, whose calls are deterministic), never on the machine running the test.

White-box test: it replaces `falsification._search.evaluate_population` (the search looks it up
in its own module) to interrupt a generation, and calls `_search.search_budget`.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import pytest

import ppc_verify as pv
from ppc_verify.cli import main
from ppc_verify.falsification import FalsifyStatus, RunKind, SearchInterrupted, StopReason, _search
from ppc_verify.falsification._search import search_budget

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
TICK = 0.05
"""Seconds the slow clock advances per reading: a batch of 16 runs of the paper's design reads it
about 2,000 times (≈ 100 s), ten times the default budget of 10 s."""


@pytest.fixture
def slow_machine(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The numpy integrator and a clock that advances `TICK` per reading; yields the count."""
    monkeypatch.setenv("PPC_VERIFY_NUMBA", "0")
    readings = [0]

    def monotonic() -> float:
        readings[0] += 1
        return 1000.0 + TICK * readings[0]

    monkeypatch.setattr(time, "monotonic", monotonic)
    return readings


def compatible_file(tmp_path: Path) -> Path:
    """The paper's design with compatible funnels (ρ_y at rate 1): no counterexample."""
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["simulation"] = {"horizon": 1}
    data["performance"]["y"]["rate"] = 1
    data["alpha_bar"] = {"y": 1, "z": 0.8}
    path = tmp_path / "compatible.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_the_budget_rule() -> None:
    assert search_budget(None, None) == 10.0
    assert search_budget(None, 32) == float("inf")
    assert search_budget(5.0, 32) == 5.0 and search_budget(5.0, None) == 5.0


def test_max_sims_runs_to_the_count_on_a_slow_machine(slow_machine: list[int]) -> None:
    design = pv.load_design(EXAMPLE)
    result = pv.falsify(design, max_sims=32, seed=0)
    assert slow_machine[0] * TICK > 2 * 10.0   # the search took far longer than the default 10 s of this clock
    assert result.counts[RunKind.ERROR] == 0   # no run was cut short by a time limit
    assert result.status is FalsifyStatus.COUNTEREXAMPLE and result.simulations == 32
    # the same search as on an unhurried clock: same first counterexample
    fast = pv.falsify(design, max_sims=32, seed=0, budget=1e6)
    assert result.counterexamples[0].x == fast.counterexamples[0].x


def test_an_explicit_budget_still_bounds_a_max_sims_search(slow_machine: list[int]) -> None:
    result = pv.falsify(pv.load_design(EXAMPLE), max_sims=64, seed=0, budget=10)
    assert result.counts[RunKind.ERROR] > 0 or result.stopped is StopReason.BUDGET
    assert result.status is not FalsifyStatus.COUNTEREXAMPLE


def _documented_falsify_commands() -> list[tuple[str, list[str], int]]:
    """Every ``$ ppc-verify falsify ... # exit N`` line of the README and docs/falsify.md."""
    found: list[tuple[str, list[str], int]] = []
    for doc in ("README.md", "docs/falsify.md", "docs/cli.md"):
        for line in (ROOT / doc).read_text(encoding="utf-8").splitlines():
            match = re.match(r"\s*\$ ppc-verify (falsify [^#]*)#\s*exit (\d)\s*$", line)
            if match and all(match.group(1).split() != argv for _, argv, _ in found):
                found.append((doc, match.group(1).split(), int(match.group(2))))
    return found


def test_documented_falsify_examples_give_their_exit_code_on_a_slow_machine(
    slow_machine: list[int], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
) -> None:
    commands = _documented_falsify_commands()
    assert any(doc == "README.md" for doc, _, _ in commands), "the README's falsify example is gone"
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    for doc, argv, code in commands:
        assert main(argv) == code, f"{doc}: ppc-verify {' '.join(argv)}"
        capsys.readouterr()


def test_cli_max_sims_without_budget_is_exit_1_on_a_slow_machine(
    slow_machine: list[int], tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "ce.json"
    assert main(["falsify", str(EXAMPLE), "--max-sims", "32", "-o", str(out), "--format", "json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "counterexample" and data["counts"]["error"] == 0
    assert pv.load_design(out).initial_state is not None
    # with --budget the time limit holds again, and the verdict is the machine's
    assert main(["falsify", str(EXAMPLE), "--max-sims", "32", "--budget", "10", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["counts"]["error"] > 0


def test_help_states_the_rule(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["falsify", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "none with --max-sims" in text and "same result on every machine" in text


# ---------------------------------------------------------------------------------------------
# -o when nothing is found


def test_output_without_a_counterexample_is_said_and_a_stale_file_removed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    design = compatible_file(tmp_path)
    out = tmp_path / "ce.json"
    out.write_text("a counterexample of an earlier run\n", encoding="utf-8")
    argv = ["falsify", str(design), "--max-sims", "4", "--population", "4", "--region", "0.2", "-o", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert f"no counterexample, {out} not written (the file of an earlier run was removed)" in err
    assert not out.exists()
    assert main(argv) == 0
    assert f"no counterexample, {out} not written\n" in capsys.readouterr().err


def test_output_over_the_input_design_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    design = compatible_file(tmp_path)
    before = design.read_bytes()
    assert main(["falsify", str(design), "--max-sims", "4", "-o", str(design)]) == 2
    assert "input designs" in capsys.readouterr().err and design.read_bytes() == before


# ---------------------------------------------------------------------------------------------
# Ctrl-C


@pytest.fixture
def interrupt_second_generation(monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C arrives while the second generation is being simulated."""
    real = _search.evaluate_population  # type: ignore[attr-defined]
    calls = [0]

    def evaluate(*args: object, **kwargs: object) -> object:
        calls[0] += 1
        if calls[0] == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(_search, "evaluate_population", evaluate)


@pytest.mark.usefixtures("interrupt_second_generation")
def test_interrupted_search_raises_with_the_result_so_far(tmp_path: Path) -> None:
    design = pv.load_design(compatible_file(tmp_path))
    with pytest.raises(KeyboardInterrupt) as caught:
        pv.falsify(design, max_sims=40, population=4, region=0.2, seed=0)
    assert isinstance(caught.value, SearchInterrupted)
    result = caught.value.result
    assert result.stopped is StopReason.INTERRUPTED and result.simulations == 4
    assert sum(result.counts.values()) == 4 and len(result.history) == 1


@pytest.mark.usefixtures("interrupt_second_generation")
@pytest.mark.parametrize("fmt", ["json", "text"])
def test_interrupted_cli_prints_the_result_so_far(
    fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    design = compatible_file(tmp_path)
    code = main(["falsify", str(design), "--max-sims", "40", "--population", "4", "--region", "0.2",
                 "--format", fmt])
    captured = capsys.readouterr()
    assert code == 130 and captured.err.endswith("ppc-verify falsify: interrupted\n")
    if fmt == "json":
        data = json.loads(captured.out)
        assert data["stopped"] == "interrupted" and data["simulations"] == 4
    else:
        assert "after 4 simulations" in captured.out and "stopped: interrupted" in captured.out


@pytest.mark.usefixtures("interrupt_second_generation")
def test_interrupted_after_a_counterexample_still_writes_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ce.json"
    code = main(["falsify", str(EXAMPLE), "--max-sims", "64", "--population", "8", "--all", "-o", str(out),
                 "--format", "json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 130 and data["stopped"] == "interrupted" and data["status"] == "counterexample"
    assert data["simulations"] == 8 and len(data["counterexamples"]) == data["counts"]["counterexample"]
    assert pv.load_design(out).initial_state is not None


def _sigint_handler() -> object:
    import signal

    return signal.getsignal(signal.SIGINT)


def test_pool_workers_leave_ctrl_c_to_the_search() -> None:
    """Ctrl-C goes to the whole process group: a pool worker ignores it (else each prints a
    traceback), the search in the main process stops and reports."""
    import signal

    from ppc_verify.falsification import open_executor

    with open_executor(2) as (pool, _):
        assert pool.submit(_sigint_handler).result(timeout=120) == signal.SIG_IGN


@pytest.mark.usefixtures("interrupt_second_generation")
def test_interrupted_find_region_prints_the_probes_that_finished(capsys: pytest.CaptureFixture[str]) -> None:
    """The first probe (c = 0.999, one generation of 8) finds a violation; Ctrl-C comes in the
    second probe's first generation, before it found anything."""
    code = main(["falsify", str(EXAMPLE), "--find-region", "--max-sims", "8", "--population", "8",
                 "--format", "json"])
    captured = capsys.readouterr()
    assert code == 130 and captured.err.endswith("ppc-verify falsify: interrupted\n")
    data = json.loads(captured.out)
    assert [p["region"] for p in data["probes"]] == [0.999] and data["probes"][0]["status"] != "none-found"
    assert data["safe_region"] is None and data["violation_above"] is not None and data["simulations"] == 8
