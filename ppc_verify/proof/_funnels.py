"""Rigorous enclosures of one funnel ρ(t) and its Taylor coefficients over a ball of times.

``coefficients(t, terms)`` returns balls ``c_k ∋ ρ⁽ᵏ⁾(s)/k!`` for every ``s`` in the ball ``t``
(k < terms), as an `arb_series` in ``τ = s − t``:

* the exponential family ``ρ = (ρ₀ − ρ∞) e^{−l t} + ρ∞`` in closed form from its exact
  Fractions: ``c_k = (ρ₀ − ρ∞) e^{−l s} (−l)^k / k!`` (plus ρ∞ at k = 0), which is python-flint's
  series exponential of ``−l (s + τ)``;
* an expression through the bounds engine's arb evaluator applied to the exact derivatives
  ``ρ⁽ᵏ⁾/k!`` (sympy, compiled once per order).

The same funnels as the simulator: the family's ``parameters()`` decide the closed form, as the
simulator's funnel table does; every other function is an expression.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from flint import arb, arb_series

from ..design import PerformanceFunction
from ._bounds_adapter import ArbFunction, Undefined, UnsupportedExpression, fraction_to_arb
from ._series import EXACT, series_length

__all__ = ["FunnelEnclosure", "FunnelUndefined", "funnel_enclosure"]


class FunnelUndefined(Exception):
    """ρ or a Taylor coefficient of it could not be enclosed by a finite ball, or ρ may be ≤ 0."""


@dataclass
class FunnelEnclosure:
    """One ρ, enclosed rigorously (exponential closed form or an expression's arb evaluator)."""

    path: str
    exponential: tuple[Fraction, Fraction, Fraction] | None
    expr: Any = None
    _derivatives: list[ArbFunction] = field(default_factory=list)

    @property
    def family(self) -> str:
        return "exponential" if self.exponential is not None else "expression"

    def coefficients(self, t: arb, terms: int) -> arb_series:
        """The Taylor coefficients ``ρ⁽ᵏ⁾(s)/k!``, k < ``terms``, enclosed for every ``s ∈ t``."""
        if self.exponential is not None:
            r0, ri, rate = (fraction_to_arb(q) for q in self.exponential)
            with series_length(terms):
                series = arb_series([-rate * t, -rate], prec=EXACT).exp() * (r0 - ri) + ri
                coeffs = list(series.coeffs())[:terms]
            if len(coeffs) < terms:
                raise FunnelUndefined(f"the series of ρ given at {self.path} was truncated")
        else:
            coeffs = [self._derivative(k)(t) for k in range(terms)]
        for c in coeffs:
            if not c.is_finite():
                raise FunnelUndefined(f"ρ given at {self.path} has no finite enclosure near t = {t.mid()}")
        if not coeffs[0] > 0:
            raise FunnelUndefined(f"ρ given at {self.path} may not be positive near t = {t.mid()}")
        with series_length(terms):
            return arb_series(coeffs, prec=terms)

    def value(self, t: arb) -> arb:
        """A ball containing ρ(s) for every s in ``t`` (positive, else `FunnelUndefined`)."""
        c: arb = self.coefficients(t, 1).coeffs()[0]
        return c

    def _derivative(self, k: int) -> Callable[[arb], arb]:
        import sympy

        from ..expressions import T

        while len(self._derivatives) <= k:
            order = len(self._derivatives)
            expr = self.expr if order == 0 else sympy.diff(self.expr, T, order) / sympy.factorial(order)
            self._derivatives.append(ArbFunction(expr))
        fn = self._derivatives[k]
        return _guarded(fn, self.path)


def _guarded(fn: ArbFunction, path: str) -> Callable[[arb], arb]:
    def call(t: arb) -> arb:
        try:
            value: arb = fn(t)
            return value
        except (Undefined, UnsupportedExpression, ZeroDivisionError, ValueError) as exc:
            raise FunnelUndefined(f"ρ given at {path} cannot be enclosed: {exc}") from None
    return call


def funnel_enclosure(func: PerformanceFunction) -> FunnelEnclosure:
    """The enclosure of ``func``: closed form for the family's own exponential parameters (as the
    simulator's funnel table), else its expression through the arb evaluator."""
    params = func.spec.parameters()
    if params is not None:
        return FunnelEnclosure(func.path, (Fraction(params[0]), Fraction(params[1]), Fraction(params[2])))
    return FunnelEnclosure(func.path, None, func.sympy_expr())
