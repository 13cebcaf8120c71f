"""The text of one simulation: status, message, maxima, spreads and the integrator's work
(what ``ppc-verify simulate`` prints; see docs/cli.md, "simulate").

The simulation core returns data (:class:`~ppc_verify.simulation._results.SimulationResult`);
this module renders it for a terminal.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..design._numbers import format_exact

if TYPE_CHECKING:
    from ..simulation._results import SimulationResult

__all__ = ["consensus_text", "control_text", "render_simulation"]


def control_text(control: Any) -> str:
    """``simulated peak |u| = … (agent …, coordinate …, t = …), RMS …`` and the limit's verdict, of
    a `ControlSummary` or the report's ``ControlReport``."""
    text = (f"simulated peak |u| = {control.peak:.6g} (agent {control.agent}, coordinate {control.coordinate}, "
            f"t = {control.t:.6g}), RMS {control.rms:.4g}")
    u_max = getattr(control, "u_max", None)
    if u_max is not None:
        text += f"; u_max = {u_max}: " + ("within" if control.within else "EXCEEDED")
    return text


def consensus_text(consensus: Any) -> str:
    """``disagreement at the end: position …, velocity …; below … from t = …, rate …``, of a
    `ConsensusSummary` or the report's ``ConsensusReport``."""
    tolerance = consensus.tolerance if isinstance(consensus.tolerance, str) else format_exact(consensus.tolerance)
    when = (f"below {tolerance} from t = {consensus.time:.6g}" if consensus.time is not None
            else f"not below {tolerance} by the end")
    rate = f", decay rate {consensus.rate:.4g}/s" if consensus.rate is not None else ""
    text = (f"disagreement at the end: position {consensus.position:.4g}, velocity {consensus.velocity:.4g}; "
            f"{when}{rate}")
    if getattr(consensus, "required", False):
        text += "; required: " + ("reached" if consensus.reached else "NOT REACHED")
    return text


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
        *([f"  control: {control_text(result.control)}"] if result.control is not None else []),
        *([f"  consensus: {consensus_text(result.consensus)}"] if result.consensus is not None else []),
        f"  integrator: {s.method}, {s.steps} steps, {s.nfev} evaluations, {s.segments} segments, "
        f"{s.wall_time:.3g} s",
    ]
    return "\n".join(lines)


def _spread_line(result: SimulationResult, which: str, start: tuple[float, ...], end: tuple[float, ...]) -> str:
    """The spread of ``x`` or ``v`` at the start and the end of the run."""
    if result.t_final <= 0:  # the run stopped before its first step: no "3 → 3"
        return f"  spread {which}: " + ", ".join(f"{a:.3g}" for a in start) + " (at t = 0; the run did not start)"
    return f"  spread {which}: " + ", ".join(f"{a:.3g} → {b:.3g}" for a, b in zip(start, end, strict=True))
