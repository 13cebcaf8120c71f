"""A certified upper bound of the peak control input ``|u_i,k(t)|`` over the proof's steps.

Every validated step encloses every solution from the set in its a priori box ``X`` on the whole
step ``[t₀, t₀ + h]`` (`ppc_verify.proof._lohner`, step 1). ``u`` there is
`ppc_verify.closed_loop.ClosedLoop.control` — the one definition of protocol (u1)'s input — in
`ARB` on ``X`` with the funnels' balls on the time interval: a ball containing ``u_i,k(t)`` for
every solution and every ``t`` of the step. The largest upper end over the steps, the agents and
the coordinates bounds the peak ``|u|`` on the time the steps cover; once they cover ``[0, T]``
(the proof is proven), that is the peak over ``[0, T]`` for the whole initial set, and
``limits.u_max`` is certified when the bound is ≤ it (docs/proof.md, "Control input").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from flint import arb

from .._numbers import format_exact
from ..closed_loop import ARB
from ._bounds_adapter import fraction_to_arb
from ._decide import float_up as _up
from ._funnels import FunnelUndefined

if TYPE_CHECKING:
    from ..design import Design
    from ._lohner import StepResult
    from ._run import PieceOutcome
    from ._system import GraphLoop, ProofSystem

__all__ = ["ControlBound", "control_summary"]

Observer = Callable[[Fraction, "GraphLoop", "StepResult"], None]


class ControlBound:
    """The certified peak ``|u|`` over the validated steps of one piece, and where it is attained."""

    def __init__(self, system: ProofSystem) -> None:
        self.system = system
        self.upper: arb | None = None  # the largest upper bound of |u_i,k| so far (an exact point)
        self.where: tuple[int, int, Fraction, Fraction] = (0, 0, Fraction(0), Fraction(0))
        self.until = Fraction(0)  # the steps cover [0, until] without a gap
        self.lost = False  # a step whose u could not be bounded (or a gap): no bound is certified

    def observe(self, t0: Fraction, g: GraphLoop, result: StepResult) -> None:
        """Raise the bound to ``|u|`` on the a priori box of the step ``[t₀, t₀ + h]``."""
        if self.lost:
            return
        if t0 != self.until or not result.box:
            self.lost = True
            return
        lo, hi = fraction_to_arb(t0), fraction_to_arb(t0 + result.h)
        try:
            ry, rz = self.system.rho_balls(g, lo.union(hi))
        except FunnelUndefined:
            self.lost = True
            return
        d = self.system.dimension
        for pos, value in enumerate(g.loop_arb.control(ARB, list(result.box), ry, rz)):
            if not value.is_finite():
                self.lost = True
                return
            top = abs(value).upper()
            if self.upper is None or top > self.upper:
                self.upper = top
                self.where = (pos // d, pos % d, t0, t0 + result.h)
        self.until = t0 + result.h

    def chained(self, observer: Observer | None) -> Observer:
        """An observer of the integration that feeds this bound, then ``observer`` (when given)."""

        def both(t0: Fraction, g: GraphLoop, result: StepResult) -> None:
            self.observe(t0, g, result)
            if observer is not None:
                observer(t0, g, result)

        return both

    def to_json(self) -> dict[str, Any] | None:
        """``{"peak_upper", "agent" (1-based), "coordinate", "t": [lo, hi], "until", "until_exact"}``:
        ``|u_i,k(t)| ≤ peak_upper`` for every solution from the piece and every ``t`` in
        ``[0, until]``; None when no step was bounded."""
        if self.upper is None or self.lost:
            return None
        agent, coordinate, t_lo, t_hi = self.where
        return {"peak_upper": _up(self.upper), "agent": agent + 1, "coordinate": coordinate,
                "t": [float(t_lo), float(t_hi)], "until": float(self.until), "until_exact": str(self.until)}


def control_summary(design: Design, horizon: Fraction, pieces: Sequence[PieceOutcome]) -> dict[str, Any] | None:
    """The certified peak ``|u|`` over ``[0, horizon]`` for the whole initial set (the largest of
    the pieces'), and whether it certifies ``limits.u_max``; None unless every piece's steps
    cover ``[0, horizon]`` (a proof that stopped early certifies no peak over ``[0, T]``)."""
    blocks = [p.control for p in pieces]
    if not blocks or any(b is None or Fraction(b["until_exact"]) != horizon for b in blocks):
        return None
    worst = max((b for b in blocks if b is not None), key=lambda b: b["peak_upper"])
    out = {k: worst[k] for k in ("peak_upper", "agent", "coordinate", "t")}
    limit = None if design.limits is None else design.limits.u_max
    out["u_max"] = None if limit is None else format_exact(limit)
    # the float peak_upper is itself an upper bound: compared exactly with the exact limit
    out["u_max_certified"] = None if limit is None else Fraction(worst["peak_upper"]) <= limit
    return out
