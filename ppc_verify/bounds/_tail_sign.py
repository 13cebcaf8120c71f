"""The sign of an exponential polynomial on a tail ``[T, ∞)`` from its leading term.

An exponential polynomial ``g(t) = Σ c_i t^{k_i} e^{p_i(t)}`` (integer ``k_i``, polynomials
``p_i`` with rational coefficients, constant ``c_i``) is dominated for large ``t`` by its
leading term: the fastest-growing ``p``, then the largest ``k``. Dividing by it,

    g(t) = c_0 t^{k_0} e^{p_0(t)} (1 + Σ_{i>0} (c_i/c_0) t^{j_i} e^{q_i(t)}),
    q_i = p_i − p_0 (→ −∞, or 0 with j_i < 0),  j_i = k_i − k_0,

and each ``t^j e^{q(t)}`` decreases once ``j + t q'(t) <= 0``, which holds beyond the Cauchy
bound of that polynomial. So when ``T`` is past every such bound and
``Σ |c_i/c_0| T^{j_i} e^{q_i(T)} < 1`` (evaluated with arb balls), ``g`` has the sign of ``c_0``
on all of ``[T, ∞)``. Powers of one logarithm ``L = log(t + a)`` may multiply the terms (ordered
after the power of ``t``): ``L`` grows slower than any power, and the monotonicity test
accounts for it. This is the tail argument for bumps ``t^k e^{−t}``, sums of
exponentials and hyperbolic functions rewritten with ``exp`` (see docs/theory.md,
"Computing ᾱ").
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import sympy
    from flint import arb

__all__ = ["ExpPoly", "exp_poly_terms", "leading_term_sign"]

MAX_TERMS = 256

Expo = tuple[Fraction, ...]  # exponent polynomial without its constant term, ascending
# (exponent, power of t, power of L = log(t + a))
Key = tuple[Expo, int, int]
Terms = dict[Key, "sympy.Expr"]


@dataclass
class ExpPoly:
    """The terms of ``Σ c t^k e^{p(t)} L^m`` and the shift ``a`` of ``L = log(t + a)``."""

    terms: Terms
    shift: Fraction | None = None  # None: no logarithm occurs


def _poly_key(arg: sympy.Expr, t: sympy.Symbol) -> tuple[Expo, sympy.Expr] | None:
    """(non-constant coefficients, constant) of a polynomial exponent, or None."""
    import sympy as sp

    try:
        poly = sp.Poly(arg, t)
    except sp.PolynomialError:
        return None
    coeffs = poly.all_coeffs()[::-1]
    if not all(isinstance(c, sp.Rational) for c in coeffs[1:]):
        return None
    rest = tuple(Fraction(int(c.p), int(c.q)) for c in coeffs[1:])
    while rest and rest[-1] == 0:
        rest = rest[:-1]
    return rest, coeffs[0]


def _log_shift(f: sympy.Expr, t: sympy.Symbol) -> Fraction | None:
    """a when f is log(t + a) with a rational a >= 0, else None."""
    import sympy as sp

    if not isinstance(f, sp.log):
        return None
    a = sp.expand(f.args[0] - t)
    if a.has(t) or not isinstance(a, sp.Rational) or a < 0:
        return None
    return Fraction(int(a.p), int(a.q))


def _factor(
    f: sympy.Expr, t: sympy.Symbol, poly: ExpPoly
) -> tuple[Expo, int, int, sympy.Expr] | None:
    """(exponent, k, m, constant) of one factor, or None when it is not of the form."""
    import sympy as sp

    if not f.has(t):
        return (), 0, 0, f
    base, power = (f.args[0], f.args[1]) if isinstance(f, sp.Pow) else (f, sp.S.One)
    if base == t and isinstance(power, sp.Integer):
        return (), int(power), 0, sp.S.One
    shift = _log_shift(base, t)
    if shift is not None and isinstance(power, sp.Integer):
        if poly.shift is not None and poly.shift != shift:
            return None  # one logarithm only
        poly.shift = shift
        return (), 0, int(power), sp.S.One
    if isinstance(f, sp.exp) or (isinstance(f, sp.Pow) and f.args[0] is sp.E):
        found = _poly_key(f.args[0] if isinstance(f, sp.exp) else f.args[1], t)
        if found is None:
            return None
        return found[0], 0, 0, sp.exp(found[1])
    return None


def _padd(a: Expo, b: Expo, sign: int = 1) -> Expo:
    n = max(len(a), len(b))
    out = [(a[i] if i < len(a) else 0) + sign * (b[i] if i < len(b) else 0) for i in range(n)]
    while out and out[-1] == 0:
        out.pop()
    return tuple(Fraction(x) for x in out)


def exp_poly_terms(g: sympy.Expr, t: sympy.Symbol) -> ExpPoly | None:
    """The terms ``c t^k e^{p(t)} L^m`` of an (expanded) exponential polynomial, or None."""
    import sympy as sp

    poly = ExpPoly({})
    for term in sp.Add.make_args(g):
        expo: Expo = ()
        k, m, coeff = 0, 0, sp.S.One
        for f in sp.Mul.make_args(term):
            parsed = _factor(f, t, poly)
            if parsed is None:
                return None
            expo, k, m = _padd(expo, parsed[0]), k + parsed[1], m + parsed[2]
            coeff = coeff * parsed[3]
        key = (expo, k, m)
        poly.terms[key] = poly.terms.get(key, sp.S.Zero) + coeff
        if len(poly.terms) > MAX_TERMS:
            return None
    return poly


def _dominance(a: Key, b: Key) -> int:
    """+1 when the term a grows faster than b as t -> oo (then -1, 0)."""
    d = _padd(a[0], b[0], -1)
    if d:
        return 1 if d[-1] > 0 else -1
    return (a[1:] > b[1:]) - (a[1:] < b[1:])


def _tail_factor(t0: Fraction, q: Expo, j: int, n: int, log0: arb | None) -> arb | None:
    """Upper bound of ``t^j e^{q(t)} L^n`` over ``[t0, ∞)`` (q: no constant term), None when
    it is not shown non-increasing there.

    ``t (log of the term)' = j + t q'(t) + n t/((t + a) L) <= j + n⁺/L(t0) + t q'(t)`` for
    t >= t0 (L increasing, positive): that polynomial is <= 0 on [t0, ∞) when its leading
    coefficient is negative and t0 is past its Cauchy bound, or when it is a constant <= 0.
    """
    from flint import arb, fmpq

    if t0 <= 0 or (n and (log0 is None or not log0 > 0)):
        return None
    c0 = arb(j) + (arb(n) / log0 if n > 0 and log0 is not None else arb(0))
    r = [(i + 1) * c for i, c in enumerate(q)]  # coefficients of t^1, t^2, ... of t q'(t)
    while r and r[-1] == 0:
        r.pop()
    if not r:
        if not c0 <= 0:
            return None
    else:
        if r[-1] > 0:
            return None
        lead = abs(r[-1])
        ratios = [abs(c0) / _ball(lead)] + [_ball(abs(c) / lead) for c in r[:-1]]
        cauchy = 1 + max(ratios, key=lambda b: b.upper())  # upper ends: the largest, rigorously
        if not _ball(t0) >= cauchy.upper():
            return None
    tb = arb(fmpq(t0.numerator, t0.denominator))
    expo = arb(0)
    for i, c in enumerate(q):
        expo += arb(fmpq(c.numerator, c.denominator)) * tb ** (i + 1)
    value = (tb**j) * expo.exp()
    if n:
        assert log0 is not None
        value *= log0**n
    return value


def _ball(q: Fraction) -> arb:
    from flint import arb, fmpq

    return arb(fmpq(q.numerator, q.denominator))


def leading_term_sign(
    g: sympy.Expr, t: sympy.Symbol, t0: Fraction, cache: dict[Any, Any] | None = None
) -> int | None:
    """+1 / −1 when ``g`` is an exponential polynomial of that sign on ``[t0, ∞)``, else None.

    ``cache`` keeps the term decomposition of ``g`` between calls with other ``t0``.
    """
    import functools

    from flint import arb, fmpq

    from ._arb_eval import const_arb, sign_of_constant
    from ._expression_nodes import Undefined, UnsupportedExpression

    if cache is not None and g in cache:
        poly = cache[g]
    else:
        poly = exp_poly_terms(g, t)
        if cache is not None:
            cache[g] = poly
    if poly is None or not poly.terms:
        return None
    terms = poly.terms
    log0 = None
    if poly.shift is not None:
        x = t0 + poly.shift
        log0 = arb(fmpq(x.numerator, x.denominator)).log()
    order = sorted(terms, key=functools.cmp_to_key(_dominance), reverse=True)
    try:
        while order:
            lead = order[0]
            s = sign_of_constant(terms[lead], exact_seconds=0.2)
            if s is None:
                return None
            if s != 0:
                break
            order.pop(0)  # an exactly cancelled leading coefficient
        else:
            return None
        if lead[2] and (log0 is None or not log0 > 0):
            return None  # L^m with L <= 0 somewhere on the tail: the sign is not c_0's
        c0 = const_arb(terms[lead])
        total = c0 * 0
        for key in order[1:]:
            bound = _tail_factor(
                t0, _padd(key[0], lead[0], -1), key[1] - lead[1], key[2] - lead[2], log0
            )
            if bound is None:
                return None
            total += abs(const_arb(terms[key]) / c0) * bound
    except (Undefined, UnsupportedExpression, ValueError, ZeroDivisionError):
        return None
    return s if total < 1 else None
