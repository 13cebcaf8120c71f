"""The text of a synthesis: the certificate, the validation, the attempts and F1 (``synthesize``).

The synthesis core returns data (:class:`~ppc_verify.synthesis._result.Certificate`,
:class:`~ppc_verify.synthesis._search.Synthesis`); this module renders it for a terminal, with
``ascii_only`` for terminals without Unicode (see docs/cli.md, '`synthesize`: gains with the largest margin').
"""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING

from .._numbers import format_exact
from ..synthesis import objective

if TYPE_CHECKING:
    from ..design import AttemptRecord
    from ..synthesis import Certificate, Synthesis

__all__ = ["render_certificate", "render_search", "render_synthesis"]


def render_synthesis(result: Synthesis, *, ascii_only: bool = False) -> str:
    """Everything ``synthesize`` prints: the certificate, the validation simulation, the attempts, F1."""
    from ..simulation import SimulationStatus

    text = render_certificate(result.certificate, ascii_only=ascii_only)
    validation = result.validation
    if validation is not None:
        status = validation["status"]
        text += f"\nvalidation simulation: {status}" + (
            "" if status == SimulationStatus.OK else f" - the conditions hold but the closed loop does not: "
            f"{validation.get('message') or ''}"
        )
    for line in render_search(result):
        text += "\n" + line
    return text


_ASCII = {"ᾱ": "alpha", "φ": "phi", "§": "S", "≤": "<=", "≥": ">=", "−": "-", "×": "x", "…": "...",
          "²": "^2", "³": "^3", "⁴": "^4"}


def _marks(ascii_only: bool) -> tuple[str, str]:
    return ("ok", "FAIL") if ascii_only else ("✓", "✗")


def render_certificate(cert: Certificate, *, ascii_only: bool = False) -> str:
    """The text the CLI prints: gains, margin, each condition's slack, solve time, conflicts."""
    ok, bad = _marks(ascii_only)
    # a message that already starts with the outcome ("certified: margin ...") is not repeated
    head = cert.message if cert.message.startswith(cert.outcome) else f"{cert.outcome} - {cert.message}"
    lines = [f"synthesis ({cert.objective}): {head}"]
    if cert.feasible:
        assert cert.margin is not None and cert.objective_value is not None
        lines.append(f"  margin {float(cert.margin):.6g} (exact {format_exact(cert.margin)}): every "
                     "condition's left side times the margin stays <= 1")
        label = objective(cert.objective).value_label
        if label is not None:  # the objective reports a value of its own beside the margin
            value = cert.objective_value
            lines.append(f"  {label}: {float(value):.6g} (exact {format_exact(value)})")
        lines.append("  gains:")
        for name, q in cert.ordered_gains().items():
            tag = "  (fixed)" if name in cert.fixed else ""
            lines.append(f"    {name:<4}= {format_exact(q):<14} {float(q):.6g}{tag}")
        lines.append("  conditions:")
        for c in cert.conditions:
            lines.append(f"    {ok if c.holds else bad} {c.id}  {c.text:<46} slack {c.slack}")
    for text in cert.conflicts:
        lines.append(f"  {bad} {text}")
    if cert.relaxations:
        parts = ", ".join(f"{cid} by a factor {f:.4g}" for cid, f in cert.relaxations.items())
        lines.append(f"  relaxation needed: {parts}")
    for note in cert.notes:
        lines.append(f"  note: {note}")
    a = cert.alpha_bar
    alpha = ", ".join(f"alpha_{w} <= {format_exact(v)}" for w, v in a.items() if v is not None)
    if alpha:
        lines.append(f"  using {alpha}")
    lines.append(f"  solver {cert.solver}, status {cert.status}, {cert.solve_time_s * 1e3:.1f} ms in the "
                 f"solver calls, {cert.total_time_s * 1e3:.1f} ms in all")
    text = "\n".join(lines)
    if ascii_only:
        for char, plain in _ASCII.items():
            text = text.replace(char, plain)
        text = text.encode("ascii", "replace").decode("ascii")
    return text


def render_search(result: Synthesis) -> list[str]:
    """Text lines for the attempts and F1 (printed after the certificate)."""
    from ..simulation import SimulationStatus

    lines = []
    if len(result.attempts) > 1:
        lines.append("attempts (the validation simulation rejected the earlier ones):")
        for i, a in enumerate(result.attempts, 1):
            what = _attempted(a)
            margin = "" if a.achieved_margin is None else f", margin {float(Fraction(a.achieved_margin)):.6g}"
            status = a.validation or "not validated"
            lines.append(f"  {i}. {what}: {a.outcome}{margin}, validation {status}"
                         + ("" if a.validation in (None, SimulationStatus.OK) else f" - {a.message[:200]}"))
    for skipped in result.skipped:      # a fallback that cannot apply to the request (also a note)
        lines.append(f"  {skipped}")
    if result.f1 == "fails":
        lines.append("F1 fails: " + ("the certificate proves C0-C5, not the funnel guarantee"
                                     if result.certificate.feasible else "gains cannot repair it")
                     + " (see the note above)")
    return lines


def _attempted(a: AttemptRecord) -> str:
    """``balanced in [1/2, 2]``, ``repair with margin >= 11/10``: the candidate an attempt tried."""
    text: str = a.objective
    if a.box is not None:
        text += f" in [{format_exact(Fraction(a.box[0]))}, {format_exact(Fraction(a.box[1]))}]"
    if a.margin is not None:
        text += f" with margin >= {format_exact(Fraction(a.margin))}"
    return text
