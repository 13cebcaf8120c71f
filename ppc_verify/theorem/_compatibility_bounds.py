"""F1 by interval branch-and-bound, for ``ρ_z + ρ̇_y`` given as any expression.

Boxes of ``[0, T]`` are enclosed with arb balls (the natural enclosure intersected with a
mean-value form); the tail ``[T, ∞)`` is proven positive by `eval_ext`. Boxes where the margin
may be ``≤ 0`` are split down to a width; those that remain are the window, an outer enclosure
(see docs/theory.md, 'Funnel compatibility (beyond the paper)').
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING

from flint import arb

from .._budget import Deadline
from .._errors import BudgetExceeded
from ..bounds._balls import fraction_to_arb, working_precision
from ._compatibility import (
    PREC,
    Decision,
    Interval,
    _decimal,
    arb_ball,
    enclosure_text,
    lower_end,
    merge_intervals,
    upper_end,
)

if TYPE_CHECKING:
    import sympy

__all__ = ["decide_by_extremum", "decide_by_intervals"]

TAIL_STARTS = [Fraction(2) ** k for k in range(-2, 21)]
"""Where the branch-and-bound tries to prove the tail ``[T, ∞)`` positive."""
SIGN_WIDTH = Fraction(1, 2**42)
"""Boxes straddling 0 are split down to this width (relative to max(1, t))."""
MIN_WIDTH = Fraction(1, 10**7)
"""Boxes that may hold the minimum are split down to this width (relative to max(1, t))."""
TAIL_SHARPENING = 6
"""Doublings of ``T`` tried after the tail is first proven positive."""
MAX_BOXES = 40_000
"""Box evaluations of one branch-and-bound run."""


class _Enclose:
    """Enclosures of ``m`` on boxes: the natural one intersected with a mean-value form."""

    def __init__(self, m: sympy.Expr) -> None:
        import sympy

        from ..bounds._arb_eval import ArbFunction
        from ..expressions._parser import T

        self.f = ArbFunction(m)
        self.df = ArbFunction(sympy.diff(m, T))

    def box(self, a: Fraction, b: Fraction) -> arb:
        x = arb_ball(a, b)
        natural = self.f(x)
        mid = fraction_to_arb((a + b) / 2)
        try:
            mean = self.f(mid) + self.df(x) * (x - mid)
        except ArithmeticError:  # _expression_nodes.Undefined: no mean-value enclosure here
            return natural
        both = natural.intersection(mean)
        return both if both.is_finite() else natural

    def point(self, t: Fraction) -> arb:
        return self.f(fraction_to_arb(t))


def _prove_tail(m: sympy.Expr, deadline: Deadline) -> tuple[Fraction | None, Fraction | None]:
    """A ``T`` with ``m > 0`` proven on ``[T, ∞)``, and the enclosure's lower end there (a few
    more doublings after the first success sharpen that lower end, which bounds the infimum)."""
    found: tuple[Fraction | None, Fraction | None] = (None, None)
    extra = 0
    from ..bounds._expression_nodes import Undefined
    from ..bounds._ext_interval import eval_ext

    for start in TAIL_STARTS:
        deadline.check("F1 tail")
        try:
            tail = eval_ext(m, start)
        except Undefined:
            continue
        if isinstance(tail.lo, Fraction) and tail.lo > 0:
            if found[1] is not None and tail.lo <= found[1] * Fraction(1001, 1000):
                break
            found = (start, tail.lo)
        if found[0] is not None:
            extra += 1
            if extra > TAIL_SHARPENING:
                break
    return found


def _refine(enc: _Enclose, end: Fraction, deadline: Deadline) -> tuple[list[Interval], arb, Fraction, bool]:
    """Branch-and-bound on ``[0, end]``: the suspect boxes (lower end ≤ 0), an enclosure of the
    minimum, the best point found, and whether some point or box is proven negative."""
    queue: list[tuple[Fraction, Fraction]] = [(Fraction(0), end)]
    suspects: list[Interval] = []
    best_t, best_ball = Fraction(0), arb("inf")
    try:
        best_ball = enc.point(Fraction(0))
    except ArithmeticError:  # _expression_nodes.Undefined: m(0) has no enclosure (e.g. rho' infinite at 0)
        pass
    leaf_low: Fraction | None = None
    negative = bool(best_ball < 0)
    evaluations = 0
    while queue:
        a, b = queue.pop(0)
        evaluations += 1
        if evaluations > MAX_BOXES or deadline.expired():
            suspects += [(a, b), *queue]
            return suspects, best_ball.union(arb("-inf")), best_t, negative
        mid = (a + b) / 2
        scale = max(Fraction(1), b)
        try:
            v, pm = enc.box(a, b), enc.point(mid)
        except ArithmeticError:  # _expression_nodes.Undefined
            v = pm = arb("nan")
        if pm.is_finite() and pm.upper() < best_ball.upper():
            best_t, best_ball = mid, pm
        negative = negative or bool(pm < 0) or bool(v < 0)
        if not v.is_finite():
            if b - a > SIGN_WIDTH * scale:
                queue += [(a, mid), (mid, b)]
            else:
                suspects.append((a, b))
                leaf_low = None if leaf_low is None else min(leaf_low, lower_end(best_ball))
            continue
        lo = lower_end(v)
        best_hi = best_ball.upper()
        near_min = (not best_hi.is_finite() or lo < upper_end(best_hi)) and b - a > MIN_WIDTH * scale
        straddles = lo <= 0 and not v < 0 and b - a > SIGN_WIDTH * scale
        if near_min or straddles:
            queue += [(a, mid), (mid, b)]
            continue
        leaf_low = lo if leaf_low is None else min(leaf_low, lo)
        if lo <= 0:
            suspects.append((a, b))
    low = best_ball if leaf_low is None else fraction_to_arb(leaf_low).union(best_ball)
    return suspects, low, best_t, negative


def decide_by_intervals(m: sympy.Expr, deadline: Deadline) -> Decision:
    """Branch-and-bound on ``[0, T]`` and a proven tail."""
    from ..bounds._expression_nodes import UnsupportedExpression

    method = "interval branch-and-bound with a proven tail"
    try:
        enc = _Enclose(m)
        with working_precision(PREC):
            start, tail_lo = _prove_tail(m, deadline)
            end = start if start is not None else TAIL_STARTS[-1]
            suspects, low, best_t, negative = _refine(enc, end, deadline)
            if tail_lo is not None and fraction_to_arb(tail_lo) < low:
                low = low.union(fraction_to_arb(tail_lo))
    except UnsupportedExpression as exc:
        return Decision(holds=None, method=method, reason=f"F1 cannot be decided for this expression: {exc}")
    except BudgetExceeded:
        return Decision(holds=None, method=method, reason="time budget exhausted before F1 was decided")
    except ArithmeticError as exc:  # _expression_nodes.Undefined outside a box: no information
        return Decision(holds=None, method=method, reason=f"rho_z + d/dt rho_y cannot be enclosed: {exc}")
    window = merge_intervals(suspects + ([] if start is not None else [(end, None)]))
    value = float(low.mid()) if low.is_finite() else None
    worst = Decision(holds=None, worst_t=best_t, margin=enclosure_text(low),
                      margin_value=value if value is not None and math.isfinite(value) else None, method=method)
    if not window:
        worst.holds = True
        return worst
    worst.window = window
    if negative:
        worst.holds = False
        return worst
    where = ", ".join(f"[{float(a):.6g}, {'inf' if b is None else f'{float(b):.6g}'}]" for a, b in window[:3])
    worst.reason = (
        f"rho_z + d/dt rho_y could not be shown positive on {where}"
        + ("" if start is not None else f" (no tail beyond t = {end} proven positive)")
        + f"; smallest enclosure {worst.margin}"
    )
    return worst


NONPOSITIVE_UPTO = 64
"""The set where the margin is <= 0 is enclosed by bisection on [0, 64] (beyond: tail proof)."""


def decide_by_extremum(m: sympy.Expr, deadline: Deadline) -> Decision | None:
    """F1 from the bounds engine's rigorous ``inf_t m(t)`` (see docs/theory.md, "Computing ᾱ");
    None when that infimum could not be proven or is exactly 0 (the caller tries another route).
    """
    from ..bounds._extremum import extremum, nonpositive_set

    res = extremum(m, kind="inf", budget_seconds=max(0.5, deadline.remaining() / 2))
    sign = res.sign() if res.valid else None
    if sign is None or sign == 0:
        return None
    assert res.lower is not None and res.upper is not None

    def text(q: Fraction | float, up: bool) -> str:
        return _decimal(q, up) if isinstance(q, Fraction) else ("inf" if q > 0 else "-inf")

    margin = f"[{text(res.lower, False)}, {text(res.upper, True)}]"
    finite = [q for q in (res.lower, res.upper) if isinstance(q, Fraction)]
    value = float(sum(finite, Fraction(0)) / len(finite)) if len(finite) == 2 else None
    at = Fraction(res.at) if isinstance(res.at, float) and math.isfinite(res.at) else None
    decision = Decision(holds=sign > 0, worst_t=at, margin=margin, margin_value=value,
                        method="bounds engine: " + res.method)
    if sign < 0:
        decision.window = merge_intervals(nonpositive_set(m, upto=NONPOSITIVE_UPTO))
    return decision
