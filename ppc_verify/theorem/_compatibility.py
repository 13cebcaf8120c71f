"""F1, funnel compatibility (beyond the paper): ``ρ_z,l(t) + ρ̇_y,l(t) > 0`` for all t ≥ 0.

For every edge that the switching signal ever activates, the margin ``m(t) = ρ_z(t) + ρ̇_y(t)``
must stay positive: where it does not, an edge near its position boundary cannot move inward as
fast as the boundary does (see docs/theory.md, 'Funnel compatibility (beyond the paper)').

Two deciders, both rigorous:

* a closed form when ``m`` is a constant plus at most two exponentials ``c e^{−λt}`` with
  rational coefficients and rates (the exponential family, and expressions of that shape): ``m``
  has at most one critical point, so it is monotone on at most two pieces; each sign change is
  isolated by arb bisection between rationals whose signs are proven;
* for any other expression, the bounds engine: its rigorous ``inf_t m(t)``
  (`ppc_verify.bounds.extremum`), and when that proves nothing its `~ppc_verify.bounds.sign_search`
  (interval branch-and-bound on ``[0, T]`` plus a tail ``[T, ∞)`` proven positive).

The window is an outer enclosure: F1 holds outside it. Undecided is ``holds = None`` with a
reason, never a guess.
"""

from __future__ import annotations

import decimal
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING

from .._budget import SYMBOLIC_BUDGET_SECONDS, Deadline, time_limit
from .._check_report import CompatibilityReport, CompatibilityWorst, EdgeCompatibility
from .._errors import BudgetExceeded
from .._numbers import finite_float, format_exact
from ..design import Design, PerformanceFunction, edge_function_codes

if TYPE_CHECKING:
    import sympy
    from flint import arb

    from ._topology import SwitchingSignal

# sympy and the interval evaluators load only for performance functions given as expressions;
# python-flint (the arb balls of the bounds engine) only when a margin is evaluated away from
# its exact ends (`_peak_is_exact`: a closed form whose critical point is a maximum needs none)

__all__ = [
    "Interval",
    "active_edge_pairs",
    "compatibility",
    "decide_by_extremum",
    "decide_by_intervals",
    "margin_expression",
]

Interval = tuple[Fraction, Fraction | None]
"""An exact interval of t; ``None`` as the right end means unbounded."""

PREC = 128
"""Working precision (bits) of the arb evaluations."""
ROOT_WIDTH = Fraction(1, 2**56)
"""Crossing times are isolated to this width (relative to max(1, t))."""
LISTED_EDGES = 1000
"""Edges listed per (ρ_y, ρ_z) pair in the report (``count`` has them all)."""
MAX_BOXES = 40_000
"""The box budget of the bounds engine's `sign_search` for one margin function."""
NONPOSITIVE_UPTO = 64
"""The set where the margin is <= 0 is enclosed by bisection on [0, 64] (beyond: tail proof)."""
WINDOW_WIDTH = Fraction(1, 2**46)
"""The smallest step (relative to max(1, t)) by which the ends of a window from the bounds engine's infimum
are refined: the ends land within about 2⁻⁴² of the crossing (docs/theory.md)."""


@dataclass
class Decision:
    """The decision for one margin function (exact intervals; converted to floats at the end)."""

    holds: bool | None
    window: list[Interval] = field(default_factory=list)
    worst_t: Fraction | None = None
    margin: str = ""
    margin_value: float | None = None
    method: str = ""
    reason: str | None = None


def margin_expression(fy: PerformanceFunction, fz: PerformanceFunction) -> sympy.Expr:
    """``ρ_z(t) + ρ̇_y(t)`` as a sympy expression (parsed safely)."""
    import sympy

    from ..expressions import T

    return fz.sympy_expr() + sympy.diff(fy.sympy_expr(), T)


def active_edge_pairs(
    design: Design, signal: SwitchingSignal
) -> dict[tuple[str, str], tuple[PerformanceFunction, PerformanceFunction, list[list[int]]]]:
    """The ever-active edges grouped by their (ρ_y, ρ_z) pair, in order of first activation
    (each undirected edge once, as first written; O(M log M), no Python object per edge but the
    returned lists)."""
    import numpy as np

    n = design.agents
    names = list(dict.fromkeys(seg.graph for seg in signal.cycle))  # in order of activation
    edges = np.concatenate([design.graph_edges(g) for g in names])
    keys = np.minimum(edges[:, 0], edges[:, 1]) * (n + 1) + np.maximum(edges[:, 0], edges[:, 1])
    order = np.argsort(keys, kind="stable")
    ranked = keys[order]
    first = np.sort(order[np.r_[True, ranked[1:] != ranked[:-1]]]) if len(keys) else order
    edges = edges[first]
    fy, cy = edge_function_codes(design, "y", edges)
    fz, cz = edge_function_codes(design, "z", edges)
    pair_code = cy * len(fz) + cz
    groups: dict[tuple[str, str], tuple[PerformanceFunction, PerformanceFunction, list[list[int]]]] = {}
    codes, first_at = np.unique(pair_code, return_index=True)
    for code in codes[np.argsort(first_at)].tolist():
        y, z = fy[code // len(fz)], fz[code % len(fz)]
        members = edges[pair_code == code].tolist()
        groups.setdefault((y.key, z.key), (y, z, []))[2].extend(members)
    return groups


# --------------------------------------------------------------------------- arb helpers


def arb_ball(lo: Fraction, hi: Fraction) -> arb:
    from ..bounds import fraction_to_arb

    a, b = fraction_to_arb(lo), fraction_to_arb(hi)
    return a if lo == hi else a.union(b)


def _sign(x: arb) -> int | None:
    if x > 0:
        return 1
    if x < 0:
        return -1
    return 0 if x.is_exact() and x.is_zero() else None


def lower_end(x: arb) -> Fraction:
    from ..bounds import arb_to_fraction

    return arb_to_fraction(x.lower())


def upper_end(x: arb) -> Fraction:
    from ..bounds import arb_to_fraction

    return arb_to_fraction(x.upper())


def _decimal(q: Fraction, up: bool) -> str:
    """``q`` to 16 significant digits, rounded toward +inf (``up``) or -inf: read as a decimal,
    the text is still on the safe side."""
    context = decimal.Context(prec=16, rounding=decimal.ROUND_CEILING if up else decimal.ROUND_FLOOR)
    return str(context.divide(decimal.Decimal(q.numerator), decimal.Decimal(q.denominator)))


def enclosure_text(x: arb) -> str:
    """``[lo, hi]``: the ball as an interval of decimals rounded outward."""
    if not x.is_finite():
        return "[-inf, inf]"
    return f"[{_decimal(lower_end(x), up=False)}, {_decimal(upper_end(x), up=True)}]"


def _float_down(q: Fraction) -> float:
    """A float below ``q`` by at least half an ulp, so that its shortest decimal is below too."""
    f = float(q)
    f = math.nextafter(f, -math.inf) if Fraction(f) > q else f
    return f if q == f == 0 else math.nextafter(f, -math.inf)


def _float_up(q: Fraction) -> float:
    """A float above ``q`` by at least half an ulp (see `_float_down`)."""
    f = float(q)
    f = math.nextafter(f, math.inf) if Fraction(f) < q else f
    return f if q == f == 0 else math.nextafter(f, math.inf)


def merge_intervals(window: list[Interval]) -> list[Interval]:
    """Union of intervals (sorted; touching ones joined)."""
    out: list[Interval] = []
    for lo, hi in sorted(window, key=lambda w: w[0]):
        if out and (out[-1][1] is None or lo <= out[-1][1]):
            last_hi = out[-1][1]
            out[-1] = (out[-1][0], None if last_hi is None or hi is None else max(last_hi, hi))
        else:
            out.append((lo, hi))
    return out


# --------------------------------------------------------------------------- closed form


@dataclass(frozen=True)
class _ExpSum:
    """``m(t) = c0 + Σ c_k e^{−λ_k t}`` with rational data, ``λ_k > 0`` distinct, ``c_k ≠ 0``."""

    c0: Fraction
    terms: tuple[tuple[Fraction, Fraction], ...]

    def at(self, t: arb) -> arb:
        from ..bounds import fraction_to_arb

        value = fraction_to_arb(self.c0)
        for c, lam in self.terms:
            value += fraction_to_arb(c) * (-fraction_to_arb(lam) * t).exp()
        return value

    def sign_at(self, t: Fraction) -> int | None:
        from ..bounds import fraction_to_arb, working_precision

        for bits in (PREC, 4 * PREC, 16 * PREC):
            with working_precision(bits):
                s = _sign(self.at(fraction_to_arb(t)))
            if s is not None and s != 0:
                return s
        return None

    def tail_sign(self) -> int:
        """Sign of m(t) for large t: the constant, else the slowest-decaying term."""
        if self.c0 != 0:
            return 1 if self.c0 > 0 else -1
        c, _ = min(self.terms, key=lambda term: term[1])
        return 1 if c > 0 else -1

    def critical_ratio(self) -> Fraction | None:
        """``r`` with ``t* = ln r / (λ2 − λ1) > 0`` the one interior critical point, if any."""
        if len(self.terms) != 2:
            return None
        (c1, l1), (c2, l2) = self.terms
        r = -(l2 * c2) / (l1 * c1)
        if r <= 0 or r == 1 or (r > 1) != (l2 > l1):
            return None
        return r


def _exp_sum(c0: Fraction, terms: dict[Fraction, Fraction]) -> _ExpSum | None:
    nonzero = tuple(sorted((c, lam) for lam, c in terms.items() if c != 0))
    if len(nonzero) > 2 or (not nonzero and c0 == 0):
        return None
    return _ExpSum(c0, nonzero)


def exponential_family_sum(fy: PerformanceFunction, fz: PerformanceFunction) -> _ExpSum | None:
    """``ρ_z + ρ̇_y`` when both have the exponential closed form (``PerformanceFamily.closed_form``,
    no sympy needed)."""
    y, z = fy.spec.closed_form(), fz.spec.closed_form()
    if y is None or z is None:
        return None
    (y0, yi, yr), (z0, zi, zr) = y, z
    if yr <= 0 or zr <= 0:
        return None
    terms = {zr: z0 - zi}
    terms[yr] = terms.get(yr, Fraction(0)) - yr * (y0 - yi)
    return _exp_sum(zi, terms)


def exponential_sum(expr: sympy.Expr) -> _ExpSum | None:
    """``expr`` as a constant plus at most two rational exponentials in ``t``, else None."""
    import sympy

    from ..expressions import T

    c0 = Fraction(0)
    terms: dict[Fraction, Fraction] = {}
    for term in sympy.Add.make_args(expr):
        coef, rest = term.as_independent(T, as_Add=False)
        if not isinstance(coef, sympy.Rational):
            return None
        c = Fraction(int(coef.p), int(coef.q))
        if rest == 1:
            c0 += c
            continue
        if not isinstance(rest, sympy.exp):
            return None
        rate, var = rest.args[0].as_coeff_Mul()
        if var != T or not isinstance(rate, sympy.Rational) or rate >= 0:
            return None
        lam = -Fraction(int(rate.p), int(rate.q))
        terms[lam] = terms.get(lam, Fraction(0)) + c
    return _exp_sum(c0, terms)


def _bisect(f: _ExpSum, lo: Fraction, hi: Fraction, s_lo: int) -> tuple[Fraction, Fraction]:
    """Shrink ``[lo, hi]`` around the one sign change of ``f`` (sign ``s_lo`` at ``lo``)."""
    while hi - lo > ROOT_WIDTH * max(Fraction(1), hi):
        mid = (lo + hi) / 2
        mid = Fraction(math.floor(mid * 2**64), 2**64) if mid.denominator > 2**64 else mid
        if mid <= lo or mid >= hi:
            break
        s = f.sign_at(mid)
        if s is None:
            break  # the value is within arb's reach of 0: keep the current enclosure
        if s == s_lo:
            lo = mid
        else:
            hi = mid
    return lo, hi


def _piece_window(
    f: _ExpSum, p: Fraction, q: Fraction | None, sp: int, sq: int
) -> list[Interval] | None:
    """Where ``f ≤ 0`` on a monotone piece ``[p, q]`` whose ends have signs ``sp``, ``sq``."""
    if sp > 0 and sq > 0:
        return []
    if sp <= 0 and sq <= 0:
        return [(p, q)]
    if sp == 0:
        return [(p, p)]
    if sq == 0:
        return [(q, q)] if q is not None else []
    # one strict sign change inside (p, q): bracket it between points of proven sign
    hi = q
    if hi is None:
        hi = max(p * 2, Fraction(1))
        while f.sign_at(hi) != sq:
            hi *= 2
            if hi > 2**40:
                return None
    lo, hi = _bisect(f, p, hi, sp)
    return [(p, hi)] if sp < 0 else [(lo, q)]


def _critical_sign(f: _ExpSum, r: Fraction, dl: Fraction) -> int | None:
    """Sign of ``f(t*)``, ``t* = ln r / dl``: arb balls, and sympy's exact test for a zero."""
    from ..bounds import fraction_to_arb, working_precision

    for bits in (PREC, 4 * PREC, 16 * PREC):
        with working_precision(bits):
            s = _sign(f.at(fraction_to_arb(r).log() / fraction_to_arb(dl)))
        if s:
            return s
    import sympy

    from ..bounds import sign_of_constant

    def q(x: Fraction) -> sympy.Expr:
        return sympy.Rational(x.numerator, x.denominator)

    # e^{-λ t*} = r^{-λ/dl}: an algebraic number, exact for sympy
    value = q(f.c0) + sum(q(c) * q(r) ** (-q(lam) / q(dl)) for c, lam in f.terms)
    return sign_of_constant(value)


PEAK_MARGIN = Fraction(1, 2**100)
"""`_peak_is_exact` asks the ends to exceed the arb route's error scale by this factor (its
128-bit balls are at most ~2**-124 of that scale wide: the route decides as the exact argument)."""


def _peak_is_exact(f: _ExpSum, r: Fraction, v0: Fraction) -> bool:
    """Whether the one critical point ``t*`` of ``f`` is a strict maximum with both ends
    positive, decided exactly: then ``f >= min(f(0), c0) > 0`` on ``[0, inf)`` (increasing up
    to ``t*``, decreasing after), F1 holds and the smallest margin is at an end, with no arb ball.

    ``f''(t*) = c1 λ1 e^{-λ1 t*} (λ1 - λ2)`` (from ``f'(t*) = 0``): its sign is that of
    ``c1 (λ1 - λ2)``. True only where the ends exceed the arb route's error scale
    ``S (1 + λ (T + 1))`` (``S`` the sum of |coefficients|, ``T >= t*`` as ``|ln r| < max(r, 1/r)``)
    by `PEAK_MARGIN`, the values are in the float range and ``f(t*)``'s float cannot rank below
    the ends' (so the arb route proves the same signs and reports the same smallest margin);
    otherwise False, and the caller takes that route.
    """
    (c1, l1), (c2, l2) = f.terms
    if f.c0 <= 0 or v0 <= 0 or c1 * (l1 - l2) >= 0:
        return False
    scale = abs(f.c0) + abs(c1) + abs(c2)
    if scale >= 2**1000:
        return False
    t_bound = max(r, 1 / r) / abs(l2 - l1)
    error = scale * (1 + max(l1, l2) * (t_bound + 1)) * PEAK_MARGIN
    # f(t*) > max(v0, c0): its float is at least that of max(v0, c0) - error, never below v0's
    return min(v0, f.c0) > error and _key(max(v0, f.c0) - error) >= _key(v0)


def decide_exponential(f: _ExpSum, *, exact_peak: bool = True) -> Decision:
    """The closed form: at most one interior critical point, so at most two monotone pieces.
    ``exact_peak=False`` decides a maximum with arb balls too, never by `_peak_is_exact` (the
    tests compare the two)."""
    v0 = f.c0 + sum((c for c, _ in f.terms), Fraction(0))
    s0 = (v0 > 0) - (v0 < 0)
    s_inf = f.tail_sign()
    r = f.critical_ratio()
    candidates: list[tuple[float, Fraction | None, str]] = [(_key(v0), Fraction(0), format_exact(v0))]
    if r is None:
        window = _piece_window(f, Fraction(0), None, s0, s_inf)
    elif exact_peak and _peak_is_exact(f, r, v0):
        window = []  # f >= min(f(0), c0) > 0 on [0, inf), and f(t*) is never the smallest
    else:
        from ..bounds import fraction_to_arb, working_precision

        (_, l1), (_, l2) = f.terms
        s_star = _critical_sign(f, r, l2 - l1)
        with working_precision(PREC):
            t_ball = (fraction_to_arb(r).log()) / fraction_to_arb(l2 - l1)
            f_ball = f.at(t_ball)
        if s_star is None:
            return Decision(
                holds=None, method="closed form (exponential sum)",
                reason=f"the margin at its critical point t* = {enclosure_text(t_ball)} cannot be "
                f"told from 0: {enclosure_text(f_ball)}",
            )
        t_lo, t_hi = lower_end(t_ball), upper_end(t_ball)
        if s_star != 0 and not (f.sign_at(t_lo) == s_star == f.sign_at(t_hi)):
            return Decision(holds=None, method="closed form (exponential sum)",
                             reason="the sign near the critical point could not be proven")
        mid = float(f_ball.mid()) if f_ball.is_finite() else -math.inf
        candidates.append((mid if math.isfinite(mid) else -math.inf, (t_lo + t_hi) / 2, enclosure_text(f_ball)))
        first = _piece_window(f, Fraction(0), t_hi if s_star != 0 else t_lo, s0, s_star)
        second = _piece_window(f, t_lo if s_star != 0 else t_hi, None, s_star, s_inf)
        window = None if first is None or second is None else first + second
        if s_star == 0:
            window = (window or []) + [(t_lo, t_hi)]
    candidates.append((_key(f.c0), None, format_exact(f.c0)))
    value, worst_t, text = min(candidates, key=lambda c: c[0])
    if window is None:
        return Decision(holds=None, method="closed form (exponential sum)",
                         reason="a crossing time could not be bracketed")
    window = merge_intervals(window)
    return Decision(
        holds=not window, window=window, worst_t=worst_t, margin=text,
        margin_value=value if math.isfinite(value) else None, method="closed form (exponential sum)",
    )


def _key(q: Fraction) -> float:
    """``q`` as a float for ranking (±inf beyond the float range)."""
    value = finite_float(q)
    return value if value is not None else (math.inf if q > 0 else -math.inf)


# --------------------------------------------------------------------------- bounds engine


def decide_by_intervals(m: sympy.Expr, deadline: Deadline) -> Decision:
    """The bounds engine's `sign_search`: branch-and-bound on ``[0, T]`` and a proven tail."""
    from ..bounds import UnsupportedExpression, sign_search

    method = "interval branch-and-bound with a proven tail"
    try:
        found = sign_search(m, deadline, prec=PREC, max_boxes=MAX_BOXES)
    except UnsupportedExpression as exc:
        return Decision(holds=None, method=method, reason=f"F1 cannot be decided for this expression: {exc}")
    except BudgetExceeded:
        return Decision(holds=None, method=method, reason="time budget exhausted before F1 was decided")
    except ArithmeticError as exc:  # Undefined outside a box: no information
        return Decision(holds=None, method=method, reason=f"rho_z + d/dt rho_y cannot be enclosed: {exc}")
    start, end, low = found.tail_start, found.end, found.low
    window = merge_intervals([*found.suspects, *([] if start is not None else [(end, None)])])
    value = float(low.mid()) if low.is_finite() else None
    worst = Decision(holds=None, worst_t=found.best_t, margin=enclosure_text(low),
                     margin_value=value if value is not None and math.isfinite(value) else None, method=method)
    if not window:
        worst.holds = True
        return worst
    worst.window = window
    if found.negative:
        worst.holds = False
        return worst
    where = ", ".join(f"[{float(a):.6g}, {'inf' if b is None else f'{float(b):.6g}'}]" for a, b in window[:3])
    worst.reason = (
        f"rho_z + d/dt rho_y could not be shown positive on {where}"
        + ("" if start is not None else f" (no tail beyond t = {end} proven positive)")
        + f"; smallest enclosure {worst.margin}"
    )
    return worst


def decide_by_extremum(m: sympy.Expr, deadline: Deadline) -> Decision | None:
    """F1 from the bounds engine's rigorous ``inf_t m(t)`` (see docs/theory.md, "Computing ᾱ");
    None when that infimum could not be proven or is exactly 0 (the caller tries another route).
    """
    from ..bounds import extremum, nonpositive_set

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
        decision.window = refine_window(m, merge_intervals(nonpositive_set(m, upto=NONPOSITIVE_UPTO)))
    return decision


def refine_window(m: sympy.Expr, window: list[Interval]) -> list[Interval]:
    """``window`` (an outer enclosure of ``{t : m(t) <= 0}``) with each finite interval's ends moved
    inward over pieces where ``m > 0`` is proven by arb, down to `WINDOW_WIDTH` (relative): still an
    outer enclosure (only proven-positive pieces are removed, and no interval is emptied)."""
    from ..bounds import ArbFunction, working_precision

    f = ArbFunction(m)

    def positive(lo: Fraction, hi: Fraction) -> bool:
        try:
            with working_precision(PREC):
                return bool(f(arb_ball(lo, hi)) > 0)
        except (ArithmeticError, ValueError):  # Undefined, UnsupportedExpression: no proof
            return False

    out: list[Interval] = []
    for lo, hi in window:
        if hi is not None:
            lo = _shrink_end(positive, lo, hi, left=True)
            hi = _shrink_end(positive, lo, hi, left=False)
        out.append((lo, hi))
    return out


def _shrink_end(positive: Callable[[Fraction, Fraction], bool], lo: Fraction, hi: Fraction, *,
                left: bool) -> Fraction:
    """The left (``left``) or right end of ``[lo, hi]`` moved inward by steps on which ``m > 0`` is
    proven, the step halved on each failure until it is below `WINDOW_WIDTH` (relative)."""
    end, other = (lo, hi) if left else (hi, lo)
    step = (hi - lo) / 2
    for _ in range(256):  # a few successes per step length at most
        if step <= WINDOW_WIDTH * max(Fraction(1), abs(end)):
            break
        inner = end + step if left else end - step
        if (inner < other if left else inner > other) and positive(*((end, inner) if left else (inner, end))):
            end = inner
        else:
            step /= 2
    return end


# --------------------------------------------------------------------------- entry point


def _decide(fy: PerformanceFunction, fz: PerformanceFunction, deadline: Deadline) -> Decision:
    # a hard limit too: one enclosure of a hostile expression (or an exact zero test of huge
    # numbers) can take long by itself
    try:
        with time_limit(deadline.remaining(), "F1"):
            family = exponential_family_sum(fy, fz)
            if family is not None:
                return decide_exponential(family)
            try:
                m = margin_expression(fy, fz)
            except (ValueError, TypeError) as exc:
                return Decision(holds=None, reason=f"the margin function cannot be formed: {exc}")
            closed = exponential_sum(m)
            if closed is not None:
                return decide_exponential(closed)
            # the bounds engine's infimum first (exact for rational margins, sign-argument
            # tails); its sign search when that proves nothing
            return decide_by_extremum(m, deadline) or decide_by_intervals(m, deadline)
    except BudgetExceeded:
        return Decision(holds=None, reason="time budget exhausted before F1 was decided")


def _window_floats(window: list[Interval]) -> list[tuple[float, float | None]]:
    return [(_float_down(a), None if b is None else _float_up(b)) for a, b in window]


def _edge_report(fy: PerformanceFunction, fz: PerformanceFunction, edges: list[list[int]],
                 d: Decision) -> EdgeCompatibility:
    worst = None
    if d.margin:
        worst = CompatibilityWorst(
            t=None if d.worst_t is None else float(d.worst_t), margin=d.margin, margin_value=d.margin_value
        )
    return EdgeCompatibility(
        edges=edges[:LISTED_EDGES], count=len(edges), y=fy.path, z=fz.path, holds=d.holds,
        window=_window_floats(d.window),
        worst=worst, method=d.method, reason=d.reason,
    )


def compatibility(
    design: Design, *, signal: SwitchingSignal | None = None, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS
) -> CompatibilityReport:
    """F1, funnel compatibility, on every ever-active edge (docs/theory.md, 'Funnel compatibility').

    Parameters
    ----------
    design
        The design.
    signal
        Its switching signal, when the caller has it already.
    budget_seconds
        Time for deciding all the edges' pairs of performance functions.

    Returns
    -------
    CompatibilityReport
        ``holds`` is True when proven for every edge, False when some edge provably violates it,
        None (with ``reason``) when undecided. ``window`` is the union of the edges' windows
        (outer enclosures, floats rounded outward); ``worst`` the edge pair with the smallest
        margin. No ``counterexample`` here: `ppc_verify.check` adds it.
    """
    from ._topology import signal_of

    deadline = Deadline(budget_seconds)
    groups = active_edge_pairs(design, signal or signal_of(design))
    edges: list[EdgeCompatibility] = []
    exact_windows: list[Interval] = []
    for fy, fz, members in groups.values():
        d = _decide(fy, fz, deadline)
        exact_windows += d.window if d.holds is False else []
        edges.append(_edge_report(fy, fz, members, d))
    states = [e.holds for e in edges]
    holds = False if False in states else (None if None in states else True)
    ranked = [(e.worst.margin_value, e.worst) for e in edges if e.worst and e.worst.margin_value is not None]
    worst = min(ranked, key=lambda pair: pair[0])[1] if ranked else None
    reasons = [f"edges {e.edges[:3]}: {e.reason}" for e in edges if e.holds is None and e.reason]
    return CompatibilityReport(
        holds=holds, window=_window_floats(merge_intervals(exact_windows)), worst=worst, edges=edges,
        reason="; ".join(reasons) if holds is None else None,
    )
