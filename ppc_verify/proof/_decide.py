"""Rigorous bounds of ``|ŝ(t₀ + τ)|`` over a step from its Taylor polynomial with remainder.

``ŝ(t₀ + τ) ∈ q(τ) ± spread`` for τ ∈ [0, h] (`ppc_verify.proof._lohner.Entry`). On a
sub-interval ``[a, b]`` the centered form ``q(m) + q'([a, b]) [−w, w]`` (m the midpoint, w the
half-width: the mean-value theorem) bounds ``q``; `sup_abs` bisects the intervals whose bound may
exceed the best lower bound known (a point value), so the certified supremum is within ``tol`` of
the true one; `first_crossing` finds the earliest sub-interval where ``|ŝ|`` may reach a
threshold and the earliest point where it certainly has.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from flint import arb

__all__ = ["centered", "derivative", "first_crossing", "float_down", "float_up", "horner", "lower_at", "sup_abs",
           "upper_on"]


def float_down(x: arb) -> float:
    """A float ≤ every point of ``x``."""
    return math.nextafter(float(x.lower()), -math.inf)


def float_up(x: arb) -> float:
    """A float ≥ every point of ``x``."""
    return math.nextafter(float(x.upper()), math.inf)


def horner(coeffs: Sequence[arb], x: arb) -> arb:
    """The polynomial ``Σ coeffs[k] x^k``, in balls."""
    acc = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * x + c
    return acc


def derivative(coeffs: Sequence[arb]) -> list[arb]:
    """The coefficients of the polynomial's derivative (``[0]`` for a constant)."""
    return [c * k for k, c in enumerate(coeffs)][1:] or [arb(0)]


def centered(coeffs: Sequence[arb], deriv: Sequence[arb], a: arb, b: arb) -> arb:
    """A ball containing ``q(τ)`` for every τ ∈ [a, b]: the centered (mean-value) form
    ``q(m) + q'([a, b]) [−w, w]``."""
    m = (a + b) / 2
    w = (b - a) / 2
    return horner(coeffs, m) + horner(deriv, a.union(b)) * w.union(-w)


def upper_on(coeffs: Sequence[arb], deriv: Sequence[arb], spread: arb, a: arb, b: arb) -> arb:
    """An upper bound of ``|q(τ)| + spread`` for τ ∈ [a, b] (centered form)."""
    value = centered(coeffs, deriv, a, b)
    return (abs(value) + spread).upper()


def lower_at(coeffs: Sequence[arb], spread: arb, tau: arb) -> arb:
    """A lower bound of ``|ŝ(t₀ + τ)|`` for every state of the set: ``|q(τ)| − spread``."""
    return (abs(horner(coeffs, tau)).lower() - spread).lower()


def sup_abs(
    coeffs: Sequence[arb], spread: arb, h: arb, known: arb, tol: float, cap: arb | None = None,
    max_pieces: int = 400,
) -> tuple[arb, arb, arb, arb]:
    """``(ub, a, b, lb)``: ``|ŝ| ≤ ub`` on ``[0, h]`` (ub attained, as a bound, on ``[a, b]``) and
    ``lb`` a certified value of ``max |ŝ|`` from below (at least ``known``). ``cap``: an upper
    bound valid on the whole step (the a priori box's), used when smaller."""
    deriv = derivative(coeffs)
    best = known
    for tau in (arb(0), h):
        lb = lower_at(coeffs, spread, tau)
        if lb > best:
            best = lb
    work = [(arb(0), h)]
    ub_max = arb(-1)
    where = (arb(0), h)
    pieces = 0
    while work:
        a, b = work.pop()
        ub = upper_on(coeffs, deriv, spread, a, b)
        if cap is not None and cap < ub:
            ub = cap
        pieces += 1
        if ub < best + tol or pieces >= max_pieces or not (b - a > h * 1e-12):
            if ub > ub_max:
                ub_max, where = ub, (a, b)
            continue
        m = (a + b) / 2
        lb = lower_at(coeffs, spread, m)
        if lb > best:
            best = lb
        work.append((m, b))
        work.append((a, m))
    return ub_max, where[0], where[1], best


def first_crossing(
    coeffs: Sequence[arb], spread: arb, h: arb, threshold: arb, parts: int = 64,
) -> tuple[arb | None, arb | None]:
    """``(possible, certain)``: the start of the first of ``parts`` sub-intervals of ``[0, h]`` on
    which ``|ŝ|`` may reach ``threshold``, and the first grid point where every state of the set
    has ``|ŝ| ≥ threshold`` (None when there is none)."""
    deriv = derivative(coeffs)
    possible: arb | None = None
    for k in range(parts):
        a, b = h * k / parts, h * (k + 1) / parts
        if possible is None and not upper_on(coeffs, deriv, spread, a, b) < threshold:
            possible = a
        if possible is not None and lower_at(coeffs, spread, b) >= threshold:
            return possible, b
    return possible, None
