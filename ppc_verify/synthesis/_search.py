"""Synthesis that returns gains a user can fly: candidates tried in turn until one validates.

A certificate proves C0–C5; the validation simulation (the one ``check`` runs) can still reject
the closed loop (say, Assumption 3 failing at a later switching instant with stiff gains). When
it does, the next candidate is tried — tighter or wider boxes of ``balanced``, other objectives,
for ``repair`` a larger margin — and every attempt is reported. F1 (funnel compatibility,
beyond the paper) depends only on the performance functions: it is decided once, and when it
fails the result says so and is not a guarantee (see docs/synthesis.md, 'When the validation
fails' and 'Funnel compatibility').
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from .._numbers import format_exact
from ..design import AttemptRecord
from ._objective import objective as objective_named
from ._result import Certificate
from ._synthesis import BALANCED_BOX, synthesize

if TYPE_CHECKING:
    from .._check_report import CompatibilityReport
    from ..design import Design
    from ._funnel_rates import RateResult

__all__ = ["Candidate", "Synthesis", "candidates", "search"]


@dataclass(frozen=True)
class Candidate:
    """One way to choose gains: an objective, a default box (balanced) and a margin."""

    objective: str
    box: tuple[Fraction, Fraction] | None = None
    margin: Fraction | None = None

    @property
    def key(self) -> tuple[str, tuple[Fraction, Fraction] | None, Fraction | None]:
        box = self.box or BALANCED_BOX if objective_named(self.objective).own_box else None
        return self.objective, box, self.margin


def candidates(name: str, box: tuple[Fraction, Fraction] | None, margin: Fraction | None) -> list[Candidate]:
    """The requested candidate first, then the ones tried when its validation fails.

    Tighter boxes trade margin for gains closer together (the closed loop is less stiff);
    wider ones and other objectives trade the other way; ``repair`` asks for more margin.
    """
    requested = objective_named(name)
    first = Candidate(name, box if requested.own_box else None, margin)
    rest = [Candidate(*fallback) for fallback in requested.fallbacks(margin)]
    out = [first]
    for cand in rest:
        if all(cand.key != c.key for c in out):
            out.append(cand)
    return out


@dataclass(frozen=True)
class Synthesis:
    """The outcome of :func:`search`: the certificate returned, the design written, every attempt."""

    certificate: Certificate
    design: Design | None
    validation: dict[str, Any] | None
    attempts: tuple[AttemptRecord, ...]
    compatibility: CompatibilityReport | None
    rates: RateResult | None = None
    """``--funnel-rates``: the rates chosen (the design returned carries them), or why not."""
    skipped: tuple[str, ...] = ()
    """Fallback candidates that cannot apply to the request (min-phi with phi fixed), each with why;
    also the last notes of the certificate (so in ``--format json`` and the written design)."""

    @property
    def f1(self) -> str | None:
        """``holds``, ``fails`` or ``undecided`` (None: not decided)."""
        if self.compatibility is None:
            return None
        return {True: "holds", False: "fails", None: "undecided"}[self.compatibility.holds]

    @property
    def flies(self) -> bool:
        """Certified, validated (or validation skipped) and F1 not failing."""
        ok = self.validation is None or self.validation.get("status") == "ok"
        rates_ok = self.rates is None or self.rates.outcome == "chosen"
        return self.certificate.feasible and ok and self.f1 != "fails" and rates_ok

    def to_json(self) -> dict[str, Any]:
        """The certificate's JSON (:meth:`Certificate.to_json`) with the validation, the attempts,
        F1 and the funnel rates (``synthesize --format json``)."""
        rates = self.rates
        return {
            **self.certificate.to_json(),
            "validation": self.validation,
            "attempts": [a.model_dump(mode="json") for a in self.attempts],
            "compatibility": self.f1,
            "compatibility_window": None if self.compatibility is None else self.compatibility.window,
            "funnel_rates": None if rates is None else {
                "outcome": rates.outcome, "message": rates.message,
                "rates": {k: format_exact(v) for k, v in rates.rates.items()},
                "slowest": None if rates.slowest is None else format_exact(rates.slowest),
                "proofs": list(rates.proofs), "notes": list(rates.notes),
            },
            "guarantee": self.flies,
        }


def _attempt(cand: Candidate, cert: Certificate, validation: dict[str, Any] | None) -> AttemptRecord:
    return AttemptRecord(
        objective=cand.objective,  # type: ignore[arg-type]
        box=None if cand.box is None else [format_exact(q) for q in cand.box],
        margin=None if cand.margin is None else format_exact(cand.margin),
        outcome=cert.outcome,
        achieved_margin=None if cert.margin is None else format_exact(cert.margin),
        validation=None if validation is None else str(validation.get("status")),
        message=(cert.message if validation is None or validation.get("status") == "ok"
                 else str(validation.get("message") or validation.get("status")))[:2000],
    )


def search(
    design: Design,
    *,
    fixed: Mapping[str, Any] | None = None,
    bounds: Mapping[str, Any] | None = None,
    objective: str = "balanced",
    margin: Any = None,
    box: tuple[Fraction, Fraction] | None = None,
    simulate: bool = True,
    compatibility: CompatibilityReport | None = None,
    funnel_rates: bool = False,
    rate_bounds: Mapping[str, tuple[Fraction | None, Fraction | None]] | None = None,
    **options: Any,
) -> Synthesis:
    """``pv.synthesize``, then the validation simulation, trying the next candidate while it fails.

    This is ``pv.synthesize_validated`` and what ``ppc-verify synthesize`` runs: it returns a
    :class:`Synthesis` (the certificate, the design to write, every attempt, F1 and the funnel
    rates), where ``pv.synthesize`` returns only the :class:`Certificate` of one candidate.

    Parameters
    ----------
    design, fixed, bounds, objective, margin, box
        As for :func:`ppc_verify.synthesize`.
    simulate
        Validate each certificate by the design's validation simulation.
    compatibility
        F1 of the design, when the caller has it (computed otherwise).
    funnel_rates
        Also choose the rates of exponential-family performance functions so that F1 holds
        (``rate_bounds``: ``{"rate_y": (lo, hi), "rate_z": (lo, hi)}``).
    **options
        Passed to :func:`ppc_verify.synthesize` (``solver_options``, ``alpha``).

    Returns
    -------
    Synthesis
        The first candidate that validates; when none does, the requested one with its failing
        validation (when the requested one has no certificate, that outcome at once: other
        objectives answer other questions).
    """
    from .._numbers import parse_exact
    from ._options import normalise_fixed

    m = None if margin is None else parse_exact(margin)
    if funnel_rates:
        from ._funnel_rates import choose_rates

        rates = choose_rates(design, rate_bounds=rate_bounds, fixed=fixed, bounds=bounds, box=box)
        base = rates.design if rates.design is not None else design
        result = search(base, fixed=fixed, bounds=bounds, objective=objective, margin=margin, box=box,
                        simulate=simulate, **options)
        return _with_rates(result, rates)
    compat = compatibility if compatibility is not None else _compatibility(design)
    attempts: list[AttemptRecord] = []
    chosen: tuple[Certificate, Design | None, dict[str, Any] | None] | None = None
    seen: list[dict[str, Fraction]] = []
    plan = candidates(objective, box, m) if simulate else [Candidate(objective, box, m)]
    skipped: list[str] = []
    for index, cand in enumerate(plan):
        reason = objective_named(cand.objective).inapplicable(normalise_fixed(fixed)) if index else None
        if reason is not None:            # a fallback that cannot apply is skipped (the request raises)
            skipped.append(f"candidate {_described(cand)} skipped: {reason}")
            continue
        cert = synthesize(design, fixed=fixed, bounds=bounds, objective=cand.objective, margin=cand.margin,
                          box=cand.box, **options)
        if not cert.feasible or cert.gains in seen:
            if chosen is None:                 # the requested candidate has no certificate
                return _finish(cert, None, None, [_attempt(cand, cert, None)], compat, skipped)
            attempts.append(_attempt(cand, cert, None))
            continue
        seen.append(dict(cert.gains))
        out, validation = cert.validated_design(design, simulate=simulate)
        attempts.append(_attempt(cand, cert, validation))
        if chosen is None:
            chosen = (cert, out, validation)
        if validation is None or validation.get("status") == "ok":
            return _finish(cert, out, validation, attempts, compat, skipped)
    assert chosen is not None
    return _finish(*chosen, attempts, compat, skipped)


def _described(cand: Candidate) -> str:
    """``min-phi``, ``balanced in [1/2, 2]``, ``repair with margin >= 3/2``."""
    text = cand.objective
    if cand.box is not None:
        text += " in [" + ", ".join(format_exact(q) for q in cand.box) + "]"
    if cand.margin is not None:
        text += f" with margin >= {format_exact(cand.margin)}"
    return text


def _with_rates(result: Synthesis, rates: RateResult) -> Synthesis:
    """Record the chosen rates in the certificate block and the notes."""
    lines = [f"funnel rates: {rates.outcome} - {rates.message}", *rates.notes]
    lines += [f"F1 proof: {p}" for p in rates.proofs]
    cert = replace(result.certificate, notes=(*lines, *result.certificate.notes))
    out = result.design
    if out is not None and out.certificate is not None:
        update = {"notes": list(cert.notes)[:50],
                  "funnel_rates": {k: format_exact(v) for k, v in rates.rates.items()}}
        out = out.model_copy(update={"certificate": out.certificate.model_copy(update=update)})
    return replace(result, certificate=cert, design=out, rates=rates)


def _compatibility(design: Design) -> CompatibilityReport | None:
    from ..theorem import compatibility

    try:
        return compatibility(design)
    except Exception:  # noqa: BLE001 - F1 undecidable here is reported as undecided, never a traceback
        return None


def _f1_note(compat: CompatibilityReport | None) -> str | None:
    if compat is None or compat.holds is True:
        return None
    if compat.holds is None:
        return (f"F1 (funnel compatibility, beyond the paper) could not be decided ({compat.reason}); the "
                "certificate covers C0-C5 only")
    where = ", ".join(f"[{a:.6g}, {'inf' if b is None else f'{b:.6g}'}]" for a, b in compat.window[:4])
    return (f"F1 (funnel compatibility, beyond the paper) fails for t in {where}: rho_z + d/dt rho_y <= 0 there "
            "on an ever-active edge. It depends only on the performance functions, so no gains can repair it: "
            "a certificate proves C0-C5, not the funnel guarantee; synthesize --funnel-rates chooses the rates")


def _finish(cert: Certificate, out: Design | None, validation: dict[str, Any] | None,
            attempts: list[AttemptRecord], compat: CompatibilityReport | None,
            skipped: list[str] | None = None) -> Synthesis:
    note = _f1_note(compat)
    cert = replace(cert, notes=(*([] if note is None else [note]), *cert.notes, *(skipped or [])))
    result = Synthesis(cert, None, validation, tuple(attempts[:20]), compat, skipped=tuple(skipped or ()))
    if out is not None and out.certificate is not None:
        record = out.certificate.model_copy(update={
            "attempts": list(result.attempts) if len(attempts) > 1 else [],
            "compatibility": result.f1,
            "notes": list(cert.notes)[:50],
        })
        out = out.model_copy(update={"certificate": record})
    return replace(result, design=out)
