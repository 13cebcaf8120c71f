"""The initial state of a design file: exact lists, files next to the design, or a sampled state.

See docs/design-format.md, "Initial state"; the values are read by `ppc_verify.design._initial`.
"""

from __future__ import annotations

import sys
from fractions import Fraction
from typing import Annotated, Any

from pydantic import Discriminator, Field, PlainSerializer, PlainValidator, StrictInt, Tag, WithJsonSchema

from .._limits import MAX_AGENTS, MAX_DIMENSION
from .._numbers import exact_to_json, parse_exact
from ._fields import NUMBER_SCHEMA, StrictModel

__all__ = [
    "Coordinate",
    "InitialState",
    "InitialStateSpec",
    "SampledInitialState",
    "StateFile",
    "StateSample",
]


def _coordinate(value: Any) -> Fraction | tuple[Fraction, ...]:
    """One agent's state: a number, or a list of numbers when ``dimension > 1`` (a 1-D numpy
    array is a list of its elements)."""
    if getattr(value, "ndim", None) == 1:
        value = list(value)
    if isinstance(value, list | tuple):
        if len(value) > MAX_DIMENSION:
            raise ValueError(f"a list of {len(value)} coordinates is longer than any dimension")
        out = []
        for k, item in enumerate(value):
            try:
                out.append(parse_exact(item))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"coordinate [{k}]: {exc}") from None
        return tuple(out)
    return parse_exact(value)


Coordinate = Annotated[
    Fraction | tuple[Fraction, ...],
    PlainValidator(_coordinate),
    PlainSerializer(
        lambda v: [exact_to_json(c) for c in v] if isinstance(v, tuple) else exact_to_json(v),
        when_used="json",
    ),
    WithJsonSchema({"anyOf": [NUMBER_SCHEMA, {"type": "array", "items": NUMBER_SCHEMA}]}),
]
Coordinates = Annotated[list[Coordinate], Field(max_length=MAX_AGENTS)]


class StateFile(StrictModel):
    """Values in a file next to the design: ``.npy`` (shape (N,) or (N, d)) or ``.csv`` (N rows)."""

    file: Annotated[str, Field(max_length=1000)]


def _column_tag(value: Any) -> str | None:
    if isinstance(value, dict | StateFile):
        return "file"
    if isinstance(value, list | tuple):
        return "list"
    numpy = sys.modules.get("numpy")  # a numpy array exists only once numpy is imported
    return "list" if numpy is not None and isinstance(value, numpy.ndarray) else None


StateColumn = Annotated[
    Annotated[Coordinates, Tag("list")] | Annotated[StateFile, Tag("file")],
    Discriminator(_column_tag, custom_error_type="state",
                  custom_error_message='expected a list of numbers or {"file": "x.npy"}'),
]


class InitialState(StrictModel):
    """Positions and velocities: lists of exact numbers, or files."""

    x: StateColumn
    v: StateColumn


class StateSample(StrictModel):
    seed: Annotated[StrictInt, Field(ge=0, le=2**63 - 1)] = 0


class SampledInitialState(StrictModel):
    """One initial state drawn inside the funnels by the validation sampler, with this seed."""

    sample: StateSample


def _state_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        return "sampled" if "sample" in value else "given"
    if isinstance(value, SampledInitialState):
        return "sampled"
    return "given" if isinstance(value, InitialState) else None


InitialStateSpec = Annotated[
    Annotated[InitialState, Tag("given")] | Annotated[SampledInitialState, Tag("sampled")],
    Discriminator(_state_tag, custom_error_type="initial_state",
                  custom_error_message='expected {"x": [...], "v": [...]} or {"sample": {"seed": 0}}'),
]

