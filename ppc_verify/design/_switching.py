"""The switching signal of a design file: a cyclic sequence, or a schedule of instants.

See docs/design-format.md, "Switching".
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Discriminator, Field, StrictBool, Tag

from .._limits import MAX_NAME, MAX_SCHEDULE
from ._fields import Exact, StrictModel

__all__ = ["ScheduleEntry", "ScheduleSwitching", "SequenceSwitching", "Switching"]


class SequenceSwitching(StrictModel):
    """Each graph of ``sequence`` in turn for ``dwell_time``; ``repeat`` cycles the sequence."""

    sequence: Annotated[list[Annotated[str, Field(max_length=MAX_NAME)]], Field(min_length=1)]
    dwell_time: Exact
    repeat: StrictBool = True


class ScheduleEntry(StrictModel):
    at: Exact
    graph: Annotated[str, Field(max_length=MAX_NAME)]


class ScheduleSwitching(StrictModel):
    """Graphs switched in at given instants; with ``period`` the schedule repeats."""

    schedule: Annotated[list[ScheduleEntry], Field(min_length=1, max_length=MAX_SCHEDULE)]
    period: Exact | None = None


def _switching_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        if "sequence" in value:
            return "sequence-switching"
        if "schedule" in value:
            return "schedule-switching"
        return None
    if isinstance(value, SequenceSwitching):
        return "sequence-switching"
    if isinstance(value, ScheduleSwitching):
        return "schedule-switching"
    return None


Switching = Annotated[
    Annotated[SequenceSwitching, Tag("sequence-switching")]
    | Annotated[ScheduleSwitching, Tag("schedule-switching")],
    Discriminator(
        _switching_tag,
        custom_error_type="switching",
        custom_error_message=(
            'expected {"sequence": [...], "dwell_time": τ, "repeat": bool} '
            'or {"schedule": [{"at": 0, "graph": "G1"}, ...], "period": P | null}'
        ),
    ),
]
