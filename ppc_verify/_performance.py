"""Performance functions of a design: which ρ applies to which edge, and ρ(0) decided exactly."""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Literal

from ._design import Design, ExponentialPerformance, ExpressionPerformance, parse_edge_key
from ._numbers import finite_float

if TYPE_CHECKING:
    import sympy
    from flint import arb

__all__ = [
    "PerformanceFunction",
    "distinct_functions",
    "edge_functions",
    "rho_at_zero_exceeds",
]

Spec = ExponentialPerformance | ExpressionPerformance


@dataclass(frozen=True)
class PerformanceFunction:
    """One ρ(t) with the JSON path where it was written."""

    spec: Spec
    path: str

    @property
    def key(self) -> str:
        """Identity of the function (two edges with the same text share one ᾱ)."""
        return self.spec.describe()

    def sympy_expr(self) -> sympy.Expr:
        """ρ as a sympy expression in the shared time symbol (parsed safely)."""
        import sympy

        from ._expressions import T, parse_expression

        if isinstance(self.spec, ExponentialPerformance):
            s = self.spec
            r0, ri, g = (sympy.Rational(v.numerator, v.denominator) for v in (s.rho0, s.rho_inf, s.rate))
            return (r0 - ri) * sympy.exp(-g * T) + ri
        return parse_expression(self.spec.expr, path=f"{self.path}.expr")

    def exact_rational_at_zero(self) -> Fraction | None:
        """ρ(0) when it is rational and known without sympy (the exponential family, also
        written as an expression)."""
        if isinstance(self.spec, ExponentialPerformance):
            return self.spec.rho0
        from ._closed_forms import value_at_zero

        return value_at_zero(self.spec.expr)


def edge_functions(
    design: Design, which: Literal["y", "z"], graphs: Collection[str] | None = None
) -> dict[frozenset[int], PerformanceFunction]:
    """The ρ of every edge of the named graphs (all declared graphs when None): the default
    function or the edge's override."""
    default = PerformanceFunction(getattr(design.performance, which), f"performance.{which}")
    overrides: dict[frozenset[int], PerformanceFunction] = {}
    for key, override in design.performance.edges.items():
        spec = getattr(override, which)
        pair = parse_edge_key(key)
        if spec is not None and pair is not None:
            overrides[pair] = PerformanceFunction(spec, f"performance.edges.{key}.{which}")
    result: dict[frozenset[int], PerformanceFunction] = {}
    for name, edges in design.graphs.items():
        if graphs is not None and name not in graphs:
            continue
        for i, j in edges:
            pair = frozenset((i, j))
            result[pair] = overrides.get(pair, default)
    return result


def distinct_functions(
    design: Design, which: Literal["y", "z"], graphs: Collection[str] | None = None
) -> list[PerformanceFunction]:
    """The distinct ρ used by the edges of the named graphs (all declared graphs when None; the
    default function if there are no edges). ᾱ is the sup over the edges of the graphs the
    switching signal reaches (docs/theory.md, 'ᾱ: the rate bound')."""
    funcs: dict[str, PerformanceFunction] = {}
    for func in edge_functions(design, which, graphs).values():
        funcs.setdefault(func.key, func)
    if not funcs:
        default = PerformanceFunction(getattr(design.performance, which), f"performance.{which}")
        funcs[default.key] = default
    return list(funcs.values())


def _rho0_ball(func: PerformanceFunction, bits: int) -> arb | None:
    """A ball containing ρ(0) at ``bits`` of precision, by interval evaluation (never by sympy
    substitution, which can build astronomically large exact constants)."""
    from flint import arb

    from ._interval import ArbFunction, Undefined, UnsupportedExpression, working_precision

    try:
        with working_precision(bits):
            ball = ArbFunction(func.sympy_expr())(arb(0))
    except (Undefined, UnsupportedExpression, ValueError, ZeroDivisionError):
        return None
    return ball if ball.is_finite() else None


def rho_at_zero_exceeds(func: PerformanceFunction, magnitude: Fraction) -> bool | None:
    """Exactly whether ρ(0) > magnitude (None when it cannot be decided)."""
    exact = func.exact_rational_at_zero()
    if exact is not None:
        return exact > magnitude
    from ._interval import fraction_to_arb

    for bits in (64, 256, 1024):
        ball = _rho0_ball(func, bits)
        if ball is None:
            return None
        difference = ball - fraction_to_arb(magnitude)
        if difference > 0:
            return True
        if difference < 0:
            return False
    # the balls keep containing |s|: decide equality symbolically, under a time limit
    import sympy

    from ._budget import time_limit
    from ._errors import BudgetExceeded
    from ._expressions import T
    from ._interval import sign_of_constant

    try:
        with time_limit(2.0, "rho(0)"):
            value = func.sympy_expr().subs(T, 0)
            sign = sign_of_constant(value - sympy.Rational(magnitude.numerator, magnitude.denominator))
    except BudgetExceeded:
        return None
    return None if sign is None else sign > 0


def rho_at_zero_float(func: PerformanceFunction) -> float | None:
    """ρ(0) as a float for reporting, or None when it is not a finite real number."""
    exact = func.exact_rational_at_zero()
    if exact is not None:
        return finite_float(exact)
    ball = _rho0_ball(func, 64)
    if ball is None:
        return None
    result = float(ball.mid())
    return result if math.isfinite(result) else None
