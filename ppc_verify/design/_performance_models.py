"""The performance functions of a design file: the families of ρ(t) and the per-edge overrides.

See docs/design-format.md, "Performance functions".
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag

from ._fields import Exact, StrictModel
from ._jsonload import MAX_EXPRESSION_LENGTH
from ._numbers import format_exact

__all__ = [
    "EdgePerformance",
    "ExponentialPerformance",
    "ExpressionPerformance",
    "Performance",
    "PerformanceSpec",
    "parse_edge_key",
]


class ExponentialPerformance(StrictModel):
    """The paper's family ρ(t) = (ρ0 − ρ∞) e^{−rate·t} + ρ∞."""

    family: Literal["exponential"]
    rho0: Exact
    rho_inf: Exact
    rate: Exact

    def describe(self) -> str:
        r0, ri, g = (format_exact(v) for v in (self.rho0, self.rho_inf, self.rate))
        return f"({r0} - {ri})*exp(-{g}*t) + {ri}"


class ExpressionPerformance(StrictModel):
    """Any allow-listed expression in ``t`` (parsed safely, never evaluated as Python)."""

    expr: Annotated[str, Field(max_length=MAX_EXPRESSION_LENGTH)]

    def describe(self) -> str:
        return self.expr


def _performance_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        if "family" in value:
            return "exponential-family"
        if "expr" in value:
            return "expression"
        return None
    if isinstance(value, ExponentialPerformance):
        return "exponential-family"
    if isinstance(value, ExpressionPerformance):
        return "expression"
    return None


Performance = Annotated[
    Annotated[ExponentialPerformance, Tag("exponential-family")]
    | Annotated[ExpressionPerformance, Tag("expression")],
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
