"""The check report (docs/report-format.md) as pydantic models: what ``check --format json`` prints."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr

from ..theorem._conditions import ConditionReport

__all__ = [
    "AlphaReport",
    "AssumptionA2",
    "AssumptionA3",
    "CheckReport",
    "Failure",
    "CompatibilityReport",
    "CompatibilityWorst",
    "CounterexampleReport",
    "EdgeCompatibility",
    "ConditionReport",
    "ErrorReport",
    "FalsificationReport",
    "SimulationReport",
    "TransformationReport",
]


class _Out(BaseModel):
    model_config = ConfigDict(extra="forbid")


class AlphaReport(_Out):
    """ᾱ for one of y, z: the exact supremum, a certified rational upper bound, the claim."""

    sup: str | None = Field(description="exact supremum when known, e.g. '147/100'")
    value: float | None = Field(description="float estimate of the supremum")
    upper_bound: str | None = Field(description="rational certified >= sup, within 1e-9 relative")
    method: str
    tail_proven: bool
    argmax: float | Literal["inf"] | None
    problem: str | None = Field(None, description="why rho is not a usable performance function")
    claimed: str | None = None
    claim_ok: bool | None = None
    claim_undecided: bool = Field(
        False, description="the claim could not be compared with the supremum (claim_ok is false)"
    )
    functions: int = Field(1, description="number of distinct performance functions (edges)")


class TransformationReport(_Out):
    """The transformation ε of y or z and the best constants of the paper's inequalities
    ``ŝ J ε ≥ ζ1 ε²`` and ``ŝ J ε ≥ ζ2 ŝ²`` (docs/theory.md, "The transformation ε")."""

    name: str = Field(description="'log' (the paper's), 'rational', 'tan', or 'expr' (written in the design)")
    epsilon: str = Field(description="ε as an expression in s")
    zeta1: str = Field(description="ζ1: exact ('1'), or a certified rational lower bound of the best ζ1")
    zeta1_value: float
    zeta2: str = Field(description="ζ2: exact ('pi**2/4'), or a certified rational lower bound of the best ζ2")
    zeta2_value: float
    method: str = Field(description="'hand-derived' (a named transformation) or the bounds engine's route")


class AssumptionA2(_Out):
    holds: bool
    nu: str | None
    nu_shortest: str | None = None
    dwell_time: str | None
    periodic: bool
    reason: str | None = None
    unused_graphs: list[str] = Field(
        default_factory=list,
        description="declared graphs the switching signal never activates (they enter neither "
        "alpha_bar nor Assumption 2)",
    )


class AssumptionA3(_Out):
    holds: bool | None = Field(description="null when there is no initial_state to check")
    max_abs_yhat: float | None = None
    max_abs_zhat: float | None = None
    edge: list[int] | None = Field(None, description="the first edge found outside a funnel")
    which: Literal["y", "z"] | None = None
    reason: str | None = None


class Assumptions(_Out):
    A2: AssumptionA2
    A3_initial: AssumptionA3


class SimulationReport(_Out):
    status: Literal["ok", "funnel-breach", "assumption3-violated", "skipped", "error"]
    max_abs_yhat: float | None = None
    max_abs_zhat: float | None = None
    t_event: float | None = None
    edge: list[int] | None = None
    which: Literal["y", "z"] | None = None
    runs: int = 0
    message: str | None = None


F1_TEXT = (
    "F1 (funnel compatibility, not part of the paper): rho_z(t) + d/dt rho_y(t) > 0 for all t >= 0 "
    "on every edge that is ever active"
)


class CompatibilityWorst(_Out):
    """Where ``rho_z + d/dt rho_y`` is smallest, and its value there."""

    t: float | None = Field(description="the worst instant; null when the infimum is the limit t -> inf")
    margin: str = Field(description="rho_z + d/dt rho_y there: exact ('-47/20') or an enclosure ('[a +/- r]')")
    margin_value: float | None = None


Window = list[tuple[float, float | None]]


class EdgeCompatibility(_Out):
    """F1 for the edges that share one pair of performance functions (see docs/theory.md)."""

    edges: list[list[int]] = Field(
        description="the ever-active edges using this (rho_y, rho_z) pair (the first 1000)"
    )
    count: int = Field(default=0, description="how many ever-active edges use this pair")
    y: str = Field(description="JSON path of their rho_y")
    z: str = Field(description="JSON path of their rho_z")
    holds: bool | None
    window: Window = Field(
        default_factory=list,
        description="intervals of t where F1 may fail (outer enclosure, floats rounded outward; "
        "null end: unbounded)",
    )
    worst: CompatibilityWorst | None = None
    method: str = ""
    reason: str | None = None


class CounterexampleReport(_Out):
    """An initial state inside both funnels from which an edge provably leaves its y funnel."""

    status: Literal["funnel-breach", "ok", "assumption3-violated", "skipped", "error"] = Field(
        description="outcome of simulating the counterexample (funnel-breach: demonstrated)"
    )
    t_event: float | None = Field(default=None, description="when the simulated trajectory left a funnel")
    t_bound: float | None = Field(
        None, description="proven: whatever the control, a funnel is left before this time"
    )
    edge: list[int]
    which: Literal["y", "z"] | None = None
    delta: str = Field(description="the edge starts at y-hat = 1 - delta, z-hat = 0")
    initial_state: dict[str, list[Any]]
    message: str | None = None


class CompatibilityReport(_Out):
    """F1, funnel compatibility: a hypothesis Theorem 1 lacks (see docs/theory.md)."""

    condition: str = F1_TEXT
    holds: bool | None = Field(description="null when it could not be decided (see reason)")
    window: Window = Field(default_factory=list, description="union of the edges' windows")
    worst: CompatibilityWorst | None = None
    edges: list[EdgeCompatibility] = Field(default_factory=list)
    counterexample: CounterexampleReport | None = None
    reason: str | None = None


class FalsificationReport(_Out):
    """``check --falsify SECONDS``: the falsifier's search (docs/falsify.md)."""

    status: Literal["counterexample", "assumption3-violation", "none-found"]
    simulations: int
    seconds: float
    min_robustness: float | None = None
    initial_state: dict[str, list[float | list[float]]] | None = Field(
        None, description="the counterexample (or first assumption-3 violation) found")
    t_event: float | None = None
    edge: list[int] | None = None
    which: Literal["y", "z"] | None = None
    message: str


class ErrorReport(_Out):
    path: str
    message: str


@dataclass(frozen=True)
class Failure:
    """One failed item of a check: its short ``id`` (``C2``, ``A2``, ``alpha_bar.y``, ``rho_z``,
    ``simulation``), the ``rule`` it breaks (a SARIF rule id: ``C2``, ``ALPHA``, ``SIM`` ...) and
    its line of text (one entry of :attr:`CheckReport.failures`)."""

    id: str
    rule: str
    text: str


class CheckReport(_Out):
    """The verdict on one design file."""

    file: str | None = None
    name: str = ""
    verdict: Literal["pass", "fail", "error"]
    alpha_bar: dict[Literal["y", "z"], AlphaReport] | None = None
    transformation: dict[Literal["y", "z"], TransformationReport] | None = Field(
        default=None, description="ε of y and z, admissible, with ζ1 and ζ2 (an inadmissible ε is refused)")
    conditions: list[ConditionReport] = Field(default_factory=list)
    assumptions: Assumptions | None = None
    simulation: SimulationReport = Field(default_factory=lambda: SimulationReport(status="skipped"))
    compatibility: CompatibilityReport | None = None
    warnings: list[str] = Field(default_factory=list, description="one line per warning (verdict unaffected)")
    strict: bool = Field(default=False, description="checked with --strict: warnings fail the design")
    falsification: FalsificationReport | None = Field(default=None, description="with check --falsify SECONDS")
    failures: list[str] = Field(default_factory=list, description="one line per failed item")
    errors: list[ErrorReport] = Field(default_factory=list)
    _failure_records: tuple[Failure, ...] = PrivateAttr(default=())

    @property
    def failure_records(self) -> tuple[Failure, ...]:
        """The failed items as records, computed once by ``check`` (empty on a report read back
        from JSON: ``verdict._check.failure_records`` recomputes them then)."""
        return self._failure_records

    def __eq__(self, other: object) -> bool:
        """Equal when every field is: the failure records are derived from the fields (a report
        read back from JSON equals the one written)."""
        if not isinstance(other, CheckReport):
            return NotImplemented
        return type(self) is type(other) and self.__dict__ == other.__dict__

    def record_failures(self, records: list[Failure]) -> None:
        """Set the failed items: the records and the ``failures`` lines they carry."""
        self._failure_records = tuple(records)
        self.failures = [f.text for f in records]

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"

    def _repr_html_(self) -> str:
        """Jupyter display: the report's tables and its funnel usage (see docs/api.md)."""
        from ._html import check_report_html

        return check_report_html(self, heading="h3", usage_plot=True)
