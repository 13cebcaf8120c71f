"""The sign of an exponential polynomial on a tail ``[T, ∞)`` from its leading term.

An exponential polynomial ``g(t) = Σ c_i t^{k_i} e^{λ_i t}`` (integer ``k_i``, rational
``λ_i``, constant ``c_i``) is dominated for large ``t`` by its leading term: the largest
``λ``, then the largest ``k``. Dividing by it,

    g(t) = c_0 t^{k_0} e^{λ_0 t} (1 + Σ_{i>0} (c_i/c_0) t^{j_i} e^{−μ_i t}),
    μ_i = λ_0 − λ_i ≥ 0,  j_i = k_i − k_0  (j_i < 0 when μ_i = 0),

and each ``t^j e^{−μt}`` decreases on ``t ≥ max(j/μ, 0)``. So when ``T`` is past every such
point and ``Σ |c_i/c_0| T^{j_i} e^{−μ_i T} < 1`` (evaluated with arb balls), ``g`` has the sign
of ``c_0`` on all of ``[T, ∞)``. This is the tail argument for bumps ``t^k e^{−t}``, sums of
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

Terms = dict[tuple[Fraction, int], "sympy.Expr"]  # (λ, k) -> coefficient


def _factor(f: sympy.Expr, t: sympy.Symbol) -> tuple[Fraction, int, sympy.Expr] | None:
    """(λ, k, constant) of one factor, or None when it is not of the form."""
    import sympy as sp

    if not f.has(t):
        return Fraction(0), 0, f
    if f == t:
        return Fraction(0), 1, sp.S.One
    if isinstance(f, sp.Pow) and f.args[0] == t and isinstance(f.args[1], sp.Integer):
        return Fraction(0), int(f.args[1]), sp.S.One
    if isinstance(f, sp.exp) or (isinstance(f, sp.Pow) and f.args[0] is sp.E):
        arg = f.args[0] if isinstance(f, sp.exp) else f.args[1]
        lam = sp.diff(arg, t)
        rest = sp.expand(arg - lam * t)
        if not isinstance(lam, sp.Rational) or rest.has(t):
            return None
        return Fraction(int(lam.p), int(lam.q)), 0, sp.exp(rest)
    return None


def exp_poly_terms(g: sympy.Expr, t: sympy.Symbol) -> Terms | None:
    """The terms of an (expanded) exponential polynomial in ``t``, or None."""
    import sympy as sp

    terms: Terms = {}
    for term in sp.Add.make_args(g):
        lam, k, coeff = Fraction(0), 0, sp.S.One
        for f in sp.Mul.make_args(term):
            parsed = _factor(f, t)
            if parsed is None:
                return None
            lam, k, coeff = lam + parsed[0], k + parsed[1], coeff * parsed[2]
        terms[(lam, k)] = terms.get((lam, k), sp.S.Zero) + coeff
        if len(terms) > MAX_TERMS:
            return None
    return terms


def _tail_factor(t0: arb, mu: Fraction, j: int) -> arb | None:
    """Upper bound of ``t^j e^{−μt}`` over ``[t0, ∞)``, None when not decreasing there."""
    from flint import arb, fmpq

    if mu == 0 and j >= 0:
        return None
    if mu > 0 and not t0 >= arb(fmpq(j, 1)) / arb(fmpq(mu.numerator, mu.denominator)):
        return None
    if not t0 > 0:
        return None
    return (t0 ** j) * (-arb(fmpq(mu.numerator, mu.denominator)) * t0).exp()


def leading_term_sign(
    g: sympy.Expr, t: sympy.Symbol, t0: Fraction, cache: dict[Any, Any] | None = None
) -> int | None:
    """+1 / −1 when ``g`` is an exponential polynomial of that sign on ``[t0, ∞)``, else None.

    ``cache`` keeps the term decomposition of ``g`` between calls with other ``t0``.
    """
    from ._interval import (
        Undefined,
        UnsupportedExpression,
        const_arb,
        fraction_to_arb,
        sign_of_constant,
    )

    if cache is not None and g in cache:
        terms = cache[g]
    else:
        terms = exp_poly_terms(g, t)
        if cache is not None:
            cache[g] = terms
    if not terms:
        return None
    order = sorted(terms, reverse=True)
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
        tb = fraction_to_arb(t0)
        total = const_arb(terms[lead]) * 0
        for key in order[1:]:
            bound = _tail_factor(tb, lead[0] - key[0], key[1] - lead[1])
            if bound is None:
                return None
            total += abs(const_arb(terms[key]) / c0) * bound
    except (Undefined, UnsupportedExpression, ValueError, ZeroDivisionError):
        return None
    return s if total < 1 else None
