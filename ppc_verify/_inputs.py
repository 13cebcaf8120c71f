"""Which files ``check`` reads: files, directories (every ``*.json`` below, sorted, skipping
hidden folders such as ``.git`` and ``.venv``), globs."""

from __future__ import annotations

import fnmatch
import glob
from collections.abc import Sequence
from pathlib import Path

__all__ = ["expand_inputs"]

_GLOB_CHARS = set("*?[")


def _hidden(relative: Path) -> bool:
    """Inside a hidden folder (``.git``, ``.venv``) or a hidden file: not a design."""
    return any(part.startswith(".") for part in relative.parts)


def excluded(path: str, patterns: Sequence[str], root: Path | None = None) -> bool:
    """Whether ``path`` (or a folder above it), relative to ``root``, matches one of the glob
    ``patterns`` (``*`` also crosses ``/``; ``designs/old`` excludes everything below it)."""
    if not patterns:
        return False
    resolved = Path(path).resolve()
    try:
        relative = resolved.relative_to((root or Path.cwd()).resolve())
    except ValueError:
        return False
    candidates = [relative.as_posix()] + [p.as_posix() for p in relative.parents if str(p) != "."]
    return any(fnmatch.fnmatchcase(c, pattern.rstrip("/")) for c in candidates for pattern in patterns)


def expand_inputs(
    arguments: list[str], *, exclude: Sequence[str] = (), exclude_root: Path | None = None
) -> list[tuple[str, bool]]:
    """Expand command-line arguments into design files, in order, without duplicates.

    Each item is ``(path, True)`` for a file to check, or ``(argument, False)`` for a
    directory or glob that matched nothing (an input error, kept in its place). Files that a
    directory or glob expands to are dropped when they match ``exclude`` (relative to
    ``exclude_root``, default the working directory); files named explicitly are kept.
    """
    items: list[tuple[str, bool]] = []
    seen: set[str] = set()

    def add(path: str) -> None:
        key = str(Path(path).resolve())
        if key not in seen:
            seen.add(key)
            items.append((path, True))

    for argument in arguments:
        path = Path(argument)
        if path.is_dir():
            found = sorted(
                str(p) for p in path.rglob("*.json")
                if p.is_file() and not _hidden(p.relative_to(path))
                and not excluded(str(p), exclude, exclude_root)
            )
            if not found:
                items.append((argument, False))
            for item in found:
                add(item)
        elif _GLOB_CHARS & set(argument) and not path.exists():
            found = sorted(
                p for p in glob.glob(argument, recursive=True)
                if Path(p).is_file() and not excluded(p, exclude, exclude_root)
            )
            if not found:
                items.append((argument, False))
            for item in found:
                add(item)
        else:
            add(argument)
    return items
