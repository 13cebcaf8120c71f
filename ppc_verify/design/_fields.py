"""Pydantic field types and the base model shared by the design's models: exact numbers."""

from __future__ import annotations

from fractions import Fraction
from typing import Annotated

from pydantic import BaseModel, ConfigDict, PlainSerializer, PlainValidator, WithJsonSchema

from .._numbers import exact_to_json, parse_exact

__all__ = ["NUMBER_SCHEMA", "Exact", "StrictModel"]

NUMBER_SCHEMA = {
    "anyOf": [
        {"type": "number"},
        {
            "type": "string",
            "pattern": r"^\s*[+-]?(\d+\s*/\s*[+-]?\d+|(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?)\s*$",
        },
    ],
    "description": 'An exact number: a JSON number means the decimal written; "p/q" is a rational.',
}

Exact = Annotated[
    Fraction,
    PlainValidator(parse_exact),
    PlainSerializer(exact_to_json, when_used="json"),
    WithJsonSchema(NUMBER_SCHEMA),
]
"""A number read exactly (see :func:`ppc_verify._numbers.parse_exact`)."""


class StrictModel(BaseModel):
    """Base of every design model: unknown keys refused, immutable, fields by name or alias."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, defer_build=True)
