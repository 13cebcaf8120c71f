"""The result of :func:`~._synthesis.synthesize`: exact gains and their verification, or why not.

``Certificate`` is the public result (``pv.Certificate``, docs/api.md); the design file's
``certificate`` block (:class:`~ppc_verify.design._certificate.CertificateRecord`) is built from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

from .._check_report import ConditionReport
from .._errors import InputError
from .._numbers import format_exact
from ..design import GAIN_NAMES, CertificateRecord, Design, Gains, Objective, Outcome
from ..design import CertificateMethod as Method

__all__ = ["Certificate"]

_RECORDED = ("objective", "objective_value", "margin", "margin_value", "solver", "status", "alpha_bar", "bounds")
"""Fields of :meth:`Certificate.to_json` the ``certificate`` block records as they are."""


def _exact(q: Fraction | None) -> str | None:
    return None if q is None else format_exact(q)


@dataclass(frozen=True)
class Certificate:
    """The result of :func:`synthesize`: exact gains and their exact verification, or why not.

    ``outcome`` is ``certified`` (``gains`` pass C0–C5 exactly), ``infeasible`` (proven, by the
    fixed values themselves or by an exact proof, the entry ``proof: …`` of ``conflicts``) or ``failed`` (no
    certificate found and infeasibility not proven; ``message`` says what happened, the notes
    what was tried).
    """

    outcome: Outcome
    objective: Objective
    gains: dict[str, Fraction]
    objective_value: Fraction | None
    margin: Fraction | None
    solver: str
    status: str
    solve_time_s: float
    total_time_s: float
    method: Method | Literal["none"]
    conditions: tuple[ConditionReport, ...]
    fixed: dict[str, Fraction]
    bounds: dict[str, tuple[Fraction, Fraction]]
    alpha_bar: dict[str, Fraction | None]
    conflicts: tuple[str, ...] = ()
    relaxations: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    message: str = ""
    solver_value: float | None = None
    """The GP's optimum before rounding (margin, phi or ratio), for comparison."""
    limited_by_default_bounds: bool = False
    """Infeasible: the conflict involves a default bound (so wider default bounds were tried)."""

    @property
    def feasible(self) -> bool:
        """True when the gains are certified (exactly verified)."""
        return self.outcome == "certified"

    def _repr_html_(self) -> str:
        """Jupyter display: outcome, gains and every condition's exact slack."""
        from .._display import View, render

        return render(View.CERTIFICATE_HTML, self)

    def to_json(self) -> dict[str, Any]:
        """The certificate as JSON-ready data: exact numbers as strings, floats beside them.

        The one serializer of a synthesis result: ``synthesize --format json`` prints it and
        :meth:`to_record` builds the design file's ``certificate`` block from it."""
        return {
            "outcome": self.outcome,
            "feasible": self.feasible,
            "objective": self.objective,
            "objective_value": _exact(self.objective_value),
            "objective_value_float": None if self.objective_value is None else float(self.objective_value),
            "margin": _exact(self.margin),
            "margin_value": None if self.margin is None else float(self.margin),
            "gains": {n: format_exact(q) for n, q in self.ordered_gains().items()},
            "conditions": [
                {"id": c.id, "text": c.text, "slack": c.slack, "slack_value": c.slack_value, "holds": c.holds,
                 "exact": c.exact}
                for c in self.conditions
            ],
            "fixed": {n: format_exact(v) for n, v in self.fixed.items()},
            "bounds": {n: [format_exact(lo), format_exact(hi)] for n, (lo, hi) in self.bounds.items()},
            "alpha_bar": {w: _exact(v) for w, v in self.alpha_bar.items()},
            "method": self.method,
            "solver": self.solver,
            "status": self.status,
            "solve_time_s": self.solve_time_s,
            "total_time_s": self.total_time_s,
            "conflicts": list(self.conflicts),
            "relaxations": dict(self.relaxations),
            "notes": list(self.notes),
            "message": self.message,
        }

    def to_record(self) -> CertificateRecord:
        """The ``certificate`` block written into the design file, built from :meth:`to_json`.

        The block keeps what a reader of the design needs (see docs/design-format.md): each
        condition's slack, the names of the fixed gains, at most 50 notes; no timing, so that the
        same synthesis writes the same bytes (``to_json`` and the printed result keep the times)."""
        from .._version import __version__

        if not self.feasible or self.margin is None or self.objective_value is None:
            raise InputError(f"synthesis is {self.outcome}: there is no certificate to record")
        assert self.alpha_bar["y"] is not None and self.alpha_bar["z"] is not None
        data = self.to_json()
        return CertificateRecord.model_validate({
            **{key: data[key] for key in _RECORDED},
            "method": "solver" if data["method"] == "none" else data["method"],
            "conditions": {c["id"]: c["slack"] or "" for c in data["conditions"]},
            "fixed": sorted(data["fixed"], key=GAIN_NAMES.index),
            "notes": data["notes"][:50],
            "validation": None,
            "ppc_verify_version": __version__,
        })

    def ordered_gains(self) -> dict[str, Fraction]:
        """The gains in the order of a design file (``h1`` … ``phi``)."""
        return {n: self.gains[n] for n in GAIN_NAMES if n in self.gains}

    def design_with_gains(self, design: Design, *, validation: dict[str, Any] | None = None) -> Design:
        """``design`` with the synthesized gains filled in and the ``certificate`` block set
        (``validation``: the outcome of the validation simulation, recorded in the block)."""
        record = self.to_record()
        if validation is not None:
            record = record.model_copy(update={"validation": validation})
        gains = Gains.model_validate(self.ordered_gains())
        return design.model_copy(update={"gains": gains, "certificate": record})

    def validated_design(self, design: Design, *, simulate: bool = True) -> tuple[Design, dict[str, Any] | None]:
        """The design with the gains, validated by the same simulation ``check`` runs.

        Returns the design (its certificate block records the validation outcome) and that
        outcome, ``None`` when ``simulate`` is false. A closed loop that fails is reported in
        the outcome (the conditions hold, the validation does not), never hidden."""
        candidate = self.design_with_gains(design)
        if not simulate:
            return candidate, None
        from ..simulation import validation_report

        outcome = validation_report(candidate).model_dump(mode="json")
        return self.design_with_gains(design, validation=outcome), outcome
