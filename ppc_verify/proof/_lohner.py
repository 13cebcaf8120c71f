"""One validated step of the closed loop: a C¹ (mean-value, Lohner-type) method on a zonotope set.

The set of states at ``t₀`` is ``S = {c + C r₀ + Q r}`` (`Doubleton`): ``c`` exact points, ``C``
and ``Q`` matrices, ``r₀`` and ``r`` boxes containing 0. One `step` over ``[t₀, t₀ + h]``
(docs/proof.md, "One step" gives the argument for each part):

1. a priori enclosure ``X`` (high order): with ``[S]_k`` the Taylor coefficients of the solutions
   through ``(t₀, [S])`` (`start_series`) and ``R`` the coefficient p + 1 over ``([t₀, t₀ + h], X̃)``,
   if ``X = Σ_{k≤p} [S]_k [0, h]^k + R [0, h]^{p+1}`` lies in the interior of ``X̃`` (on which
   ``|ŝ| < 1``), every solution from ``S`` stays in ``X`` on the step;
2. the Taylor polynomial of order p of the solution through ``(t₀, c)`` (series Picard iteration
   in `SERIES`: after k iterations the first k + 1 coefficients are exact) and the Lagrange
   remainder from the coefficient p + 1 of the series through ``([t₀, t₀ + h], X)``;
3. the variational equation ``V' = A(t) V`` with ``A`` enclosed by the loop's Jacobian (`RelativeLoop.jacobian`) over
   ``X``: ``‖V(τ) − I‖∞ ≤ e^{τ‖A‖∞} − 1 = δ`` (Grönwall) and ``V(h) ∈ I + h A (I + [±δ])``;
4. the mean-value form ``x(h; x₀) ∈ x(h; c) + V̄ (x₀ − c)`` for the starts on the solutions'
   subspace (the hull holds the segments from ``c`` to them, `Doubleton.hull`), split as
   ``M (C r₀ + Q r) + (V̄ − M)(offsets)`` with ``M = mid(V)`` and the offsets on the subspace
   (`Doubleton.on_solutions`), and the new set with ``C' = mid(M C)`` and the generators
   ``[mid(M Q) | I]`` on ``[r ; f]``, ``f = (y − c') + (M Q − mid) r + (M C − C') r₀ +
   (V − M)((Π C) r₀ + (Π Q) r − (I − Π) c)``, reduced to at most `generator_limit` columns
   (`reduce_generators`).

The normalized errors of the active edges come out of the same computation as Taylor
polynomials in τ with a remainder, plus the spread of the set (`Entry`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from flint import arb, arb_mat, arb_series

from ..closed_loop import ARB
from ._decide import horner
from ._funnels import FunnelUndefined
from ._series import EXACT, SERIES, series_length
from ._system import GraphLoop, ProofSystem

__all__ = [
    "GENERATORS", "MAX_GENERATORS", "POINT_GENERATORS", "Doubleton", "Entry", "StartSeries", "StepFailure",
    "StepResult", "generator_limit", "initial_doubleton", "reduce_generators", "start_series", "step",
]


class StepFailure(Exception):
    """A step that could not be validated (the a priori enclosure, a non-finite ball, ρ), or
    whose remainders are too large for the requested accuracy (a shorter step will do).
    ``ratio``: the remainder's estimate of a factor for the step size (a heuristic), or None."""

    def __init__(self, message: str, ratio: float | None = None) -> None:
        super().__init__(message)
        self.ratio = ratio


def _ball(lo: arb, hi: arb) -> arb:
    return lo if lo == hi else lo.union(hi)


def _column(values: list[arb]) -> arb_mat:
    m = arb_mat(len(values), 1)
    for i, v in enumerate(values):
        m[i, 0] = v
    return m


def _entries(m: arb_mat) -> list[arb]:
    return [m[i, 0] for i in range(m.nrows())]


def _identity(n: int) -> arb_mat:
    m = arb_mat(n, n)
    for i in range(n):
        m[i, i] = 1
    return m


@dataclass
class Doubleton:
    """``{c + C r₀ + Q r}``: ``c`` exact, ``r₀`` and ``r`` boxes containing 0 (columns)."""

    c: list[arb]
    C: arb_mat | None  # None: no r₀ part (a point start)
    r0: arb_mat | None
    Q: arb_mat
    r: arb_mat
    back: arb_mat  # the design's state from these coordinates: x = back · ξ
    project: arb_mat | None  # Π with ξ = Π ξ on every solution (`ProofSystem.projector`), or None

    def states(self) -> list[arb]:
        """A box containing the design's states (positions, then velocities) of the set."""
        return self.linear(self.back)

    def deviation(self) -> arb_mat:
        """``C r₀ + Q r`` (a box)."""
        dev = self.Q * self.r
        if self.C is not None and self.r0 is not None:
            dev = dev + self.C * self.r0
        return dev

    def hull(self) -> list[arb]:
        """A box containing the set's points in Π's image (where the solutions are) and every segment
        from ``c`` to one of them (the mean-value form's): with ``project``, ``Π c + (Π C) r₀ + (Π Q) r``
        without wrapping, widened by ``[0, 1] (I − Π) c`` (``c`` is a float point, a rounding off Π's
        image: a point ``p = c + s (x₀ − c)`` is ``Π p + (1 − s)(I − Π) c``); else the set's own box."""
        if self.project is None:
            return [ci + di for ci, di in zip(self.c, _entries(self.deviation()), strict=True)]
        offset = _entries(self._across(self.project))
        return [v + off.union(arb(0)) for v, off in zip(self.linear(self.project), offset, strict=True)]

    def _across(self, project: arb_mat) -> arb_mat:
        """``(I − Π) c``: how far the float centre is off Π's image (a column of balls)."""
        centre = _column(self.c)
        return centre - project * centre

    def on_solutions(self) -> tuple[arb_mat | None, arb_mat, arb_mat | None]:
        """``(Π C, Π Q, (I − Π) c)``: the offset ``x₀ − c`` of every point ``x₀`` of the set in Π's
        image (every solution's state) is ``(Π C) r₀ + (Π Q) r − (I − Π) c`` (``Π x₀ = x₀``). Without
        ``project``, ``(C, Q, None)``."""
        if self.project is None:
            return self.C, self.Q, None
        c_on = self.project * self.C if self.C is not None else None
        return c_on, self.project * self.Q, self._across(self.project)

    def linear(self, rows: arb_mat) -> list[arb]:
        """``rows · x`` over the set, without wrapping: ``rows c + (rows C) r₀ + (rows Q) r``."""
        out = rows * _column(self.c) + (rows * self.Q) * self.r
        if self.C is not None and self.r0 is not None:
            out = out + (rows * self.C) * self.r0
        return _entries(out)

    def contributions(self) -> list[float]:
        """How much each coordinate of ``r₀`` (each direction of the initial box) adds to the hull's
        widths: ``Σ_i |C_ij| rad(r₀_j)`` (floats; a heuristic for where to split, docs/proof.md,
        "Sets by subdivision"). All 0 for a point start."""
        if self.C is None or self.r0 is None:
            return []
        n = self.C.nrows()
        return [sum(float(self.C[i, j].abs_upper()) for i in range(n)) * float(self.r0[j, 0].rad())
                for j in range(self.C.ncols())]

    def width(self) -> float:
        """The largest width of the box of the design's states (`states`; an upper bound, as a float)."""
        return max((2 * float(d.rad()) + 0.0 for d in self.states()), default=0.0)


def initial_doubleton(
    lower: list[Fraction], upper: list[Fraction], into: list[list[Fraction]], back: arb_mat, project: arb_mat,
) -> Doubleton:
    """The box ``[lower, upper]`` of states ``x`` as a doubleton of ``ξ = P x`` (``P = into``, exact;
    ``back`` maps ξ back to x): with ``m`` the float midpoints and
    ``r₀ = x − m``, ``ξ = P m + P r₀``; ``c`` is ``P m`` rounded to floats, the rounding and the
    offsets of the coordinates of width 0 go into ``r``, and ``C`` is ``P`` as balls."""
    from ._bounds_adapter import fraction_to_arb

    n = len(into)
    mids = [Fraction(float((lo + hi) / 2)) for lo, hi in zip(lower, upper, strict=True)]
    boxed = [lo != hi for lo, hi in zip(lower, upper, strict=True)]
    r0: list[arb] = []
    for lo, hi, mid, wide in zip(lower, upper, mids, boxed, strict=True):
        half = _ball((fraction_to_arb(lo - mid)).lower(), (fraction_to_arb(hi - mid)).upper()).union(arb(0))
        r0.append(half if wide else arb(0))
    c: list[arb] = []
    r: list[arb] = []
    for row in into:
        exact = sum((q * m for q, m in zip(row, mids, strict=True)), Fraction(0))
        centre = arb(float(exact))
        c.append(centre)
        off = fraction_to_arb(exact) - centre  # the rounding of c
        for q, lo, mid, wide in zip(row, lower, mids, boxed, strict=True):
            if q and not wide:  # a coordinate of width 0: its offset from the float midpoint
                off = off + fraction_to_arb(q * (lo - mid))
        r.append(off.union(arb(0)))
    c_mat = arb_mat([[fraction_to_arb(q) for q in row] for row in into]) if any(boxed) else None
    return Doubleton(c, c_mat, _column(r0) if any(boxed) else None, _identity(n), _column(r), back, project)


@dataclass(frozen=True)
class Entry:
    """One normalized error of an active edge over the step: ``ŝ(t₀ + τ) ∈ q(τ) ± spread`` with
    the polynomial ``q`` (ball coefficients, the last one the Lagrange remainder's), and the
    a priori bound ``|ŝ| ≤ bound`` on the whole step."""

    which: str  # "y" or "z"
    edge: int  # row in the graph
    coordinate: int
    coefficients: tuple[arb, ...]
    spread: arb  # an upper bound ≥ 0
    bound: arb  # upper bound of |ŝ| over the a priori box


@dataclass(frozen=True)
class StepResult:
    """The set at ``t₀ + h`` and the active edges' normalized errors over the step."""

    h: Fraction
    state: Doubleton
    entries: tuple[Entry, ...]
    box: tuple[arb, ...] = ()  # the a priori enclosure X of every solution on the whole step


def _picard(
    system: ProofSystem, g: GraphLoop, t: arb, x0: list[arb], terms: int, normalized: bool = True,
) -> tuple[list[Any], Any, Any]:
    """The Taylor series (``terms`` coefficients, enclosed for every time in ``t`` and start in
    ``x0``) of the solution, and of its normalized errors on ``g``."""
    ry, rz = system.rho_series(g, t, terms)
    xs: list[Any] = [arb_series([x], prec=EXACT) for x in x0]
    try:
        for k in range(1, terms):
            with series_length(k + 1):
                f = g.loop_series.vector_field(SERIES, xs, ry, rz)
                xs = [x + fi.integral() for x, fi in zip(x0, f, strict=True)]
    except (ValueError, ZeroDivisionError):  # a series divided by one whose leading ball contains 0
        raise StepFailure("the set reaches the funnel boundary") from None
    if any(x.prec < terms for x in xs):
        raise StepFailure("a Taylor series came out shorter than its order")
    if not normalized:
        return xs, None, None
    with series_length(terms):
        ys, zs = g.loop_series.normalized(xs, ry, rz)
    return xs, ys, zs


def _variational(system: ProofSystem, g: GraphLoop, t: arb, xs: list[Any], terms: int) -> list[arb_mat]:
    """Taylor coefficients (``terms`` of them) of the fundamental matrix ``V`` (``V' = A V``,
    ``V(0) = I``) along the series ``xs``: ``A = RelativeLoop.jacobian`` in series arithmetic, then
    the recurrence ``(k + 1) V_{k+1} = Σ_{i ≤ k} A_i V_{k−i}`` on ball matrices."""
    n = system.size
    ry, rz = system.rho_series(g, t, terms - 1)
    with series_length(terms - 1):
        jac = g.loop_series.jacobian(SERIES, xs, ry, rz)
    pattern = g.loop_series.pattern()
    zero = arb(0)
    rows: list[list[list[arb]]] = [[[zero] * n for _ in range(n)] for _ in range(terms - 1)]
    for i in range(n):
        for j in pattern[i]:
            for k, c in enumerate(jac[i][j].coeffs()[: terms - 1]):
                rows[k][i][j] = c
    a_coeffs = [arb_mat(m) for m in rows]
    v = [_identity(n)]
    for k in range(terms - 1):
        acc = a_coeffs[0] * v[k]
        for i in range(1, k + 1):
            acc = acc + a_coeffs[i] * v[k - i]
        v.append(acc / (k + 1))
    return v


def _matrix_horner(coeffs: list[arb_mat], x: arb) -> arb_mat:
    acc = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * x + c
    return acc


def _coeffs(s: Any, terms: int) -> list[arb]:
    c = list(s.coeffs())[:terms]
    return c + [arb(0)] * (terms - len(c))


def _remainder_series(
    system: ProofSystem, g: GraphLoop, t: arb, box: list[arb], order: int,
) -> tuple[list[Any], Any, Any, list[arb]]:
    """The series through ``(t, box)`` (``order + 2`` coefficients) and their coefficient
    ``order + 1``, the Lagrange remainder's, finite or the step fails."""
    try:
        xs, ys, zs = _picard(system, g, t, box, order + 2)
    except FunnelUndefined as exc:
        raise StepFailure(str(exc)) from None
    rem = [_coeffs(x, order + 2)[order + 1] for x in xs]
    _finite(rem, "the Lagrange remainder")
    return xs, ys, zs, rem


def _finite(values: list[arb], what: str) -> None:
    for v in values:
        if not v.is_finite():
            raise StepFailure(f"no finite enclosure of {what}")


Coefficients = tuple[list[list[arb]], list[list[arb]], list[list[arb]]]
"""Taylor coefficients of the state, of ŷ and of ẑ (one row per component)."""


def center_series(system: ProofSystem, g: GraphLoop, t0: Fraction, c: list[arb], order: int) -> Coefficients:
    """Taylor coefficients 0..order of the solution through ``(t₀, c)`` and of its ŷ, ẑ."""
    from ._bounds_adapter import fraction_to_arb

    try:
        xs, ys, zs = _picard(system, g, fraction_to_arb(t0), c, order + 1)
    except FunnelUndefined as exc:
        raise StepFailure(str(exc)) from None
    out = [_coeffs(x, order + 1) for x in xs]
    yc = [_coeffs(y, order + 1) for y in ys]
    zc = [_coeffs(z, order + 1) for z in zs]
    for group in (out, yc, zc):
        for row in group:
            _finite(row, "the Taylor coefficients")
    return out, yc, zc


@dataclass(frozen=True)
class StartSeries:
    """What a step needs from its start ``(t₀, S)`` whatever its length: the Taylor coefficients
    0..p of the solutions through ``(t₀, [S])`` (every start in the hull) and of their
    fundamental matrix."""

    hull_coefficients: list[list[arb]]
    v_coefficients: list[arb_mat]


def start_series(system: ProofSystem, g: GraphLoop, t0: Fraction, s: Doubleton, order: int) -> StartSeries:
    """`StartSeries` of the set ``s`` at ``t₀`` (raises `StepFailure`)."""
    from ._bounds_adapter import fraction_to_arb

    t0b = fraction_to_arb(t0)
    try:
        xs_h, _, _ = _picard(system, g, t0b, s.hull(), order + 1, normalized=False)
        v_coeffs = _variational(system, g, t0b, xs_h, order + 1)
    except FunnelUndefined as exc:
        raise StepFailure(str(exc)) from None
    except (ValueError, ZeroDivisionError):  # a series divided by one whose leading ball contains 0
        raise StepFailure("the set reaches the funnel boundary") from None
    rows = [_coeffs(x, order + 1) for x in xs_h]
    for row in rows:
        _finite(row, "the Taylor coefficients of the set")
    return StartSeries(rows, v_coeffs)


_APRIORI_TRIES = 3
"""Tries of the high-order a priori enclosure before the step is shortened."""


def _pm(x: arb) -> arb:
    """The ball ``[−x, x]``."""
    return (-x).union(x)


def _inside_funnels(loop: Any, box: list[arb], ry: list[arb], rz: list[arb]) -> None:
    """``|ŝ| < 1`` for every active edge on ``box`` (else `StepFailure`): the box lies in the
    closed loop's domain."""
    ys, zs = loop.normalized(box, ry, rz)
    for v in (*ys, *zs):
        if not abs(v) < 1:
            raise StepFailure("the a priori enclosure reaches the funnel boundary")


def _first_order_box(loop: Any, hull: list[arb], span: arb, ry: list[arb], rz: list[arb]) -> list[arb]:
    """``X = P(X̃)`` with ``P(X̃) = [S] + [0, h] f(T, X̃) ⊆ X̃`` (Picard iteration with inflation, at
    most 8 tries; raises `StepFailure`)."""
    f = loop.vector_field(ARB, hull, ry, rz)
    _finite(f, "the vector field on the set")
    x_tilde = [x + span * fi for x, fi in zip(hull, f, strict=True)]
    for _ in range(8):
        x_tilde = [x + arb(0, 0.5 * float(x.rad()) + 1e-15 * float(x.mid().abs_upper()) + 1e-300) for x in x_tilde]
        f = loop.vector_field(ARB, x_tilde, ry, rz)
        if not all(v.is_finite() for v in f):
            raise StepFailure("the a priori enclosure reaches the funnel boundary")
        image = [x + span * fi for x, fi in zip(hull, f, strict=True)]
        if all(big.contains(small) for big, small in zip(x_tilde, image, strict=True)):
            return image
        x_tilde = [a.union(b) for a, b in zip(x_tilde, image, strict=True)]
    raise StepFailure("no a priori enclosure")


def suggested_step(coeffs: list[list[arb]], order: int, tol: float) -> float:
    """``h`` with ``|x_k| h^k ≈ tol`` for the two highest orders (a heuristic: soundness never
    depends on it)."""
    h = math.inf
    for k in (order - 1, order):
        size = max((float(row[k].abs_upper()) for row in coeffs), default=0.0)
        if size > 0:
            h = min(h, (tol / size) ** (1.0 / k))
    return 0.8 * h


def step(
    system: ProofSystem, g: GraphLoop, t0: Fraction, h: Fraction, s: Doubleton, order: int,
    center: Coefficients, accuracy: float = math.inf, start: StartSeries | None = None,
) -> StepResult:
    """One validated step from ``t₀`` of length ``h`` (raises `StepFailure`; halve ``h`` then).
    ``start``: `start_series` of ``(t₀, s)`` (computed here when not given; it does not depend on ``h``)."""
    from ._bounds_adapter import fraction_to_arb

    n = system.size
    t0b, t1b = fraction_to_arb(t0), fraction_to_arb(t0 + h)
    tb = _ball(t0b.lower(), t1b.upper())
    hb = fraction_to_arb(h)
    span = _ball(arb(0), hb.upper())
    try:
        ry, rz = system.rho_balls(g, tb)
    except FunnelUndefined as exc:
        raise StepFailure(str(exc)) from None
    loop = g.loop_arb
    if start is None:
        start = start_series(system, g, t0, s, order)
    # 1. a priori enclosure (high order): X_new = Σ_{k≤p} [S]_k [0, h]^k + R_{p+1}(T, X_old) [0, h]^{p+1}
    #    strictly inside X_old (docs/proof.md, "One step", 1)
    hull_poly = start.hull_coefficients
    guess = [horner(row, span) for row in hull_poly]
    hpow_p = hb ** order
    last = [(row[order] * hpow_p).abs_upper() for row in hull_poly]
    x_old = [x + _pm(arb(0.25 * float(x.rad()) + 4.0 * float(e) + 1e-15 * float(x.mid().abs_upper()) + 1e-300))
             for x, e in zip(guess, last, strict=True)]
    x_box: list[arb] | None = None
    xs_r: list[Any] = []
    ys_r: Any = None
    zs_r: Any = None
    rem_old: list[arb] = []
    hpow = hb ** (order + 1)
    span_pow = span ** (order + 1)
    for _ in range(_APRIORI_TRIES):
        _inside_funnels(loop, x_old, ry, rz)
        xs_r, ys_r, zs_r, rem_old = _remainder_series(system, g, tb, x_old, order)
        x_new = [gs + r * span_pow for gs, r in zip(guess, rem_old, strict=True)]
        if all(big.lower() < small.lower() and small.upper() < big.upper()
               for big, small in zip(x_old, x_new, strict=True)):
            x_box = x_new
            break
        x_old = [a.union(b) for a, b in zip(x_old, x_new, strict=True)]
        x_old = [x + _pm(arb(0.5 * float(x.rad()) + 1e-300)) for x in x_old]
    if x_box is None:
        # the first-order enclosure (docs/proof.md, "One step", 1): for wide sets, whose series blow up
        x_box = _first_order_box(loop, s.hull(), span, ry, rz)
        _inside_funnels(loop, x_box, ry, rz)
        xs_r, ys_r, zs_r, rem_old = _remainder_series(system, g, tb, x_box, order)
    # 2. the Lagrange remainder from the series through ([t0, t0 + h], X_old) ⊇ ([t0, t0 + h], X)
    rem = rem_old
    coeffs, yc, zc = center
    size = max(float((e * hpow).abs_upper()) for e in rem)
    if size > accuracy:
        ratio = 0.9 * (accuracy / size) ** (1.0 / (order + 1)) if math.isfinite(size) else 0.5
        raise StepFailure("the Lagrange remainder exceeds the accuracy", min(max(ratio, 0.25), 0.9))
    y_end = [horner(row + [e], hb) for row, e in zip(coeffs, rem, strict=True)]
    _finite(y_end, "the solution at the step's end")
    # 3. variational equation: Taylor series through (t0, [S]), remainder through ([t0, t0 + h], X)
    jac = arb_mat(loop.jacobian(ARB, x_box, ry, rz))
    norm = arb(0)
    for i in range(n):
        row_sum = arb(0)
        for j in range(n):
            row_sum = row_sum + abs(jac[i, j])
        norm = norm.union(row_sum)
    delta = ((hb * norm.upper()).exp() - 1).upper()
    if not delta.is_finite():
        raise StepFailure("no finite bound of the variational equation")
    pm_delta = _ball(-delta, delta)
    w = _identity(n)
    for i in range(n):
        for j in range(n):
            w[i, j] = w[i, j] + pm_delta
    v_coeffs = start.v_coefficients
    try:
        m_rem = _variational(system, g, tb, xs_r, order + 2)[order + 1]
    except FunnelUndefined as exc:
        raise StepFailure(str(exc)) from None
    except (ValueError, ZeroDivisionError):  # a series divided by one whose leading ball contains 0
        raise StepFailure("the a priori enclosure reaches the funnel boundary") from None
    v_rem = m_rem * w
    if accuracy < math.inf:
        # the remainder's width reaches the set through V (C r0 + Q r): bound that, and keep V sane
        size = max(float((v_rem[i, j] * hpow).abs_upper()) for i in range(n) for j in range(n))
        spread = max((float(dv.abs_upper()) for dv in _entries(s.deviation())), default=0.0)
        if size > 1e-3 or n * size * spread > accuracy:
            raise StepFailure("the variational remainder exceeds the accuracy")
    v_end = _matrix_horner(v_coeffs + [v_rem], hb)
    v_range = _matrix_horner(v_coeffs + [v_rem], span)
    _finite([v_end[i, j] for i in range(n) for j in range(n)], "the variational equation")
    # 4. the new set (docs/proof.md, "One step", 4): every point is y + V̄ C r₀ + V̄ Q r; the
    #    generators are carried by mid([V]), what the midpoints leave out is a box, the smallest are boxed
    #    V̄ (x₀ − c) = M (C r₀ + Q r) + (V̄ − M)((Π C) r₀ + (Π Q) r − (I − Π) c) with M = mid([V]): the
    #    spread of [V] multiplies only the set's offsets on the solutions' subspace (`on_solutions`)
    c_new = [arb(float(y.mid())) for y in y_end]
    fresh = _column([y - c for y, c in zip(y_end, c_new, strict=True)])
    v_mid = v_end.mid()
    v_spread = v_end - v_mid
    c_on, q_on, off = s.on_solutions()
    mq = v_mid * s.Q
    q_mid = mq.mid()  # exact midpoints
    fresh = fresh + (mq - q_mid) * s.r + (v_spread * q_on) * s.r
    if off is not None:
        fresh = fresh - v_spread * off
    c_mat = r0 = None
    if s.C is not None and s.r0 is not None and c_on is not None:
        mc = v_mid * s.C
        c_mat = mc.mid()
        fresh = fresh + (mc - c_mat) * s.r0 + (v_spread * c_on) * s.r0
        r0 = s.r0
    most = generator_limit(n, point=s.C is None)
    generators = [row + unit for row, unit in zip(q_mid.tolist(), _identity(n).tolist(), strict=True)]
    q_new, r_new = _reduce_rows(generators, _entries(s.r) + _entries(fresh), most)
    _finite(_entries(r_new), "the new set")
    new = Doubleton(c_new, c_mat, r0, q_new, r_new, s.back, s.project)
    # the active edges' normalized errors over the step
    spread_y = [v.abs_upper() for v in _deviation_rows(s, g.rows_y * v_range, (c_on, q_on, off))]
    spread_z = [v.abs_upper() for v in _deviation_rows(s, g.rows_z * v_range, (c_on, q_on, off))]
    ys_x, zs_x = loop.normalized(x_box, ry, rz)
    d = system.dimension
    entries: list[Entry] = []
    for which, cen, remser, spreads, rho, bounds in (
        ("y", yc, ys_r, spread_y, ry, ys_x), ("z", zc, zs_r, spread_z, rz, zs_x),
    ):
        for pos, row in enumerate(cen):
            e = _coeffs(remser[pos], order + 2)[order + 1]
            rho_lo = rho[pos // d].lower()
            bound = (spreads[pos] / rho_lo).abs_upper()
            entries.append(Entry(which, pos // d, pos % d, tuple(row + [e]), bound, bounds[pos].abs_upper()))
    for en in entries:
        _finite([*en.coefficients, en.spread, en.bound], "the normalized errors")
    return StepResult(h, new, tuple(entries), tuple(x_box))


GENERATORS = 20
"""The error part ``Q r`` of a set keeps at most this many generators (columns of ``Q``) per
coordinate, `POINT_GENERATORS` for a point start (whose errors are roundings), and at most
`MAX_GENERATORS` (`generator_limit`); the rest are boxed. Measured on the compatible example
(docs/proof.md, "One step", 4)."""
POINT_GENERATORS = 8
MAX_GENERATORS = 240


def generator_limit(n: int, point: bool = False) -> int:
    """How many generators the error part of a set of ``n`` coordinates keeps (more than ``n``)."""
    return max(2 * n, min((POINT_GENERATORS if point else GENERATORS) * n, MAX_GENERATORS))


def reduce_generators(q: arb_mat, r: arb_mat, most: int) -> tuple[arb_mat, arb_mat]:
    """``{Q r : r ∈ [r]}`` with at most ``most`` generators (columns), enclosed. When there are more,
    the columns ``g_j = Q_j [r_j]`` with the smallest ``‖g_j‖₁ − ‖g_j‖∞`` (what boxing them costs;
    Girard's order reduction) are summed into one box ``B = Σ_j Q_j [r_j]`` (ball arithmetic: it
    contains the sum for every choice of the ``r_j``), kept as the identity's ``n`` columns with
    the coefficients ``[B] ∪ 0``; the coefficients of the others are ``[r_j] ∪ 0``. ``most > n``."""
    return _reduce_rows(q.tolist(), _entries(r), most)


def _reduce_rows(rows: list[list[arb]], coefficients: list[arb], most: int) -> tuple[arb_mat, arb_mat]:
    """`reduce_generators` of the matrix with these rows and these coefficients."""
    n, k = len(rows), len(coefficients)
    if k <= most:
        return arb_mat(rows), _column([x.union(arb(0)) for x in coefficients])
    mids = np.array([[float(x.mid()) for x in row] for row in rows], dtype=float)
    sizes = np.abs(mids) * np.array([float(c.abs_upper()) for c in coefficients])
    cost = sizes.sum(axis=0) - sizes.max(axis=0)  # a heuristic: it never affects soundness
    keep = sorted(int(j) for j in np.argsort(-cost, kind="stable")[: most - n])
    dropped = sorted(set(range(k)) - set(keep))
    box = _entries(arb_mat([[row[j] for j in dropped] for row in rows]) * _column([coefficients[j] for j in dropped]))
    out_q = arb_mat([[row[j] for j in keep] + unit for row, unit in zip(rows, _identity(n).tolist(), strict=True)])
    out_r = _column([coefficients[j].union(arb(0)) for j in keep] + [b.union(arb(0)) for b in box])
    return out_q, out_r


def _deviation_rows(
    s: Doubleton, rows: arb_mat, offsets: tuple[arb_mat | None, arb_mat, arb_mat | None],
) -> list[arb]:
    """``rows (x₀ − c)`` over the set's points on the solutions' subspace, without wrapping:
    ``rows ((Π C) r₀ + (Π Q) r − (I − Π) c)`` with ``offsets`` = `Doubleton.on_solutions`."""
    c_on, q_on, off = offsets
    out = (rows * q_on) * s.r
    if c_on is not None and s.r0 is not None:
        out = out + (rows * c_on) * s.r0
    if off is not None:
        out = out - rows * off
    return _entries(out)

