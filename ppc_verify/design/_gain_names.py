"""The names of the gains of Theorem 1, defined once (see docs/design-format.md, 'Keys').

A light module without imports from the package: the design model, the ``certificate`` block
(which the design model imports) and the theorem's conditions all take the names from here.
"""

from __future__ import annotations

from typing import Literal, get_args

__all__ = ["GAIN_NAMES", "REQUIRED_GAINS", "UNCONDITIONED_GAINS", "GainName"]

GainName = Literal["h1", "h2", "h3", "h4", "h5", "h6", "a1", "a2", "a3", "a4", "a5", "phi"]
"""A gain of Theorem 1, in the order a design file lists them."""

GAIN_NAMES: tuple[GainName, ...] = get_args(GainName)

UNCONDITIONED_GAINS: tuple[GainName, ...] = ("a1", "a3", "a5")
"""Gains that enter no condition of Theorem 1 (``a1``, ``a3`` must be > 0 when given)."""

REQUIRED_GAINS: tuple[GainName, ...] = tuple(n for n in GAIN_NAMES if n not in UNCONDITIONED_GAINS)
"""Gains Theorem 1 needs, all > 0: ``h1``…``h6``, ``a2``, ``a4``, ``phi``."""
