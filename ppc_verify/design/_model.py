"""The design file (docs/design-format.md) as pydantic models, with exact numbers and JSON-path errors."""

from __future__ import annotations

import re
from collections.abc import Collection, Mapping
from fractions import Fraction
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PlainSerializer,
    PlainValidator,
    PrivateAttr,
    StrictBool,
    StrictInt,
    Tag,
    ValidationError,
    ValidationInfo,
    WithJsonSchema,
    model_validator,
)

from .._errors import InputError, Problem, key_path, shown_name
from ..synthesis._certificate import CertificateRecord
from ._fields import NUMBER_SCHEMA, Exact
from ._formats import read_design_file
from ._gain_names import GAIN_NAMES
from ._graphs import GRAPH_TAGS, EdgeFile, GraphSpec, edge_array, edge_problems, union_keys
from ._initial import StateValues, read_state_file, state_from_arrays, state_from_rows
from ._jsonload import MAX_EXPRESSION_LENGTH, MAX_FILE_BYTES
from ._limits import MAX_AGENTS, MAX_EDGES, MAX_NAME
from ._numbers import exact_to_json, format_exact, parse_exact
from ._pydata import plain_data

__all__ = [
    "Design",
    "design_from_data",
    "ExponentialPerformance",
    "ExpressionPerformance",
    "load_design",
    "validation_problems",
]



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
    WithJsonSchema({"anyOf": [NUMBER_SCHEMA, {"type": "array", "items": NUMBER_SCHEMA}]}),
]
Coordinates = Annotated[list[Coordinate], Field(max_length=MAX_AGENTS)]


class StateFile(_Model):
    """Values in a file next to the design: ``.npy`` (shape (N,) or (N, d)) or ``.csv`` (N rows)."""

    file: Annotated[str, Field(max_length=1000)]


def _column_tag(value: Any) -> str | None:
    if isinstance(value, dict | StateFile):
        return "file"
    return "list" if isinstance(value, list | tuple | np.ndarray) else None


StateColumn = Annotated[
    Annotated[Coordinates, Tag("list")] | Annotated[StateFile, Tag("file")],
    Discriminator(_column_tag, custom_error_type="state",
                  custom_error_message='expected a list of numbers or {"file": "x.npy"}'),
]


class InitialState(_Model):
    """Positions and velocities: lists of exact numbers, or files."""

    x: StateColumn
    v: StateColumn


class StateSample(_Model):
    seed: Annotated[StrictInt, Field(ge=0, le=2**63 - 1)] = 0


class SampledInitialState(_Model):
    """One initial state drawn inside the funnels by the validation sampler, with this seed."""

    sample: StateSample


def _state_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        return "sampled" if "sample" in value else "given"
    if isinstance(value, SampledInitialState):
        return "sampled"
    return "given" if isinstance(value, InitialState) else None


InitialStateSpec = Annotated[
    Annotated[InitialState, Tag("given")] | Annotated[SampledInitialState, Tag("sampled")],
    Discriminator(_state_tag, custom_error_type="initial_state",
                  custom_error_message='expected {"x": [...], "v": [...]} or {"sample": {"seed": 0}}'),
]


DEFAULT_HORIZON = Fraction(5)
DEFAULT_SAMPLES = 8


class SimulationSettings(_Model):
    """Settings of the validation simulation (docs/design-format.md)."""

    horizon: Exact = DEFAULT_HORIZON
    samples: Annotated[StrictInt, Field(ge=1, le=1000)] = DEFAULT_SAMPLES
    seed: Annotated[StrictInt, Field(ge=0, le=2**63 - 1)] = 0
    # integrator settings (ppc_verify.simulation._simulation): tolerances, scipy method, work budget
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


class _Derived(dict[str, Any]):
    """Arrays derived from a design's fields (edge arrays, the initial state): equal for equal
    designs, so they take no part in comparing designs."""

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Derived)

    __hash__ = None


class Design(_Model):
    """A design file, schema version 1 (docs/design-format.md). Numbers are exact Fractions."""

    schema_: Annotated[str | None, Field(alias="$schema", max_length=2000)] = None
    schema_version: Literal[1]
    name: Annotated[str, Field(max_length=MAX_NAME)] = ""
    description: Annotated[str, Field(max_length=10_000)] = ""
    agents: Annotated[StrictInt, Field(ge=1, le=MAX_AGENTS)]
    dimension: Annotated[StrictInt, Field(ge=1, le=64)] = 1
    graphs: dict[Annotated[str, Field(max_length=MAX_NAME)], GraphSpec]
    switching: Switching
    performance: PerformanceSpec
    jacobian: Literal["paper", "chain-rule"] = "paper"
    gains: Gains = Field(default_factory=Gains)
    alpha_bar: AlphaBarClaim | None = None
    initial_state: InitialStateSpec | None = None
    simulation: SimulationSettings = Field(default_factory=SimulationSettings)
    certificate: CertificateRecord | None = None
    _resolved: _Derived = PrivateAttr(default_factory=lambda: _Derived())

    @model_validator(mode="before")
    @classmethod
    def _plain(cls, data: Any) -> Any:
        # numpy integers and arrays anywhere (agents, edges, seed): the public model_validate
        # takes what design_from_data takes (see docs/api.md, "Numbers from Python and numpy")
        return plain_data(data)

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> Design:
        base = (info.context or {}).get("base_dir") if info is not None else None
        self._resolved["base_dir"] = None if base is None else Path(base)
        problems = _resolve(self, self._resolved["base_dir"])
        problems = problems or semantic_problems(self)
        if problems:
            raise _Inconsistent(problems)
        return self

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Design:
        """A copy with ``update`` applied; the derived arrays (edges, initial state) follow the
        updated fields (pydantic's copy would share the original's)."""
        copy = super().model_copy(update=update, deep=deep)
        if update and {"graphs", "initial_state", "agents", "dimension"} & set(update):
            base = self._resolved.get("base_dir")
            copy._resolved = _Derived(base_dir=base)
            if "graphs" in update:
                problems = _resolve(copy, base)
            else:
                copy._resolved["graphs"] = self._resolved["graphs"]
                state = copy.initial_state
                problems = _read_state(copy, state, base) if isinstance(state, InitialState) else []
            if problems:
                raise InputError(problems)
        return copy

    def graph_edges(self, name: str) -> np.ndarray:
        """Edges of graph ``name`` as an int64 array (M, 2), 1-based, as written (read-only)."""
        edges: np.ndarray = self._resolved["graphs"][name]
        return edges

    def union_edges(self, names: Collection[str] | None = None) -> np.ndarray:
        """Every edge of every graph (of the graphs ``names`` when given), concatenated in graph
        order (duplicates across graphs kept)."""
        parts = [self.graph_edges(name) for name in self.graphs if names is None or name in names]
        return np.concatenate(parts) if parts else np.zeros((0, 2), dtype=np.int64)

    def initial_values(self) -> StateValues | None:
        """The initial state as arrays with a way back to its exact numbers (None: none given);
        a ``{"sample": …}`` state is drawn here, once."""
        if self.initial_state is None:
            return None
        if "state" not in self._resolved:
            from ..simulation._sampling import sample_initial_states

            assert isinstance(self.initial_state, SampledInitialState)
            (x, v), = sample_initial_states(self, 1, self.initial_state.sample.seed)
            self._resolved["state"] = state_from_arrays(x, v)
        state: StateValues = self._resolved["state"]
        return state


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


def _resolve(design: Design, base_dir: Path | None) -> list[Problem]:
    """Build every graph's edge array and read the initial-state files (problems by path)."""
    problems: list[Problem] = []
    resolved: dict[str, np.ndarray] = {}
    total = 0
    for name, spec in design.graphs.items():
        try:
            edges = edge_array(spec, base_dir, key_path("graphs", name))
        except InputError as exc:
            problems += exc.problems
            continue
        edges.setflags(write=False)
        resolved[name] = edges
        total += len(edges)
        if total > MAX_EDGES:
            return [*problems, Problem("graphs", f"over {MAX_EDGES} edges in all, the limit")]
    design._resolved["graphs"] = resolved
    if isinstance(design.initial_state, InitialState) and not problems:
        problems += _read_state(design, design.initial_state, base_dir)
    return problems


def _read_state(design: Design, state: InitialState, base_dir: Path | None) -> list[Problem]:
    n, d = design.agents, design.dimension
    columns = []
    rounded = False
    for label, column in (("x", state.x), ("v", state.v)):
        path = f"initial_state.{label}"
        if isinstance(column, StateFile):
            try:
                array, exact, is_rounded = read_state_file(column.file, base_dir, f"{path}.file", n, d)
            except InputError as exc:
                return exc.problems
            rounded = rounded or is_rounded
        else:
            problems = _column_problems(column, path, n, d)
            if problems:
                return problems
            array, exact = state_from_rows([c if isinstance(c, tuple) else (c,) for c in column], d)
            rounded = True
        array.setflags(write=False)
        columns.append((array, exact))
    design._resolved["state"] = StateValues(columns[0][0], columns[1][0], columns[0][1], columns[1][1], rounded)
    return []


def semantic_problems(design: Design) -> list[Problem]:
    """Cross-field checks the schema cannot express, each with its JSON path."""
    problems: list[Problem] = []
    n = design.agents
    for name, spec in design.graphs.items():
        size = None if isinstance(spec, list | EdgeFile) else spec.nodes()
        if size is not None and size > n:
            problems.append(
                Problem(key_path("graphs", name), f"the generated graph has {size} nodes, more than agents = {n}")
            )
            continue
        problems += edge_problems(name, design.graph_edges(name), n, isinstance(spec, list))
    problems += _switching_problems(design)
    if design.performance.edges:
        problems += _performance_problems(design, np.sort(union_keys(design.union_edges(), n)))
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


def _performance_problems(design: Design, all_keys: np.ndarray) -> list[Problem]:
    problems: list[Problem] = []
    seen: dict[frozenset[int], str] = {}
    for key, override in design.performance.edges.items():
        path = f"performance.edges.{key}"
        pair = parse_edge_key(key)
        if pair is None or len(pair) != 2:
            problems.append(Problem(path, 'edge keys are written "i-j" with two different agents'))
            continue
        lo, hi = sorted(pair)
        code = lo * (design.agents + 1) + hi
        at = int(np.searchsorted(all_keys, code))
        if max(pair) > design.agents or at >= len(all_keys) or all_keys[at] != code:
            problems.append(Problem(path, "this edge is in no graph (a typo?)"))
        if pair in seen:
            problems.append(Problem(path, f"the same edge as performance.edges.{seen[pair]}"))
        seen[pair] = key
        if override.y is None and override.z is None:
            problems.append(Problem(path, "give y, z or both"))
    return problems


def _column_problems(values: list[Any], path: str, n: int, dim: int) -> list[Problem]:
    if len(values) != n:
        return [Problem(path, f"has {len(values)} entries, expected agents = {n}")]
    problems: list[Problem] = []
    for k, item in enumerate(values):
        if isinstance(item, tuple):
            if len(item) != dim:
                problems.append(Problem(f"{path}[{k}]", f"has {len(item)} coordinates, expected dimension = {dim}"))
        elif dim != 1:
            problems.append(Problem(f"{path}[{k}]", f"expected a list of {dim} numbers (dimension = {dim})"))
    return problems


_UNION_TAGS = frozenset(
    {"exponential-family", "expression", "sequence-switching", "schedule-switching",
     "list", "file", "given", "sampled", *GRAPH_TAGS}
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


def design_from_data(data: Any, *, base_dir: str | Path | None = None) -> Design:
    """Validate parsed JSON (or Python data: numpy numbers and arrays are accepted, see
    :mod:`ppc_verify.design._pydata`) into a Design; every problem becomes an :class:`InputError`.

    ``base_dir``: the directory ``{"file": …}`` references are resolved in (and confined to);
    without it a design with file references is refused."""
    if not isinstance(data, dict):
        raise InputError("a design file must be a JSON object")
    try:
        return Design.model_validate(plain_data(data), context={"base_dir": base_dir})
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
    path = Path(path)
    return design_from_data(read_design_file(path, max_bytes=max_bytes), base_dir=path.parent)
