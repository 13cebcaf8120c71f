"""What the falsifier searches for: the registered objectives (docs/falsify.md, "Objectives").

An `Objective` simulates a work unit of initial states and judges every run (an `Evaluation`:
kind, robustness, score); the search minimizes the score and reports the runs of kind
``counterexample``. `OBJECTIVES` is the registry, by the name ``falsify --objective`` takes:

- ``funnels`` (the default): robustness ``1 − max(|ŷ|, |ẑ|)`` of a batched run
  (`ppc_verify.falsification._robustness.evaluate`); a counterexample leaves a funnel;
- ``control``: robustness ``u_max − peak |u|`` (``limits.u_max``, the peak as the simulation
  computes ``control.peak``), each run simulated alone by `simulate` (the batch integrator does
  not observe ``u``), so a counterexample is a start on which ``check`` fails rule UMAX. A funnel
  breach or an Assumption 3 violation met on the way keeps its funnel kind (``check`` fails SIM
  on it); a design without ``limits.u_max`` is refused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

from .._errors import InputError

if TYPE_CHECKING:  # numpy, the simulation and the robustness load with the first run, not here
    import numpy as np

    from ..design import Design
    from ..simulation import SimulationResult
    from ._robustness import Evaluation

__all__ = ["CONTROL", "FUNNELS", "OBJECTIVES", "ControlObjective", "Objective", "evaluate_control"]

States = Sequence[tuple["np.ndarray", "np.ndarray"]]


@dataclass(frozen=True)
class Objective:
    """The funnels' robustness (the default objective)."""

    name: str
    summary: str
    verdict: str
    """The result's message when the search found a counterexample (``{message}``: the
    counterexample's own)."""
    batched: bool = True
    """Its work units are batch integrations (the batch integrator is compiled before the search)."""

    def refuse(self, design: Design) -> None:
        """Raise an `InputError` when ``design`` cannot be searched with this objective."""

    def simulate(self, design: Design, starts: States, wall_time: float) -> list[SimulationResult]:
        """The runs of one work unit (one batch, ``wall_time`` seconds in all)."""
        from ..simulation import simulate_batch

        return simulate_batch(design, list(starts), wall_time=wall_time)

    def judge(self, design: Design, result: SimulationResult) -> Evaluation:
        """One run's kind, robustness and score."""
        from ._robustness import evaluate

        return evaluate(result)


@dataclass(frozen=True)
class ControlObjective(Objective):
    """``u_max − peak |u|``: the search for a start whose control input exceeds ``limits.u_max``."""

    def refuse(self, design: Design) -> None:
        if design.limits is None:
            raise InputError(f"--objective {self.name} needs the design's limits.u_max (the control "
                             "input's limit): the design declares none", path="limits.u_max")

    def simulate(self, design: Design, starts: States, wall_time: float) -> list[SimulationResult]:
        """Each run alone by `simulate` (which observes ``u``), the unit's time shared out."""
        import time

        import numpy as np

        from ..simulation import simulate

        end = time.monotonic() + wall_time
        out: list[SimulationResult] = []
        for k, (x, v) in enumerate(starts):
            share = max((end - time.monotonic()) / (len(starts) - k), 1e-3)
            out.append(simulate(design, initial_state=(np.asarray(x), np.asarray(v)), wall_time=share))
        return out

    def judge(self, design: Design, result: SimulationResult) -> Evaluation:
        assert design.limits is not None
        return evaluate_control(result, design.limits.u_max)


def evaluate_control(result: SimulationResult, u_max: Fraction) -> Evaluation:
    """Kind, robustness ``u_max − peak|u|`` and score of one run for the control objective.

    ``peak > u_max`` (the float peak compared exactly with the exact limit, as ``check``'s
    ``within``) is a counterexample of the limit; otherwise the run keeps its funnel kind, and
    an ok run scores its robustness relative to ``u_max`` (lower: closer to the limit)."""
    from ._robustness import Evaluation, RunKind, evaluate

    funnels = evaluate(result)
    control = result.control
    if funnels.kind is RunKind.ERROR or control is None:
        return funnels
    peak = control.peak
    robustness = float(u_max) - peak
    if math.isfinite(peak) and Fraction(peak) > u_max:
        message = (f"peak |u| = {peak:.9g} (agent {control.agent}, coordinate {control.coordinate}, "
                   f"t = {control.t:.6g}) exceeds limits.u_max = {u_max}")
        return Evaluation(RunKind.COUNTEREXAMPLE, robustness, -1.0 - min(peak / float(u_max) - 1.0, 1.0),
                          control.t, None, None, None, message)
    if funnels.kind is not RunKind.OK:
        return funnels
    return Evaluation(RunKind.OK, robustness, robustness / float(u_max), *(
        funnels.t_event, funnels.edge, funnels.which, funnels.graph, funnels.message))


FUNNELS = Objective(
    "funnels", "robustness 1 - max(|yhat|, |zhat|): a counterexample leaves a funnel",
    "counterexample: from an admissible initial state the closed loop leaves a funnel inside a dwell "
    "segment with Assumption 3 holding at every switch before: Theorem 1's conclusion fails for this design")
CONTROL = ControlObjective(
    "control", "robustness u_max - peak |u| (limits.u_max): a counterexample exceeds the control limit",
    "counterexample (objective control): from an admissible initial state {message} (check fails "
    "on it: rule UMAX, or SIM when a funnel breaks first)", batched=False)

OBJECTIVES: dict[str, Objective] = {o.name: o for o in (FUNNELS, CONTROL)}
"""The falsifier's objectives by name (``falsify --objective``); ``funnels`` is the default."""
