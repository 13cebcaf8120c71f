"""The interval branch-and-bound: boxes of ``[0, T]`` enclosed with arb balls, split, bounded.

Two searches over one box enclosure (the natural interval extension intersected with the
mean-value form):

* `numeric`: a rigorous enclosure of sup α (or of another objective) over the bounded search
  ``[0, T]``; a box where α' has one sign is bounded by α at its maximizing end, boxes are split
  in order of their exact upper bounds until the best certified value is within the tolerance;
  the tail ``t >= T`` comes proven from ``_tail`` (see docs/theory.md, "Computing ᾱ");
* `sign_search`: where a function ``m`` may be ``<= 0`` (an outer enclosure) and an enclosure of
  its minimum, with a tail ``[T, ∞)`` proven positive by `eval_ext` and a box budget — funnel
  compatibility F1 for any expression (docs/theory.md, "Funnel compatibility (beyond the paper)").
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING

import sympy
from flint import arb

from .._numbers import format_exact
from ._alpha_result import REL_TOL
from ._arb_eval import const_arb, interval_ball
from ._expression_nodes import Undefined
from ._flint_exact import arb_to_fraction, fraction_to_arb, working_precision
from ._outcomes import Failure, Outcome, failure
from ._pieces import PREC, Analysis, num_text
from ._tail import Tail, TailKind, find_tail

if TYPE_CHECKING:
    from .._budget import Deadline

__all__ = ["Numeric", "NumericMethod", "SignSearch", "all_below", "numeric", "sign_search"]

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
    how: NumericMethod

    @property
    def method(self) -> str:
        """How the enclosure was proven, for ᾱ (`NumericMethod.render`)."""
        return self.how.render("alpha")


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
        method = _method(an, tail)
        try:
            up_f = arb_to_fraction(upper)
            lo_f = arb_to_fraction(lower)
        except ValueError:
            return failure(Outcome.non_finite_bound)
        if up_f < lo_f or (tail is not None and _exceeded_beyond(an, tail.t0, up_f)):
            # a certified value of alpha above the "upper bound": never report it
            return failure(Outcome.inconsistent_enclosure)
        return Numeric(up_f, lo_f, argmax, exact, method)


TAIL_PROBES = 40
"""Points ``2^k · max(1, T)`` (k = 1 … 40) beyond the tail's start where `numeric` checks that
no certified value of the objective exceeds its upper bound (a guard: the tail's proof is the
proof; a tail argument that is wrong for the objective is caught here and fails closed)."""


def _exceeded_beyond(an: Analysis, t0: Fraction, upper: Fraction) -> bool:
    """Whether some certified value of the objective on the tail is above ``upper``."""
    last = an.pieces[-1]
    base = max(Fraction(1), t0)
    for k in range(1, TAIL_PROBES + 1):
        try:
            value = last.alpha(fraction_to_arb(base * 2**k))
        except ArithmeticError:  # Undefined, or a ball arithmetic error: no value there
            continue
        if value.lower() > fraction_to_arb(upper):
            return True
    return False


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


@dataclass(frozen=True)
class NumericMethod:
    """How the numeric route proved its enclosure: the bounded search and the tail's proof.

    A value, rendered by `render` with the objective's name (``alpha`` for ᾱ, ``f`` for an
    `~ppc_verify.bounds.Extremum`), never edited as text.
    """

    start: Fraction
    end: object  # the search's right end: the period's end, the tail's t0, or None
    pieces: int
    periodic: sympy.Expr | None
    tail: Tail | None

    def render(self, name: str = "alpha") -> str:
        """The report's ``method`` text."""
        start = format_exact(self.start)
        method = f"interval branch-and-bound on [{start}, {self.end}]" + (
            f" ({self.pieces} pieces)" if self.pieces > 1 else ""
        )
        tail = self.tail
        if self.periodic is not None:
            return method + f", rho periodic with period {self.periodic} (checked symbolically)"
        if tail is None:
            return method
        if self.pieces == 1 and tail.t0 == self.start and tail.kind is TailKind.decreasing:
            return f"{name}' <= 0 on t >= {start} (interval proof): sup = {name}({start})"
        if self.pieces == 1 and tail.t0 == self.start and tail.kind is TailKind.increasing:
            return (
                f"{name}' >= 0 on t >= {start} (interval proof): sup = limit at infinity "
                "(computed symbolically)"
            )
        return method + ", " + tail.how(name)


def _method(an: Analysis, tail: Tail | None) -> NumericMethod:
    """How the numeric route proved its enclosure (see `NumericMethod`)."""
    end = (
        an.pieces[-1].b
        if an.periodic is not None
        else (tail.t0 if tail is not None else None)
    )
    return NumericMethod(arb_to_fraction(an.pieces[0].lo), end, len(an.pieces), an.periodic, tail)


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




# --------------------------------------------------------------------------- where m may be <= 0

TAIL_STARTS = [Fraction(2) ** k for k in range(-2, 21)]
"""Where `sign_search` tries to prove the tail ``[T, ∞)`` positive."""
SIGN_WIDTH = Fraction(1, 2**42)
"""Boxes straddling 0 are split down to this width (relative to max(1, t))."""
MIN_WIDTH = Fraction(1, 10**7)
"""Boxes that may hold the minimum are split down to this width (relative to max(1, t))."""
TAIL_SHARPENING = 6
"""Doublings of ``T`` tried after the tail is first proven positive."""
SIGN_SEARCH_BOXES = 40_000
"""Box evaluations of one `sign_search` (its default box budget)."""


@dataclass
class SignSearch:
    """What `sign_search` proved about ``m`` on ``t >= 0``.

    ``suspects`` cover every point of ``[0, end]`` where ``m <= 0`` may hold (an outer enclosure,
    also when the box budget or the deadline ran out: the unexplored boxes are suspects then);
    ``tail_start`` is the ``T`` from which ``m > 0`` is proven (None: no tail proven, ``[end, ∞)``
    is not covered); ``low`` encloses ``inf m`` from below (``-inf`` when the search was cut
    short); ``best_t`` is the point with the smallest value seen; ``negative``: some point or
    box is proven negative.
    """

    suspects: list[tuple[Fraction, Fraction]]
    low: arb
    best_t: Fraction
    negative: bool
    tail_start: Fraction | None
    end: Fraction


class _Enclose:
    """Enclosures of ``m`` on boxes: the natural one intersected with a mean-value form."""

    def __init__(self, m: sympy.Expr) -> None:
        from ._arb_eval import ArbFunction
        from ._expression_nodes import T

        self.f = ArbFunction(m)
        self.df = ArbFunction(sympy.diff(m, T))

    def box(self, a: Fraction, b: Fraction) -> arb:
        x = fraction_to_arb(a) if a == b else fraction_to_arb(a).union(fraction_to_arb(b))
        natural = self.f(x)
        mid = fraction_to_arb((a + b) / 2)
        try:
            mean = self.f(mid) + self.df(x) * (x - mid)
        except ArithmeticError:  # Undefined (or a ball arithmetic error): no mean-value form here
            return natural
        both = natural.intersection(mean)
        return both if both.is_finite() else natural

    def point(self, t: Fraction) -> arb:
        return self.f(fraction_to_arb(t))


def _prove_tail(m: sympy.Expr, deadline: Deadline) -> tuple[Fraction | None, Fraction | None]:
    """A ``T`` with ``m > 0`` proven on ``[T, ∞)``, and the enclosure's lower end there (a few
    more doublings after the first success sharpen that lower end, which bounds the infimum)."""
    from ._ext_interval import eval_ext

    found: tuple[Fraction | None, Fraction | None] = (None, None)
    extra = 0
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


def _lower_end(x: arb) -> Fraction:
    return arb_to_fraction(x.lower())


def _refine(enc: _Enclose, end: Fraction, deadline: Deadline, max_boxes: int
            ) -> tuple[list[tuple[Fraction, Fraction]], arb, Fraction, bool]:
    """Branch-and-bound on ``[0, end]``: the suspect boxes (lower end ≤ 0), an enclosure of the
    minimum, the best point found, and whether some point or box is proven negative."""
    queue: list[tuple[Fraction, Fraction]] = [(Fraction(0), end)]
    suspects: list[tuple[Fraction, Fraction]] = []
    best_t, best_ball = Fraction(0), arb("inf")
    try:
        best_ball = enc.point(Fraction(0))
    except ArithmeticError:  # Undefined: m(0) has no enclosure (e.g. rho' infinite at 0)
        pass
    leaf_low: Fraction | None = None
    negative = bool(best_ball < 0)
    evaluations = 0
    while queue:
        a, b = queue.pop(0)
        evaluations += 1
        if evaluations > max_boxes or deadline.expired():
            # out of budget: every unexplored box is a suspect, the minimum unbounded below
            suspects += [(a, b), *queue]
            return suspects, best_ball.union(arb("-inf")), best_t, negative
        mid = (a + b) / 2
        scale = max(Fraction(1), b)
        try:
            v, pm = enc.box(a, b), enc.point(mid)
        except ArithmeticError:  # Undefined
            v = pm = arb("nan")
        if pm.is_finite() and pm.upper() < best_ball.upper():
            best_t, best_ball = mid, pm
        negative = negative or bool(pm < 0) or bool(v < 0)
        if not v.is_finite():
            if b - a > SIGN_WIDTH * scale:
                queue += [(a, mid), (mid, b)]
            else:
                suspects.append((a, b))
                leaf_low = None if leaf_low is None else min(leaf_low, _lower_end(best_ball))
            continue
        lo = _lower_end(v)
        best_hi = best_ball.upper()
        near_min = (
            (not best_hi.is_finite() or lo < arb_to_fraction(best_hi.upper()))
            and b - a > MIN_WIDTH * scale
        )
        straddles = lo <= 0 and not v < 0 and b - a > SIGN_WIDTH * scale
        if near_min or straddles:
            queue += [(a, mid), (mid, b)]
            continue
        leaf_low = lo if leaf_low is None else min(leaf_low, lo)
        if lo <= 0:
            suspects.append((a, b))
    low = best_ball if leaf_low is None else fraction_to_arb(leaf_low).union(best_ball)
    return suspects, low, best_t, negative


def sign_search(
    m: sympy.Expr, deadline: Deadline, *, prec: int = PREC, max_boxes: int = SIGN_SEARCH_BOXES
) -> SignSearch:
    """Where ``m`` may be ``<= 0`` on ``t >= 0``, and ``inf m`` enclosed (see `SignSearch`).

    Raises `UnsupportedExpression` for a node the evaluators do not know, `BudgetExceeded` when
    the deadline passes during the tail proof, and `Undefined` (an ArithmeticError) when ``m``
    cannot be evaluated outside a box.
    """
    enc = _Enclose(m)
    with working_precision(prec):
        start, tail_lo = _prove_tail(m, deadline)
        end = start if start is not None else TAIL_STARTS[-1]
        suspects, low, best_t, negative = _refine(enc, end, deadline, max_boxes)
        if tail_lo is not None and fraction_to_arb(tail_lo) < low:
            low = low.union(fraction_to_arb(tail_lo))
    return SignSearch(suspects, low, best_t, negative, start, end)
