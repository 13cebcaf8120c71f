"""The conditions of Theorem 1 as exact posynomials, and what exact arithmetic can do with them.

Each condition is written ``P_k < 1`` with ``P_k`` a sum of monomials ``c · Π v^e`` (rational
``c > 0``, integer ``e``) in the variables of the geometric program ``(h1, d, h4, h5, h6, a2,
a4, phi)``, ``d = h3 − h2``; C4 uses ``|h3 − h2|`` (see docs/theory.md, 'C4 and the sign of
h3 − h2'). Three uses, all in rationals (see docs/synthesis.md, 'Honest solving'):

* :func:`sides` — the exact left sides at a point (the margin is ``min_k 1/P_k``);
* :func:`centre` — exact coordinate ascent of the margin from a candidate (each variable
  appears in at most one term of each condition, so each left side is monotone in it);
* :func:`prove_infeasible` — an exact proof that no point of the box reaches a margin: a
  condition whose infimum over the box is too large, or a Farkas certificate (a product of
  integer powers of the monomial constraints that is a constant ≥ 1, checked in rationals).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction

from .._numbers import format_exact, parse_decimal
from ..theorem import HOLDS, THEOREM_1, Term, fold

__all__ = [
    "CONDITIONS", "DIRECT_GAINS", "VARIABLES", "centre", "constants", "posynomials", "prove_infeasible",
    "sides",
]

VARIABLES = ("h1", "d", "h4", "h5", "h6", "a2", "a4", "phi")
"""The variables of the geometric program (``d = h3 − h2``)."""
DIRECT_GAINS = tuple(n for n in VARIABLES if n != "d")
"""The gains that are variables of the geometric program themselves (all but ``h2``, ``h3``)."""
CONDITIONS = tuple(c.id for c in THEOREM_1.posynomial)
"""The conditions written as posynomials (C1–C5; C0 is the positivity of the variables)."""


Posynomials = dict[str, list[Term]]
"""The left sides by condition: monomials ``coef · Π var^exp`` (theorem's `Term`, ``coef > 0``)."""


def posynomials(const: Mapping[str, Fraction], ay: Fraction, az: Fraction) -> Posynomials | None:
    """The left sides ``P_k`` of Theorem 1's conditions (those that hold identically are left out),
    derived from their definitions (``theorem/_theorem1``).

    ``const`` holds the fixed variables; a fixed ``d`` may be ``<= 0`` (then C1 and C4 use
    ``|d|``, and C2 needs ``ᾱ_y < 0``). None: a condition cannot hold (say C2 with ``d <= 0``
    fixed and ``ᾱ_y >= 0``).
    """
    values = constants(const, ay, az)
    out: Posynomials = {}
    for cond in THEOREM_1.posynomial:
        terms = cond.posynomial(values)
        if terms is None:
            return None
        if terms is not HOLDS:
            out[cond.id] = [Term(*fold(t, values)) for t in terms]
    return out


def constants(const: Mapping[str, Fraction], ay: Fraction, az: Fraction) -> dict[str, Fraction]:
    """The constant symbols of the conditions: the fixed variables (``d`` also as ``abs_d``) and ᾱ."""
    values = {**const, "alpha_y": ay, "alpha_z": az}
    if "d" in const:
        values["abs_d"] = abs(const["d"])
    return values


def sides(point: Mapping[str, Fraction], ay: Fraction, az: Fraction) -> dict[str, Fraction] | None:
    """The exact left sides at a complete point (``d`` of any sign); None: C2 cannot hold."""
    posy = posynomials(point, ay, az)
    if posy is None:
        return None
    return {cid: sum((t.coef for t in terms), Fraction(0)) for cid, terms in posy.items()}


# --------------------------------------------------------------------------- centring


def _exact_margin(posy: Posynomials, point: Mapping[str, Fraction]) -> Fraction:
    values = [sum((t.value(point) for t in terms), Fraction(0)) for terms in posy.values()]
    return min((1 / v for v in values if v > 0), default=Fraction(10**30))


def _best_along(name: str, point: Mapping[str, Fraction], posy: Posynomials,
                box: tuple[Fraction, Fraction]) -> float | None:
    """The value of ``name`` (others fixed) that maximizes the smallest ``1/P_k`` among the
    conditions involving it. Each ``P_k`` is ``α v^e + β``, monotone in ``v``, so the smallest
    ``1/P_k`` is unimodal in ``log v``: a ternary search in floats finds its top."""
    parts = []
    for terms in posy.values():
        own = [t for t in terms if t.exponent(name) != 0]
        if own:
            rest = sum((t.value(point) for t in terms if t.exponent(name) == 0), Fraction(0))
            parts.append((float(own[0].value({**point, name: Fraction(1)})), own[0].exponent(name), float(rest)))
    if not parts:
        return None

    def worst(u: float) -> float:
        v = math.exp(u)
        return max(alpha * v**e + beta for alpha, e, beta in parts)

    lo, hi = math.log(box[0]), math.log(box[1])
    try:
        for _ in range(200):
            a, b = lo + (hi - lo) / 3, hi - (hi - lo) / 3
            if worst(a) <= worst(b):
                hi = b
            else:
                lo = a
    except OverflowError:
        return None
    return math.exp((lo + hi) / 2)


def centre(point: Mapping[str, Fraction], const: Mapping[str, Fraction], ay: Fraction, az: Fraction,
           box: Mapping[str, tuple[Fraction, Fraction]], sweeps: int = 6) -> dict[str, Fraction]:
    """Exact coordinate ascent of the margin from ``point`` (the free variables, rationals).

    Each free variable in turn is moved to where the smallest ``1/P_k`` of its conditions is
    largest (located in floats); a move is kept only when the exact margin does not drop, so
    the result is never worse than the start. It reaches points that rounding the solver's
    answer misses when the feasible set is very thin (relative width down to about 1e-14).
    """
    current = dict(point)
    for _ in range(sweeps):
        for name in list(current):
            full = {**const, **current}
            posy = posynomials({n: v for n, v in full.items() if n != name}, ay, az)
            whole = posynomials(full, ay, az)
            if posy is None or whole is None:
                return current
            target = _best_along(name, full, posy, box[name])
            if target is None:
                continue
            before = _exact_margin(whole, {})
            options = []
            for digits in (3, 6, 10, 13, 17):
                q = min(max(parse_decimal(f"{target:.{digits - 1}e}"), box[name][0]), box[name][1])
                moved = posynomials({**full, name: q}, ay, az)
                if moved is not None:
                    options.append((q, _exact_margin(moved, {})))
            best = max((m for _, m in options), default=before)
            if best >= before:
                # the shortest value within a thousandth of the gain the longest one achieves
                enough = best - (best - before) / 1000
                current[name] = next(q for q, m in options if m >= enough)
    return current


# --------------------------------------------------------------------------- proofs of infeasibility


def _box_infimum(terms: list[Term], box: Mapping[str, tuple[Fraction, Fraction]]) -> Fraction:
    """A lower bound of the posynomial over the box (exact: each monomial at its best corner)."""
    total = Fraction(0)
    for t in terms:
        value = t.coef
        for name, e in t.exps:
            lo, hi = box[name]
            value *= (hi if e < 0 else lo) ** e
        total += value
    return total


def prove_infeasible(const: Mapping[str, Fraction], ay: Fraction, az: Fraction,
                     box: Mapping[str, tuple[Fraction, Fraction]], margin: Fraction) -> str | None:
    """An exact reason why no point of ``box`` has every ``P_k · margin < 1`` (None: no proof).

    ``margin == 1`` asks whether the conditions can hold at all. The proof is checked in
    rationals; the floating-point search that proposes a Farkas certificate decides nothing.
    """
    posy = posynomials(const, ay, az)
    if posy is None:
        return "C2 cannot hold for any h5: h3 - h2 <= 0 is fixed and alpha_y >= 0"
    for cid, terms in posy.items():
        low = _box_infimum(terms, box) * margin
        if low >= 1:
            what = "< 1" if margin == 1 else f"< 1/{format_exact(margin)}"
            return (f"{cid}: its left side is at least {format_exact(low / margin)} over the fixed gains and "
                    f"bounds, but must be {what} (exact)")
    return _farkas(posy, box, margin)


@dataclass(frozen=True)
class _Row:
    label: str
    coef: Fraction
    exps: dict[str, int]
    strict: bool


def _rows(posy: Posynomials, box: Mapping[str, tuple[Fraction, Fraction]], margin: Fraction) -> list[_Row]:
    """Monomial constraints ``coef · x^exps <= 1`` implied by the problem: every term of every
    condition (``term · margin < 1``, strict) and both ends of every free variable's box."""
    rows = []
    for cid, terms in posy.items():
        for i, t in enumerate(terms):
            label = cid if len(terms) == 1 else f"{cid} (term {i + 1})"
            rows.append(_Row(label, t.coef * margin, dict(t.exps), True))
    names = sorted({n for terms in posy.values() for t in terms for n, _ in t.exps})
    for name in names:
        lo, hi = box[name]
        label = "h3 - h2" if name == "d" else name
        rows.append(_Row(f"{label} >= {format_exact(lo)}", lo, {name: -1}, False))
        rows.append(_Row(f"{label} <= {format_exact(hi)}", 1 / hi, {name: 1}, False))
    return rows


def _farkas(posy: Posynomials, box: Mapping[str, tuple[Fraction, Fraction]], margin: Fraction) -> str | None:
    """Integer powers ``n_k`` with ``Π row_k^{n_k}`` free of every variable and ``Π coef_k^{n_k} >= 1``:
    since each row is ``<= 1`` and a strict one ``< 1``, the rows cannot hold together."""
    import numpy as np
    from scipy.optimize import linprog

    rows = _rows(posy, box, margin)
    names = sorted({n for r in rows for n in r.exps})
    if not rows or not names:
        return None
    a = np.array([[r.exps.get(n, 0) for r in rows] for n in names], dtype=float)
    logs = np.array([math.log(r.coef.numerator) - math.log(r.coef.denominator) for r in rows])
    strict = np.array([[1.0 if r.strict else 0.0 for r in rows]])
    result = linprog(-logs, A_eq=np.vstack([a, strict]), b_eq=np.r_[np.zeros(len(names)), 1.0],
                     bounds=(0, None), method="highs")
    if result.status != 0 or -result.fun < -1e-9:
        return None
    powers = _integer_powers(result.x, rows, names)
    if powers is None:
        return None
    product = Fraction(1)
    for r, n in zip(rows, powers, strict=True):
        product *= r.coef**n
    if product < 1:
        return None
    used = [f"({r.label})^{n}" if n != 1 else f"({r.label})" for r, n in zip(rows, powers, strict=True) if n]
    return ("no point satisfies " + " and ".join(r.label for r, n in zip(rows, powers, strict=True) if n)
            + f" together: the product {' * '.join(used)} of their left sides is the constant "
            f"{format_exact(product)} >= 1, but each factor must be <= 1 and the condition factors < 1 "
            "(an exact Farkas certificate)")


def _integer_powers(x: object, rows: list[_Row], names: list[str]) -> list[int] | None:
    """Small integers proportional to the LP's weights whose exponents cancel exactly."""
    weights = [Fraction(float(v)).limit_denominator(1000) for v in x]  # type: ignore[attr-defined]
    weights = [w if w > Fraction(1, 10**6) else Fraction(0) for w in weights]
    scale = math.lcm(*(w.denominator for w in weights))
    powers = [int(w * scale) for w in weights]
    if not any(p and r.strict for p, r in zip(powers, rows, strict=True)):
        return None
    g = math.gcd(*powers)
    powers = [p // g for p in powers]
    for name in names:
        if sum(p * r.exps.get(name, 0) for p, r in zip(powers, rows, strict=True)) != 0:
            return None
    return powers
