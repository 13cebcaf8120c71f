"""Checking many design files: one report at a time, in input order, in parallel with ``jobs``.

:func:`check_inputs` is a generator, so a caller can show each result as soon as it and every
result before it are known, and can stop early (Ctrl-C) keeping what finished. With
``jobs > 1`` the designs run in worker processes; a result that arrives before an earlier
one waits in its future until its turn. Never prints.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator, Sequence
from functools import partial
from typing import TYPE_CHECKING

from .._check_report import CheckReport
from .._errors import InputError
from ._check import CheckOptions, check_path, error_report
from ._inputs import InputItem

if TYPE_CHECKING:
    from concurrent.futures import Future, ProcessPoolExecutor

# concurrent.futures (and multiprocessing) load only when designs run in worker processes

__all__ = ["check_inputs", "invalid_input_report"]


def invalid_input_report(item: InputItem) -> CheckReport:
    """The ``error`` report of an input that names no readable design (exit code 2)."""
    return error_report(item.path, InputError(item.problem or "cannot be read"))


def _check_in_worker(path: str, options: CheckOptions) -> CheckReport:
    """What a worker process runs: picklable by name, and it looks `check_path` up when it runs
    (so a worker forked from a patched parent runs the patched function)."""
    return check_path(path, options=options)


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops them (no traceback from each worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def check_inputs(items: Sequence[InputItem], options: CheckOptions | None = None) -> Iterator[CheckReport]:
    """Yield the report of each item of :func:`~ppc_verify.verdict._inputs.expand_inputs`, in order.

    An item with a problem becomes a report with verdict ``error``. Closing the generator
    (or an exception in the caller's loop, such as ``KeyboardInterrupt``) stops the workers.
    """
    options = options or CheckOptions()
    jobs = options.jobs
    work = partial(_check_in_worker, options=options)
    files = [item.path for item in items if item.ok]
    if jobs <= 1 or len(files) <= 1:
        for item in items:
            yield work(item.path) if item.ok else invalid_input_report(item)
        return
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=min(jobs, len(files)), initializer=_ignore_sigint)
    finished = False
    try:
        futures = iter([pool.submit(work, path) for path in files])
        for item in items:
            yield _result(next(futures), item.path) if item.ok else invalid_input_report(item)
        finished = True
    finally:
        if finished:
            pool.shutdown()
        else:
            _stop(pool)


def _result(future: Future[CheckReport], path: str) -> CheckReport:
    from concurrent.futures.process import BrokenProcessPool

    try:
        return future.result()
    except BrokenProcessPool:
        # fail closed: a design whose check did not finish is not a pass
        return error_report(path, InputError(
            "the worker process checking this file ended abruptly (out of memory, or killed); "
            "check it alone to see why"
        ))


def _stop(pool: ProcessPoolExecutor) -> None:
    """Shut the pool down now: queued work is cancelled and running workers are terminated."""
    # the executor has no public way to stop a running task; its process table is the one handle
    workers = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in workers:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            if process.is_alive():
                process.terminate()
    for process in workers:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            process.join(timeout=5)
