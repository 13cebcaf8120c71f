"""The check report (SPEC §4) as pydantic models: what ``check --format json`` prints."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "AlphaReport",
    "AssumptionA2",
    "AssumptionA3",
    "CheckReport",
    "ConditionReport",
    "ErrorReport",
    "FalsificationReport",
    "SimulationReport",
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
    functions: int = Field(1, description="number of distinct performance functions (edges)")


class ConditionReport(_Out):
    id: str
    text: str
    slack: str | None = Field(description="exact slack (left minus right side) as a string")
    slack_value: float | None = None
    holds: bool
    exact: bool = True
    message: str | None = None
    suggestion: str | None = None


class AssumptionA2(_Out):
    holds: bool
    nu: str | None
    nu_shortest: str | None = None
    dwell_time: str | None
    periodic: bool
    reason: str | None = None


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


class CheckReport(_Out):
    """The verdict on one design file."""

    file: str | None = None
    name: str = ""
    verdict: Literal["pass", "fail", "error"]
    alpha_bar: dict[Literal["y", "z"], AlphaReport] | None = None
    conditions: list[ConditionReport] = Field(default_factory=list)
    assumptions: Assumptions | None = None
    simulation: SimulationReport = Field(default_factory=lambda: SimulationReport(status="skipped"))
    falsification: FalsificationReport | None = Field(default=None, description="with check --falsify SECONDS")
    failures: list[str] = Field(default_factory=list, description="one line per failed item")
    errors: list[ErrorReport] = Field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"
