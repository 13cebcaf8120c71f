"""Where the command line's output goes: standard output that fails cleanly, output files
checked before the work and written atomically, and check reports streamed as they finish.

Shared by every subcommand that prints or writes (see docs/cli.md, 'Output files').
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

from .._atomic import check_writable, write_text_atomic
from .._check_report import CheckReport
from .._errors import OutputError
from ..report import Reporter, reporter_named, summary_line

__all__ = [
    "EXIT_FAIL",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_PASS",
    "emit_reports",
    "exit_code_of",
    "output_problem",
    "silence_stdout",
    "stdout_is_unicode",
    "write_stdout",
]

EXIT_PASS, EXIT_FAIL, EXIT_INVALID = 0, 1, 2
EXIT_INTERRUPTED = 130
"""128 + SIGINT, what shells report for a program stopped by Ctrl-C."""


def write_stdout(text: str) -> None:
    """Write and flush; a closed pipe or a full device is an :class:`OutputError`."""
    try:
        try:
            sys.stdout.write(text)
        except UnicodeEncodeError:  # a terminal that is not UTF-8, or a file name that is not
            encoding = getattr(sys.stdout, "encoding", None) or "ascii"
            sys.stdout.write(text.encode(encoding, "backslashreplace").decode(encoding))
        sys.stdout.flush()
    except OSError as exc:
        reason = "it was closed" if isinstance(exc, BrokenPipeError) else (exc.strerror or str(exc))
        raise OutputError(f"cannot write to standard output: {reason}") from None


def silence_stdout() -> None:
    """After a failed write, point the real standard output at the null device, so that the
    interpreter's last flush at exit does not print a second error."""
    if sys.stdout is not sys.__stdout__ or sys.stdout is None:
        return
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def stdout_is_unicode() -> bool:
    encoding = (getattr(sys.stdout, "encoding", None) or "").lower()
    return "utf" in encoding


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return Path(a).resolve() == Path(b).resolve()


def output_problem(path: str, *, inputs: Iterable[str] = (), suffixes: Iterable[str] = ()) -> str | None:
    """Why the tool must not write ``path`` (one line), or ``None``: its folder must accept
    files, it must not be one of ``inputs`` (a report written over a design destroys it), and
    it must end in one of ``suffixes`` when they are given. Called before the long work."""
    wanted = [s.lower() for s in suffixes]
    if wanted and Path(path).suffix.lower() not in wanted:
        return f"{path}: the file name must end in {' or '.join(wanted)}"
    for design in inputs:
        if _same_file(path, design):
            return f"{path} is one of the input designs; writing it would destroy the design"
    return check_writable(path)


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold Ctrl-C back for the duration; it is raised right after.

    A Python-level handler that only records the signal, rather than a signal mask: a mask is
    per thread, and a process-directed SIGINT may be delivered to another thread (a process
    pool's manager), whose C handler would still make the main thread raise mid-print."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if pending:
            raise KeyboardInterrupt


def exit_code_of(reports: Iterable[CheckReport]) -> int:
    """2 if any input is invalid, else 1 if any design fails, else 0."""
    verdicts = {r.verdict for r in reports}
    if "error" in verdicts:
        return EXIT_INVALID
    return EXIT_FAIL if "fail" in verdicts else EXIT_PASS


def emit_reports(
    reports: Iterator[CheckReport],
    *,
    total: int,
    fmt: str,
    output: str | None = None,
    ascii_only: bool = False,
    text: Reporter | None = None,
    decorate: Callable[[str], str] | None = None,
) -> tuple[list[CheckReport], bool]:
    """Print each report as it arrives and write the whole-run outputs at the end.

    A format that streams (text, github) goes to standard output one design at a time. With
    ``output``, the file gets ``fmt`` at the end and the terminal the streamed text report; a
    whole-list format (json, junit) without ``output`` is printed at the end. Ctrl-C stops the
    run: what finished is still printed (and written), with the summary of the run. Returns
    the finished reports and whether the run was interrupted. ``text`` replaces the text
    reporter (``-q``); ``decorate`` is applied to streamed text (colour on a terminal).
    """
    # ``ascii_only`` is about the terminal; a file written with ``output`` is UTF-8
    machine = reporter_named(fmt, ascii_only=ascii_only and not output)
    if text is not None and fmt == "text" and not output:
        machine = text
    text_reporter = text or reporter_named("text", ascii_only=ascii_only)
    stream = text_reporter if output else (machine if machine.streams else None)
    show = decorate or (lambda chunk: chunk)
    done: list[CheckReport] = []
    interrupted = False
    try:
        for report in reports:
            with _sigint_deferred():   # a result is counted exactly when it was printed
                if stream is not None:
                    write_stdout(show(stream.render_item(report, len(done))))
                done.append(report)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        close = getattr(reports, "close", None)
        if close is not None:
            close()
    unchecked = total - len(done) if interrupted else 0
    if stream is not None:
        write_stdout(show(stream.render_end(done, unchecked=unchecked)))
    if output:
        write_text_atomic(output, machine.render(done, unchecked=unchecked))
    elif stream is None:
        write_stdout(machine.render(done, unchecked=unchecked))
        if interrupted:
            sys.stderr.write(summary_line(done, unchecked=unchecked) + "\n")
    return done, interrupted
