"""The text and HTML of one proof (what ``ppc-verify prove`` prints; see docs/proof.md, "CLI").

The prover returns data (`ppc_verify.proof.ProofResult`); this module renders it.
"""

from __future__ import annotations

from html import escape
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..proof import ProofResult

__all__ = ["proof_html", "render_proof"]


def _where(closest: dict[str, Any] | None) -> str:
    if closest is None:
        return "—"
    t0, t1 = closest["t"]
    return f"edge {closest['edge']} of {closest['graph']!r} at t ∈ [{t0:.9g}, {t1:.9g}]"


def _set_text(initial: dict[str, Any]) -> str:
    kind = initial.get("kind")
    if kind == "radius":
        return f"the initial state ± {initial['radius']} in every coordinate"
    if kind == "box":
        return "a box of initial states"
    if kind == "region":
        return f"the admissible region |ŷ|, |ẑ| ≤ {initial['scale']} on the first graph at t = 0"
    return "the design's initial state"


def _control_lines(control: dict[str, Any] | None) -> list[str]:
    """The certified peak |u| and, when a limit is declared, whether it certifies u_max."""
    if control is None:
        return []
    t0, t1 = control["t"]
    line = (f"  control: |u| ≤ {control['peak_upper']:.9g} (certified), largest at agent {control['agent']}"
            f"{'' if control['coordinate'] == 0 else ', coordinate ' + str(control['coordinate'])} "
            f"at t ∈ [{t0:.9g}, {t1:.9g}]")
    if control.get("u_max") is not None:
        line += f"; u_max = {control['u_max']}: " + ("certified" if control["u_max_certified"] else "not certified")
    return [line]


def render_proof(result: ProofResult) -> str:
    """A few lines of text for a terminal (the CLI's text format)."""
    lines = [f"prove {result.design or 'design'}: {result.status} on [0, {result.horizon_exact}] for "
             f"{_set_text(result.initial_set)}", f"  {result.reason}"]
    if result.status == "proven":
        for w, symbol in (("y", "ŷ"), ("z", "ẑ")):
            m = result.margins[w]
            lines.append(f"  margin {w}: {m:.9g} (|{symbol}| ≤ {1 - m:.9g}), closest at {_where(result.closest[w])}"
                         if m is not None else f"  margin {w}: none (no active edge)")
    if result.breach is not None:
        b = result.breach
        lines.append(f"  {b['kind']}: edge {b['edge']} of {b['graph']!r}, {b['which']}, "
                     f"t ∈ [{b['t'][0]:.9g}, {b['t'][1]:.9g}]")
    lines += _control_lines(result.control)
    shares = result.shares
    if len(result.pieces) > 1:
        lines.append(f"  pieces: {len(result.pieces)} (proven {shares['proven']:.3%}, refuted {shares['refuted']:.3%}, "
                     f"undecided {shares['undecided']:.3%} of the volume)")
    if result.find_region is not None:
        tried = ", ".join(f"{t['scale']} {t['status']}" for t in result.find_region["tried"])
        best = result.find_region["largest_proven"]
        lines.append(f"  find-region: tried {tried}; largest proven c: {best if best is not None else 'none'}")
    if result.initial_set.get("pieces_outside"):
        lines.append(f"  {result.initial_set['pieces_outside']} pieces of the region's hull miss the region (dropped)")
    steps = sum(p.steps for p in result.pieces)
    lines.append(f"  enclosure: {steps} validated steps, width {result.width:.3g} at the end, "
                 f"{result.wall_time:.3g} s ({result.engine})")
    return "\n".join(lines) + "\n"


def proof_html(result: ProofResult) -> str:
    """An HTML fragment (notebooks: `ProofResult._repr_html_`); every string is escaped."""
    rows = "".join(
        f"<tr><td>{k}</td><td>{escape(str(p.status))}</td><td>{p.share:.4g}</td><td>{p.t_reached:.6g}</td>"
        f"<td>{escape(p.reason)}</td></tr>"
        for k, p in enumerate(result.pieces)
    )
    margins = ", ".join(f"m_{w} = {m:.9g}" for w, m in result.margins.items() if m is not None) or "—"
    return (
        f"<div class='ppc-proof'><h3>prove: {escape(result.status)} on [0, {escape(result.horizon_exact)}]</h3>"
        f"<p>{escape(result.reason)}</p><p>margins: {escape(margins)}</p>"
        "<table><tr><th>piece</th><th>status</th><th>share</th><th>reached t</th><th>why</th></tr>"
        f"{rows}</table></div>"
    )
