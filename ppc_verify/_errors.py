"""Exceptions raised by ppc-verify: one package base class, subclasses of builtins."""

from __future__ import annotations

from dataclasses import dataclass


def shown_name(name: str) -> str:
    """A user-chosen name (a graph's) for a one-line message: as written when it is printable,
    else quoted with its escapes (a name may hold a newline)."""
    return name if name and name.isprintable() else repr(name)


def key_path(parent: str, key: str) -> str:
    """The JSON path of ``parent[key]``: ``graphs.G1``, or ``graphs["a\\nb"]`` for a key that
    is not printable or holds a dot or bracket."""
    import json

    plain = key.isprintable() and key and not any(c in key for c in '.[]"')
    if not parent:
        return key if plain else f"[{json.dumps(key)}]"
    return f"{parent}.{key}" if plain else f"{parent}[{json.dumps(key)}]"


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


class BudgetExceeded(PPCVerifyError, TimeoutError):
    """Symbolic or numerical work ran out of its time or size budget."""
