"""Files a design refers to (``{"file": "edges-A.csv"}``): confined to the design's directory,
size-bounded, parsed without building a Python object per number (see docs/design-format.md,
'External files')."""

from __future__ import annotations

import io
import os
import re
import stat
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING

from .._errors import InputError, Problem
from .._limits import MAX_DATA_FILE_BYTES

if TYPE_CHECKING:
    import numpy as np

__all__ = ["read_data_file", "parse_csv_numbers", "resolve_data_file"]

SUFFIXES = (".csv", ".npy")
_MAX_NAME = 1000


def _refuse(path: str, why: str) -> InputError:
    return InputError(Problem(path, why))


def resolve_data_file(name: str, base_dir: Path | None, path: str) -> Path:
    """The real path of ``name`` inside ``base_dir``; refuses absolute paths, ``..``, symlinks
    that lead out of the directory, anything but a regular file, and unknown suffixes."""
    if not name or len(name) > _MAX_NAME or "\x00" in name:
        raise _refuse(path, "a file name must be 1 to 1000 characters without NUL")
    if "\\" in name or ":" in name:
        raise _refuse(path, "write the file name with '/' separators, without '\\' or ':'")
    pure = PurePosixPath(name)
    if pure.is_absolute():
        raise _refuse(path, f"{name!r} is absolute; give a path relative to the design file")
    if ".." in pure.parts:
        raise _refuse(path, f"{name!r} leaves the design file's directory ('..' is not allowed)")
    if pure.suffix.lower() not in SUFFIXES:
        raise _refuse(path, f"{name!r}: the file must end in .csv or .npy")
    if base_dir is None:
        raise _refuse(path, "a file reference needs the design file's directory (use load_design)")
    base = base_dir.resolve()
    try:
        real = (base / pure).resolve(strict=True)
    except (OSError, RuntimeError):
        raise _refuse(path, f"no file {name!r} next to the design file") from None
    if not real.is_relative_to(base):
        raise _refuse(path, f"{name!r} resolves outside the design file's directory (a symlink?)")
    return real


def read_data_file(real: Path, path: str, *, max_bytes: int = MAX_DATA_FILE_BYTES) -> bytes:
    """The bytes of a resolved data file (a regular file of at most ``max_bytes``)."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(real, flags)
    except OSError as exc:
        raise _refuse(path, f"cannot read {real.name!r}: {exc.strerror or exc}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise _refuse(path, f"{real.name!r} is not a regular file")
    with os.fdopen(fd, "rb") as handle:
        if info.st_size > max_bytes:
            raise _refuse(path, f"{real.name!r} is {info.st_size} bytes, over the limit of {max_bytes}")
        raw = handle.read(max_bytes + 1)
    if len(raw) > max_bytes:
        raise _refuse(path, f"{real.name!r} is over the limit of {max_bytes} bytes")
    return raw


def load_npy(raw: bytes, path: str) -> np.ndarray:
    """An array from ``.npy`` bytes (never pickles)."""
    import numpy as np

    try:
        array = np.load(io.BytesIO(raw), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise _refuse(path, f"not a valid .npy file ({exc})") from None
    if not isinstance(array, np.ndarray):
        raise _refuse(path, "a .npy file must hold one array")
    return array


_CSV_LINE = re.compile(rb"[ \t]*(?:#[^\n]*)?\r?\n?")
_CSV_ALLOWED = re.compile(rb"[0-9eE+\-., \t\r\n#]*")


def parse_csv_numbers(raw: bytes, path: str, *, integers: bool) -> tuple[np.ndarray, int]:
    """The numbers of a CSV file (commas or blanks between them, ``#`` comments) as one flat
    float64 or int64 array, and the number of data rows; every data row must have the same
    number of fields. Decimal text only (no ``nan``, ``inf``, ``_`` or hexadecimal); a UTF-8
    byte-order mark at the start (as spreadsheet programs write it) is skipped."""
    import numpy as np

    text = re.sub(rb"#[^\n]*", b"", raw.removeprefix(b"\xef\xbb\xbf"))
    if not _CSV_ALLOWED.fullmatch(text):
        bad = next(i for i, b in enumerate(text) if not _CSV_ALLOWED.fullmatch(bytes([b])))
        line = text.count(b"\n", 0, bad) + 1
        raise _refuse(path, f"line {line}: unexpected character {chr(text[bad])!r} (decimal numbers only)")
    rows = [r for r in text.replace(b",", b" ").split(b"\n") if r.strip()]
    if not rows:
        return np.zeros(0, dtype=np.int64 if integers else np.float64), 0
    fields = len(rows[0].split())
    flat = b" ".join(rows)
    try:
        if integers:
            if re.search(rb"[eE.+]", flat):
                raise ValueError("node numbers are whole numbers")
            values = np.array(flat.split(), dtype=np.int64)
        else:
            values = np.array(flat.split(), dtype=np.float64)
    except (ValueError, OverflowError) as exc:
        raise _refuse(path, f"not a table of numbers ({exc})") from None
    if values.size != fields * len(rows):
        widths = [len(r.split()) for r in rows]
        k = next(k for k, w in enumerate(widths) if w != fields)
        raise _refuse(path, f"data row {k + 1} has {widths[k]} fields, the first has {fields}")
    if not integers and not np.isfinite(values).all():
        raise _refuse(path, "a number is too large for a float (over 1.8e308)")
    return values, len(rows)
