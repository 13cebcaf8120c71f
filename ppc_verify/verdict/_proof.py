"""The proof hook of ``check``: how a verdict asks for a proof and decides whether it covers F1's
window (docs/theory.md, "Levels of a PASS"). Never prints.

A prover is any callable ``prover(design, *, horizon, budget_seconds)`` returning the proof block
of the report: a mapping with at least ``status`` (``"proven"``, ``"refuted"``, ``"undecided"``),
``horizon`` (the T of [0, T] the status is about, a number) and ``margins``. ``check`` passes one
through :class:`~ppc_verify.verdict.CheckOptions` ``prover``; without one it looks up
:data:`PROVER_ENTRY` in ``ppc_verify.proof`` when that subpackage exists. No prover, a prover that
raises, or a block that is not proven over the horizon needed: no proof, and the gate fails closed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from .._check_report import CheckReport
    from ..design import Design

__all__ = [
    "NO_PROVER",
    "PROOF_UNAVAILABLE",
    "PROVEN",
    "PROVER_ENTRY",
    "Prover",
    "default_prover",
    "proof_covers",
    "proof_horizon",
    "run_prover",
]

PROVER_ENTRY = "prove_initial_state"
"""The function ``check`` looks up in ``ppc_verify.proof`` (a :class:`Prover`)."""
PROVEN = "proven"
"""The proof block's ``status`` that shows the funnels hold on [0, horizon] for the initial state."""
PROOF_UNAVAILABLE = "unavailable"
"""The ``status`` of the block ``check --prove`` reports when no proof could be obtained (no prover,
or the prover raised)."""
NO_PROVER = "no prover is available: ppc_verify.proof is not installed in this version"


class Prover(Protocol):
    """Proves a design's closed loop from its initial state over [0, horizon]."""

    def __call__(self, design: Design, *, horizon: float, budget_seconds: float) -> Mapping[str, Any]:
        """The proof block: at least ``status``, ``horizon``, ``margins``."""
        ...


def default_prover() -> Prover | None:
    """``ppc_verify.proof``'s :data:`PROVER_ENTRY`, or ``None`` when there is none."""
    try:
        from .. import proof
    except ImportError:
        return None
    found = getattr(proof, PROVER_ENTRY, None)
    return found if callable(found) else None


def proof_horizon(design: Design, window: list[tuple[float, float | None]]) -> float:
    """The horizon ``check --prove`` asks for: the end of F1's window (rounded up to a whole
    number of seconds), at least the validation simulation's horizon; ``inf`` when the window
    is unbounded (then no finite proof covers it)."""
    needed = float(design.simulation.horizon)
    for _, end in window:
        if end is None:
            return math.inf
        needed = max(needed, float(math.ceil(end)))
    return needed


def run_prover(
    prover: Prover | None, design: Design, *, horizon: float, budget_seconds: float
) -> dict[str, Any]:
    """The proof block of the report: the prover's answer, or a block of status
    :data:`PROOF_UNAVAILABLE` with the reason (no prover, an unbounded horizon, the prover raised)."""
    def unavailable(reason: str) -> dict[str, Any]:
        return {"status": PROOF_UNAVAILABLE, "horizon": None, "margins": None, "reason": reason}

    if prover is None:
        return unavailable(NO_PROVER)
    if not math.isfinite(horizon):
        return unavailable("F1's window is unbounded: no proof over a finite horizon covers it")
    try:
        block = dict(prover(design, horizon=horizon, budget_seconds=budget_seconds))
    except Exception as exc:  # noqa: BLE001 - a prover that fails is no proof, never a traceback
        return unavailable(f"the prover failed: {type(exc).__name__}: {exc}")
    if "status" not in block:
        return unavailable("the prover returned no status")
    return block


def _proven_horizon(block: Mapping[str, Any] | None) -> Fraction | None:
    """T when ``block`` says proven on [0, T] with a finite number T, else ``None``."""
    if block is None or block.get("status") != PROVEN:
        return None
    horizon = block.get("horizon")
    if isinstance(horizon, bool) or not isinstance(horizon, int | float | str):
        return None
    try:
        value = Fraction(horizon)  # exactly the number the prover wrote
    except (ValueError, ZeroDivisionError, OverflowError):
        return None
    return value if value > 0 else None


def proof_covers(report: CheckReport) -> bool:
    """Whether the report's proof shows the funnels hold on [0, T] for the initial state with T
    at or beyond the end of F1's window (an unbounded window is never covered). The window's ends
    are outward-rounded floats, compared exactly."""
    proven = _proven_horizon(report.proof)
    if proven is None:
        return False
    window = report.compatibility.window if report.compatibility is not None else []
    for _, end in window:
        if end is None or not math.isfinite(end) or Fraction(end) > proven:
            return False
    return True
