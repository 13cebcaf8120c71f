"""The sign of an exponential polynomial on a tail ``[T, ∞)`` from its leading term.

An exponential polynomial ``g(t) = Σ c_i t^{k_i} e^{p_i(t)}`` (integer ``k_i``, polynomials
``p_i`` with rational coefficients, constant ``c_i``) is dominated for large ``t`` by its
leading term: the fastest-growing ``p``, then the largest ``k``. Dividing by it,

    g(t) = c_0 t^{k_0} e^{p_0(t)} (1 + Σ_{i>0} (c_i/c_0) t^{j_i} e^{q_i(t)}),
    q_i = p_i − p_0 (→ −∞, or 0 with j_i < 0),  j_i = k_i − k_0,

and each ``t^j e^{q(t)}`` decreases once ``j + t q'(t) <= 0``, which holds beyond the Cauchy
bound of that polynomial. So when ``T`` is past every such bound and
``Σ |c_i/c_0| T^{j_i} e^{q_i(T)} < 1`` (evaluated with arb balls), ``g`` has the sign of ``c_0``
on all of ``[T, ∞)``. This is the tail argument for bumps ``t^k e^{−t}``, sums of
exponentials and hyperbolic functions rewritten with ``exp`` (see docs/theory.md,
"Computing ᾱ").
"""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import sympy
    from flint import arb

__all__ = ["exp_poly_terms", "leading_term_sign"]

MAX_TERMS = 64

# (exponent polynomial without its constant term, ascending coefficients; power of t)
Key = tuple[tuple[Fraction, ...], int]
Terms = dict[Key, "sympy.Expr"]


def _poly_key(arg: sympy.Expr, t: sympy.Symbol) -> tuple[tuple[Fraction, ...], sympy.Expr] | None:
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


def _factor(f: sympy.Expr, t: sympy.Symbol) -> tuple[tuple[Fraction, ...], int, sympy.Expr] | None:
    """(exponent, k, constant) of one factor, or None when it is not of the form."""
    import sympy as sp

    if not f.has(t):
        return (), 0, f
    if f == t:
        return (), 1, sp.S.One
    if isinstance(f, sp.Pow) and f.args[0] == t and isinstance(f.args[1], sp.Integer):
        return (), int(f.args[1]), sp.S.One
    if isinstance(f, sp.exp) or (isinstance(f, sp.Pow) and f.args[0] is sp.E):
        found = _poly_key(f.args[0] if isinstance(f, sp.exp) else f.args[1], t)
        if found is None:
            return None
        return found[0], 0, sp.exp(found[1])
    return None


def _padd(a: tuple[Fraction, ...], b: tuple[Fraction, ...], sign: int = 1) -> tuple[Fraction, ...]:
    n = max(len(a), len(b))
    out = [(a[i] if i < len(a) else 0) + sign * (b[i] if i < len(b) else 0) for i in range(n)]
    while out and out[-1] == 0:
        out.pop()
    return tuple(Fraction(x) for x in out)


def exp_poly_terms(g: sympy.Expr, t: sympy.Symbol) -> Terms | None:
    """The terms ``c t^k e^{p(t)}`` of an (expanded) exponential polynomial in ``t``, or None."""
    import sympy as sp

    terms: Terms = {}
    for term in sp.Add.make_args(g):
        expo: tuple[Fraction, ...] = ()
        k, coeff = 0, sp.S.One
        for f in sp.Mul.make_args(term):
            parsed = _factor(f, t)
            if parsed is None:
                return None
            expo, k, coeff = _padd(expo, parsed[0]), k + parsed[1], coeff * parsed[2]
        terms[(expo, k)] = terms.get((expo, k), sp.S.Zero) + coeff
        if len(terms) > MAX_TERMS:
            return None
    return terms


def _dominance(a: Key, b: Key) -> int:
    """+1 when the term a grows faster than b as t -> oo (then -1, 0)."""
    d = _padd(a[0], b[0], -1)
    if d:
        return 1 if d[-1] > 0 else -1
    return (a[1] > b[1]) - (a[1] < b[1])


def _tail_factor(t0: Fraction, q: tuple[Fraction, ...], j: int) -> arb | None:
    """Upper bound of ``t^j e^{q(t)}`` over ``[t0, ∞)`` (q: no constant term), None when it is
    not shown decreasing there: ``j + t q'(t) <= 0`` for t >= t0, by a root bound."""
    from flint import arb, fmpq

    if t0 <= 0:
        return None
    # r(t) = j + t q'(t) = j + sum_i i q_i t^i (q_i: coefficient of t^i, i >= 1)
    r = [Fraction(j)] + [(i + 1) * c for i, c in enumerate(q)]
    while len(r) > 1 and r[-1] == 0:
        r.pop()
    if r[-1] > 0 or (len(r) == 1 and r[0] == 0 and not q):
        return None
    if len(r) > 1:
        cauchy = 1 + max(abs(c / r[-1]) for c in r[:-1])
        if t0 < cauchy:
            return None
    tb = arb(fmpq(t0.numerator, t0.denominator))
    expo = arb(0)
    for i, c in enumerate(q):
        expo += arb(fmpq(c.numerator, c.denominator)) * tb ** (i + 1)
    return (tb**j) * expo.exp()


def leading_term_sign(
    g: sympy.Expr, t: sympy.Symbol, t0: Fraction, cache: dict[Any, Any] | None = None
) -> int | None:
    """+1 / −1 when ``g`` is an exponential polynomial of that sign on ``[t0, ∞)``, else None.

    ``cache`` keeps the term decomposition of ``g`` between calls with other ``t0``.
    """
    import functools

    from ._interval import Undefined, UnsupportedExpression, const_arb, sign_of_constant

    if cache is not None and g in cache:
        terms = cache[g]
    else:
        terms = exp_poly_terms(g, t)
        if cache is not None:
            cache[g] = terms
    if not terms:
        return None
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
        c0 = const_arb(terms[lead])
        total = c0 * 0
        for key in order[1:]:
            bound = _tail_factor(t0, _padd(key[0], lead[0], -1), key[1] - lead[1])
            if bound is None:
                return None
            total += abs(const_arb(terms[key]) / c0) * bound
    except (Undefined, UnsupportedExpression, ValueError, ZeroDivisionError):
        return None
    return s if total < 1 else None
