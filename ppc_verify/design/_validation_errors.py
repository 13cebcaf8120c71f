"""Pydantic's validation errors as problems with user-facing JSON paths (docs/design-format.md)."""

from __future__ import annotations

import re

from pydantic import ValidationError

from .._errors import Problem, key_path
from ._graphs import GRAPH_TAGS
from ._performance_models import FAMILY_TAGS
from ._transformations import TRANSFORMATION_TAGS

__all__ = ["Inconsistent", "validation_problems"]


class Inconsistent(ValueError):
    """The cross-field problems of a design, carried as objects through pydantic (which keeps
    the exception in the error's context): never joined into a string and split again, since a
    graph name may hold any character, a newline included."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = problems
        super().__init__("design is inconsistent: " + "; ".join(str(p) for p in problems))


_UNION_TAGS = frozenset(
    {*FAMILY_TAGS, "sequence-switching", "schedule-switching",
     "list", "file", "given", "sampled", *GRAPH_TAGS, *TRANSFORMATION_TAGS}
)
_VALIDATOR_PARTS = re.compile(r"(function-\w+|list|tuple|union|nullable|lax-or-strict)\[.*\]|int|str|float|bool")


_USER_KEYED = frozenset({("graphs",), ("performance", "edges")})
"""Locations of the objects whose keys the user chooses (dicts in the schema): the part after
them is a key, whatever its name (a graph may be called ``list`` or ``G: x``)."""


def _is_internal(part: int | str) -> bool:
    """Parts of a pydantic error location that name a union member or validator, not a key."""
    return isinstance(part, str) and (part in _UNION_TAGS or _VALIDATOR_PARTS.fullmatch(part) is not None)


def _user_location(loc: tuple[int | str, ...]) -> tuple[int | str, ...]:
    """The parts of a pydantic error location that are keys and indices of the design file."""
    kept: list[int | str] = []
    for part in loc:
        if tuple(kept) in _USER_KEYED or not _is_internal(part):
            kept.append(part)
    return tuple(kept)


def _format_loc(loc: tuple[int | str, ...]) -> str:
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path = key_path(path, part) if path or not part.isidentifier() else part
    return path


def validation_problems(error: ValidationError) -> list[Problem]:
    """Turn a pydantic ValidationError into problems with user-facing JSON paths."""
    problems: list[Problem] = []
    for item in error.errors(include_url=False):
        cause = item.get("ctx", {}).get("error")
        if isinstance(cause, Inconsistent):
            problems.extend(cause.problems)
            continue
        # a validator's own ValueError is the message (pydantic's "msg" prefixes "Value error, ")
        message = str(cause) if item["type"] == "value_error" and cause is not None else item["msg"]
        path = _format_loc(_user_location(item["loc"]))
        if item["type"] == "extra_forbidden":
            message = "unknown key (not in schema_version 1)"
        elif item["type"] == "missing":
            message = "required key is missing"
        problems.append(Problem(path, message))
    return problems

