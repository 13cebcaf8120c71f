"""The level of a PASS in words, the same in every output format (docs/theory.md, "Levels of a PASS")."""

from __future__ import annotations

from .._check_report import CheckReport

__all__ = ["CONDITIONS_TEXT", "assurance_text"]

CONDITIONS_TEXT = "conditions, F1 and simulations (not a proof)"
"""A PASS without a proof: C0-C5, A2, A3 at t = 0, F1 and the validation simulation of the
initial states it ran (the text names what is missing: F1 opted out of, no simulation)."""


def assurance_text(report: CheckReport) -> str | None:
    """``proven on [0, T] for the initial state`` or :data:`CONDITIONS_TEXT` for a passing report
    (``None`` for any other); a report read back from JSON without the field counts as unproven."""
    if report.verdict != "pass":
        return None
    proof = report.proof
    if report.assurance == "proven" and proof is not None:
        return f"proven on [0, {proof.get('horizon')}] for the initial state"
    compat = report.compatibility
    shown = ["conditions"]
    notes = ["not a proof"]
    if compat is not None and compat.holds is True:
        shown.append("F1")
    elif compat is not None:
        notes.append("F1 only a warning")
    if report.simulation.status == "skipped":
        notes.append("simulation skipped")
    else:
        shown.append("simulations")
    listed = shown[0] if len(shown) == 1 else f"{', '.join(shown[:-1])} and {shown[-1]}"
    return f"{listed} ({'; '.join(notes)})"
