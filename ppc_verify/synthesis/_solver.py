"""Solving a geometric program with cvxpy and Clarabel; every outcome becomes data (see docs/synthesis.md).

cvxpy is imported on the first solve only. Compiled problems are cached by structure (DPP), so
a synthesis that re-solves with other numbers does not recompile.
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ._program import Builder
from ._setup import Setup

__all__ = ["Run", "Solve"]


@dataclass
class Solve:
    """One solver call: its status and, when usable, the point (every outcome is data)."""

    status: str
    values: dict[str, float] | None       # the GP variables (None: no usable point)
    value: float | None                   # the objective's variable (s, t or phi)
    extra: dict[str, float]               # auxiliary variables (elastic factors)
    seconds: float
    error: str | None = None


@dataclass
class _Compiled:
    """A compiled problem with its variables and parameters (re-solved with new parameter values)."""

    problem: Any
    variables: dict[str, Any]
    params: dict[str, Any]
    handles: dict[str, Any]


_TIGHT = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12, "tol_ktratio": 1e-10}
"""Clarabel tolerances of the second, tighter solve (the defaults are about 1e-8)."""


_CACHE: dict[tuple[Any, ...], _Compiled] = {}


_CACHE_SIZE = 64


_CACHE_LOCK = threading.Lock()


@dataclass
class Run:
    """Bookkeeping of one synthesis: solver calls, their time, the notes."""

    setup: Setup
    solver_options: dict[str, Any]
    solver: str = "CLARABEL"
    seconds: float = 0.0
    statuses: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    default_limited: bool = False     # a conflict involves a default bound (wider ones may help)

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)

    def solve(self, kind: str, build: Builder, data: dict[str, float], shape: tuple[Any, ...] = (),
              tighter: bool = False) -> Solve:
        """Solve the DGP ``build(cp, variables, parameters)`` with the numbers ``data``.

        Every number is a cvxpy Parameter, so a problem of the same structure (same free gains,
        same conditions, same ``shape``) is compiled once and re-solved from its cache (DPP).
        Every outcome becomes data: solver errors, ``None`` statuses, unusable points.
        """
        started = time.perf_counter()
        key = (kind, tuple(sorted(data)), shape)
        with warnings.catch_warnings(record=True) as caught, _CACHE_LOCK:
            warnings.simplefilter("always")
            import cvxpy as cp

            entry = _CACHE.get(key)
            if entry is None:
                params = {k: cp.Parameter(pos=True, name=k, value=v) for k, v in data.items()}
                variables = {n: cp.Variable(pos=True, name=n) for n in self.setup.free}
                problem, handles = build(cp, variables, params)
                entry = _Compiled(problem, variables, params, handles)
                if len(_CACHE) >= _CACHE_SIZE:
                    _CACHE.pop(next(iter(_CACHE)))
                _CACHE[key] = entry
            else:
                for k, v in data.items():
                    entry.params[k].value = v
            _forget(entry)                # a cached problem must not report an earlier solve
            options = dict(self.solver_options)
            if tighter and "solver" not in options:
                options.update(_TIGHT)
            solver = options.pop("solver", cp.CLARABEL)
            # cvxpy's warm start keeps the cached Clarabel object and its *settings* (say a
            # max_iter from an earlier call): every solve starts afresh unless asked otherwise
            options.setdefault("warm_start", False)
            self.solver = str(solver)
            error = None
            try:
                entry.problem.solve(gp=True, solver=solver, **options)
            except cp.SolverError as exc:
                error = str(exc) or type(exc).__name__
            status = "solver_error" if error is not None else (entry.problem.status or "none")
            values: dict[str, float] | None = None
            value: float | None = None
            extra: dict[str, float] = {}
            if error is None and status in ("optimal", "optimal_inaccurate", "user_limit"):
                values = _read(entry.variables)
                extra = _read(entry.handles) or {}
                value = extra.get("value")
        for w in caught:
            self.note(f"solver warning: {w.message}")
        seconds = time.perf_counter() - started
        self.seconds += seconds
        self.statuses.append(status)
        return Solve(status, values, value, extra, seconds, error)


def _forget(entry: _Compiled) -> None:
    for var in (*entry.variables.values(), *entry.handles.values()):
        var.value = None
    entry.problem._status = None          # cvxpy keeps the last status on the problem


def _read(variables: Mapping[str, Any]) -> dict[str, float] | None:
    """The variables' values, or None unless every one is a finite positive number."""
    out = {}
    for name, var in variables.items():
        raw = var.value
        if raw is None:
            return None
        value = float(raw)
        if not (math.isfinite(value) and value > 0):
            return None
        out[name] = value
    return out
