"""Performance functions of a design: which ρ applies to which edge, and ρ(0) decided exactly."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Literal

from ._design import Design, ExponentialPerformance, ExpressionPerformance, parse_edge_key

if TYPE_CHECKING:
    import sympy

__all__ = [
    "PerformanceFunction",
    "distinct_functions",
    "edge_functions",
    "rho_at_zero_exceeds",
    "sign_of_constant",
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
        """ρ(0) when it is rational and known without sympy (the exponential family)."""
        if isinstance(self.spec, ExponentialPerformance):
            return self.spec.rho0
        return None


def edge_functions(design: Design, which: Literal["y", "z"]) -> dict[frozenset[int], PerformanceFunction]:
    """The ρ of every edge that appears in some graph (default or per-edge override)."""
    default = PerformanceFunction(getattr(design.performance, which), f"performance.{which}")
    overrides: dict[frozenset[int], PerformanceFunction] = {}
    for key, override in design.performance.edges.items():
        spec = getattr(override, which)
        pair = parse_edge_key(key)
        if spec is not None and pair is not None:
            overrides[pair] = PerformanceFunction(spec, f"performance.edges.{key}.{which}")
    result: dict[frozenset[int], PerformanceFunction] = {}
    for edges in design.graphs.values():
        for i, j in edges:
            pair = frozenset((i, j))
            result[pair] = overrides.get(pair, default)
    return result


def distinct_functions(design: Design, which: Literal["y", "z"]) -> list[PerformanceFunction]:
    """The distinct ρ used by the design's edges (the default one if there are no edges)."""
    funcs: dict[str, PerformanceFunction] = {}
    for func in edge_functions(design, which).values():
        funcs.setdefault(func.key, func)
    if not funcs:
        default = PerformanceFunction(getattr(design.performance, which), f"performance.{which}")
        funcs[default.key] = default
    return list(funcs.values())


def rho_at_zero_exceeds(func: PerformanceFunction, magnitude: Fraction) -> bool | None:
    """Exactly whether ρ(0) > magnitude (None when it cannot be decided)."""
    exact = func.exact_rational_at_zero()
    if exact is not None:
        return exact > magnitude
    import sympy

    from ._expressions import T

    value = func.sympy_expr().subs(T, 0)
    difference = value - sympy.Rational(magnitude.numerator, magnitude.denominator)
    sign = sign_of_constant(difference)
    return None if sign is None else sign > 0


def sign_of_constant(value: sympy.Expr, *, max_bits: int = 4096) -> int | None:
    """The exact sign of a constant sympy expression: balls at rising precision, and a symbolic
    zero test when they keep containing 0. None when it cannot be decided."""
    import sympy

    from ._interval import Undefined, const_arb, working_precision

    if value.is_Rational:
        return 1 if value.is_positive else (-1 if value.is_negative else 0)
    bits = 64
    while bits <= max_bits:
        try:
            with working_precision(bits):
                ball = const_arb(value)
        except Undefined:
            return None
        if ball > 0:
            return 1
        if ball < 0:
            return -1
        bits *= 4
    return 0 if sympy.simplify(value) == 0 else None


def rho_at_zero_float(func: PerformanceFunction) -> float:
    """ρ(0) as a float, for reporting only."""
    exact = func.exact_rational_at_zero()
    if exact is not None:
        return float(exact)
    from ._expressions import T

    return float(func.sympy_expr().subs(T, 0).evalf(20))
