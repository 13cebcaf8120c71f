"""Which files ``check`` reads: files, directories (every design file below: ``*.json``,
``*.yaml``, ``*.yml``, ``*.toml``, sorted, skipping hidden folders such as ``.git`` and
``.venv``), globs.

Nothing is skipped silently: a folder that cannot be listed, an entry whose type cannot be
read and a dangling symbolic link become input errors in their sorted place, so that a gate
never passes because a failing design was out of its sight (see docs/cli.md, 'Inputs: files,
directories, globs').
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Literal

from ..design import DESIGN_SUFFIXES

__all__ = ["InputItem", "excluded", "expand_inputs"]

_GLOB_CHARS = frozenset("*?[")
_ABSENT = (errno.ENOENT, errno.ENOTDIR)


@dataclass(frozen=True)
class InputItem:
    """One place in the list of inputs: a design file to check, or why a path cannot be."""

    path: str
    problem: str | None = None

    @property
    def ok(self) -> bool:
        return self.problem is None


@dataclass(frozen=True)
class _Entry:
    name: str
    path: str
    kind: Literal["dir", "file", "special", "unreadable"]
    problem: str = ""

    @property
    def hidden(self) -> bool:
        return self.name.startswith(".")


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _is_glob(text: str) -> bool:
    return bool(_GLOB_CHARS & set(text))


def _link_target(path: str) -> str:
    try:
        return os.readlink(path)
    except OSError:
        return "(unknown)"


def _entry(directory: str, item: os.DirEntry[str]) -> _Entry:
    """Classify one directory entry; symbolic links are followed."""
    path = os.path.join(directory, item.name)
    try:
        if item.is_dir():
            return _Entry(item.name, path, "dir")
        if item.is_file():
            return _Entry(item.name, path, "file")
        if not item.is_symlink():
            return _Entry(item.name, path, "special", f"{path} is not a regular file")
        os.stat(path)
        return _Entry(item.name, path, "special", f"{path} links to something that is not a regular file")
    except OSError as exc:
        if not item.is_symlink():
            return _Entry(item.name, path, "unreadable", f"cannot read {path}: {_why(exc)}")
        why = "it is a loop of links" if exc.errno == errno.ELOOP else (
            f"its target {_link_target(path)} cannot be read ({_why(exc)})"
        )
        return _Entry(item.name, path, "unreadable", f"dangling symbolic link {path}: {why}")


class _Walker:
    """Lists folders, following links to folders once each (so a cycle of links ends), and
    collects every path it cannot read as an :class:`InputItem` with a problem."""

    def __init__(self) -> None:
        self.problems: list[InputItem] = []
        self._visited: set[tuple[int, int, int]] = set()

    def first_visit(self, directory: str, depth_left: int) -> bool:
        """Whether ``directory`` is entered for the first time with this much pattern left:
        a link back to an ancestor would otherwise make the walk endless."""
        try:
            st = os.stat(directory)
        except OSError:
            return True   # entries() reports it
        key = (st.st_dev, st.st_ino, depth_left)
        if key in self._visited:
            return False
        self._visited.add(key)
        return True

    def entries(self, directory: str) -> list[_Entry]:
        """The entries of ``directory``; ``[]`` when it does not exist."""
        try:
            with os.scandir(directory) as it:
                return [_entry(directory, item) for item in it]
        except OSError as exc:
            if exc.errno not in _ABSENT:
                self.problems.append(InputItem(directory, f"cannot read folder {directory}: {_why(exc)}"))
            return []

    def refuse(self, entry: _Entry) -> None:
        self.problems.append(InputItem(entry.path, entry.problem))

    def json_files(self, directory: str) -> Iterator[str]:
        """Every design file (a suffix of ``DESIGN_SUFFIXES``: a YAML design in a folder is
        never out of sight) below ``directory`` outside hidden folders.

        Links to folders are entered after every real folder: a folder reached both directly
        and through a link is listed under its real path, whatever order the file system
        lists the entries in (a folder reached only through a link keeps the link's path)."""
        links: list[str] = []
        yield from self._json_files(directory, links)
        while links:
            yield from self._json_files(links.pop(0), links)

    def _json_files(self, directory: str, links: list[str]) -> Iterator[str]:
        if not self.first_visit(directory, 0):
            return
        for entry in self.entries(directory):
            if entry.hidden:
                continue
            if entry.kind == "unreadable":
                self.refuse(entry)     # it may be a folder of designs, or a design
            elif entry.kind == "dir":
                if os.path.islink(entry.path):
                    links.append(entry.path)
                else:
                    yield from self._json_files(entry.path, links)
            elif Path(entry.name).suffix.lower() in DESIGN_SUFFIXES:
                if entry.kind == "special":
                    self.refuse(entry)   # a fifo would block the reader
                else:
                    yield entry.path

    def glob(self, directory: str, parts: list[str]) -> Iterator[str]:
        """Paths below ``directory`` that match the pattern components ``parts``: ``**`` is any
        number of folders, and ``*`` does not match a leading dot, as in :mod:`glob`."""
        if not parts:
            yield directory
            return
        part, rest = parts[0], parts[1:]
        if part == "**":
            if rest:
                yield from self.glob(directory, rest)
            if not self.first_visit(directory, len(parts)):
                return
            for entry in self.entries(directory):
                if entry.hidden:
                    continue
                if entry.kind == "unreadable":
                    self.refuse(entry)
                    continue
                if not rest:
                    yield entry.path
                if entry.kind == "dir":
                    yield from self.glob(entry.path, parts)
        elif not _is_glob(part):
            path = os.path.join(directory, part)
            if rest:
                yield from self.glob(path, rest)
            elif os.path.lexists(path):
                yield path
        else:
            for entry in self.entries(directory):
                if not fnmatchcase(entry.name, part) or (entry.hidden and not part.startswith(".")):
                    continue
                if entry.kind == "unreadable" or (entry.kind == "special" and not rest):
                    self.refuse(entry)
                elif entry.kind == "dir" or not rest:
                    yield from self.glob(entry.path, rest)


def _expand_glob(pattern: str, walker: _Walker) -> list[str]:
    """The files a glob pattern matches (folders it matches are not designs)."""
    absolute = pattern.startswith(os.sep)
    parts = [p for p in pattern.split(os.sep) if p]
    literal: list[str] = []
    while parts and not _is_glob(parts[0]):
        literal.append(parts.pop(0))
    base = (os.sep if absolute else "") + os.sep.join(literal)
    found = walker.glob(base or os.curdir, parts)
    if not base:
        found = (p[len(os.curdir) + 1:] for p in found)
    files = []
    for path in found:
        try:
            if stat.S_ISREG(os.stat(path).st_mode):
                files.append(path)
        except OSError as exc:
            walker.problems.append(InputItem(path, f"cannot read {path}: {_why(exc)}"))
    return files


def _kind(argument: str) -> tuple[bool, bool]:
    """``(is a folder, exists)``. A path that cannot be examined counts as an existing file:
    reading it then reports why."""
    try:
        st = os.stat(argument)
    except OSError as exc:
        return False, exc.errno not in _ABSENT
    return stat.S_ISDIR(st.st_mode), True


def excluded(path: str, patterns: Sequence[str], root: Path | None = None) -> bool:
    """Whether ``path`` (or a folder above it), relative to ``root`` (default: the working
    directory), matches one of the glob ``patterns``; ``*`` also crosses ``/``, and a folder
    pattern (``designs/old``) excludes everything below it."""
    if not patterns:
        return False
    try:
        relative = Path(path).resolve().relative_to((root or Path.cwd()).resolve())
    except ValueError:
        return False
    candidates = [relative.as_posix(), *(p.as_posix() for p in relative.parents if str(p) != ".")]
    return any(fnmatchcase(c, pattern.rstrip("/")) for c in candidates for pattern in patterns)


def expand_inputs(
    arguments: list[str], *, exclude: Sequence[str] = (), exclude_root: Path | None = None
) -> list[InputItem]:
    """Expand command-line arguments into design files, in order, without duplicates.

    A folder or glob contributes its files in sorted order, together with an item carrying a
    problem for each path below it that cannot be read (a folder that cannot be listed, a
    dangling link); a folder or glob that matches nothing is itself such an item. A plain
    file is kept as given: reading it reports its own errors. Files a folder or glob expands
    to are left out when they match ``exclude`` (see :func:`excluded`); named files never are.
    """
    items: list[InputItem] = []
    seen: set[str] = set()
    for argument in arguments:
        walker = _Walker()
        is_dir, exists = _kind(argument)
        if is_dir:
            found = list(walker.json_files(str(Path(argument))))
        elif _is_glob(argument) and not exists:
            found = _expand_glob(argument, walker)
        else:
            found = [argument]
        if exclude and (is_dir or (_is_glob(argument) and not exists)):
            found = [p for p in found if not excluded(p, exclude, exclude_root)]
        listed = sorted([InputItem(p) for p in found] + walker.problems, key=lambda i: i.path)
        if not listed:
            items.append(InputItem(argument, f"no design file matches {argument!r}"))
        for item in listed:
            key = str(Path(item.path).resolve()) if item.ok else f"\0{item.path}\0{item.problem}"
            if key not in seen:
                seen.add(key)
                items.append(item)
    return items
