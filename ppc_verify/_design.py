"""The design file (SPEC §3) as pydantic models, with exact numbers and JSON-path errors."""

from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PlainSerializer,
    PlainValidator,
    StrictBool,
    StrictInt,
    Tag,
    ValidationError,
    WithJsonSchema,
    model_validator,
)

from ._certificate import CertificateRecord
from ._errors import InputError, Problem, key_path, shown_name
from ._formats import read_design_file
from ._jsonload import MAX_EXPRESSION_LENGTH, MAX_FILE_BYTES
from ._numbers import exact_to_json, format_exact, parse_exact
from ._pydata import plain_data

__all__ = [
    "Design",
    "design_from_data",
    "ExponentialPerformance",
    "ExpressionPerformance",
    "GAIN_NAMES",
    "load_design",
    "validation_problems",
]

_NUMBER_SCHEMA = {
    "anyOf": [
        {"type": "number"},
        {
            "type": "string",
            "pattern": r"^\s*[+-]?(\d+\s*/\s*[+-]?\d+|(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?)\s*$",
        },
    ],
    "description": 'An exact number: a JSON number means the decimal written; "p/q" is a rational.',
}

Exact = Annotated[
    Fraction,
    PlainValidator(parse_exact),
    PlainSerializer(exact_to_json, when_used="json"),
    WithJsonSchema(_NUMBER_SCHEMA),
]
"""A number read exactly (see :func:`ppc_verify._numbers.parse_exact`)."""

MAX_AGENTS = 1_000_000
MAX_EDGES = 5_000_000
MAX_NAME = 200

_STRICT = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class _Model(BaseModel):
    model_config = _STRICT


def _positive(name: str, value: Fraction) -> Fraction:
    if value <= 0:
        raise ValueError(f"{name} must be > 0, got {format_exact(value)}")
    return value


class ExponentialPerformance(_Model):
    """The paper's family ρ(t) = (ρ0 − ρ∞) e^{−rate·t} + ρ∞."""

    family: Literal["exponential"]
    rho0: Exact
    rho_inf: Exact
    rate: Exact

    def describe(self) -> str:
        r0, ri, g = (format_exact(v) for v in (self.rho0, self.rho_inf, self.rate))
        return f"({r0} - {ri})*exp(-{g}*t) + {ri}"


class ExpressionPerformance(_Model):
    """Any allow-listed expression in ``t`` (parsed safely, never evaluated as Python)."""

    expr: Annotated[str, Field(max_length=MAX_EXPRESSION_LENGTH)]

    def describe(self) -> str:
        return self.expr


def _performance_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        if "family" in value:
            return "exponential-family"
        if "expr" in value:
            return "expression"
        return None
    if isinstance(value, ExponentialPerformance):
        return "exponential-family"
    if isinstance(value, ExpressionPerformance):
        return "expression"
    return None


Performance = Annotated[
    Annotated[ExponentialPerformance, Tag("exponential-family")]
    | Annotated[ExpressionPerformance, Tag("expression")],
    Discriminator(
        _performance_tag,
        custom_error_type="performance",
        custom_error_message=(
            'expected {"family": "exponential", "rho0", "rho_inf", "rate"} or {"expr": "..."}'
        ),
    ),
]


class EdgePerformance(_Model):
    """Per-edge override: either funnel, or both."""

    y: Performance | None = None
    z: Performance | None = None


class PerformanceSpec(_Model):
    y: Performance
    z: Performance
    edges: dict[str, EdgePerformance] = Field(default_factory=dict)


class SequenceSwitching(_Model):
    """Each graph of ``sequence`` in turn for ``dwell_time``; ``repeat`` cycles the sequence."""

    sequence: Annotated[list[Annotated[str, Field(max_length=MAX_NAME)]], Field(min_length=1)]
    dwell_time: Exact
    repeat: StrictBool = True


class ScheduleEntry(_Model):
    at: Exact
    graph: Annotated[str, Field(max_length=MAX_NAME)]


class ScheduleSwitching(_Model):
    """Graphs switched in at given instants; with ``period`` the schedule repeats."""

    schedule: Annotated[list[ScheduleEntry], Field(min_length=1, max_length=100_000)]
    period: Exact | None = None


def _switching_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        if "sequence" in value:
            return "sequence-switching"
        if "schedule" in value:
            return "schedule-switching"
        return None
    if isinstance(value, SequenceSwitching):
        return "sequence-switching"
    if isinstance(value, ScheduleSwitching):
        return "schedule-switching"
    return None


Switching = Annotated[
    Annotated[SequenceSwitching, Tag("sequence-switching")]
    | Annotated[ScheduleSwitching, Tag("schedule-switching")],
    Discriminator(
        _switching_tag,
        custom_error_type="switching",
        custom_error_message=(
            'expected {"sequence": [...], "dwell_time": τ, "repeat": bool} '
            'or {"schedule": [{"at": 0, "graph": "G1"}, ...], "period": P | null}'
        ),
    ),
]

GAIN_NAMES = ("h1", "h2", "h3", "h4", "h5", "h6", "a1", "a2", "a3", "a4", "a5", "phi")
REQUIRED_GAINS = ("h1", "h2", "h3", "h4", "h5", "h6", "a2", "a4", "phi")
"""Gains Theorem 1 needs; ``a1``, ``a3``, ``a5`` are optional (they enter no condition)."""


class Gains(_Model):
    """The gains of Theorem 1; any subset may be given (``check`` needs the required ones)."""

    h1: Exact | None = None
    h2: Exact | None = None
    h3: Exact | None = None
    h4: Exact | None = None
    h5: Exact | None = None
    h6: Exact | None = None
    a1: Exact | None = None
    a2: Exact | None = None
    a3: Exact | None = None
    a4: Exact | None = None
    a5: Exact | None = None
    phi: Exact | None = None

    def given(self) -> dict[str, Fraction]:
        """The gains that are set, by name."""
        return {n: v for n in GAIN_NAMES if (v := getattr(self, n)) is not None}


class AlphaBarClaim(_Model):
    """The designer's claimed bounds ᾱ_y, ᾱ_z; each must be ≥ the true supremum."""

    y: Exact | None = None
    z: Exact | None = None


def _coordinate(value: Any) -> Fraction | tuple[Fraction, ...]:
    """One agent's state: a number, or a list of numbers when ``dimension > 1`` (a 1-D numpy
    array is a list of its elements)."""
    if getattr(value, "ndim", None) == 1:
        value = list(value)
    if isinstance(value, list | tuple):
        if len(value) > 64:
            raise ValueError(f"a list of {len(value)} coordinates is longer than any dimension")
        out = []
        for k, item in enumerate(value):
            try:
                out.append(parse_exact(item))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"coordinate [{k}]: {exc}") from None
        return tuple(out)
    return parse_exact(value)


Coordinate = Annotated[
    Fraction | tuple[Fraction, ...],
    PlainValidator(_coordinate),
    PlainSerializer(
        lambda v: [exact_to_json(c) for c in v] if isinstance(v, tuple) else exact_to_json(v),
        when_used="json",
    ),
    WithJsonSchema({"anyOf": [_NUMBER_SCHEMA, {"type": "array", "items": _NUMBER_SCHEMA}]}),
]
Coordinates = Annotated[list[Coordinate], Field(max_length=MAX_AGENTS)]


class InitialState(_Model):
    x: Coordinates
    v: Coordinates


DEFAULT_HORIZON = Fraction(5)
DEFAULT_SAMPLES = 8


class SimulationSettings(_Model):
    """Settings of the validation simulation (SPEC §3)."""

    horizon: Exact = DEFAULT_HORIZON
    samples: Annotated[StrictInt, Field(ge=1, le=1000)] = DEFAULT_SAMPLES
    seed: Annotated[StrictInt, Field(ge=0, le=2**63 - 1)] = 0
    # integrator settings (ppc_verify._simulation): tolerances, scipy method, work budget
    rtol: Exact = Fraction(1, 10**8)
    atol: Exact = Fraction(1, 10**10)
    method: Literal["auto", "LSODA", "BDF", "Radau", "RK45", "RK23", "DOP853"] = "auto"
    max_steps: Annotated[StrictInt, Field(ge=1, le=10**9)] = 200_000
    wall_time: Exact = Fraction(120)
    """Seconds for the whole validation (all runs)."""

    @model_validator(mode="after")
    def _positive_settings(self) -> SimulationSettings:
        for name in ("rtol", "atol", "wall_time"):
            if getattr(self, name) <= 0:
                raise ValueError(f"simulation.{name} must be > 0")
        if self.rtol >= 1:
            raise ValueError("simulation.rtol must be < 1")
        return self


Edge = Annotated[list[StrictInt], Field(min_length=2, max_length=2)]


class Design(_Model):
    """A design file, schema version 1 (SPEC §3). Numbers are exact Fractions."""

    schema_: Annotated[str | None, Field(alias="$schema", max_length=2000)] = None
    schema_version: Literal[1]
    name: Annotated[str, Field(max_length=MAX_NAME)] = ""
    description: Annotated[str, Field(max_length=10_000)] = ""
    agents: Annotated[StrictInt, Field(ge=1, le=MAX_AGENTS)]
    dimension: Annotated[StrictInt, Field(ge=1, le=64)] = 1
    graphs: dict[Annotated[str, Field(max_length=MAX_NAME)], list[Edge]]
    switching: Switching
    performance: PerformanceSpec
    jacobian: Literal["paper", "chain-rule"] = "paper"
    gains: Gains = Field(default_factory=Gains)
    alpha_bar: AlphaBarClaim | None = None
    initial_state: InitialState | None = None
    simulation: SimulationSettings = Field(default_factory=SimulationSettings)
    certificate: CertificateRecord | None = None

    @model_validator(mode="before")
    @classmethod
    def _plain(cls, data: Any) -> Any:
        # numpy integers and arrays anywhere (agents, edges, seed): the public model_validate
        # takes what design_from_data takes (see docs/api.md, "Numbers from Python and numpy")
        return plain_data(data)

    @model_validator(mode="after")
    def _consistent(self) -> Design:
        problems = semantic_problems(self)
        if problems:
            raise _Inconsistent(problems)
        return self


class _Inconsistent(ValueError):
    """The cross-field problems of a design, carried as objects through pydantic (which keeps
    the exception in the error's context): never joined into a string and split again, since a
    graph name may hold any character, a newline included."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = problems
        super().__init__("design is inconsistent: " + "; ".join(str(p) for p in problems))


_EDGE_KEY = re.compile(r"\s*(\d{1,7})\s*-\s*(\d{1,7})\s*")


def parse_edge_key(key: str) -> frozenset[int] | None:
    """``"1-2"`` → {1, 2} (unordered), or None if the key is not of that form."""
    match = _EDGE_KEY.fullmatch(key)
    return frozenset((int(match.group(1)), int(match.group(2)))) if match else None


def semantic_problems(design: Design) -> list[Problem]:
    """Cross-field checks the schema cannot express, each with its JSON path."""
    problems: list[Problem] = []
    n = design.agents
    all_edges: set[frozenset[int]] = set()
    total = 0
    for name, edges in design.graphs.items():
        seen: dict[frozenset[int], int] = {}
        total += len(edges)
        for k, (i, j) in enumerate(edges):
            path = f"{key_path('graphs', name)}[{k}]"
            bad = [node for node in (i, j) if not 1 <= node <= n]
            if bad:
                problems.append(Problem(path, f"node {bad[0]} is outside 1..{n}"))
                continue
            if i == j:
                problems.append(Problem(path, f"self-loop [{i}, {j}] is not allowed"))
                continue
            key = frozenset((i, j))
            if key in seen:
                problems.append(
                    Problem(path, f"duplicate edge [{i}, {j}] (same as {key_path('graphs', name)}[{seen[key]}])")
                )
                continue
            seen[key] = k
            all_edges.add(key)
    if total > MAX_EDGES:
        problems.append(Problem("graphs", f"{total} edges in all, over the limit of {MAX_EDGES}"))
    problems += _switching_problems(design)
    problems += _performance_problems(design, all_edges)
    problems += _initial_state_problems(design)
    if design.simulation.horizon <= 0:
        problems.append(Problem("simulation.horizon", "must be > 0"))
    return problems


def _switching_problems(design: Design) -> list[Problem]:
    problems: list[Problem] = []
    sw = design.switching
    known = ", ".join(shown_name(g) for g in sorted(design.graphs)) or "(none)"
    if isinstance(sw, SequenceSwitching):
        for k, g in enumerate(sw.sequence):
            if g not in design.graphs:
                problems.append(Problem(f"switching.sequence[{k}]", f"unknown graph {g!r} (known: {known})"))
        if sw.dwell_time <= 0:
            problems.append(Problem("switching.dwell_time", "must be > 0"))
        return problems
    previous: Fraction | None = None
    for k, entry in enumerate(sw.schedule):
        path = f"switching.schedule[{k}]"
        if entry.graph not in design.graphs:
            problems.append(Problem(f"{path}.graph", f"unknown graph {entry.graph!r} (known: {known})"))
        if k == 0 and entry.at != 0:
            problems.append(Problem(f"{path}.at", "the schedule must start at 0"))
        if previous is not None and entry.at <= previous:
            problems.append(
                Problem(f"{path}.at", f"must be greater than the previous instant {format_exact(previous)}")
            )
        previous = entry.at
    if sw.period is not None and previous is not None and sw.period <= previous:
        problems.append(
            Problem("switching.period", f"must be greater than the last instant {format_exact(previous)}")
        )
    return problems


def _performance_problems(design: Design, all_edges: set[frozenset[int]]) -> list[Problem]:
    problems: list[Problem] = []
    seen: dict[frozenset[int], str] = {}
    for key, override in design.performance.edges.items():
        path = f"performance.edges.{key}"
        pair = parse_edge_key(key)
        if pair is None or len(pair) != 2:
            problems.append(Problem(path, 'edge keys are written "i-j" with two different agents'))
            continue
        if pair not in all_edges:
            problems.append(Problem(path, "this edge is in no graph (a typo?)"))
        if pair in seen:
            problems.append(Problem(path, f"the same edge as performance.edges.{seen[pair]}"))
        seen[pair] = key
        if override.y is None and override.z is None:
            problems.append(Problem(path, "give y, z or both"))
    return problems


def _initial_state_problems(design: Design) -> list[Problem]:
    state = design.initial_state
    if state is None:
        return []
    problems: list[Problem] = []
    n, dim = design.agents, design.dimension
    for label, values in (("x", state.x), ("v", state.v)):
        path = f"initial_state.{label}"
        if len(values) != n:
            problems.append(Problem(path, f"has {len(values)} entries, expected agents = {n}"))
            continue
        for k, item in enumerate(values):
            if isinstance(item, tuple):
                if len(item) != dim:
                    problems.append(Problem(f"{path}[{k}]", f"has {len(item)} coordinates, expected dimension = {dim}"))
            elif dim != 1:
                problems.append(Problem(f"{path}[{k}]", f"expected a list of {dim} numbers (dimension = {dim})"))
    return problems


_UNION_TAGS = frozenset(
    {"exponential-family", "expression", "sequence-switching", "schedule-switching"}
)
_VALIDATOR_PARTS = re.compile(r"(function-\w+|list|tuple|union|nullable|lax-or-strict)\[.*\]|int|str|float|bool")


def _is_internal(part: int | str) -> bool:
    """Parts of a pydantic error location that name a union member or validator, not a key."""
    return isinstance(part, str) and (part in _UNION_TAGS or _VALIDATOR_PARTS.fullmatch(part) is not None)


def _format_loc(loc: tuple[int | str, ...]) -> str:
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path = key_path(path, part) if path or not part.isidentifier() else part
    return path


def validation_problems(error: ValidationError) -> list[Problem]:
    """Turn a pydantic ValidationError into problems with user-facing JSON paths."""
    problems: list[Problem] = []
    for item in error.errors(include_url=False):
        cause = item.get("ctx", {}).get("error")
        if isinstance(cause, _Inconsistent):
            problems.extend(cause.problems)
            continue
        message = item["msg"]
        if message.startswith("Value error, "):
            message = message[len("Value error, "):]
        loc = tuple(p for p in item["loc"] if not _is_internal(p))
        path = _format_loc(loc)
        if item["type"] == "extra_forbidden":
            message = "unknown key (not in schema_version 1)"
        elif item["type"] == "missing":
            message = "required key is missing"
        problems.append(Problem(path, message))
    return problems


def design_from_data(data: Any) -> Design:
    """Validate parsed JSON (or Python data: numpy numbers and arrays are accepted, see
    :mod:`ppc_verify._pydata`) into a Design; every problem becomes an :class:`InputError`."""
    if not isinstance(data, dict):
        raise InputError("a design file must be a JSON object")
    try:
        return Design.model_validate(plain_data(data))
    except ValidationError as exc:
        raise InputError(validation_problems(exc)) from None
    except RecursionError:
        raise InputError("design is nested too deeply") from None


def declared_name(data: Any) -> str:
    """The ``name`` a parsed design file declares, when it is a usable one, even if the rest of
    the file is invalid (so that an error report can say which design it is)."""
    name = data.get("name") if isinstance(data, dict) else None
    if not isinstance(name, str) or len(name) > MAX_NAME:
        return ""
    try:
        name.encode("utf-8")   # a lone surrogate is refused by the schema: not a usable name
    except UnicodeEncodeError:
        return ""
    return name


def load_design(path: str | Path, *, max_bytes: int = MAX_FILE_BYTES) -> Design:
    """Read a design file: JSON, or YAML (``.yaml``/``.yml``) or TOML (``.toml``) with the same
    schema (see docs/design-format.md). Raises :class:`InputError` naming each JSON path."""
    return design_from_data(read_design_file(path, max_bytes=max_bytes))
