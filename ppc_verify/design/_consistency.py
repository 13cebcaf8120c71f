"""The cross-field checks of a design that the schema cannot express, and its derived arrays.

Each problem carries its JSON path as a :class:`~ppc_verify._errors.Problem` (docs/design-format.md).
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._errors import InputError, Problem, key_path, shown_name
from .._limits import MAX_EDGES
from .._numbers import format_exact
from ._graphs import EdgeFile, edge_array, edge_problems, pair_key, union_keys
from ._initial import StateValues, read_state_file, state_from_rows
from ._performance_models import parse_edge_key
from ._state_models import InitialState, StateFile
from ._switching import SequenceSwitching
from ._transformations import transformation_problems

if TYPE_CHECKING:
    import numpy as np

    from ._model import Design

__all__ = ["read_initial_state", "resolve_arrays", "semantic_problems"]


def resolve_arrays(design: Design, base_dir: Path | None) -> list[Problem]:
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
        problems += read_initial_state(design, design.initial_state, base_dir)
    return problems


def read_initial_state(design: Design, state: InitialState, base_dir: Path | None) -> list[Problem]:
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
    import numpy as np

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
    problems += transformation_problems(design.transformation)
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
    import numpy as np

    problems: list[Problem] = []
    seen: dict[frozenset[int], str] = {}
    for key, override in design.performance.edges.items():
        path = f"performance.edges.{key}"
        pair = parse_edge_key(key)
        if pair is None or len(pair) != 2:
            problems.append(Problem(path, 'edge keys are written "i-j" with two different agents'))
            continue
        code = pair_key(pair, design.agents)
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

