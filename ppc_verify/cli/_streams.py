"""Standard streams for the command line, cheap to import (no reporters, no core): the exit codes,
standard output that is written whole or fails cleanly and never carries a workflow command from user
data, and a standard error that never raises (docs/cli.md, 'Output files').
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
from typing import Any

from .._errors import OutputError

__all__ = [
    "EXIT_FAIL",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_PASS",
    "GuardedStderr",
    "log_safe",
    "silence_stdout",
    "stdout_is_unicode",
    "write_stdout",
]

EXIT_PASS, EXIT_FAIL, EXIT_INVALID = 0, 1, 2
EXIT_INTERRUPTED = 130
"""128 + SIGINT, what shells report for a program stopped by Ctrl-C."""


_COMMAND_LINE = re.compile(r"(?:^|(?<=\r))([ \t]*):(?=:)", re.MULTILINE)


def log_safe(text: str) -> str:
    """``text`` with the first colon of every line that starts with ``::`` (after blanks, which a
    GitHub runner skips) written ``\\x3a``, so that no output line can be read as a workflow
    command (``::stop-commands::``, a forged ``::error``)."""
    return _COMMAND_LINE.sub(lambda m: m[1] + "\\x3a", text)


def write_stdout(text: str, *, workflow_commands: bool = False) -> None:
    """Write and flush; a closed pipe, a full device or a closed standard output is an
    :class:`OutputError`. Lines that would start a workflow command are neutralized
    (:func:`log_safe`) unless the text is the ``github`` format's, whose commands are meant.

    The real standard output is written with :func:`os.write` until every byte is taken: a
    buffered write of a large document can end after one partial write to a pipe whose reader
    closed, and the cut-off document would pass unnoticed."""
    if not workflow_commands:
        text = log_safe(text)
    stream = sys.stdout
    if stream is None:
        raise OutputError("cannot write to standard output: it is closed")
    try:
        if not _write_descriptor(stream, text):
            try:
                stream.write(text)
            except UnicodeEncodeError:  # a terminal that is not UTF-8, or a file name that is not
                encoding = getattr(stream, "encoding", None) or "ascii"
                stream.write(text.encode(encoding, "backslashreplace").decode(encoding))
            stream.flush()
    except OSError as exc:
        reason = "it was closed" if isinstance(exc, BrokenPipeError) else (exc.strerror or str(exc))
        raise OutputError(f"cannot write to standard output: {reason}") from None


def _write_descriptor(stream: Any, text: str) -> bool:
    """Write ``text`` to the file descriptor of the process's own standard output; ``False``
    when ``stream`` is another object (a test's capture, a wrapper)."""
    if stream is not sys.__stdout__ or stream is None:
        return False
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return False
    stream.flush()
    encoding = getattr(stream, "encoding", None) or "utf-8"
    if os.linesep != "\n":
        text = text.replace("\n", os.linesep)
    try:
        data = text.encode(encoding)
    except UnicodeEncodeError:  # a terminal that is not UTF-8, or a file name that is not
        data = text.encode(encoding, "backslashreplace")
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]
    return True


class GuardedStderr:
    """Standard error that never raises: a closed stream (``2>&-``) or a failing one
    (``2>/dev/full``) records that a diagnostic was lost, so the command can exit 2. What it
    writes is :func:`log_safe` too (standard error ends up in a CI log as well)."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.failed = False

    def write(self, text: str) -> int:
        if self.stream is None:
            self.failed = self.failed or bool(text)
            return len(text)
        try:
            self.stream.write(log_safe(text))
        except (OSError, ValueError):
            self.failed = True
        return len(text)

    def flush(self) -> None:
        if self.stream is None:
            return
        try:
            self.stream.flush()
        except (OSError, ValueError):
            self.failed = True

    def isatty(self) -> bool:
        try:
            return self.stream is not None and bool(self.stream.isatty())
        except (AttributeError, OSError, ValueError):
            return False

    def __getattr__(self, name: str) -> Any:
        if self.stream is None:
            raise AttributeError(name)
        return getattr(self.stream, name)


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
