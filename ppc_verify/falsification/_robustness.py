"""Robustness of one closed-loop run, and what kind of violation a run with ``r ≤ 0`` is.

``r = min`` over the horizon and the active edges (the incoming edges at every switching instant
included) of ``1 − max(|ŷ_l|, |ẑ_l|)``; see docs/falsify.md, 'Robustness':

- ``r > 0``: the run stayed inside both funnels with that margin (``ok``);
- a funnel breach inside a dwell segment (Assumption 3 held at every switch before it, since a
  simulation stops at the first violation) is a **counterexample** to Theorem 1's conclusion: the
  run reaches the boundary, ``r = 0``;
- an edge that switches in outside its funnel is an **assumption-3 violation** (the theorem's
  hypothesis fails there): ``r = 1 − |ŝ| ≤ 0``;
- a run that could not be completed (work budget, integrator failure) has no robustness.

The optimizer minimizes a *score* that orders runs the way a search for counterexamples wants:
counterexamples first (earlier breaches lower), then runs by robustness, then assumption-3
violations (graded by how close the run came to a boundary before the switch), then failures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from ..simulation import SimulationResult, SimulationStatus

__all__ = ["KIND_OF_STATUS", "Evaluation", "FalsifyStatus", "RunKind", "StopReason", "evaluate"]


class RunKind(StrEnum):
    """What one run is to the falsifier (the values are the JSON spellings: ``kind``, ``counts``).

    The falsifier's reading of a `SimulationStatus`: a funnel breach is a counterexample, an
    edge that switches in outside its funnel an assumption-3 violation (spelled ``-violation``
    here, ``-violated`` in the simulation's JSON; both spellings are kept for compatibility)."""

    OK = "ok"
    COUNTEREXAMPLE = "counterexample"
    ASSUMPTION3_VIOLATION = "assumption3-violation"
    ERROR = "error"


KIND_OF_STATUS = {
    SimulationStatus.OK: RunKind.OK,
    SimulationStatus.FUNNEL_BREACH: RunKind.COUNTEREXAMPLE,
    SimulationStatus.ASSUMPTION3_VIOLATED: RunKind.ASSUMPTION3_VIOLATION,
    SimulationStatus.ERROR: RunKind.ERROR,
}
"""How the falsifier reads each simulation outcome."""


class FalsifyStatus(StrEnum):
    """What a search concludes (``status`` of its JSON): the worst kind of run it found."""

    COUNTEREXAMPLE = RunKind.COUNTEREXAMPLE.value
    ASSUMPTION3_VIOLATION = RunKind.ASSUMPTION3_VIOLATION.value
    NONE_FOUND = "none-found"


class StopReason(StrEnum):
    """Why a search stopped (``stopped`` of its JSON)."""

    COUNTEREXAMPLE = RunKind.COUNTEREXAMPLE.value
    ASSUMPTION3_VIOLATION = RunKind.ASSUMPTION3_VIOLATION.value
    MAX_SIMS = "max-sims"
    BUDGET = "budget"
    EXHAUSTED = "exhausted"
    INTERRUPTED = "interrupted"


@dataclass(frozen=True)
class Evaluation:
    """One run, judged: ``robustness`` (NaN for an error), ``kind``, the optimizer's ``score``
    and where the run ended."""

    kind: RunKind
    robustness: float
    score: float
    t_event: float | None
    edge: list[int] | None
    which: str | None
    graph: str | None
    message: str

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind, "robustness": None if math.isnan(self.robustness) else self.robustness,
            "t_event": self.t_event, "edge": self.edge, "which": self.which, "graph": self.graph,
            "message": self.message,
        }


def evaluate(result: SimulationResult) -> Evaluation:
    """Robustness, kind and score of one simulation result."""
    peak = max(result.max_abs_yhat, result.max_abs_zhat)
    where = (result.t_event, result.edge, result.which, result.graph, result.message)
    kind = KIND_OF_STATUS[SimulationStatus(result.status)]
    if kind is RunKind.OK:
        r = 1.0 - peak
        return Evaluation(kind, r, r, *where)
    if kind is RunKind.COUNTEREXAMPLE:
        t_event = result.t_event if result.t_event is not None else result.t_final
        remaining = max(0.0, 1.0 - t_event / result.horizon) if result.horizon > 0 else 0.0
        return Evaluation(kind, 0.0, -1.0 - remaining, *where)
    if kind is RunKind.ASSUMPTION3_VIOLATION:
        value = abs(result.value) if result.value is not None and math.isfinite(result.value) else math.inf
        r = max(1.0 - value, -1e300)
        return Evaluation(kind, r, 2.0 - min(peak, 1.0), *where)
    return Evaluation(kind, math.nan, 3.0, *where)
