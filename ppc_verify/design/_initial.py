"""Initial states as arrays: float64 (N, d) plus a way back to the exact numbers the design
wrote (JSON decimals, CSV text, or the floats themselves for ``.npy`` files and sampled states)."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from .._errors import InputError, Problem
from ._datafiles import load_npy, parse_csv_numbers, read_data_file, resolve_data_file

if TYPE_CHECKING:
    import numpy as np

__all__ = ["StateValues", "read_state_file", "state_from_arrays", "state_from_rows"]

Which = Literal["y", "z"]


@dataclass(frozen=True)
class StateValues:
    """``x``, ``v`` of shape (N, d) as floats; ``exact_x(a, k)`` / ``exact_v(a, k)`` give the exact
    value of agent ``a`` (0-based), coordinate ``k``; ``rounded``: the floats may differ from it."""

    x: np.ndarray
    v: np.ndarray
    exact_x: Callable[[int, int], Fraction]
    exact_v: Callable[[int, int], Fraction]
    rounded: bool

    def exact(self, which: Which, agent: int, k: int) -> Fraction:
        return (self.exact_x if which == "y" else self.exact_v)(agent, k)


@dataclass(frozen=True)
class _ArrayExact:
    """Exact values held in a numeric array (integers or floats are exact rationals)."""

    array: np.ndarray

    def __call__(self, a: int, k: int) -> Fraction:
        return Fraction(self.array[a, k].item())


@dataclass(frozen=True)
class _RowsExact:
    rows: list[tuple[Fraction, ...]]

    def __call__(self, a: int, k: int) -> Fraction:
        return self.rows[a][k]


@dataclass
class _CsvExact:
    """Exact values of a CSV file's decimal text (split only when first asked)."""

    raw: bytes
    d: int
    tokens: list[bytes] | None = None

    def __call__(self, a: int, k: int) -> Fraction:
        from .._numbers import parse_decimal

        if self.tokens is None:
            self.tokens = re.sub(rb"#[^\n]*", b"", self.raw).replace(b",", b" ").split()
        return parse_decimal(self.tokens[a * self.d + k].decode())


def state_from_arrays(x: np.ndarray, v: np.ndarray) -> StateValues:
    """Floats that are themselves the exact values (``.npy`` files, sampled states)."""
    return StateValues(x, v, _ArrayExact(x), _ArrayExact(v), False)


def _to_float(value: Fraction) -> float:
    try:
        return float(value)
    except OverflowError:  # beyond the float range: inf, decided exactly where it matters
        return math.inf if value > 0 else -math.inf


def state_from_rows(rows: list[tuple[Fraction, ...]], d: int) -> tuple[np.ndarray, Callable[[int, int], Fraction]]:
    """Float array (±inf beyond the float range) and exact accessor of exact rows (the JSON form)."""
    import numpy as np

    array = np.array([[_to_float(c) for c in row] for row in rows], dtype=np.float64).reshape(len(rows), d)
    return array, _RowsExact(rows)


def read_state_file(
    name: str, base_dir: Path | None, path: str, n: int, d: int
) -> tuple[np.ndarray, Callable[[int, int], Fraction], bool]:
    """One of ``x``/``v`` from a file: ``.npy`` (shape (N,) or (N, d), integer or float) or
    ``.csv`` (N rows of d decimal numbers). Returns the floats, the exact accessor and whether the
    floats may be rounded."""
    import numpy as np

    real = resolve_data_file(name, base_dir, path)
    raw = read_data_file(real, path)
    if real.suffix.lower() == ".npy":
        array = load_npy(raw, path)
        if array.dtype.kind not in "iuf" or array.size != n * d or array.ndim not in (1, 2):
            raise InputError(Problem(path, f"expected a numeric array of {n} × {d}, got {array.dtype} {array.shape}"))
        if array.ndim == 2 and array.shape != (n, d) or array.ndim == 1 and d != 1:
            raise InputError(Problem(path, f"expected shape ({n}, {d}), got {array.shape}"))
        rounded = array.dtype.kind != "f" and bool(np.abs(array).max(initial=0) > 2**53)
        exact_source = array.reshape(n, d)
        floats = exact_source.astype(np.float64)
        if not np.isfinite(floats).all():
            raise InputError(Problem(path, "values must be finite"))
        return floats, _ArrayExact(exact_source), rounded
    values, rows = parse_csv_numbers(raw, path, integers=False)
    if rows != n or values.size != n * d:
        raise InputError(Problem(path, f"expected {n} rows of {d} numbers, got {rows} rows ({values.size} numbers)"))

    return values.reshape(n, d), _CsvExact(raw, d), True
