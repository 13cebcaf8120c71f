"""The text of one simulation: status, message, maxima, spreads and the integrator's work
(what ``ppc-verify simulate`` prints; see docs/cli.md, "simulate").

The simulation core returns data (:class:`~ppc_verify.simulation._results.SimulationResult`);
this module renders it for a terminal.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..simulation import SimulationResult

__all__ = ["render_simulation"]


def render_simulation(result: SimulationResult) -> str:
    """A few lines of text for a terminal (the CLI's text format)."""
    s = result.stats
    lines = [
        f"simulation: {result.status} ({result.jacobian} J, horizon {result.horizon:g} s)",
        f"  {result.message}",
        f"  max |ŷ| = {result.max_abs_yhat:.6g}, max |ẑ| = {result.max_abs_zhat:.6g}"
        if result.t_final > 0 else "  max |ŷ|, max |ẑ|: none (the run did not start)",
        _spread_line(result, "x", result.initial_spread_x, result.spread_x),
        _spread_line(result, "v", result.initial_spread_v, result.spread_v),
        f"  integrator: {s.method}, {s.steps} steps, {s.nfev} evaluations, {s.segments} segments, "
        f"{s.wall_time:.3g} s",
    ]
    return "\n".join(lines)


def _spread_line(result: SimulationResult, which: str, start: tuple[float, ...], end: tuple[float, ...]) -> str:
    """The spread of ``x`` or ``v`` at the start and the end of the run."""
    if result.t_final <= 0:  # the run stopped before its first step: no "3 → 3"
        return f"  spread {which}: " + ", ".join(f"{a:.3g}" for a in start) + " (at t = 0; the run did not start)"
    return f"  spread {which}: " + ", ".join(f"{a:.3g} → {b:.3g}" for a, b in zip(start, end, strict=True))
