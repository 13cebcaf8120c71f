"""Pins of the falsifier's local process pool through its face (`open_executor`): its description,
and that its workers leave Ctrl-C to the search (they ignore SIGINT, sent to the whole process
group), as docs/falsify.md's exit 130 needs: the search stops and reports what finished. And what
a search says while the batch integrator is compiled first (`simulation.prepare_batch_kernel`
replaced by one that reports a compilation), then after every generation."""

from __future__ import annotations

import math
import signal
from collections.abc import Callable
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify import simulation
from ppc_verify.design import design_from_data
from ppc_verify.falsification import Progress, falsify, open_executor
from tests.test_pins_falsify_search import _data  # the three-agent path design, ρ = 4.9 e^{−1.5t} + 0.1


def test_a_process_pool_is_described_and_its_workers_ignore_ctrl_c() -> None:
    with open_executor(2) as (pool, engine):
        assert engine == "local process pool of 2"
        assert pool.submit(signal.getsignal, signal.SIGINT).result(timeout=120) == signal.SIG_IGN
        assert pool.submit(divmod, 7, 2).result(timeout=120) == (3, 1)




def _design(**fields: Any) -> pv.Design:
    return design_from_data(_data(**fields))


def test_a_first_compilation_is_announced_and_kept_out_of_the_search(monkeypatch: pytest.MonkeyPatch) -> None:
    # docs/falsify.md 'Compilation': "falsify: compiling the batch integrator (first run after
    # install, about 20 s) …" through the progress callback (phase "compiling", that note), and
    # the result's compile_seconds. A kernel compiled in 1.5 s after an estimate of 20 s:
    calls: list[Any] = []

    def compile_first(design: pv.Design, notify: Callable[[float], None] | None = None) -> float:
        calls.append(notify)
        if notify is not None:
            notify(20.0)
        return 1.5

    monkeypatch.setattr(simulation, "prepare_batch_kernel", compile_first)
    seen: list[Progress] = []
    result = falsify(_design(), max_sims=4, population=2, region=0.5, progress=seen.append)
    assert seen[0] == Progress(0, "compiling", 0, math.inf, 0.0,
                               "compiling the batch integrator (first run after install, about 20 s) …")
    assert result.compile_seconds == 1.5 and result.to_json()["compile_seconds"] == 1.5
    # after it, one progress per generation: its index, phase, count and best robustness so far
    later = seen[1:]
    assert [(p.generation, p.phase, p.simulations) for p in later] == [(0, "start", 2), (1, "cma-0", 4)]
    assert [p.best_robustness for p in later] == [h["best_robustness"] for h in result.history]
    assert all(p.note is None and 0 < p.seconds for p in later) and later[0].seconds <= later[1].seconds
    # without a callback nothing is announced; the control objective does not batch: no compilation
    assert falsify(_design(), max_sims=2, population=2, region=0.5).compile_seconds == 1.5 and calls[-1] is None
    count = len(calls)
    control = falsify(_design(limits={"u_max": 100}), max_sims=2, population=2, region=0.5, objective="control")
    assert control.compile_seconds == 0.0 and len(calls) == count and "compile_seconds" not in control.to_json()
