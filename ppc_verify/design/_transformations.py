"""The design's ``transformation`` key: the transformation ε of each error (docs/design-format.md).

``{"y": …, "z": …}``, each a name of `ppc_verify.closed_loop.TRANSFORMATIONS` (``"log"``, the
default and the paper's; ``"rational"``; ``"tan"``) or ``{"expr": "s/(1 - s**2)"}``, an
allow-listed expression in ``s``. The names are pinned to the registry by
tests/test_transformations.py; the expression is parsed when the design is read
(`transformation_problems`). Whether ε is admissible is Theorem 1's business
(``ppc_verify.theorem._transformation``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag

from .._errors import ExpressionError, Problem
from .._limits import MAX_EXPRESSION_LENGTH
from ._fields import StrictModel

if TYPE_CHECKING:
    from ..closed_loop import Transformation

__all__ = [
    "TRANSFORMATION_TAGS", "ExpressionTransformationSpec", "TransformationName", "TransformationSpec",
    "transformation_problems",
]

TransformationName = Literal["log", "rational", "tan"]
"""The names of `ppc_verify.closed_loop.TRANSFORMATIONS` (pinned to it by a test)."""


class ExpressionTransformationSpec(StrictModel):
    """ε written as an expression in ``s`` (parsed safely, never evaluated as Python)."""

    expr: Annotated[str, Field(max_length=MAX_EXPRESSION_LENGTH)]


TRANSFORMATION_TAGS = frozenset({"named-transformation", "expression-transformation"})
"""The members of `TransformationItem` (they are no JSON key in error paths)."""


def _transformation_tag(value: Any) -> str | None:
    if isinstance(value, str):
        return "named-transformation"
    if isinstance(value, dict | ExpressionTransformationSpec):
        return "expression-transformation"
    return None


TransformationItem = Annotated[
    Annotated[TransformationName, Tag("named-transformation")]
    | Annotated[ExpressionTransformationSpec, Tag("expression-transformation")],
    Discriminator(
        _transformation_tag,
        custom_error_type="transformation",
        custom_error_message='expected "log", "rational", "tan" or {"expr": "..."} (an expression in s)',
    ),
]


class TransformationSpec(StrictModel):
    """The transformation of the position errors (``y``) and of the velocity errors (``z``)."""

    y: TransformationItem = "log"
    z: TransformationItem = "log"

    def of(self, which: Literal["y", "z"]) -> Transformation:
        """The closed loop's `Transformation` of ``which`` (an expression is parsed here; an
        `ExpressionError` with its JSON path when it is not one)."""
        from ..closed_loop import transformation_of

        item = self.y if which == "y" else self.z
        spec = item if isinstance(item, str) else {"expr": item.expr}
        return transformation_of(spec, f"transformation.{which}")


def transformation_problems(spec: TransformationSpec) -> list[Problem]:
    """The expressions that do not parse as expressions in ``s``, with their JSON paths."""
    problems: list[Problem] = []
    for which in ("y", "z"):
        if isinstance(getattr(spec, which), ExpressionTransformationSpec):
            try:
                spec.of(which)
            except ExpressionError as exc:
                problems += exc.problems
    return problems
