"""Designs built in Python: numpy scalars and arrays become the plain values the schema reads.

Numbers keep their meaning exactly (see docs/api.md, "Numbers from Python and numpy"): numpy
integers become ``int``; numpy floats stay numpy floats, which
:func:`~ppc_verify._numbers.parse_exact` reads as their shortest round-trip decimal; arrays
become lists of their elements (rows of a 2-D array become lists).
"""

from __future__ import annotations

import sys
from typing import Any

from .._errors import InputError
from .._limits import MAX_NESTING

__all__ = ["plain_data"]



def plain_data(data: Any) -> Any:
    """``data`` with numpy arrays turned into lists and numpy integers/booleans into Python ones.

    Without numpy loaded nothing can be a numpy value, so the data is returned unchanged."""
    numpy = sys.modules.get("numpy")
    if numpy is None:
        return data
    return _plain(data, numpy, 0)


def _plain(value: Any, np: Any, depth: int) -> Any:
    if depth > MAX_NESTING:
        raise InputError(f"design data nested deeper than {MAX_NESTING} levels")
    if isinstance(value, dict):
        return {key: _plain(item, np, depth + 1) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(_plain(item, np, depth + 1) for item in value)
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            return _plain(value[()], np, depth + 1)
        return [_plain(item, np, depth + 1) for item in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return value
