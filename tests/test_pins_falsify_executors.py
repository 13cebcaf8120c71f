"""Pins of the falsifier's local process pool through its face (`open_executor`): its description,
and that its workers leave Ctrl-C to the search (they ignore SIGINT, sent to the whole process
group), as docs/falsify.md's exit 130 needs: the search stops and reports what finished."""

from __future__ import annotations

import signal

from ppc_verify.falsification import open_executor


def test_a_process_pool_is_described_and_its_workers_ignore_ctrl_c() -> None:
    with open_executor(2) as (pool, engine):
        assert engine == "local process pool of 2"
        assert pool.submit(signal.getsignal, signal.SIGINT).result(timeout=120) == signal.SIG_IGN
        assert pool.submit(divmod, 7, 2).result(timeout=120) == (3, 1)
    # this process keeps its own handler
    assert signal.getsignal(signal.SIGINT) is not signal.SIG_IGN
