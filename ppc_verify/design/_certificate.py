"""The ``certificate`` block of a design file: how synthesized gains were obtained and verified.

A light module (no cvxpy): the design model imports it. Exact numbers are stored as strings
(``"147/100"``); the floats beside them are for reading only.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Annotated, Any, Literal, get_args

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from .._numbers import finite_float, format_exact, parse_exact
from ._gain_names import GainName

__all__ = ["OBJECTIVES", "AttemptRecord", "CertificateRecord", "Method", "Objective", "Outcome"]

Objective = Literal["balanced", "max-margin", "min-phi", "repair"]
"""What the synthesis optimises (see docs/synthesis.md)."""
OBJECTIVES: tuple[Objective, ...] = get_args(Objective)
Outcome = Literal["certified", "infeasible", "failed"]
"""``certified`` (C0–C5 hold exactly), ``infeasible`` (proven) or ``failed`` (neither)."""
Method = Literal["solver", "witness", "unchanged"]
"""How certified gains were found: rounded solver point, constructive witness, or kept as given."""


def _exact_string(value: Any) -> str:
    """Any exact number (Fraction, int, ``"p/q"``, decimal string) → its canonical ``"p/q"``."""
    return format_exact(parse_exact(value))


def _float(value: Any) -> Any:
    # the design loader reads JSON decimals as Fractions; these fields are informative floats
    if isinstance(value, bool):
        raise ValueError("expected a number, got a boolean")
    if isinstance(value, Fraction):
        result = finite_float(value)
        if result is None:
            raise ValueError("number is outside the range of a float")
        return result
    return value


ExactString = Annotated[
    str,
    BeforeValidator(_exact_string),
    Field(description='an exact number as a string: "p/q", or "p" when integral'),
]
InfoFloat = Annotated[float, BeforeValidator(_float)]
Text = Annotated[str, Field(max_length=2000)]


class _Record(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)


class AlphaUsed(_Record):
    """The ᾱ values the synthesis used: certified upper bounds of the suprema."""

    y: ExactString
    z: ExactString


class AttemptRecord(_Record):
    """One candidate the synthesis tried (see docs/synthesis.md, 'When the validation fails')."""

    objective: Objective
    box: Annotated[list[ExactString], Field(min_length=2, max_length=2)] | None = Field(
        None, description="default bounds of the free gains (balanced), [lo, hi]"
    )
    margin: ExactString | None = Field(None, description="the margin asked for (min-phi, repair)")
    outcome: Outcome
    achieved_margin: ExactString | None = None
    validation: Annotated[str, Field(max_length=100)] | None = Field(
        None, description="the validation simulation's status (null: not run)"
    )
    message: Text = ""


class CertificateRecord(_Record):
    """How the gains of a design were synthesized, and their exact verification (C0–C5)."""

    objective: Objective
    objective_value: ExactString = Field(
        description="margin (balanced, max-margin), phi (min-phi) or the largest ratio change (repair)"
    )
    margin: ExactString = Field(
        description="min over C1..C5 of 1/(left side), each condition written as 'left side < 1'; "
        "> 1 means every condition holds"
    )
    margin_value: InfoFloat
    method: Method = "solver"
    solver: Annotated[str, Field(max_length=100)]
    status: Annotated[str, Field(max_length=100)]
    solve_time_s: Annotated[float, Field(ge=0), BeforeValidator(_float)] | None = Field(
        None, description="not written by synthesize -o (a written design is byte-reproducible: the "
        "time is in the printed and JSON result); accepted in files written before"
    )
    alpha_bar: AlphaUsed
    conditions: Annotated[
        dict[Annotated[str, Field(pattern=r"^C[0-5]$")], Text], Field(max_length=6)
    ] = Field(description="condition id -> exact slack, as check reports it")
    fixed: Annotated[list[GainName], Field(max_length=12)] = Field(default_factory=list)
    bounds: Annotated[
        dict[GainName, Annotated[list[ExactString], Field(min_length=2, max_length=2)]],
        Field(max_length=12),
    ] = Field(default_factory=dict, description="bounds given by the user: name -> [lo, hi]")
    notes: Annotated[list[Text], Field(max_length=50)] = Field(default_factory=list)
    validation: dict[str, Any] | None = Field(
        None, description="the validation simulation's outcome, when it was run"
    )
    attempts: Annotated[list[AttemptRecord], Field(max_length=20)] = Field(
        default_factory=list, description="the candidates tried, in order, when validation was run"
    )
    compatibility: Literal["holds", "fails", "undecided"] | None = Field(
        default=None,
        description="F1, funnel compatibility (beyond the paper): it depends only on the performance "
        "functions, so gains cannot repair it; 'fails' means the certificate is not a guarantee",
    )
    funnel_rates: Annotated[dict[Annotated[str, Field(max_length=200)], ExactString], Field(max_length=100)] = Field(
        default_factory=dict, description="rates chosen by synthesize --funnel-rates: JSON path -> rate"
    )
    ppc_verify_version: Annotated[str, Field(max_length=100)]

    def _repr_html_(self) -> str:
        """Jupyter display: objective, margin and the slacks of the certificate block."""
        from .._display import View, render

        return render(View.CERTIFICATE_HTML, self)
