"""Performance functions of a design: which ρ applies to which edge, and ρ(0) decided exactly."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Collection
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Literal

from .._numbers import finite_float
from ._model import Design
from ._performance_models import PerformanceFamily, parse_edge_key

if TYPE_CHECKING:
    import numpy as np
    import sympy
    from flint import arb

__all__ = [
    "PerformanceFunction",
    "edge_function_codes",
    "rho_zero_enclosure",
    "distinct_functions",
    "rho_at_zero_exceeds",
]


@dataclass(frozen=True)
class PerformanceFunction:
    """One ρ(t) with the JSON path where it was written."""

    spec: PerformanceFamily
    path: str

    @property
    def key(self) -> str:
        """Identity of the function (two edges with the same text share one ᾱ)."""
        return self.spec.describe()

    def sympy_expr(self) -> sympy.Expr:
        """ρ as a sympy expression in the shared time symbol (parsed safely)."""
        return self.spec.sympy_expr(self.path)

    def exact_rational_at_zero(self) -> Fraction | None:
        """ρ(0) when it is rational and known without sympy (the exponential family, also
        written as an expression)."""
        return self.spec.rational_at_zero()

    def numpy_function(self) -> Callable[[Any], Any]:
        """ρ as numpy code, vectorized over ``t``."""
        return self.spec.numpy_function(self.path)


def distinct_functions(
    design: Design, which: Literal["y", "z"], graphs: Collection[str] | None = None
) -> list[PerformanceFunction]:
    """The distinct ρ used by the edges of the named graphs (all declared graphs when None; the
    default function if there are no edges). ᾱ is the sup over the edges of the graphs the
    switching signal reaches (docs/theory.md, 'ᾱ: the rate bound')."""
    return edge_function_codes(design, which, design.union_edges(graphs))[0]


def _rho0_ball(func: PerformanceFunction, bits: int) -> arb | None:
    """A ball containing ρ(0) at ``bits`` of precision, by interval evaluation (never by sympy
    substitution, which can build astronomically large exact constants)."""
    from flint import arb

    from ..bounds import ArbFunction, Undefined, UnsupportedExpression, working_precision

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
    from ..bounds import fraction_to_arb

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

    from .._budget import time_limit
    from .._errors import BudgetExceeded
    from ..bounds import sign_of_constant
    from ..expressions import T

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


def edge_function_codes(
    design: Design, which: Literal["y", "z"], edges: np.ndarray
) -> tuple[list[PerformanceFunction], np.ndarray]:
    """The distinct ρ among ``edges`` ((M, 2), 1-based) and each edge's index into them, in
    O(M log K) for K per-edge overrides (no Python object per edge). The default function is
    always first; the list holds only functions some edge uses (the default when M = 0)."""
    import numpy as np

    from ._graphs import pair_key, union_keys

    n = design.agents
    default = PerformanceFunction(getattr(design.performance, which), f"performance.{which}")
    funcs: dict[str, int] = {default.key: 0}
    ordered = [default]
    keys, positions = [], []
    for key, override in design.performance.edges.items():
        spec = getattr(override, which)
        pair = parse_edge_key(key)
        if spec is None or pair is None or len(pair) != 2 or max(pair) > n:
            continue
        func = PerformanceFunction(spec, f"performance.edges.{key}.{which}")
        if func.key not in funcs:
            funcs[func.key] = len(ordered)
            ordered.append(func)
        keys.append(pair_key(pair, n))
        positions.append(funcs[func.key])
    codes = np.zeros(len(edges), dtype=np.intp)
    if keys and len(edges):
        order = np.argsort(keys)
        sorted_keys = np.asarray(keys, dtype=np.int64)[order]
        edge_keys = union_keys(edges, n)
        at = np.minimum(np.searchsorted(sorted_keys, edge_keys), len(sorted_keys) - 1)
        hit = sorted_keys[at] == edge_keys
        codes[hit] = np.asarray(positions, dtype=np.intp)[order][at[hit]]
    used = np.flatnonzero(np.bincount(codes, minlength=len(ordered))) if len(edges) else np.zeros(1, dtype=np.intp)
    remap = np.full(len(ordered), -1, dtype=np.intp)
    remap[used] = np.arange(len(used))
    return [ordered[k] for k in used], remap[codes]


def rho_zero_enclosure(func: PerformanceFunction) -> tuple[float, float] | None:
    """Floats ``lo ≤ ρ(0) ≤ hi`` (rigorous), or None when ρ(0) is not a finite real number."""
    exact = func.exact_rational_at_zero()
    if exact is not None:
        value = finite_float(exact)
        if value is None:  # beyond the float range
            return (sys.float_info.max, math.inf) if exact > 0 else (-math.inf, -sys.float_info.max)
        return math.nextafter(value, -math.inf), math.nextafter(value, math.inf)
    ball = _rho0_ball(func, 64)
    if ball is None:
        return None
    lo, hi = float(ball.lower()), float(ball.upper())
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return None
    return math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
