"""Assumption 3 at t = 0 decided exactly in O(N + M).

``|x_i − x_j| < ρ(0)`` on the first graph's edges is decided from the floats with a rigorous
error bound; only entries within that bound of the funnel's boundary are re-decided from the
design's exact numbers (see docs/theory.md, 'Assumption 3 at t = 0').
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

from .._check_report import AssumptionA3
from .._errors import shown_name
from .._numbers import finite_float
from ..design import Design, PerformanceFunction, edge_function_codes, rho_at_zero_exceeds, rho_zero_enclosure
from ._topology import SwitchingSignal, signal_of

if TYPE_CHECKING:
    import numpy as np

__all__ = ["A3Decision", "assumption3_at_zero", "assumption3_initial"]

_U = 2.0**-52
"""Twice the unit roundoff: the relative error allowed per float operation (generous)."""
_TINY = 2.0**-1000
"""Absolute error allowance (subnormal rounding of tiny values)."""


@dataclass(frozen=True)
class A3Decision:
    """Assumption 3 at t = 0 on one of y/z: ``inside`` per edge and coordinate (None: undecidable),
    the float ratios ``|ŝ|`` for reporting, and how many entries needed the exact route."""

    inside: np.ndarray  # (M, d) of 1 (inside), 0 (outside), −1 (undecided)
    ratio: np.ndarray  # (M, d) floats
    exact_checks: int
    rho_bad: int | None  # index of an edge whose ρ(0) is not a positive real number


def assumption3_at_zero(
    edges: np.ndarray, values: np.ndarray, exact_of: Callable[[int, int], Fraction], rounded: bool,
    funcs: list[PerformanceFunction], codes: np.ndarray,
) -> A3Decision:
    """Whether each edge ``[i, j]`` (1-based, (M, 2)) has ``|value_i − value_j| < ρ(0)`` exactly.

    Floats decide every entry farther than a rigorous error bound from the boundary; the rest
    are decided from the exact numbers (``rho_at_zero_exceeds``)."""
    import numpy as np

    m = len(edges)
    bounds = [rho_zero_enclosure(f) for f in funcs]
    positive = np.array([_positive(f, b) for f, b in zip(funcs, bounds, strict=True)])
    lo = np.array([b[0] if b is not None else np.nan for b in bounds])[codes][:, None]
    hi = np.array([b[1] if b is not None else np.nan for b in bounds])[codes][:, None]
    bad_rho = np.flatnonzero(~positive[codes]) if m else np.zeros(0, dtype=np.intp)
    a = values[edges[:, 0] - 1]
    b = values[edges[:, 1] - 1]
    with np.errstate(all="ignore"):
        diff = np.abs(a - b)
        err = 2 * _U * (diff + (np.abs(a) + np.abs(b) if rounded else diff)) + 4 * _TINY
        inside_f = diff + err < lo * (1 - 2 * _U)
        outside_f = diff - err >= hi * (1 + 2 * _U)
        ratio = diff / np.where(lo > 0, (lo + hi) / 2, np.nan)
    decided = np.where(inside_f, 1, np.where(outside_f, 0, -1)).astype(np.int8)
    open_rows, open_k = np.nonzero(decided < 0)
    for row, k in zip(open_rows.tolist(), open_k.tolist(), strict=True):
        if not positive[codes[row]]:
            continue
        i, j = int(edges[row, 0]), int(edges[row, 1])
        magnitude = abs(exact_of(i - 1, k) - exact_of(j - 1, k))
        func = funcs[int(codes[row])]
        verdict = rho_at_zero_exceeds(func, magnitude)
        decided[row, k] = -1 if verdict is None else int(verdict)
        rho = func.exact_rational_at_zero() or (Fraction(lo[row, 0]) if lo[row, 0] > 0 else None)
        shown = None if rho is None or rho <= 0 else finite_float(magnitude / rho)
        ratio[row, k] = np.inf if shown is None else shown
    return A3Decision(decided, np.nan_to_num(ratio, nan=np.inf, posinf=np.inf), len(open_rows),
                      int(bad_rho[0]) if len(bad_rho) else None)


def _positive(func: PerformanceFunction, bounds: tuple[float, float] | None) -> bool:
    """Whether ρ(0) is a positive real number: exactly for the exponential family, else by the
    midpoint of its enclosure (as `ppc_verify.design._performance.rho_at_zero_float` reports it)."""
    exact0 = func.exact_rational_at_zero()
    if exact0 is not None:
        return exact0 > 0
    return bounds is not None and (bounds[0] + bounds[1]) / 2 > 0


def assumption3_initial(design: Design, signal: SwitchingSignal | None = None) -> AssumptionA3:
    """Assumption 3 at t = 0: every edge of the first graph starts inside both funnels (decided
    exactly, in O(N + M); see docs/theory.md, 'Assumption 3 at t = 0')."""
    import numpy as np

    state = design.initial_values()
    if state is None:
        return AssumptionA3(
            holds=None, edge=None,
            reason="no initial_state: validation samples random initial states inside the funnels",
        )
    first = (signal or signal_of(design)).cycle[0].graph
    edges = design.graph_edges(first)
    worst: dict[str, float] = {"y": 0.0, "z": 0.0}
    for which in ("y", "z"):
        funcs, codes = edge_function_codes(design, which, edges)
        values, exact = (state.x, state.exact_x) if which == "y" else (state.v, state.exact_v)
        decision = assumption3_at_zero(edges, values, exact, state.rounded, funcs, codes)
        ratios = decision.ratio
        worst[which] = float(ratios.max(initial=0.0))
        failing = np.flatnonzero((decision.inside != 1).any(axis=1))
        bad_rho = decision.rho_bad
        if bad_rho is not None and (len(failing) == 0 or bad_rho <= failing[0]):
            i, j = (int(a) for a in edges[bad_rho])
            why = f"rho_{which}(0) of edge [{i}, {j}] is not a positive real number"
            return _a3_failed(worst, [i, j], which, why)
        if len(failing):
            row = int(failing[0])
            k = int(np.flatnonzero(decision.inside[row] != 1)[0])
            i, j = (int(a) for a in edges[row])
            symbol = "ŷ" if which == "y" else "ẑ"
            ratio = float(ratios[row, k])
            shown = f"{ratio:.6g}" if math.isfinite(ratio) else "a huge value"
            why = (
                f"|{symbol}| = {shown} ≥ 1 on edge [{i}, {j}] of {shown_name(first)} at t = 0"
                if decision.inside[row, k] == 0
                else f"could not decide whether edge [{i}, {j}] starts inside its {which} funnel"
            )
            return _a3_failed(worst, [i, j], which, why)
    return AssumptionA3(holds=True, max_abs_yhat=finite_float(worst["y"]) or 0.0,
                        max_abs_zhat=finite_float(worst["z"]) or 0.0, edge=None)


def _a3_failed(worst: dict[str, float], edge: list[int], which: str, why: str) -> AssumptionA3:
    return AssumptionA3(
        holds=False, max_abs_yhat=finite_float(worst["y"]), max_abs_zhat=finite_float(worst["z"]),
        edge=edge, which=which, reason=why,  # type: ignore[arg-type]
    )
