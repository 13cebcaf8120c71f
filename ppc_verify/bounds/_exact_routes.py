"""The exact routes of ᾱ before any symbolic work: closed forms read from the text, rational ρ.

See docs/theory.md, "Computing ᾱ". Used first by ``_entry_points.alpha_bar_expression``.
"""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from typing import Any

from ._alpha_result import (
    CLOSED_FORM,
    CLOSED_FORM_TEXT,
    AlphaBar,
    alpha_bar_exponential,
    invalid_bar,
    rational_bar,
    short_above,
    short_below,
)

__all__ = ["RATIONAL", "recognized", "rational_from_text", "rational_pieces", "sympy_rational_pieces"]


def recognized(text: str) -> AlphaBar | None:
    """The closed form when the text is the exponential family written out (no sympy)."""
    from ._closed_forms import recognized_exponential

    found = recognized_exponential(text)
    if found is None:
        return None
    bar = alpha_bar_exponential(*found)
    return replace(bar, method=bar.method.replace(CLOSED_FORM, CLOSED_FORM_TEXT, 1))


RATIONAL = "exact (rational rho: real roots of alpha' isolated with flint)"


def rational_from_text(ratio: Any) -> AlphaBar | None:
    """ᾱ of a rational ρ given as (numerator, denominator) coefficients, or None (too hard)."""
    from ._flint_exact import RationalPiece

    return rational_pieces([RationalPiece(ratio[0], ratio[1], Fraction(0), None)])


def rational_pieces(pieces: Any) -> AlphaBar | None:
    from ._flint_exact import Undecided, analyse_rational

    try:
        res = analyse_rational(pieces)
    except Undecided:
        return None
    where = f" ({len(pieces)} pieces)" if len(pieces) > 1 else ""
    if res.problem is not None:
        return invalid_bar(res.problem, f"validity check, {RATIONAL}{where}")
    assert res.upper is not None and res.lower is not None
    method = RATIONAL + where
    if res.exact is not None:
        return rational_bar(res.exact, method, res.argmax if res.argmax is not None else 0.0)
    up, lo = short_above(res.upper), short_below(res.lower)
    return AlphaBar(
        None, float((res.upper + res.lower) / 2), up, lo, method, True, res.argmax,
        _decide=res.compare,
    )


def sympy_rational_pieces(an: Any) -> list[Any] | None:
    """The pieces of ρ as rational functions with rational coefficients and ends, or None."""
    from ._flint_exact import RationalPiece

    sp = an.sp
    out = []
    for p in an.pieces:
        ends = [p.a] + ([] if p.b is None else [p.b])
        if not all(isinstance(x, sp.Rational) for x in ends) or not p.rho.is_rational_function(an.t):
            return None
        num, den = sp.fraction(sp.cancel(sp.together(p.rho)))
        try:
            pn, pd = sp.Poly(num, an.t, domain="QQ"), sp.Poly(den, an.t, domain="QQ")
        except (sp.PolynomialError, sp.polys.polyerrors.CoercionFailed):
            return None
        coeffs = [
            [Fraction(int(c.p), int(c.q)) for c in reversed(poly.all_coeffs())] for poly in (pn, pd)
        ]
        b = None if p.b is None else Fraction(int(p.b.p), int(p.b.q))
        out.append(RationalPiece(coeffs[0], coeffs[1], Fraction(int(p.a.p), int(p.a.q)), b))
    return out
