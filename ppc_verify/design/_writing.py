"""Design files the tool writes: a design with another ``initial_state`` (a counterexample).

One writer for every counterexample file (``check --counterexample``, ``falsify -o``): the
design's JSON as loaded (exact numbers as written, only the fields the file set) with the
``initial_state`` replaced, validated first and written atomically through
`ppc_verify._atomic`. ``check`` on the file re-checks the counterexample.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._atomic import write_text_atomic
from ._model import Design
from ._state_models import InitialState

__all__ = ["design_with_initial_state", "write_counterexample_design"]


def design_with_initial_state(design: Design, initial_state: Mapping[str, list[Any]]) -> str:
    """The JSON text of ``design`` with ``initial_state`` (``{"x": …, "v": …}`` as in a design
    file, written as given); pydantic's ``ValidationError`` if the design format refuses it."""
    state = InitialState.model_validate(dict(initial_state))
    data = design.model_copy(update={"initial_state": state}).model_dump(
        mode="json", by_alias=True, exclude_unset=True
    )
    data["initial_state"] = dict(initial_state)
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"


def write_counterexample_design(design: Design, initial_state: Mapping[str, list[Any]], out: str | Path) -> None:
    """Write ``design`` with ``initial_state`` to ``out``, atomically (``OSError`` if it cannot)."""
    write_text_atomic(out, design_with_initial_state(design, initial_state))
