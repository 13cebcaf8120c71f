"""The text of a falsifier search: its verdict, the initial state it reports, the runs it made,
the empirical safe region of ``--find-region`` and the progress line (what ``ppc-verify
falsify`` prints; see docs/falsify.md).

The falsifier returns data (:class:`~ppc_verify.falsification._search.FalsifyResult`); this
module renders it for a terminal, from the same numbers its JSON holds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..falsification import FalsifyResult, Progress, RegionResult

__all__ = ["render_falsify", "render_progress", "render_region"]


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
    if data["t_event"] is not None:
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
