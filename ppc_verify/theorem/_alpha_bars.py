"""ᾱ_y and ᾱ_z of a design: the rate bounds Theorem 1's conditions use (docs/theory.md,
'ᾱ: the rate bound'), each the max over the distinct performance functions the switching
signal reaches, under one time budget for the whole design."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._budget import SYMBOLIC_BUDGET_SECONDS
from .._errors import InputError, Problem
from ..design import SwitchingSignal, distinct_functions, reached_graphs, signal_of

if TYPE_CHECKING:
    from ..bounds import AlphaBar
    from ..design import Design

__all__ = ["DESIGN_BUDGET_FACTOR", "MIN_FUNCTION_BUDGET", "design_alpha_bars"]

DESIGN_BUDGET_FACTOR = 2.0
"""ᾱ of all of a design's performance functions together gets this many times ``--budget``."""
MIN_FUNCTION_BUDGET = 0.5
"""Seconds every performance function gets even when the design's budget is spent."""


def design_alpha_bars(
    design: Design, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS, signal: SwitchingSignal | None = None
) -> dict[str, AlphaBar]:
    """ᾱ_y and ᾱ_z of a design: the max over the distinct performance functions of the edges of
    the graphs its switching signal reaches (docs/theory.md, 'ᾱ: the rate bound')."""
    import time

    from ..bounds import combine_max

    active = reached_graphs(signal or signal_of(design))
    # one budget for the whole design (however many performance functions it has), shared in turn
    ends = time.monotonic() + DESIGN_BUDGET_FACTOR * budget_seconds
    result: dict[str, AlphaBar] = {}
    for which in ("y", "z"):
        bars = []
        for func in distinct_functions(design, which, active):
            share = min(budget_seconds, max(ends - time.monotonic(), MIN_FUNCTION_BUDGET))
            try:
                bars.append(func.spec.alpha_bar(budget_seconds=share))
            except InputError as exc:
                # re-anchor the parser's message at the function's own JSON path
                raise InputError(
                    [Problem(p.path if p.path.startswith("performance") else f"{func.path}.expr", p.message)
                     for p in exc.problems]
                ) from None
        result[which] = combine_max(bars) if len(bars) > 1 else bars[0]
    return result
