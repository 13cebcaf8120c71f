"""Exact conversions between Fractions and flint ``arb`` balls, and the working precision.

Kept free of sympy so that the closed-form paths (exponential family) can use arb without
importing it; the evaluators of ``_arb_eval`` and ``_ext_interval`` import them from here.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from fractions import Fraction

from flint import arb, ctx, fmpq

__all__ = ["arb_to_fraction", "fraction_to_arb", "working_precision"]


@contextmanager
def working_precision(bits: int) -> Iterator[None]:
    """Set ``flint.ctx.prec`` to at least ``bits`` for the block, then restore it."""
    old = ctx.prec
    ctx.prec = max(int(bits), 2)
    try:
        yield
    finally:
        ctx.prec = old


def arb_to_fraction(x: arb) -> Fraction:
    """The exact value of an exact (radius 0), finite arb point."""
    if not x.is_finite() or not x.is_exact():
        raise ValueError(f"not an exact finite point: {x}")
    man, exp = x.mid().man_exp()
    m = int(man)
    e = int(exp)
    return Fraction(m * 2**e) if e >= 0 else Fraction(m, 2**-e)


def fraction_to_arb(q: Fraction) -> arb:
    """A ball containing ``q`` (exact when ``q`` is dyadic and fits the precision)."""
    return arb(fmpq(q.numerator, q.denominator))
