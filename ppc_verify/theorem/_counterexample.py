"""A constructive counterexample to Theorem 1's conclusion when F1 fails at t = 0.

If ``−ρ̇_y,l(0) > ρ_z,l(0)`` on an edge ``l`` of the first graph, start that edge at
``ŷ = 1 − δ``, ``ẑ = 0`` and every other agent at the origin at rest. Whatever the control, while
both funnels hold ``y(t) − ρ_y(t) > −δ ρ_y(0) + ∫_0^t −(ρ_z + ρ̇_y)``, so a funnel is left before
the first ``t`` where that integral reaches ``δ ρ_y(0)`` — about ``δ ρ_y(0) / (−ρ̇_y(0) − ρ_z(0))``.
The bound is proven with arb enclosures, the breach is then shown by simulation
(see docs/theory.md, 'Funnel compatibility (beyond the paper)'). When both funnels are of the
exponential family (also written as expressions), the margin is the closed form of
`ppc_verify.theorem._compatibility` and everything is done in arb without sympy; any other margin is
evaluated through sympy and `ppc_verify.bounds._arb_eval.ArbFunction`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from flint import arb

from .._budget import time_limit
from .._check_report import CompatibilityReport, CounterexampleReport
from .._errors import BudgetExceeded
from .._numbers import exact_to_json, log_of
from ..bounds import arb_to_fraction, fraction_to_arb
from ..bounds import working_precision as _precision
from ..design import Design, InitialState, PerformanceFunction
from ._compatibility import active_edge_pairs, exponential_family_sum

if TYPE_CHECKING:
    from ._topology import SwitchingSignal

# sympy loads only for a margin outside the closed form (see `_sympy_edge_data`)

__all__ = ["Construction", "construct", "counterexample"]

SHARE = Fraction(1, 4)
"""The breach is aimed at this share of the first dwell segment (and of the F1 window)."""
MAX_DELTA = Fraction(1, 10)
MAX_TRIES = 8
"""Edges of one failing pair tried before giving up on a construction."""
CONSTRUCTION_SECONDS = 10.0
"""Time for building and proving the counterexample (before its simulation)."""
SIMULATION_SECONDS = 30.0
"""Wall time of the counterexample's simulation."""

Margin = Callable[[arb], "arb | None"]
"""An enclosure of ``m(t) = ρ_z(t) + ρ̇_y(t)`` on a ball of ``t``; None where it is undefined."""


@dataclass(frozen=True)
class Construction:
    """The counterexample's design (with its ``initial_state``) and what proves the breach."""

    design: Design
    edge: list[int]
    delta: Fraction
    t_bound: Fraction | None
    horizon: Fraction


@dataclass(frozen=True)
class _EdgeData:
    """What the construction needs of one (ρ_y, ρ_z) pair that fails F1 at t = 0."""

    rho_y0: arb
    rho_y0_exact: Fraction | None
    gap: arb
    margin: Margin
    window_end: float | None


def _failing_groups(
    design: Design, comp: CompatibilityReport, signal: SwitchingSignal
) -> Iterator[tuple[_EdgeData, list[list[int]]]]:
    """Each (ρ_y, ρ_z) pair with ``−ρ̇_y(0) − ρ_z(0) > 0`` proven, with its edges in the first graph."""
    first = set(map(tuple, design.graph_edges(signal.cycle[0].graph).tolist()))
    ends = {(r.y, r.z): (r.window[0][1] if r.window and r.window[0][0] == 0 else None)
            for r in comp.edges if r.holds is False}
    for fy, fz, members in active_edge_pairs(design, signal).values():
        in_first = [edge for edge in members if tuple(edge) in first]
        if not in_first or (fy.path, fz.path) not in ends:
            continue
        data = _edge_data(fy, fz, ends[(fy.path, fz.path)])
        if data is not None:
            yield data, in_first


def _edge_data(fy: PerformanceFunction, fz: PerformanceFunction, window_end: float | None) -> _EdgeData | None:
    data = _closed_edge_data(fy, fz, window_end)
    if data is None:
        data = _sympy_edge_data(fy, fz, window_end)
    if data is None or not (data.gap > 0 and data.rho_y0 > 0):
        return None
    return data


def _closed_edge_data(fy: PerformanceFunction, fz: PerformanceFunction, window_end: float | None) -> _EdgeData | None:
    """The exponential family on both sides: ``m`` in closed form, ``ρ_y(0)`` and ``m(0)`` exact."""
    closed = exponential_family_sum(fy, fz)
    rho_exact = fy.exact_rational_at_zero()
    if closed is None or rho_exact is None:
        return None
    m0 = closed.c0 + sum((c for c, _ in closed.terms), Fraction(0))
    with _precision(128):
        rho_y0, gap = fraction_to_arb(rho_exact), fraction_to_arb(-m0)
    return _EdgeData(rho_y0, rho_exact, gap, closed.at, window_end)


def _sympy_edge_data(fy: PerformanceFunction, fz: PerformanceFunction, window_end: float | None) -> _EdgeData | None:
    """Any other margin: ``m`` formed by sympy, enclosed by `ArbFunction`."""
    from ..bounds import ArbFunction, Undefined, UnsupportedExpression
    from ._compatibility import margin_expression

    try:
        m = ArbFunction(margin_expression(fy, fz))
        rho = ArbFunction(fy.sympy_expr())
        with _precision(128):
            rho_y0, gap = rho(arb(0)), -m(arb(0))
    except (Undefined, UnsupportedExpression, ValueError, TypeError):
        return None

    def margin(t: arb) -> arb | None:
        try:
            return m(t)
        except Undefined:
            return None

    exact = fy.exact_rational_at_zero()
    return _EdgeData(rho_y0, exact if exact is not None else _exact_point(rho_y0), gap, margin, window_end)


def _short_below(x: float) -> Fraction:
    """A power of ten not above ``x``, as an exact Fraction (``MAX_DELTA`` for a huge or odd ``x``)."""
    if not (math.isfinite(x) and x > 0):
        return MAX_DELTA
    return Fraction(10) ** max(math.floor(math.log10(x)), -300)


def _rational_below(x: arb) -> Fraction | None:
    """A short rational not above the ball ``x`` (8 significant digits); None unless ``x > 0``."""
    if not (x > 0 and x.is_finite()):
        return None
    lo = arb_to_fraction(x.lower())
    if lo <= 0:
        return None
    scale = Fraction(10) ** (7 - math.floor(log_of(lo) / math.log(10)))
    return Fraction(math.floor(lo * scale)) / scale


def _prove_bound(m: Margin, deficit: arb, gap: arb, limit: Fraction | None) -> Fraction | None:
    """A ``t`` (inside the first segment) with ``t · min_{[0, t]} (−m) ≥ deficit``, proven."""
    t = arb_to_fraction((deficit / gap).upper()) * Fraction(51, 50)
    t = Fraction(math.ceil(t * 10**6), 10**6)
    with _precision(128):
        for _ in range(40):
            if limit is not None and t >= limit:
                return None
            value = m(fraction_to_arb(Fraction(0)).union(fraction_to_arb(t)))
            if value is None:
                return None
            low = -value.upper()
            if low > 0 and fraction_to_arb(t) * low >= deficit:
                return t
            t = Fraction(math.ceil(t * Fraction(11, 10) * 10**6), 10**6)
    return None


def construct(design: Design, comp: CompatibilityReport, signal: SwitchingSignal) -> Construction | None:
    """The counterexample design, or None when F1 does not provably fail at t = 0 on an edge of
    the first graph (or no tried construction starts inside both funnels)."""
    from ._assumption3 import assumption3_initial

    segment = signal.cycle[0].length
    for data, edges in _failing_groups(design, comp, signal):
        limits = [float(v) for v in (segment, data.window_end, design.simulation.horizon) if v is not None]
        target = min(limits) * float(SHARE)
        with _precision(128):
            ratio = float((data.gap / data.rho_y0).lower())  # arb: no overflow for huge ρ
        delta = min(MAX_DELTA, _short_below(target * ratio))
        rho_exact = data.rho_y0_exact
        x0 = (1 - delta) * rho_exact if rho_exact is not None else _rational_below(
            data.rho_y0 * fraction_to_arb(1 - delta))
        if x0 is None:
            continue
        # the edge's first or second agent moved to the boundary (the other edges at that agent
        # may have narrower funnels); a few edges at most
        for edge in edges[:MAX_TRIES]:
            for agent in edge:
                cx = design.model_copy(update={"initial_state": _state(design, agent, x0)})
                if assumption3_initial(cx, signal).holds is True:
                    deficit = data.rho_y0 - fraction_to_arb(x0)
                    bound = _prove_bound(data.margin, deficit, data.gap, segment)
                    horizon = min(Fraction(segment) if segment is not None else design.simulation.horizon,
                                  design.simulation.horizon)
                    return Construction(cx, edge, delta, bound, horizon)
    return None


def _exact_point(ball: arb) -> Fraction | None:
    """The value of an exact ball (ρ_y(0) of the exponential family is dyadic or not: a
    non-dyadic rational comes back as a ball and is rounded down instead)."""
    return arb_to_fraction(ball) if ball.is_exact() else None


def _state(design: Design, agent: int, x0: Fraction) -> InitialState:
    zero = Fraction(0)
    d = design.dimension
    rows: list[Any] = [zero if d == 1 else tuple([zero] * d) for _ in range(design.agents)]
    rows_x = list(rows)
    rows_x[agent - 1] = x0 if d == 1 else tuple([x0] + [zero] * (d - 1))
    return InitialState(x=rows_x, v=rows)


def _state_json(state: InitialState) -> dict[str, list[Any]]:
    def value(v: Any) -> Any:
        return [exact_to_json(c) for c in v] if isinstance(v, tuple) else exact_to_json(v)

    return {"x": [value(v) for v in state.x], "v": [value(v) for v in state.v]}


def counterexample(
    design: Design, comp: CompatibilityReport, signal: SwitchingSignal
) -> tuple[CounterexampleReport, Construction] | None:
    """Construct and prove the counterexample: its report (``skipped``: not simulated yet) and the
    construction, whose design the caller simulates (``verdict``, a layer above the simulation)."""
    try:
        with time_limit(CONSTRUCTION_SECONDS, "counterexample"):
            built = construct(design, comp, signal)
    except (ArithmeticError, ValueError, BudgetExceeded):  # a ball too wide, a number out of range
        return None
    if built is None:
        return None
    state = built.design.initial_state
    assert isinstance(state, InitialState)
    report = CounterexampleReport(
        status="skipped", t_bound=None if built.t_bound is None else float(built.t_bound),
        edge=built.edge, delta=str(exact_to_json(built.delta)), initial_state=_state_json(state),
    )
    return report, built
