"""The text of a run, what ``ppc-verify simulate`` and ``ppc-verify falsify`` print (docs/cli.md,
"simulate"; docs/falsify.md): one simulation's status, message, maxima, spreads and the
integrator's work; a falsifier search's verdict, the initial state it reports, the runs it made,
the empirical safe region of ``--find-region`` and the progress line.

The simulation and the falsifier return data (`~ppc_verify.simulation.SimulationResult`,
`~ppc_verify.falsification.FalsifyResult`); this module renders it for a terminal, from the same
numbers their JSON holds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from .._numbers import format_exact

if TYPE_CHECKING:
    from ..falsification import FalsifyResult, Progress, RegionResult
    from ..simulation import SimulationResult

__all__ = ["consensus_text", "control_text", "render_falsify", "render_progress", "render_region", "render_simulation"]


def render_falsify(file: str, result: FalsifyResult, *, written: str | None = None) -> str:
    """The lines ``falsify FILE`` prints; ``written``: the counterexample design was written there."""
    from ..falsification import FalsifyStatus, RunKind

    data = result.to_json()
    status = FalsifyStatus(data["status"])
    lines = [f"falsify {file}: {status} after {data['simulations']} simulations "
             f"({data['seconds']:.3g} s, stopped: {data['stopped']})", f"  {data['message']}"]
    state = data["initial_state"]
    if state is not None:
        label = "least robust initial state" if status is FalsifyStatus.NONE_FOUND else "initial state"
        lines.append(f"  {label}: x = {state['x']}, v = {state['v']}")
    if data["t_event"] is not None and data["edge"] is not None:  # a control counterexample has no edge
        kind = "leaves" if status is FalsifyStatus.COUNTEREXAMPLE else "switches in outside"
        lines.append(f"  edge {data['edge']} {kind} its {data['which']} funnel at t = {data['t_event']:.9g}")
    if data["min_robustness"] is not None:
        lines.append(f"  min robustness {data['min_robustness']:.6g}")
    counts = data["counts"]
    lines.append(f"  runs: {counts.get(RunKind.OK, 0)} inside, {counts.get(RunKind.COUNTEREXAMPLE, 0)} "
                 f"counterexamples, {counts.get(RunKind.ASSUMPTION3_VIOLATION, 0)} assumption-3 violations, "
                 f"{counts.get(RunKind.ERROR, 0)} not completed")
    search = data["search"]
    lines.append(f"  search: {search['space']}; seed {search['seed']}, population {search['population']}, "
                 f"{search['engine']}")
    if written is not None:
        lines.append(f"  wrote {written} (check fails on it)")
    return "\n".join(lines) + "\n"


def render_region(result: RegionResult) -> str:
    """The lines ``falsify --find-region FILE`` prints."""
    data = result.to_json()
    safe = data["safe_region"]
    lines = [f"empirical safe region: c = {safe:.6g}" if safe is not None
             else "empirical safe region: none found (a violation at every probed c)",
             f"  {data['message']}"]
    lines += [f"  c = {p['region']:.6g}: {p['status']} ({p['simulations']} simulations)" for p in data["probes"]]
    return "\n".join(lines) + "\n"


def render_progress(p: Progress) -> str:
    """One progress line of a running search (no newline)."""
    best = "—" if not math.isfinite(p.best_robustness) else f"{p.best_robustness:.4g}"
    return (f"falsify: {p.simulations} simulations, best robustness {best}, "
            f"{p.rate:.1f} simulations/s ({p.phase})")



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
