"""Exceptions raised by ppc-verify: one package base class, subclasses of builtins."""

from __future__ import annotations

from dataclasses import dataclass


class PPCVerifyError(Exception):
    """Base class of every exception raised on purpose by ppc-verify."""


@dataclass(frozen=True)
class Problem:
    """One problem with the input, located by its JSON path (``performance.z.expr``)."""

    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


class InputError(PPCVerifyError, ValueError):
    """Invalid input (unreadable file, schema violation, refused expression): exit code 2.

    Carries every problem found, each with the JSON path it concerns.
    """

    def __init__(self, problems: list[Problem] | Problem | str, path: str = "") -> None:
        if isinstance(problems, str):
            problems = [Problem(path, problems)]
        elif isinstance(problems, Problem):
            problems = [problems]
        self.problems: list[Problem] = list(problems)
        super().__init__("; ".join(str(p) for p in self.problems))


class ExpressionError(InputError):
    """A performance expression was refused (not on the allow-list, too large, malformed)."""


class OutputError(PPCVerifyError, OSError):
    """An output cannot be written (a missing folder, a full disk, a closed standard output):
    exit code 2, with one line naming the output and the reason."""


class BudgetExceeded(PPCVerifyError, TimeoutError):
    """Symbolic or numerical work ran out of its time or size budget."""
