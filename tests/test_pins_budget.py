"""Time limits leave nothing armed: after `time_limit` returns or raises, the process's
``ITIMER_REAL`` is off and the previous ``SIGALRM`` handler is back, even when the alarm comes
before the body runs (a limit of 0 s: the alarm is due at once, while the context manager is
still arming it)."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from ppc_verify import BudgetExceeded
from ppc_verify.bounds import time_limit
from ppc_verify.verdict import check_file

LATE = Path(__file__).resolve().parent / "cases" / "pass-f1-fails-later-warning" / "design.json"


def _nothing_armed(handler: object) -> None:
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert signal.getsignal(signal.SIGALRM) is handler


@pytest.mark.parametrize("seconds", [0.0, 1e-9, 1e-6, 1e-4])
def test_an_expired_limit_disarms_its_timer(seconds: float) -> None:
    before = signal.getsignal(signal.SIGALRM)
    for _ in range(300):
        try:
            with time_limit(seconds, "test"):
                sum(range(2000))
        except BudgetExceeded:
            pass
        _nothing_armed(before)


def test_nested_expired_limits_disarm_both() -> None:
    before = signal.getsignal(signal.SIGALRM)
    for _ in range(200):
        with pytest.raises(BudgetExceeded):
            with time_limit(1e-9, "outer"):
                try:
                    with time_limit(0.0, "inner"):
                        sum(range(2000))
                except BudgetExceeded:
                    pass
                sum(range(200_000))  # the outer limit is long past: it must still interrupt
        _nothing_armed(before)


def test_a_check_out_of_budget_leaves_the_next_computation_alone() -> None:
    """Was: the F1 alarm of a zero budget stayed armed and killed the next computation."""
    before = signal.getsignal(signal.SIGALRM)
    for _ in range(5):
        report = check_file(LATE, simulate=False, budget_seconds=1e-9)
        assert report.verdict == "fail"
        _nothing_armed(before)
    assert sum(range(10**6)) == 499999500000
