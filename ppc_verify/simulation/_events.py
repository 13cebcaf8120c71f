"""Events of a simulation: Assumption 3 at ``t = 0`` and at every switching instant (exactly,
from the design's numbers, when an edge at ``t = 0`` is close to its boundary), the breach
threshold of a segment, locating the worst edge value, and the wording of breaches, stalls and
clean runs (see docs/theory.md)."""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from typing import Any

import numpy as np

from .._numbers import format_exact
from ..design import StateValues, rho_at_zero_exceeds
from ._model import _GraphSystem, _Model
from ._results import Which

A3_CANDIDATE = 1e-9
"""An entry value within this of 1 is decided from the design's exact numbers (at t = 0), by
every path: the one-at-a-time simulation, the numpy batch and the compiled batch."""

__all__ = ["breach_message", "ok_message", "segment_limit", "stall_message", "too_many_segments_message"]

_STALL_NEAR = 1e-3
"""An integrator that stalls with ``|ŝ| > 1 − _STALL_NEAR`` is reported as a breach."""


def _locate(model: _Model, g: _GraphSystem, yh: np.ndarray, zh: np.ndarray) -> dict[str, Any]:
    """The worst entry of ŷ, ẑ: edge (as written), which, coordinate, signed value (as written)."""
    ay = float(np.abs(yh).max(initial=0.0))
    az = float(np.abs(zh).max(initial=0.0))
    which: Which = "y" if ay >= az else "z"
    arr = yh if which == "y" else zh
    row, k = divmod(int(np.argmax(np.abs(arr))), model.d)
    i, j = (int(a) for a in g.written[row])
    return {
        "edge": [i, j], "which": which, "graph": g.name, "coordinate": k,
        "value": float(arr[row, k] * g.sign[row]),
    }


def _assumption3(
    model: _Model, g: _GraphSystem, tq: Fraction, state: np.ndarray, exact: StateValues | None
) -> dict[str, Any] | None:
    """Assumption 3 for the edges of the incoming graph ``g`` at the instant ``tq`` (None: holds)."""
    if len(g.index) == 0:
        return None
    t = float(tq)
    yh, zh = model.normalized(g, t, state)
    mags: dict[Which, np.ndarray] = {}
    which: Which
    pairs: tuple[tuple[Which, np.ndarray], ...] = (("y", yh), ("z", zh))
    for which, arr in pairs:
        mag = np.abs(arr)
        mag = np.where(np.isfinite(mag), mag, np.inf)
        if exact is not None:
            # near the boundary, decide from the design's exact numbers (t = 0 only)
            for row, k in np.argwhere(np.abs(mag - 1.0) < A3_CANDIDATE):
                verdict = _exact_inside(model, g, which, int(row), int(k), exact)
                if verdict is not None:
                    mag[row, k] = 0.5 if verdict else 1.0
        mags[which] = mag
    outside = {w: m >= 1.0 for w, m in mags.items()}
    count = int(sum(int(o.sum()) for o in outside.values()))
    if count == 0:
        return None
    which = "y" if outside["y"].any() else "z"
    row, k = divmod(int(np.flatnonzero(outside[which].ravel())[0]), model.d)
    arr = yh if which == "y" else zh
    i, j = (int(a) for a in g.written[row])
    value = float(np.clip(arr[row, k] * g.sign[row], -1e300, 1e300))
    symbol = "ŷ" if which == "y" else "ẑ"
    when = "t = 0" if tq == 0 else f"the switching instant t = {format_exact(tq)}"
    coord = f", coordinate {k + 1}" if model.d > 1 else ""
    others = f" ({count - 1} more edge values outside)" if count > 1 else ""
    return {
        "message": (
            f"Assumption 3 fails at {when}: edge [{i}, {j}] of graph {g.name!r} switches in with "
            f"|{symbol}| = {abs(value):.6g} ≥ 1{coord}{others}; the protocol is undefined there "
            f"(ε = ln((1+ŝ)/(1−ŝ)) needs |ŝ| < 1). Widen ρ_{which} at that instant, or change the "
            "initial state or the switching so that the edge enters inside its funnel"
        ),
        "t_event": t, "t_event_exact": tq, "edge": [i, j], "which": which, "graph": g.name,
        "coordinate": k, "value": value,
    }


def _exact_inside(
    model: _Model, g: _GraphSystem, which: Which, row: int, k: int, exact: StateValues
) -> bool | None:
    """Exactly whether edge ``row`` of ``g`` starts strictly inside its funnel (None: undecided)."""
    i, j = (int(a) for a in g.written[row])
    magnitude = abs(exact.exact(which, i - 1, k) - exact.exact(which, j - 1, k))
    try:
        return rho_at_zero_exceeds(model.function_of(which, int(g.index[row])), magnitude)
    except Exception:  # noqa: BLE001 - an undecidable constant falls back to floating point
        return None


def segment_limit(opts_limit: float, worst_at_entry: float) -> float:
    """The breach threshold on a segment: an edge that switched in (Assumption 3 holds) closer to
    the boundary than the margin gets the threshold halfway between its entry value and 1."""
    return max(opts_limit, 0.5 * (1.0 + worst_at_entry))


def breach_message(graph: str, t_ev: float, limit: float, where: Mapping[str, Any], dimension: int) -> str:
    """The message of a funnel breach located by the event logic."""
    symbol = "ŷ" if where["which"] == "y" else "ẑ"
    coord = f", coordinate {where['coordinate'] + 1}" if dimension > 1 else ""
    return (
        f"|{symbol}| reached the funnel boundary (|{symbol}| ≥ {limit:.9g}) on edge {where['edge']} "
        f"of graph {graph!r} at t = {t_ev:.9g}{coord}: "
        f"the closed loop leaves the {where['which']} funnel inside a dwell segment, so Theorem 1's "
        "conclusion fails for this initial state (check ᾱ, the conditions and the gains)"
    )


def stall_message(graph: str, t: float, near: float, where: Mapping[str, Any], why: str) -> str:
    """The message of a breach seen as a stalled integrator next to the funnel boundary."""
    symbol = "ŷ" if where["which"] == "y" else "ẑ"
    return (
        f"the integrator stalled at t = {t:.9g} with |{symbol}| = {near:.9g} on edge "
        f"{where['edge']} of graph {graph!r} ({why}): the closed loop is being driven "
        "out of the funnel (J → ∞ at its boundary)"
    )


def ok_message(horizon: float) -> str:
    """The message of a run that stayed inside both funnels (the maxima are fields of the result)."""
    return f"every active edge stayed inside both funnels on [0, {horizon:g}]"


def too_many_segments_message(estimate: float, horizon: float, max_steps: int) -> str:
    """The message of a run refused before its start: more dwell segments than ``max_steps``."""
    return (
        f"the switching signal has about {estimate:.0f} dwell segments before the horizon "
        f"{horizon:g}, more than max_steps = {max_steps} (each segment needs at least one step); "
        "shorten the horizon or raise max_steps"
    )
