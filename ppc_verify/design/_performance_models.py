"""The performance functions of a design file: the families of ρ(t) and the per-edge overrides.

See docs/design-format.md, "performance".
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections.abc import Callable
from fractions import Fraction
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal

from pydantic import Discriminator, Field, Tag

from .._budget import SYMBOLIC_BUDGET_SECONDS
from .._limits import MAX_EXPRESSION_LENGTH
from .._numbers import format_exact
from ._fields import Exact, StrictModel

if TYPE_CHECKING:
    import sympy

    from ..bounds import AlphaBar

__all__ = [
    "FAMILY_TAGS",
    "EdgePerformance",
    "ExponentialPerformance",
    "Exponential",
    "ExpressionPerformance",
    "Performance",
    "PerformanceFamily",
    "PerformanceSpec",
    "parse_edge_key",
]


Exponential = tuple[Fraction, Fraction, Fraction]
"""``(ρ0, ρ∞, rate)`` of ``ρ(t) = (ρ0 − ρ∞) e^{−rate·t} + ρ∞``."""


class PerformanceFamily(StrictModel, ABC):
    """A family of performance functions ρ(t). The rest of the package asks the family for what
    it needs and never tests its class: a new family is one subclass in this module and its tag
    in :data:`Performance` (docs/architecture.md, "Where a change goes")."""

    tag: ClassVar[str]
    """The family's member name in the :data:`Performance` union."""

    @abstractmethod
    def describe(self) -> str:
        """ρ as expression text: also the function's identity (equal texts share one ᾱ)."""

    @abstractmethod
    def sympy_expr(self, path: str) -> sympy.Expr:
        """ρ as a sympy expression in the time symbol ``T``; ``path`` locates ρ in errors."""

    @abstractmethod
    def rational_at_zero(self) -> Fraction | None:
        """ρ(0) when it is rational and known without sympy, else None."""

    @abstractmethod
    def alpha_bar(self, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS) -> AlphaBar:
        """ᾱ of ρ (docs/theory.md, "ᾱ: the rate bound"): a closed form, else the expression engine."""

    def closed_form(self) -> Exponential | None:
        """``(ρ0, ρ∞, rate)`` when ρ is known without sympy to be of the exponential form (F1's
        closed form, docs/theory.md, "Funnel compatibility"), else None."""
        return None

    def parameters(self) -> Exponential | None:
        """The family's own ``(ρ0, ρ∞, rate)`` when ρ is written by them, else None: their rate is
        what ``synthesize --funnel-rates`` chooses, and the simulation evaluates every such ρ in one
        vectorized formula."""
        return None

    def numpy_function(self, path: str) -> Callable[[Any], Any]:
        """ρ as numpy code, vectorized over ``t`` (a float or an array)."""
        import sympy

        from ..expressions import T

        # the tree comes from the allow-listed parser, so the generated code is plain numpy arithmetic
        fn: Callable[[Any], Any] = sympy.lambdify([T], self.sympy_expr(path), "numpy")
        return fn


class ExponentialPerformance(PerformanceFamily):
    """The paper's family ρ(t) = (ρ0 − ρ∞) e^{−rate·t} + ρ∞."""

    tag: ClassVar[str] = "exponential-family"

    family: Literal["exponential"]
    rho0: Exact
    rho_inf: Exact
    rate: Exact

    def describe(self) -> str:
        r0, ri, g = (format_exact(v) for v in (self.rho0, self.rho_inf, self.rate))
        return f"({r0} - {ri})*exp(-{g}*t) + {ri}"

    def sympy_expr(self, path: str) -> sympy.Expr:
        import sympy

        from ..expressions import T

        r0, ri, g = (sympy.Rational(v.numerator, v.denominator) for v in (self.rho0, self.rho_inf, self.rate))
        return (r0 - ri) * sympy.exp(-g * T) + ri

    def rational_at_zero(self) -> Fraction | None:
        return self.rho0

    def alpha_bar(self, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS) -> AlphaBar:
        from ..bounds import alpha_bar_exponential

        return alpha_bar_exponential(self.rho0, self.rho_inf, self.rate)

    def closed_form(self) -> Exponential | None:
        return self.rho0, self.rho_inf, self.rate

    def parameters(self) -> Exponential | None:
        return self.rho0, self.rho_inf, self.rate


class ExpressionPerformance(PerformanceFamily):
    """Any allow-listed expression in ``t`` (parsed safely, never evaluated as Python)."""

    tag: ClassVar[str] = "expression"

    expr: Annotated[str, Field(max_length=MAX_EXPRESSION_LENGTH)]

    def describe(self) -> str:
        return self.expr

    def sympy_expr(self, path: str) -> sympy.Expr:
        from ..expressions import parse_expression

        return parse_expression(self.expr, path=f"{path}.expr")

    def rational_at_zero(self) -> Fraction | None:
        from ..bounds import value_at_zero

        return value_at_zero(self.expr)

    def alpha_bar(self, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS) -> AlphaBar:
        from ..bounds import alpha_bar_expression

        return alpha_bar_expression(self.expr, budget_seconds=budget_seconds)

    def closed_form(self) -> Exponential | None:
        from ..bounds import recognized_exponential

        return recognized_exponential(self.expr)


FAMILY_TAGS = frozenset({ExponentialPerformance.tag, ExpressionPerformance.tag})
"""The members of the :data:`Performance` union (they are no JSON key in error paths)."""

_FAMILY_KEYS = {"family": ExponentialPerformance.tag, "expr": ExpressionPerformance.tag}
"""The key that tells a family's JSON object apart, in the order they are tried."""


def _performance_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        return next((tag for key, tag in _FAMILY_KEYS.items() if key in value), None)
    return value.tag if isinstance(value, PerformanceFamily) else None


Performance = Annotated[
    Annotated[ExponentialPerformance, Tag(ExponentialPerformance.tag)]
    | Annotated[ExpressionPerformance, Tag(ExpressionPerformance.tag)],
    Discriminator(
        _performance_tag,
        custom_error_type="performance",
        custom_error_message=(
            'expected {"family": "exponential", "rho0", "rho_inf", "rate"} or {"expr": "..."}'
        ),
    ),
]


class EdgePerformance(StrictModel):
    """Per-edge override: either funnel, or both."""

    y: Performance | None = None
    z: Performance | None = None


class PerformanceSpec(StrictModel):
    y: Performance
    z: Performance
    edges: dict[str, EdgePerformance] = Field(default_factory=dict)


_EDGE_KEY = re.compile(r"\s*(\d{1,7})\s*-\s*(\d{1,7})\s*")


def parse_edge_key(key: str) -> frozenset[int] | None:
    """``"1-2"`` → {1, 2} (unordered), or None if the key is not of that form."""
    match = _EDGE_KEY.fullmatch(key)
    return frozenset((int(match.group(1)), int(match.group(2)))) if match else None
