"""Atomic file output: every file the tool writes goes through here.

The content is written to a temporary file in the target's own directory, flushed to disk,
and renamed over the target with :func:`os.replace`, so a reader sees either the old file or
the whole new one — never a truncated file (a full disk, a crash, Ctrl-C). A failure is an
:class:`~ppc_verify._errors.OutputError` (an ``OSError``) naming the target.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO

from ._errors import OutputError

__all__ = ["atomic_path", "check_writable", "write_bytes_atomic", "write_text_atomic"]


def _special(target: Path) -> bool:
    """An existing target that is not a regular file (``/dev/null``, ``/dev/stdout``, a fifo):
    it is written in place, never replaced (replacing would destroy the device node)."""
    try:
        return not stat.S_ISREG(os.stat(target).st_mode)
    except OSError:
        return False


def check_writable(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` cannot be written (one line), or ``None`` when its directory accepts files.

    Used before long work starts, so that a run does not end in a write error.
    """
    target = Path(path)
    try:
        if target.is_dir():
            return f"{target}: is a directory"
        if _special(target):
            return None if os.access(target, os.W_OK) else f"{target}: not writable"
        target = Path(os.path.realpath(target))    # a link to a file: its target is replaced
        parent = target.parent
        if not parent.exists():
            return f"{path}: directory {Path(path).parent} does not exist"
        if not parent.is_dir():
            return f"{path}: {parent} is not a directory"
    except OSError as exc:  # e.g. a directory on the way that may not be searched
        return f"{path}: cannot look into {Path(path).parent}: {exc.strerror or exc}"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"{path}: directory {parent} is not writable"
    return None


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    For writers that want a file name (``savefig``, ``np.savez``). ``suffix`` defaults to the
    target's own suffix so that writers choosing a format by extension pick the right one.
    On any exception the temporary file is removed and ``path`` is left untouched; an
    ``OSError`` becomes an :class:`OutputError` naming ``path``. A symbolic link keeps
    pointing where it did (the file it names is replaced); a device or fifo is written in
    place.
    """
    shown = Path(path)
    if _special(shown):
        try:
            yield shown
        except OSError as exc:
            if isinstance(exc, OutputError):
                raise
            raise _output_error(shown, exc) from None
        return
    target = Path(os.path.realpath(shown))
    try:
        handle, temporary = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=target.suffix if suffix is None else suffix, dir=target.parent
        )
    except OSError as exc:
        raise _output_error(shown, exc) from None
    os.close(handle)
    try:
        yield Path(temporary)
        with open(temporary, "rb") as written:
            os.fsync(written.fileno())
        _keep_mode(target, temporary)
        os.replace(temporary, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise _output_error(shown, exc) from None
        raise


def _output_error(target: Path, exc: OSError) -> OutputError:
    return OutputError(f"cannot write {target}: {exc.strerror or exc}")


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + ``os.replace``)."""
    _write(path, lambda handle: handle.write(data))


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` atomically.

    A character UTF-8 cannot carry (a lone surrogate from a file name that is not UTF-8) is
    written as its ``\\udcff`` escape, which JSON reads back as the same string."""
    write_bytes_atomic(path, text.encode("utf-8", "backslashreplace"))


def _write(path: str | os.PathLike[str], fill: Callable[[BinaryIO], object]) -> None:
    with atomic_path(path) as temporary, open(temporary, "wb") as handle:
        fill(handle)
        handle.flush()


def _keep_mode(target: Path, temporary: str) -> None:
    """A replaced file keeps its permissions; a new one gets the umask's default."""
    try:
        mode = target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    os.chmod(temporary, mode)
