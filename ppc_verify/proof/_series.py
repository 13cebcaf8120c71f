"""Truncated Taylor series in time with arb-ball coefficients, as an `Arithmetic` of the closed loop.

`SERIES` evaluates `ppc_verify.closed_loop.ClosedLoop` on python-flint's `arb_series`: every
value is a power series in ``τ = t − t₀`` truncated at ``flint.ctx.cap`` terms, each coefficient
a ball that contains the exact coefficient for every point of the argument balls (python-flint's
series arithmetic rounds outward). ``artanh s = (ln(1 + s) − ln(1 − s))/2``. `series_length`
sets the truncation for a block.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from fractions import Fraction
from typing import Any

from flint import arb_series, ctx

from ._bounds_adapter import fraction_to_arb

__all__ = ["EXACT", "SERIES", "series_length"]

EXACT = 1 << 20
"""The series precision of an exact polynomial (python-flint tracks ``O(τ^prec)`` per series and
keeps the smallest of the operands': a constant built without it would truncate everything)."""


class _Series:
    name = "arb-series"

    def constant(self, value: Fraction | int) -> Any:
        return arb_series([fraction_to_arb(Fraction(value))], prec=EXACT)

    def atanh(self, x: Any) -> Any:
        return (arb_series.log(1 + x) - arb_series.log(1 - x)) / 2

    def tan(self, x: Any) -> Any:
        return arb_series.tan(x)

    def pi(self) -> Any:
        from flint import arb

        return arb_series([arb.pi()], prec=EXACT)

    def function(self, expr: Any, symbol: Any) -> Callable[[Any], Any]:
        # a transformation written as an expression: not in series arithmetic (the prover refuses
        # such designs before integrating, see `ProofSystem`)
        raise NotImplementedError("a transformation given as an expression has no series form")


SERIES = _Series()
"""The closed loop's arithmetic over truncated arb power series in time."""


@contextlib.contextmanager
def series_length(terms: int) -> Iterator[None]:
    """Truncate every series operation of the block after ``terms`` coefficients."""
    old = ctx.cap
    ctx.cap = max(int(terms), 1)
    try:
        yield
    finally:
        ctx.cap = old
