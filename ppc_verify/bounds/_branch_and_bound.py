"""The interval branch-and-bound: a rigorous enclosure of sup α over the bounded search ``[0, T]``.

Boxes are bounded with arb balls (natural interval extension intersected with the mean-value
form; a box where α' has one sign is bounded by α at its maximizing end) and split in order of
their exact upper bounds until the best certified value of α is within the tolerance; the tail
``t >= T`` comes proven from ``_tail`` (see docs/theory.md, "Computing ᾱ").
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import sympy
from flint import arb

from ..design._numbers import format_exact
from ._alpha_bar import REL_TOL
from ._analysis import PREC, Analysis, num_text
from ._arb_eval import const_arb, interval_ball
from ._balls import arb_to_fraction, fraction_to_arb, working_precision
from ._expression_nodes import Undefined
from ._outcomes import Failure, Outcome, failure
from ._tail import Tail, TailKind, find_tail

__all__ = ["Numeric", "all_below", "numeric"]

ABS_TOL = 1e-13  # ... or <= ABS_TOL near 0


class Unsupported(Exception):
    """Internal: this route cannot handle the expression (``failure`` says why)."""

    def __init__(self, failure: Failure) -> None:
        super().__init__(failure.message)
        self.failure = failure


@dataclass(order=True)
class Box:
    """A box of the search with its exact upper bound (the heap orders by ``key``)."""

    key: Fraction | float  # minus the exact upper bound (-inf: no bound yet), so the heap is exact
    seq: int
    lo: arb = field(compare=False)
    hi: arb = field(compare=False)
    upper: arb | None = field(compare=False)  # None: no information yet
    leaf: arb | None = field(compare=False, default=None)  # monotone: max at this point
    piece: int = field(compare=False, default=0)


@dataclass
class Numeric:
    """The route's result: ``lower <= sup <= upper`` exactly, an exact sup when one was found."""

    upper: Fraction
    lower: Fraction
    argmax: float | str | None
    exact: sympy.Expr | None
    method: str


def sample_lb(an: Analysis, upto: Fraction, n: int = 64) -> arb | None:
    """max of certified lower values α(t_i) at sample points of [0, upto] (or None)."""
    best: arb | None = an.lb_hint
    for p in an.pieces:
        a = arb_to_fraction(p.lo)
        b = upto if p.hi is None else min(arb_to_fraction(p.hi), upto)
        if b < a:
            continue
        for i in range(n + 1):
            x = fraction_to_arb(a + (b - a) * Fraction(i, n)).mid()
            if not p.inside(x):
                continue
            try:
                v = p.alpha(x).lower()
            except Undefined:
                continue
            if best is None or v > best:
                best = v
    return best


def bound_box(
    an: Analysis, k: int, lo: arb, hi: arb, witness: Callable[[arb, arb, int], None]
) -> tuple[arb | None, arb | None]:
    """(upper bound of α on [lo, hi] or None, the maximizing end when α is monotone there).

    Upper bound: natural extension ∩ mean-value form; a box where α' has one sign is
    bounded by α at its right end. Point values seen on the way go to ``witness``.
    """
    p = an.pieces[k]
    box = interval_ball(lo, hi)
    if lo == hi:
        try:
            v = p.alpha(lo)
        except Undefined:
            raise Unsupported(failure(Outcome.not_evaluable_at, t=num_text(lo))) from None
        witness(v, lo, k)
        return v.upper(), lo
    d: arb | None
    try:
        a, d = p.alpha_and_slope(box)
    except Undefined:
        try:
            a = p.alpha(box)
            d = None
        except Undefined:
            return None, None
    end = lo if d is not None and d <= 0 else hi if d is not None and d >= 0 else None
    if end is not None:
        v_end: arb | None
        try:
            v_end = p.alpha(end)
        except Undefined:
            v_end = None
        if v_end is not None:
            witness(v_end, end, k)
            return v_end.upper(), end
    m = ((lo + hi) / 2).mid()
    up = a.upper()
    try:
        am = p.alpha(m)
        witness(am, m, k)
        if d is not None:
            mvf = (am + d * (box - m)).upper()
            if mvf < up:
                up = mvf
    except Undefined:
        pass
    return up, None


def all_below(an: Analysis, regions: list[tuple[int, arb, arb]], target: arb) -> bool:
    """Prove α <= target on every region (bisection; False when it cannot)."""
    exceeded = False

    def witness(v: arb, x: arb, k: int) -> None:
        nonlocal exceeded
        if an.pieces[k].inside(x) and v.lower() > target:
            exceeded = True

    stack = list(regions)
    boxes = 0
    while stack:
        an.check("proving the symbolic maximum")
        k, lo, hi = stack.pop()
        up, _leaf = bound_box(an, k, lo, hi, witness)
        if exceeded:
            return False
        if up is not None and up <= target:
            continue
        boxes += 1
        m = ((lo + hi) / 2).mid()
        if boxes > 20000 or not (lo < m < hi) or (hi - lo) < arb(2) ** -70 * (1 + abs(lo)):
            return False
        stack.append((k, m, hi))
        stack.append((k, lo, m))
    return True


def maximize(
    an: Analysis, regions: list[tuple[int, arb, arb]], rel_tol: float, lb0: arb | None
) -> tuple[arb, arb, arb, list[Box]]:
    """Branch-and-bound: (upper, lower, argmax point, remaining boxes) of α over regions."""
    seq = itertools.count()
    lb: arb | None = lb0
    lb_t: arb | None = None
    heap: list[Box] = []

    def witness(v: arb, x: arb, k: int) -> None:
        nonlocal lb, lb_t
        if not an.pieces[k].inside(x):
            return
        low = v.lower()
        if lb is None or low > lb:
            lb, lb_t = low, x

    def evaluate(k: int, lo: arb, hi: arb) -> Box:
        up, leaf = bound_box(an, k, lo, hi, witness)
        key: Fraction | float = -math.inf if up is None else -arb_to_fraction(up.upper())
        return Box(key, next(seq), lo, hi, up, leaf, k)

    for k, lo, hi in regions:
        for x in (lo, hi):
            try:
                witness(an.pieces[k].alpha(x), x, k)
            except Undefined:
                pass
        heapq.heappush(heap, evaluate(k, lo, hi))
    while heap:
        an.check("branch-and-bound on alpha")
        top = heap[0]
        if top.upper is not None and lb is not None:
            # exact comparison: the heap's top has the largest upper bound of all boxes
            lb_q = arb_to_fraction(lb.lower())
            tol = Fraction(max(rel_tol * abs(float(lb_q)), ABS_TOL * (rel_tol / REL_TOL)))
            if -top.key <= lb_q + tol or top.leaf is not None:
                break
        box = heapq.heappop(heap)
        m = ((box.lo + box.hi) / 2).mid()
        if not (box.lo < m < box.hi) or (box.hi - box.lo) < arb(2) ** -70 * (
            1 + abs(box.lo)
        ):
            raise Unsupported(failure(Outcome.not_enclosable_near, t=num_text(m)))
        heapq.heappush(heap, evaluate(box.piece, box.lo, m))
        heapq.heappush(heap, evaluate(box.piece, m, box.hi))
    if lb is None:
        raise Unsupported(failure(Outcome.not_evaluable))
    upper = heap[0].upper if heap else lb
    assert upper is not None
    return upper, lb, lb_t if lb_t is not None else arb(0), heap


def numeric(an: Analysis, rel_tol: float = REL_TOL, prec: int = PREC) -> Numeric | Failure:
    """The rigorous numeric route (a failure when something cannot be proven)."""
    tail: Tail | None = None
    with working_precision(prec):
        if an.periodic is None:
            found = find_tail(an, lambda upto: sample_lb(an, upto))
            if isinstance(found, Failure):
                return found
            tail = found
        regions = _search_regions(an, tail)
        an.regions, an.tail = regions, tail
        try:
            upper, lower, at, boxes = maximize(an, regions, rel_tol, an.lb_hint)
        except Unsupported as exc:
            return exc.failure
        exact: sympy.Expr | None = None
        argmax: float | str | None = float(at.mid())
        if tail is not None and tail.limit is not None:
            lball = const_arb(tail.limit)
            if lball.lower() > upper:
                exact, argmax = tail.limit, "inf"
                upper, lower = lball.upper(), lball.lower()
            elif lball.upper() > upper:
                upper = lball.upper()
                lower = lower if lower > lball.lower() else lball.lower()
        if exact is None and boxes:
            exact_at = exact_at_leaf(an, boxes)
            if exact_at is not None:
                exact, argmax = exact_at
        method = _method_text(an, tail)
        try:
            up_f = arb_to_fraction(upper)
            lo_f = arb_to_fraction(lower)
        except ValueError:
            return failure(Outcome.non_finite_bound)
        if up_f < lo_f:
            # a certified value of alpha above the "upper bound": never report it
            return failure(Outcome.inconsistent_enclosure)
        return Numeric(up_f, lo_f, argmax, exact, method)


def _search_regions(an: Analysis, tail: Tail | None) -> list[tuple[int, arb, arb]]:
    """(piece, lo, hi) of the bounded search: every piece, the last one cut at the tail's t0."""
    regions: list[tuple[int, arb, arb]] = []
    for k, p in enumerate(an.pieces):
        if p.hi is not None:
            regions.append((k, p.lo, p.hi))
        else:
            assert tail is not None
            t0 = fraction_to_arb(tail.t0)
            t0 = t0 if t0.is_exact() else t0.upper()
            regions.append((k, p.lo, t0 if t0 > p.lo else p.lo))
    return regions


def _method_text(an: Analysis, tail: Tail | None) -> str:
    """How the numeric route proved its enclosure, as the report's ``method`` says it."""
    span = [arb_to_fraction(p.lo) for p in an.pieces]
    end = (
        an.pieces[-1].b
        if an.periodic is not None
        else (tail.t0 if tail is not None else None)
    )
    method = (
        f"interval branch-and-bound on [{format_exact(span[0])}, {end}]"
        + (f" ({len(an.pieces)} pieces)" if len(an.pieces) > 1 else "")
    )
    if an.periodic is not None:
        method += f", rho periodic with period {an.periodic} (checked symbolically)"
    elif tail is not None:
        method += ", " + tail.how
        start = format_exact(span[0])
        if len(an.pieces) == 1 and tail.t0 == span[0] and tail.kind is TailKind.decreasing:
            method = (
                f"alpha' <= 0 on t >= {start} (interval proof): sup = alpha({start})"
            )
        elif len(an.pieces) == 1 and tail.t0 == span[0] and tail.kind is TailKind.increasing:
            method = (
                f"alpha' >= 0 on t >= {start} (interval proof): sup = limit at infinity "
                "(computed symbolically)"
            )
    return method


def exact_at_leaf(an: Analysis, boxes: list[Box]) -> tuple[sympy.Expr, float] | None:
    """If the maximum is a monotone box's end at an exact point of its piece: α there."""
    top = min(boxes)
    if top.leaf is None or top.upper is None:
        return None
    p = an.pieces[top.piece]
    value = p.alpha(top.leaf)
    others = [b for b in boxes if b is not top]
    if any(b.upper is None or b.upper > value.lower() for b in others):
        return None
    q = arb_to_fraction(top.leaf)
    point = sympy.Rational(q.numerator, q.denominator)
    if point < p.a or (p.b is not None and point > p.b):
        return None
    return an.alpha_expr(p).subs(an.t, point), float(q)


