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
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path

from .._atomic import check_writable, write_text_atomic
from .._check_report import CheckReport
from .._errors import OutputError
from ..report import GitHubReporter, Reporter, reporter_named, summary_line

__all__ = [
    "EXIT_FAIL",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_PASS",
    "GuardedStderr",
    "emit_reports",
    "exit_code_of",
    "log_safe",
    "output_problem",
    "silence_stdout",
    "stdout_is_unicode",
    "write_stdout",
]

from ._streams import EXIT_FAIL as EXIT_FAIL
from ._streams import EXIT_INTERRUPTED as EXIT_INTERRUPTED
from ._streams import EXIT_INVALID as EXIT_INVALID
from ._streams import EXIT_PASS as EXIT_PASS
from ._streams import GuardedStderr as GuardedStderr
from ._streams import log_safe as log_safe
from ._streams import silence_stdout as silence_stdout
from ._streams import stdout_is_unicode as stdout_is_unicode
from ._streams import write_stdout as write_stdout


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
    extra: Sequence[tuple[str, str]] = (),
) -> tuple[list[CheckReport], bool, OutputError | None]:
    """Print each report as it arrives and write the whole-run outputs at the end.

    A format that streams (text, github) goes to standard output one design at a time. With
    ``output``, the file gets ``fmt`` at the end and the terminal the streamed text report; a
    whole-list format (json, junit) without ``output`` is printed at the end. ``extra`` are
    ``(format, file)`` pairs written at the end too (``--write``). Ctrl-C stops the run: what
    finished is still printed (and written), with the summary of the run. Standard output that
    cannot be written stops the printing, not the run: the files are still written. Returns the
    finished reports, whether the run was interrupted, and the standard output's error (to be
    reported once every file is written). ``text`` replaces the text reporter (``-q``; under
    the github format, the text between the annotations); ``decorate`` is applied to streamed
    text (colour on a terminal).
    """
    # ``ascii_only`` is about the terminal; a file written with ``output`` is UTF-8
    machine = reporter_named(fmt, ascii_only=ascii_only and not output)
    if text is not None and fmt == "text" and not output:
        machine = text
    elif text is not None and isinstance(machine, GitHubReporter) and not output:
        machine.text = text
    text_reporter = text or reporter_named("text", ascii_only=ascii_only)
    stream = text_reporter if output else (machine if machine.streams else None)
    show = decorate or (lambda chunk: chunk)
    commands = isinstance(stream, GitHubReporter)
    failed: list[OutputError] = []

    def emit(chunk: str) -> None:
        if failed:
            return
        try:
            write_stdout(chunk, workflow_commands=commands)
        except OutputError as exc:
            failed.append(exc)

    done: list[CheckReport] = []
    interrupted = False
    try:
        for report in reports:
            with _sigint_deferred():   # a result is counted exactly when it was printed
                if stream is not None:
                    emit(show(stream.render_item(report, len(done))))
                done.append(report)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        close = getattr(reports, "close", None)
        if close is not None:
            close()
    unchecked = total - len(done) if interrupted else 0
    if stream is not None:
        emit(show(stream.render_end(done, unchecked=unchecked)))
    if output:
        write_text_atomic(output, machine.render(done, unchecked=unchecked))
    elif stream is None:
        emit(machine.render(done, unchecked=unchecked))
        if interrupted:
            sys.stderr.write(summary_line(done, unchecked=unchecked) + "\n")
    for extra_fmt, path in extra:
        write_text_atomic(path, reporter_named(extra_fmt).render(done, unchecked=unchecked))
    return done, interrupted, (failed[0] if failed else None)
