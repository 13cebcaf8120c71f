"""Reading design files: bounded size, exact numbers, duplicate keys refused."""

from __future__ import annotations

import json
import stat
from pathlib import Path
from typing import Any

from .._errors import InputError, Problem
from .._limits import MAX_FILE_BYTES, MAX_NESTING
from .._numbers import json_constant, json_float, json_int


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    result: dict[str, Any] = {}
    for key, value in pairs:
        if key in result:
            raise InputError(f"duplicate key {key!r} in one object (JSON allows it, a design may not)")
        result[key] = value
    return result


def _nesting_depth(text: str) -> int:
    depth = deepest = 0
    in_string = escaped = False
    for char in text:
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    return deepest


def parse_json_text(text: str, *, source: str = "") -> Any:
    """Parse JSON text with exact numbers; NaN/Infinity and oversized numbers are kept as
    :class:`~ppc_verify._numbers.BadNumber` so the schema reports them by path."""
    if _nesting_depth(text) > MAX_NESTING:
        raise InputError(f"JSON nesting deeper than {MAX_NESTING} levels")
    try:
        return json.loads(
            text,
            parse_float=json_float,
            parse_int=json_int,
            parse_constant=json_constant,
            object_pairs_hook=_no_duplicate_keys,
        )
    except json.JSONDecodeError as exc:
        # some of json's messages already end in "at" ("Invalid control character at")
        what = exc.msg.removesuffix(" at")
        raise InputError(f"not valid JSON ({what} at line {exc.lineno} column {exc.colno})") from None
    except RecursionError:
        raise InputError(f"JSON nesting deeper than {MAX_NESTING} levels") from None


def read_text_file(path: str | Path, *, max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of one design file, size-bounded; every failure is an :class:`InputError`."""
    path = Path(path)
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            what = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
            raise InputError(f"{path} is {what}")
        size = info.st_size
        if size > max_bytes:
            raise InputError(f"file is {size} bytes, over the limit of {max_bytes} bytes")
        with path.open("rb") as handle:
            raw = handle.read(max_bytes + 1)
    except InputError:
        raise
    except OSError as exc:
        raise InputError(Problem("", f"cannot read {path}: {exc.strerror or exc}")) from None
    if len(raw) > max_bytes:
        raise InputError(f"file is over the limit of {max_bytes} bytes")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"file is not UTF-8 text (byte {exc.start})") from None


def read_json_file(path: str | Path, *, max_bytes: int = MAX_FILE_BYTES) -> Any:
    """Read and parse one design file; every failure is an :class:`InputError` (exit code 2)."""
    return parse_json_text(read_text_file(path, max_bytes=max_bytes), source=str(path))
