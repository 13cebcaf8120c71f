"""Time budgets: a cooperative deadline and a SIGALRM-based interrupt for long library calls."""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import _GeneratorContextManager, contextmanager
from types import FrameType
from typing import Any

from ._errors import BudgetExceeded

__all__ = ["SYMBOLIC_BUDGET_SECONDS", "Deadline", "time_limit"]

SYMBOLIC_BUDGET_SECONDS = 10.0
"""The default time budget (seconds) of the rigorous engine: ᾱ of one performance function, F1 of a
design, ``check --budget`` / ``alpha --budget`` / ``report --budget``."""


class Deadline:
    """A point on the monotonic clock; ``seconds=None`` (or ``inf``) never expires."""

    __slots__ = ("_end", "seconds")

    def __init__(self, seconds: float | None = None) -> None:
        self.seconds = math.inf if seconds is None else float(seconds)
        if math.isnan(self.seconds):
            raise ValueError("the time budget must be a number, not NaN")
        self._end = time.monotonic() + self.seconds

    def remaining(self) -> float:
        """Seconds left (never negative; ``inf`` without a limit)."""
        return max(0.0, self._end - time.monotonic())

    def expired(self) -> bool:
        return time.monotonic() >= self._end

    def check(self, what: str = "") -> None:
        """Raise `BudgetExceeded` when the deadline has passed."""
        if self.expired():
            detail = f" ({what})" if what else ""
            raise BudgetExceeded(f"time budget of {self.seconds:g} s exhausted{detail}")

    def sub(self, seconds: float) -> Deadline:
        """A deadline at most ``seconds`` from now and never later than this one."""
        child = Deadline(None)
        child.seconds = seconds
        child._end = min(self._end, time.monotonic() + seconds)
        return child


# Absolute monotonic end of every `time_limit` currently active in the main thread, innermost last.
_ACTIVE: list[float] = []
# After a first alarm, keep re-raising at this interval: library code that swallows the first
# exception (``except Exception``) must not be able to run on unbounded.
_REARM_SECONDS = 0.05
# The frames of the context manager machinery around `time_limit`'s generator: an alarm that
# interrupts them is deferred (see the handler), never raised there.
_CONTEXT_MANAGER_CODES = (_GeneratorContextManager.__enter__.__code__, _GeneratorContextManager.__exit__.__code__)


def _in_finalizer(frame: FrameType | None) -> bool:
    """Whether the interrupted code runs inside ``__del__`` or a ``gc.callbacks`` function."""
    import gc

    callback_codes = {getattr(cb, "__code__", None) for cb in gc.callbacks}
    depth = 0
    while frame is not None and depth < 200:
        if frame.f_code.co_name == "__del__" or frame.f_code in callback_codes:
            return True
        frame = frame.f_back
        depth += 1
    return False


@contextmanager
def time_limit(seconds: float | None, what: str = "") -> Iterator[None]:
    """Interrupt the enclosed block with `BudgetExceeded` after ``seconds``.

    In the main thread this uses ``setitimer(ITIMER_REAL)``; nested limits never extend an outer
    one, and the previous handler and timer are restored on exit. If the alarm fired but the
    exception was swallowed by the code inside, `BudgetExceeded` is raised on exit, so a result
    computed after an interrupt is never trusted. Outside the main thread this does nothing: use
    a `Deadline` cooperatively there.
    """
    if seconds is None or math.isinf(seconds):
        yield
        return
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    now = time.monotonic()
    end = now + max(0.0, float(seconds))
    if _ACTIVE:
        end = min(end, _ACTIVE[-1])
    old_handler: Any = signal.getsignal(signal.SIGALRM)
    old_delay, old_interval = signal.getitimer(signal.ITIMER_REAL)
    foreign_end = now + old_delay if old_delay > 0 and not _ACTIVE else math.inf
    fired = False
    closing = False
    label = f" ({what})" if what else ""

    def handler(signum: int, frame: FrameType | None) -> None:
        nonlocal fired
        if closing:
            return
        if frame is not None and frame.f_code in own_codes:
            # The alarm came while this context manager itself runs (arming, or its exit):
            # an exception here would skip the clean-up and leave the timer armed. Try again
            # shortly: the body is interrupted then, or the exit (which raises, as the limit
            # has passed) has disarmed the timer.
            fired = True
            signal.setitimer(signal.ITIMER_REAL, _REARM_SECONDS)
            return
        if time.monotonic() >= foreign_end and callable(old_handler):
            # A timer that was armed before us (not one of ours) is due: let its owner act.
            old_handler(signum, frame)
            return
        if _in_finalizer(frame):
            # An exception raised in a finalizer or gc callback cannot propagate (Python prints
            # it as "Exception ignored"): try again as soon as that code has returned.
            signal.setitimer(signal.ITIMER_REAL, _REARM_SECONDS)
            return
        fired = True
        signal.setitimer(signal.ITIMER_REAL, _REARM_SECONDS)
        raise BudgetExceeded(f"time limit of {seconds:g} s exceeded{label}")

    own_codes = {sys._getframe().f_code, *_CONTEXT_MANAGER_CODES}
    depth = len(_ACTIVE)
    try:
        # armed inside the try: an alarm that comes before the body still runs the clean-up
        _ACTIVE.append(end)
        signal.signal(signal.SIGALRM, handler)
        delay = min(end, foreign_end) - time.monotonic()
        signal.setitimer(signal.ITIMER_REAL, max(delay, 1e-6))
        yield
    except (BudgetExceeded, GeneratorExit, KeyboardInterrupt):
        # GeneratorExit: the context manager itself is being closed (abandoned); never turn
        # that into a budget error, which Python would print as "Exception ignored".
        # KeyboardInterrupt: Ctrl-C stops the run (see docs/cli.md), it is not a budget verdict
        raise
    except BaseException as exc:
        if fired:
            # The interrupt was swallowed and turned into something else: report the cause.
            raise BudgetExceeded(f"time limit of {seconds:g} s exceeded{label}") from exc
        raise
    finally:
        closing = True
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old_handler)
        del _ACTIVE[depth:]
        left = time.monotonic()
        if _ACTIVE:
            # Re-arm the enclosing limit of ours (its handler is old_handler, restored above).
            signal.setitimer(signal.ITIMER_REAL, max(_ACTIVE[-1] - left, 1e-6))
        elif old_delay > 0:
            signal.setitimer(signal.ITIMER_REAL, max(foreign_end - left, 1e-6), old_interval)
    if fired:
        raise BudgetExceeded(f"time limit of {seconds:g} s exceeded{label}")
