"""Closed-loop simulation of protocol (u1): one design at a time, large designs with compiled kernels,
seeded initial states, and many initial states batched in one integration (docs/paper-example.md,
"How the simulation works (and what it reports)", docs/falsify.md, "Batched simulation").

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.simulation``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._batch import prepare_batch_kernel as prepare_batch_kernel
    from ._batch import simulate_batch as simulate_batch
    from ._batch_dynamics import VectorLoop as VectorLoop
    from ._dopri import DOP853 as DOP853
    from ._dopri import DormandPrince as DormandPrince
    from ._funnel_program import compile_functions as compile_functions
    from ._model import _Model
    from ._model import funnel_widths as funnel_widths
    from ._results import ControlSummary as ControlSummary
    from ._results import IntegratorStats as IntegratorStats
    from ._results import SimulationResult as SimulationResult
    from ._results import SimulationStatus as SimulationStatus
    from ._results import Trajectories as Trajectories
    from ._results import ValidationOutcome as ValidationOutcome
    from ._results import Which as Which
    from ._results import status_name as status_name
    from ._simulation import simulate as simulate
    from ._simulation import validate as validate
    from ._simulation import validation_report as validation_report
    from ._step_checks import _root
    from ._tableaus import DOP853 as _DOP853_TABLEAU
    from ._tableaus import RK45 as RK45
    from ._vector_rk import VectorRK as VectorRK

    Model = _Model
    DOP853_TABLEAU = _DOP853_TABLEAU
    event_root = _root

_LAZY = {
    "prepare_batch_kernel": ("._batch", "prepare_batch_kernel"),
    # one design, one initial state
    "compile_functions": ("._funnel_program", "compile_functions"),
    "funnel_widths": ("._model", "funnel_widths"),
    "Model": ("._model", "_Model"),
    "IntegratorStats": ("._results", "IntegratorStats"),
    "SimulationResult": ("._results", "SimulationResult"),
    "SimulationStatus": ("._results", "SimulationStatus"),
    "status_name": ("._results", "status_name"),
    "Trajectories": ("._results", "Trajectories"),
    "ValidationOutcome": ("._results", "ValidationOutcome"),
    "Which": ("._results", "Which"),
    "simulate": ("._simulation", "simulate"),
    "validate": ("._simulation", "validate"),
    "validation_report": ("._simulation", "validation_report"),
    # many initial states batched in one integration
    "simulate_batch": ("._batch", "simulate_batch"),
    "VectorLoop": ("._batch_dynamics", "VectorLoop"),
    # steppers and compiled kernels
    "DOP853": ("._dopri", "DOP853"),
    "DormandPrince": ("._dopri", "DormandPrince"),
    "DOP853_TABLEAU": ("._tableaus", "DOP853"),
    "RK45": ("._tableaus", "RK45"),
    "VectorRK": ("._vector_rk", "VectorRK"),
    "ControlSummary": ("._results", "ControlSummary"),
    "event_root": ("._step_checks", "_root"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
