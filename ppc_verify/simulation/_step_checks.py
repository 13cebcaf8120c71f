"""The funnel checks of one accepted step: the worst ``|ŝ|`` of a state, the parabola peak of a
step, the fused scan of large designs, the interpolant the checks use and the root finding
that locates a breach on the step's dense output (see docs/theory.md)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._dopri import Stepper
from ._model import _GraphSystem, _Model

__all__ = ["step_peak"]


def _worst(yh: np.ndarray, zh: np.ndarray) -> float:
    """The largest ``|ŷ|``, ``|ẑ|`` of one state."""
    return max(float(np.abs(yh).max(initial=0.0)), float(np.abs(zh).max(initial=0.0)))


def step_peak(start: np.ndarray, middle: np.ndarray, end: np.ndarray, limit: float | np.ndarray) -> np.ndarray:
    """Largest ``|ŝ|`` over one step, elementwise, from the signed values at its start, midpoint
    and end: the samples' maximum, raised to the vertex of the interpolating parabola where that
    lies inside the step (error O(h³) instead of the samples' O(h²)), and at most ``limit``."""
    c = 2.0 * (end - 2.0 * middle + start)
    b = end - start - c
    with np.errstate(all="ignore"):
        tau = -b / (2.0 * c)
        vertex = np.abs(start - b * b / (4.0 * c))
    peak = np.maximum(np.maximum(np.abs(start), np.abs(middle)), np.abs(end))
    inside = (c != 0) & (tau > 0) & (tau < 1) & np.isfinite(vertex)
    out: np.ndarray = np.where(inside, np.minimum(np.maximum(peak, vertex), limit), peak)
    return out


def _scan_step(
    model: _Model, g: _GraphSystem, interpolants: tuple[Any, Any], checkpoints: list[float], t_prev: float,
    t_new: float, s_new: np.ndarray, limit: float, scan_into: tuple[np.ndarray, np.ndarray],
) -> tuple[float | None, float]:
    """The compiled kernel's fused check of one step: raw ``|ŝ|`` at the checkpoints and the end,
    per-edge maxima raised in place while below ``limit``. Returns the first instant at or past
    ``limit`` (None if none) and the last instant checked before it. ``interpolants``: the probe
    of the checks and the dense output that decides what the probe flags (see `_probe`)."""
    probe, dense = interpolants
    t_lo = t_prev
    for t in [*checkpoints, t_new]:
        s = s_new if t == t_new else probe(t)
        worst = model.scan(g, t, s, *scan_into, limit)
        if not worst < limit and t != t_new and probe is not dense:
            worst = model.scan(g, t, dense(t), *scan_into, limit)
        if not worst < limit:
            return t, t_lo
        t_lo = t
    return None, t_lo


def _probe(solver: Stepper, dense: Any, keep: bool) -> Any:
    """The interpolant of a step's funnel checks: the solver's cheap ``probe`` when it has one
    (DOP853: the cubic Hermite of the step's ends, no evaluation), else — and always when
    trajectories are recorded — the dense output."""
    probe = getattr(solver, "probe", None)
    return dense if keep or probe is None else probe()


def _root(
    model: _Model, g: _GraphSystem, dense: Any, t_lo: float, t_hi: float, limit: float,
    s_hi: np.ndarray | None = None,
) -> tuple[float, np.ndarray]:
    """First instant in (t_lo, t_hi] where max |ŝ| reaches ``limit`` (bisection on the dense output).
    The returned state is at or past ``limit``: ``s_hi``, the state that flagged ``t_hi`` (the
    step's end), when the dense output disagrees there."""
    from scipy.optimize import brentq

    def h(t: float) -> float:
        yh, zh = model.normalized(g, t, dense(t))
        value = max(float(np.abs(yh).max(initial=0.0)), float(np.abs(zh).max(initial=0.0)))
        return limit - value if math.isfinite(value) else -1.0

    if h(t_lo) <= 0:
        t_ev = t_lo
    elif h(t_hi) > 0:  # the breach was seen at the step's end state, the interpolant disagrees
        return float(t_hi), np.asarray(dense(t_hi) if s_hi is None else s_hi)
    else:
        eps = float(np.finfo(float).eps)
        t_ev = brentq(h, t_lo, t_hi, xtol=4 * eps * max(1.0, abs(t_hi)), rtol=4 * eps)
        # take the bracket side at or past the boundary so that the reported value is ≥ limit:
        # bisect (h(lo) > 0 ≥ h(hi)) down to adjacent floats; one ulp of t may not be enough
        if h(t_ev) > 0:
            lo, hi = float(t_ev), float(t_hi)
            mid = 0.5 * (lo + hi)
            while lo < mid < hi:
                lo, hi = (mid, hi) if h(mid) > 0 else (lo, mid)
                mid = 0.5 * (lo + hi)
            t_ev = hi
    return float(t_ev), np.asarray(dense(t_ev))
