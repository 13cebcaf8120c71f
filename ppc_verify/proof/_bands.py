"""The proof drawn: for every validated step, the enclosure of each active edge's normalized error.

`BandRecorder` is the observer `prove_piece` calls after every step (``prove(..., bands=True)``):
for each entry ``ŝ(t₀ + τ) ∈ q(τ) ± spread`` it records ``[lo, hi] ∋ ŝ(t)`` for all ``t`` in the
step (the centered form of ``q`` on four sub-intervals, ± spread, clipped by the a priori
bound), rounded outward to floats. Consecutive steps are merged (their hull) so that a series
keeps at most `MAX_CHUNKS` intervals; only the `MAX_SERIES` worst series per kind are kept.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

from flint import arb

from ._bounds_adapter import fraction_to_arb
from ._decide import centered, derivative
from ._lohner import StepResult
from ._system import GraphLoop

__all__ = ["MAX_CHUNKS", "MAX_SERIES", "BandRecorder", "worst_series"]

MAX_CHUNKS = 120
"""Intervals per series (edge, kind, coordinate) at most; consecutive steps are merged beyond it."""
MAX_SERIES = 4
"""Series per kind (ŷ, ẑ) kept: those coming closest to ±1."""

_PARTS = 4


def _range(coefficients: tuple[arb, ...], spread: arb, bound: arb, h: arb) -> tuple[float, float]:
    """Floats ``lo ≤ ŝ ≤ hi`` over ``τ ∈ [0, h]``."""
    deriv = derivative(coefficients)
    hull: arb | None = None
    for k in range(_PARTS):
        a, b = h * k / _PARTS, h * (k + 1) / _PARTS
        value = centered(coefficients, deriv, a, b) + spread.union(-spread)
        hull = value if hull is None else hull.union(value)
    assert hull is not None
    lo = math.nextafter(float(hull.lower()), -math.inf)
    hi = math.nextafter(float(hull.upper()), math.inf)
    cap = math.nextafter(float(bound.upper()), math.inf)
    if not math.isfinite(lo) or not math.isfinite(hi):
        return -cap, cap
    return max(lo, -cap), min(hi, cap)


class BandRecorder:
    """Collects the enclosures of one piece, step by step (an observer of `prove_piece`)."""

    def __init__(self) -> None:
        self.series: dict[tuple[str, int, int], dict[str, Any]] = {}

    def __call__(self, t: Fraction, g: GraphLoop, result: StepResult) -> None:
        hb = fraction_to_arb(result.h)
        t0, t1 = float(t), float(t + result.h)
        for e in result.entries:
            lo, hi = _range(e.coefficients, e.spread, e.bound, hb)
            key = (e.which, g.index[e.edge], e.coordinate)
            s = self.series.get(key)
            if s is None:
                s = self.series[key] = {"which": e.which, "edge": list(g.written[e.edge]),
                                        "coordinate": e.coordinate, "t": [], "lo": [], "hi": []}
            s["t"].append([t0, t1])
            s["lo"].append(lo)
            s["hi"].append(hi)

    def result(self) -> list[dict[str, Any]]:
        """The worst series of each kind, each with at most `MAX_CHUNKS` intervals."""
        return worst_series([_compact(s) for s in self.series.values()])


def _peak(s: dict[str, Any]) -> float:
    return max([0.0, *(abs(float(v)) for v in s["lo"]), *(abs(float(v)) for v in s["hi"])])


def worst_series(series: list[dict[str, Any]], keep: int = MAX_SERIES) -> list[dict[str, Any]]:
    """The ``keep`` series of each kind with the largest ``max |ŝ|`` bound, y before z."""
    out: list[dict[str, Any]] = []
    for which in ("y", "z"):
        mine = sorted((s for s in series if s["which"] == which),
                      key=lambda s: (-_peak(s), s["edge"], s["coordinate"]))
        out.extend(mine[:keep])
    return out


def _compact(s: dict[str, Any]) -> dict[str, Any]:
    """Merge runs of contiguous steps into at most `MAX_CHUNKS` hulls (a hull is still an enclosure)."""
    count = len(s["t"])
    group = max(1, math.ceil(count / MAX_CHUNKS))
    t: list[list[float]] = []
    lo: list[float] = []
    hi: list[float] = []
    run = 0
    for (a, b), low, high in zip(s["t"], s["lo"], s["hi"], strict=True):
        if t and run < group and t[-1][1] == a:
            t[-1][1] = b
            lo[-1], hi[-1] = min(lo[-1], low), max(hi[-1], high)
            run += 1
        else:
            t.append([a, b])
            lo.append(low)
            hi.append(high)
            run = 1
    return {**s, "t": t, "lo": lo, "hi": hi}
