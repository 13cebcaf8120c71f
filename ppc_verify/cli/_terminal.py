"""Terminal conventions: colour, progress, quiet and verbose output (the CLI's side only).

- Colour (PASS/FAIL, ✓/✗) only on a terminal, never when ``NO_COLOR`` is set (non-empty),
  always when ``FORCE_COLOR`` is set (non-empty) and ``NO_COLOR`` is not; ``TERM=dumb`` turns it
  off. Machine formats (JSON, JUnit, SARIF, workflow commands) are never coloured.
- Progress goes to standard error, and only when standard error is a terminal, ``CI`` is not
  set and ``-q`` is not given (rich draws it; without rich there is none).
See docs/cli.md, "Terminal: colour, progress, -q and -v".
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import IO, Any

__all__ = ["Terminal", "colour_enabled", "colourize_report", "progress_enabled"]

_GREEN, _RED, _YELLOW, _BOLD, _RESET = "\x1b[32m", "\x1b[31m", "\x1b[33m", "\x1b[1m", "\x1b[0m"
_VERDICT_LINE = re.compile(r"^(\s*)(PASS|FAIL|INVALID INPUT|INVALID)(?=$|\s)")
_MARK = re.compile(r"^(\s*)(✓|✗|ok|XX)(\s)")


def _isatty(stream: IO[str] | Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def colour_enabled(stream: IO[str] | Any, environ: Mapping[str, str] | None = None) -> bool:
    """Whether to colour text written to ``stream`` (``NO_COLOR`` > ``FORCE_COLOR`` > a TTY)."""
    env = os.environ if environ is None else environ
    if env.get("NO_COLOR"):
        return False
    if env.get("FORCE_COLOR"):
        return True
    return env.get("TERM") != "dumb" and _isatty(stream)


def progress_enabled(stream: IO[str] | Any, *, quiet: bool, environ: Mapping[str, str] | None = None) -> bool:
    """Whether to draw progress on ``stream`` (a TTY, not under ``CI``, not ``-q``)."""
    env = os.environ if environ is None else environ
    return not quiet and not env.get("CI") and env.get("TERM") != "dumb" and _isatty(stream)


def colourize_report(text: str) -> str:
    """The text report with its verdict lines and marks coloured (ANSI escapes)."""
    colours = {"PASS": _GREEN, "FAIL": _RED, "INVALID INPUT": _YELLOW, "INVALID": _YELLOW, "✓": _GREEN, "ok": _GREEN,
               "✗": _RED, "XX": _RED}
    out = []
    for line in text.split("\n"):
        if line.startswith("::"):  # a workflow command: never touched
            out.append(line)
            continue
        line = _VERDICT_LINE.sub(lambda m: f"{m[1]}{_BOLD}{colours[m[2]]}{m[2]}{_RESET}", line)
        line = _MARK.sub(lambda m: f"{m[1]}{colours[m[2]]}{m[2]}{_RESET}{m[3]}", line)
        out.append(line)
    return "\n".join(out)


@dataclass
class Terminal:
    """What the CLI may do on this terminal: ``-q``, ``-v``, colour, progress."""

    quiet: bool = False
    verbose: bool = False
    colour: bool = False
    progress: bool = False
    stderr: IO[str] | Any = field(default_factory=lambda: sys.stderr)
    started: float = field(default_factory=time.monotonic)

    @classmethod
    def detect(cls, *, quiet: bool = False, verbose: bool = False) -> Terminal:
        return cls(quiet=quiet, verbose=verbose and not quiet, colour=colour_enabled(sys.stdout),
                   progress=progress_enabled(sys.stderr, quiet=quiet))

    def info(self, message: str) -> None:
        """A ``-v`` line on standard error."""
        if self.verbose:
            elapsed = time.monotonic() - self.started
            self.stderr.write(f"[{elapsed:7.2f} s] {message}\n")
            self.stderr.flush()

    @contextlib.contextmanager
    def bar(self, label: str, total: int) -> Iterator[Callable[[str], None]]:
        """A progress bar of ``total`` steps; the yielded function advances it by one."""
        progress = self._rich_progress()
        if progress is None or total < 2:
            yield lambda _description: None
            return
        with progress:
            task = progress.add_task(label, total=total)
            yield lambda description: progress.update(task, advance=1, description=f"{label} {description}")

    @contextlib.contextmanager
    def spinner(self, label: str) -> Iterator[None]:
        """An indeterminate progress line with the elapsed time (long simulation, synthesis)."""
        progress = self._rich_progress(spinner=True)
        if progress is None:
            yield
            return
        with progress:
            progress.add_task(label, total=None)
            yield

    def _rich_progress(self, *, spinner: bool = False) -> Any:
        if not self.progress:
            return None
        try:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                SpinnerColumn,
                TextColumn,
                TimeElapsedColumn,
            )
        except ImportError:
            return None
        console = Console(file=self.stderr, stderr=True)
        columns: list[Any] = [SpinnerColumn(), TextColumn("{task.description}")]
        if not spinner:
            columns += [BarColumn(), MofNCompleteColumn()]
        # standard output joins the live display only when it is the same terminal: text meant
        # for a redirected standard output must never end up on standard error
        return Progress(*columns, TimeElapsedColumn(), console=console, transient=True,
                        redirect_stdout=_isatty(sys.stdout), redirect_stderr=False)
