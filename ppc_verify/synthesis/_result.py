"""The result of :func:`~._synthesis.synthesize`: exact gains and their verification, or why not.

``Certificate`` is the public result (``pv.Certificate``, docs/api.md); the design file's
``certificate`` block (:class:`~._certificate.CertificateRecord`) is built from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

from .._errors import InputError
from ..design._gain_names import GAIN_NAMES
from ..design._model import Design, Gains
from ..design._numbers import format_exact
from ..theorem._conditions import ConditionResult
from ._certificate import AlphaUsed, CertificateRecord, Objective, Outcome

__all__ = ["Certificate"]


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
    method: Literal["solver", "witness", "unchanged", "none"]
    conditions: tuple[ConditionResult, ...]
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
        from ..report._html import certificate_html

        return certificate_html(self)

    def to_record(self) -> CertificateRecord:
        """The ``certificate`` block written into the design file."""
        from .._version import __version__

        if not self.feasible or self.margin is None or self.objective_value is None:
            raise InputError(f"synthesis is {self.outcome}: there is no certificate to record")
        ay, az = self.alpha_bar["y"], self.alpha_bar["z"]
        assert ay is not None and az is not None
        return CertificateRecord(
            objective=self.objective,
            objective_value=format_exact(self.objective_value),
            margin=format_exact(self.margin),
            margin_value=float(self.margin),
            method="solver" if self.method == "none" else self.method,
            solver=self.solver,
            status=self.status,
            solve_time_s=round(self.solve_time_s, 6),
            alpha_bar=AlphaUsed(y=format_exact(ay), z=format_exact(az)),
            conditions={c.id: c.slack or "" for c in self.conditions},
            fixed=sorted(self.fixed, key=GAIN_NAMES.index),  # type: ignore[arg-type]
            bounds={n: [format_exact(lo), format_exact(hi)] for n, (lo, hi) in self.bounds.items()},  # type: ignore[misc]
            notes=list(self.notes)[:50],
            validation=None,
            ppc_verify_version=__version__,
        )

    def design_with_gains(self, design: Design, *, validation: dict[str, Any] | None = None) -> Design:
        """``design`` with the synthesized gains filled in and the ``certificate`` block set
        (``validation``: the outcome of the validation simulation, recorded in the block)."""
        record = self.to_record()
        if validation is not None:
            record = record.model_copy(update={"validation": validation})
        gains = Gains.model_validate({n: self.gains[n] for n in GAIN_NAMES if n in self.gains})
        return design.model_copy(update={"gains": gains, "certificate": record})

    def validated_design(self, design: Design, *, simulate: bool = True) -> tuple[Design, dict[str, Any] | None]:
        """The design with the gains, validated by the same simulation ``check`` runs.

        Returns the design (its certificate block records the validation outcome) and that
        outcome, ``None`` when ``simulate`` is false. A closed loop that fails is reported in
        the outcome (the conditions hold, the validation does not), never hidden."""
        candidate = self.design_with_gains(design)
        if not simulate:
            return candidate, None
        from ..verdict._check import validation_report

        outcome = validation_report(candidate).model_dump(mode="json")
        return self.design_with_gains(design, validation=outcome), outcome
