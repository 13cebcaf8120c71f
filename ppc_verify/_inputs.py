"""Which files ``check`` reads: files, directories (every ``*.json`` below, sorted, skipping
hidden folders such as ``.git`` and ``.venv``), globs."""

from __future__ import annotations

import glob
from pathlib import Path

__all__ = ["expand_inputs"]

_GLOB_CHARS = set("*?[")


def _hidden(relative: Path) -> bool:
    """Inside a hidden folder (``.git``, ``.venv``) or a hidden file: not a design."""
    return any(part.startswith(".") for part in relative.parts)


def expand_inputs(arguments: list[str]) -> list[tuple[str, bool]]:
    """Expand command-line arguments into design files, in order, without duplicates.

    Each item is ``(path, True)`` for a file to check, or ``(argument, False)`` for a
    directory or glob that matched nothing (an input error, kept in its place).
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
            )
            if not found:
                items.append((argument, False))
            for item in found:
                add(item)
        elif _GLOB_CHARS & set(argument) and not path.exists():
            found = sorted(p for p in glob.glob(argument, recursive=True) if Path(p).is_file())
            if not found:
                items.append((argument, False))
            for item in found:
                add(item)
        else:
            add(argument)
    return items
