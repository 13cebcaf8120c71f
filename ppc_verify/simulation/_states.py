"""Initial states as float arrays: the design's own (with its exact values for ``t = 0``) or one
passed to `ppc_verify.simulation._simulation.simulate`, checked for shape and finiteness; and the
spread of a state per coordinate."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._errors import InputError
from ..design import Design, InitialState, StateValues
from ._settings import _float_of

__all__: list[str] = []


def _as_rows(values: Sequence[Any], n: int, d: int, label: str) -> np.ndarray:
    """A state given as lists (one number or one list of ``d`` numbers per agent) as an ``(n, d)`` array."""
    try:
        path = f"initial_state.{label}"
        arr = np.array([[_float_of(c, path) for c in (v if isinstance(v, tuple | list) else (v,))] for v in values])
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError(f"initial_state.{label}: {exc}", path=f"initial_state.{label}") from None
    if arr.shape != (n, d):
        raise InputError(
            f"expected {n} agents × {d} coordinates, got shape {arr.shape}", path=f"initial_state.{label}"
        )
    if not np.isfinite(arr).all():
        raise InputError("values must be finite", path=f"initial_state.{label}")
    return arr


def _array_rows(values: np.ndarray, n: int, d: int, label: str) -> np.ndarray:
    """A numpy state of shape ``(n, d)``, or ``(n,)`` when ``d == 1``; never reshaped from
    another shape (a transposed ``(d, n)`` array would mix agents and coordinates)."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"initial_state.{label}: {exc}", path=f"initial_state.{label}") from None
    if d == 1 and arr.shape == (n,):
        arr = arr.reshape(n, 1)
    if arr.shape != (n, d):
        raise InputError(
            f"expected {n} agents × {d} coordinates, got shape {arr.shape}", path=f"initial_state.{label}"
        )
    return arr


def _initial_arrays(design: Design, initial_state: Any) -> tuple[np.ndarray, np.ndarray, StateValues | None]:
    """Float arrays (N, d) and, for the design's own initial state, its exact values for t = 0."""
    n, d = design.agents, design.dimension
    own = isinstance(initial_state, InitialState) and initial_state == design.initial_state
    if initial_state is None or own:  # the design's own state (also passed in): its exact values
        values = design.initial_values()
        if values is None:
            raise InputError(
                "the design has no initial_state: pass initial_state=… or use validate(), which "
                "samples initial states inside the funnels", path="initial_state",
            )
        return values.x, values.v, values
    state = initial_state
    if isinstance(state, InitialState):
        xs, vs = state.x, state.v
        if not isinstance(xs, list) or not isinstance(vs, list):
            raise InputError("pass file-based initial states through the design", path="initial_state")
    elif isinstance(state, Mapping):
        xs, vs = state["x"], state["v"]
    else:
        xs, vs = state
    x = _array_rows(xs, n, d, "x") if isinstance(xs, np.ndarray) else _as_rows(xs, n, d, "x")
    v = _array_rows(vs, n, d, "v") if isinstance(vs, np.ndarray) else _as_rows(vs, n, d, "v")
    if not (np.isfinite(x).all() and np.isfinite(v).all()):
        raise InputError("initial_state: values must be finite", path="initial_state")
    return x, v, None


def _spread(a: np.ndarray) -> tuple[float, ...]:
    """Spread (max − min over the agents) of every coordinate of ``a`` (shape (N, d))."""
    return tuple(float(s) for s in (a.max(axis=0) - a.min(axis=0)))
