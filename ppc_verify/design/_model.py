"""The design file (docs/design-format.md): the root model `Design`, and reading it.

The parts live beside it, one concern each: ``_performance_models`` (the families of ρ),
``_switching`` (the switching signal), ``_graphs`` (the graphs), ``_settings`` (gains, claimed
ᾱ, simulation settings), ``_state_models`` (the initial state), ``_consistency`` (cross-field
checks and the derived arrays) and ``_validation_errors`` (pydantic errors as JSON paths).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import (
    Field,
    PrivateAttr,
    StrictInt,
    ValidationError,
    ValidationInfo,
    model_validator,
)

from .._errors import InputError
from .._limits import MAX_AGENTS, MAX_DIMENSION, MAX_FILE_BYTES, MAX_NAME
from ._certificate import CertificateRecord
from ._consistency import read_initial_state, resolve_arrays, semantic_problems
from ._fields import StrictModel
from ._formats import read_design_file
from ._graphs import GraphSpec
from ._initial import StateValues, state_from_arrays
from ._performance_models import PerformanceSpec
from ._pydata import plain_data
from ._settings import AlphaBarClaim, ControlLimits, Gains, SimulationSettings
from ._state_models import InitialState, InitialStateSpec, SampledInitialState
from ._switching import Switching
from ._transformations import TransformationSpec
from ._validation_errors import Inconsistent, validation_problems

if TYPE_CHECKING:
    import numpy as np

__all__ = ["Design", "declared_name", "design_from_data", "load_design"]


class _Derived(dict[str, Any]):
    """Arrays derived from a design's fields (edge arrays, the initial state): equal for equal
    designs, so they take no part in comparing designs."""

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Derived)

    __hash__ = None


class Design(StrictModel):
    """A design file, schema version 1 (docs/design-format.md). Numbers are exact Fractions."""

    schema_: Annotated[str | None, Field(alias="$schema", max_length=2000)] = None
    schema_version: Literal[1]
    name: Annotated[str, Field(max_length=MAX_NAME)] = ""
    description: Annotated[str, Field(max_length=10_000)] = ""
    agents: Annotated[StrictInt, Field(ge=1, le=MAX_AGENTS)]
    dimension: Annotated[StrictInt, Field(ge=1, le=MAX_DIMENSION)] = 1
    graphs: dict[Annotated[str, Field(max_length=MAX_NAME)], GraphSpec]
    switching: Switching
    performance: PerformanceSpec
    jacobian: Literal["paper", "chain-rule"] = "paper"
    transformation: TransformationSpec = Field(default_factory=TransformationSpec)
    gains: Gains = Field(default_factory=Gains)
    alpha_bar: AlphaBarClaim | None = None
    initial_state: InitialStateSpec | None = None
    simulation: SimulationSettings = Field(default_factory=SimulationSettings)
    limits: ControlLimits | None = None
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
        problems = resolve_arrays(self, self._resolved["base_dir"])
        problems = problems or semantic_problems(self)
        if problems:
            raise Inconsistent(problems)
        return self

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Design:
        """A copy with ``update`` applied; the derived arrays (edges, initial state) follow the
        updated fields (pydantic's copy would share the original's)."""
        copy = super().model_copy(update=update, deep=deep)
        if update and {"graphs", "initial_state", "agents", "dimension"} & set(update):
            base = self._resolved.get("base_dir")
            copy._resolved = _Derived(base_dir=base)
            if "graphs" in update:
                problems = resolve_arrays(copy, base)
            else:
                copy._resolved["graphs"] = self._resolved["graphs"]
                state = copy.initial_state
                problems = read_initial_state(copy, state, base) if isinstance(state, InitialState) else []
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
        import numpy as np

        parts = [self.graph_edges(name) for name in self.graphs if names is None or name in names]
        return np.concatenate(parts) if parts else np.zeros((0, 2), dtype=np.int64)

    def initial_values(self) -> StateValues | None:
        """The initial state as arrays with a way back to its exact numbers (None: none given);
        a ``{"sample": …}`` state is drawn here, once."""
        if self.initial_state is None:
            return None
        if "state" not in self._resolved:
            from ._sampling import sample_initial_states

            assert isinstance(self.initial_state, SampledInitialState)
            (x, v), = sample_initial_states(self, 1, self.initial_state.sample.seed)
            self._resolved["state"] = state_from_arrays(x, v)
        state: StateValues = self._resolved["state"]
        return state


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
    """Read a design file.

    Parameters
    ----------
    path
        JSON, or YAML (``.yaml``/``.yml``) or TOML (``.toml``) with the same schema (see
        docs/design-format.md). Files the design names are resolved in its directory.
    max_bytes
        The largest file read.

    Returns
    -------
    Design
        The validated design, with exact numbers.

    Raises
    ------
    InputError
        Naming the JSON path of each problem.
    """
    path = Path(path)
    return design_from_data(read_design_file(path, max_bytes=max_bytes), base_dir=path.parent)
