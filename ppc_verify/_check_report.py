"""The check report (docs/report-format.md) as pydantic models: what ``check --format json`` prints."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr

__all__ = [
    "AlphaReport",
    "AssumptionA2",
    "AssumptionA3",
    "Assurance",
    "CheckReport",
    "Failure",
    "CompatibilityReport",
    "CompatibilityWorst",
    "ConsensusReport",
    "ControlReport",
    "CounterexampleReport",
    "EdgeCompatibility",
    "ConditionReport",
    "ErrorReport",
    "FalsificationReport",
    "SimulationReport",
    "TransformationReport",
]



class ConditionReport(BaseModel):
    # One condition, as decided here and as the check report carries it (docs/report-format.md):
    # ``holds`` is exact; ``slack`` is the exact left side minus the right side ("35", "37/125",
    # or an exact expression when ᾱ is irrational). No docstring: it would enter the schema.
    model_config = ConfigDict(extra="forbid")

    id: str
    text: str
    slack: str | None = Field(description="exact slack (left minus right side) as a string")
    slack_value: float | None = None
    holds: bool
    exact: bool = True
    message: str | None = None
    suggestion: str | None = None


class _Out(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)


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


class ControlReport(_Out):
    """The simulated control input: the largest |u_i,k(t)| over the runs and its RMS
    (docs/report-format.md); floats from the integration, evidence rather than a bound."""

    peak: float = Field(description="simulated peak |u_i,k(t)| over the runs, agents, coordinates and steps")
    agent: int = Field(description="the agent of the peak (1-based, as in the graphs)")
    coordinate: int = Field(description="the coordinate of the peak (0-based)")
    t: float = Field(description="the instant of the peak")
    rms: float = Field(description="the largest RMS of u over the runs: sqrt(integral of mean u^2 dt / t_final)")
    run: int = Field(1, description="the run of the peak (1-based)")
    u_max: str | None = Field(None, description="the design's limits.u_max, exact (null: none declared)")
    within: bool | None = Field(None, description="simulated peak <= u_max (null: no limit declared)")


class ConsensusReport(_Out):
    """The disagreement over all agents (max_i - min_i of every coordinate), docs/theory.md."""

    position: float = Field(description="largest position disagreement at the end of the runs")
    velocity: float = Field(description="largest velocity disagreement at the end of the runs")
    time: float | None = Field(description="after this instant both stayed below the tolerance (latest over "
                               "the runs; null: not reached within the horizon)")
    rate: float | None = Field(description="estimated decay rate of the disagreement (slowest run)")
    tolerance: str = Field(description="the tolerance (simulation.consensus.tolerance, default 1/1000)")
    required: bool = Field(False, description="simulation.consensus.require: not reaching it fails")
    reached: bool = Field(False, description="every run reached the horizon with consensus from time on")


class SimulationReport(_Out):
    status: Literal["ok", "funnel-breach", "assumption3-violated", "skipped", "error"]
    max_abs_yhat: float | None = None
    max_abs_zhat: float | None = None
    t_event: float | None = None
    edge: list[int] | None = None
    which: Literal["y", "z"] | None = None
    runs: int = 0
    message: str | None = None
    control: ControlReport | None = Field(default=None, description="the simulated control input (docs/theory.md)")
    consensus: ConsensusReport | None = Field(default=None, description="the disagreement over all agents")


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


Assurance = Literal["proven", "conditions-and-simulation"]
"""The level of a PASS: proven on [0, T] for the initial state, or conditions, F1 and simulations."""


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
    allow_f1_warning: bool = Field(
        default=False, description="checked with --allow-f1-warning: F1 failing after t = 0 or undecided "
        "is a warning, not a failure (the default fails closed unless a proof covers F1's window)")
    proof: dict[str, Any] | None = Field(
        default=None, description="with check --prove: the prover's block (status, horizon, margins, ...), "
        "or status 'unavailable' with the reason")
    assurance: Assurance | None = Field(
        default=None, description="the level of a PASS (null unless verdict is pass): 'proven' on "
        "[0, proof.horizon] for the initial state, or 'conditions-and-simulation' (C0-C5, A2, A3 at "
        "t = 0, F1 and the validation simulation; no proof)")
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
        from ._display import View, render

        return render(View.CHECK_REPORT_HTML, self)
