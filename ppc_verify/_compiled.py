"""Whether the compiled kernels (numba, the optional ``fast`` extra) are used: from
`COMPILE_MIN_SIZE` agents, where compiling (about 1.5 s once per process) pays;
``PPC_VERIFY_NUMBA=0`` turns them off. Shared by the simulation and the sampled initial states."""

from __future__ import annotations

import os
from functools import cache

__all__ = ["COMPILE_MIN_SIZE", "numba_available", "use_compiled"]

COMPILE_MIN_SIZE = 250_000
"""Smallest problem (agents) for which the numba kernels are compiled and used: where they pay
for their compilation (measured with ``benchmarks/bench_simulation.py`` on a ring, 5 s: 6.58 s
compiled against 5.04 s numpy at 10⁵ agents, 19.1 s against 20.5 s at 3·10⁵)."""


@cache
def numba_available() -> bool:
    """Whether numba can be imported (and is not turned off by ``PPC_VERIFY_NUMBA=0``)."""
    if os.environ.get("PPC_VERIFY_NUMBA", "1") == "0":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def use_compiled(size: int, compiled: bool | None) -> bool:
    """``compiled``: True/False forces the choice (True needs numba); None decides by size."""
    if compiled is None:
        return size >= COMPILE_MIN_SIZE and numba_available()
    return compiled and numba_available()
