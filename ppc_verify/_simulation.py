"""Closed-loop simulation of protocol (u1) under switching (SPEC §1), with funnel and Assumption 3 checks.

The closed loop is ``ẋ = v``, ``v̇ = −B F_y(ŷ) − φ B F_z(ẑ)`` with ``F(ŝ) = J(ŝ) ε(ŝ)``,
``ε(ŝ) = 2 artanh(ŝ)`` and ``J = 2/(1 − ŝ²)`` (``"jacobian": "paper"``) or ``2/(ρ(1 − ŝ²))``
(``"chain-rule"``), for the graph active at ``t``; one funnel per edge and coordinate.

How it is integrated:

- one fresh integration per dwell segment, started exactly at each switching instant (the
  right-hand side jumps there), with a scipy ``OdeSolver`` stepped by hand (what ``solve_ivp``
  does inside) so that every accepted step is checked, counted and timed;
- Assumption 3 is checked at ``t = 0`` (exactly, from the design's numbers, when an edge is close
  to its boundary) and at every switching instant for every edge of the incoming graph;
- after every accepted step the normalized errors are evaluated at the step's midpoint and end
  (raw, unsaturated); a value with ``|ŝ| ≥ 1 − breach_margin`` is located by root finding on the
  step's dense output (one aggregated event for all edges) and reported as a funnel breach;
- the right-hand side saturates ``ŝ`` to ``[−s_max, s_max]`` (``s_max = 1 − 1e−13``) before taking
  ``artanh``, so a trial state outside the funnel gives a huge but finite force and is rejected by
  the error control or found by the event; ``ln`` is never evaluated outside ``(−1, 1)`` and no
  NaN reaches a result;
- the right-hand side and its sparse Jacobian are vectorized with incidence matrices
  (``scipy.sparse``); ``max_steps`` and ``wall_time`` bound the work (status ``error``).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

import numpy as np
import scipy.sparse as sp
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, Radau
from scipy.integrate._ivp.base import OdeSolver

from ._design import Design, ExponentialPerformance, InitialState, parse_edge_key
from ._errors import InputError
from ._numbers import format_exact
from ._performance import PerformanceFunction, edge_functions, rho_at_zero_exceeds
from ._topology import signal_of

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "DEFAULT_WALL_TIME",
    "IntegratorStats",
    "SegmentTrace",
    "SimulationResult",
    "Status",
    "Trajectories",
    "ValidationOutcome",
    "Which",
    "funnel_widths",
    "sample_initial_states",
    "simulate",
    "validate",
]

Status = Literal["ok", "funnel-breach", "assumption3-violated", "error"]
Which = Literal["y", "z"]

DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-10
DEFAULT_MAX_STEPS = 200_000
"""Accepted steps over the whole horizon (all segments together)."""
DEFAULT_WALL_TIME = 120.0
"""Seconds for one ``simulate`` call (``validate`` shares it between its runs)."""
DEFAULT_BREACH_MARGIN = 1e-6
"""``|ŝ| ≥ 1 − breach_margin`` inside a segment counts as leaving the funnel. It must stay well
above what the tolerances resolve (``(rtol |x| + atol)/ρ``): closer to the boundary an integrator
cannot tell a trajectory that touches it from one that does not, and stalls."""
_S_MAX = 1.0 - 1e-13
"""Saturation of ``ŝ`` inside the right-hand side (trial states only)."""
_S_MAX_JACOBIAN = 1.0 - 1e-8
"""Saturation of ``ŝ`` in the Jacobian: it only steers Newton's iteration, and larger slopes make
``I − cJ`` numerically singular (``1 + a − a`` with ``a ≈ 1e27``)."""
_STALL_NEAR = 1e-3
"""An integrator that stalls with ``|ŝ| > 1 − _STALL_NEAR`` is reported as a breach."""
_AUTO_LSODA_MAX_STATES = 200
"""``method="auto"``: LSODA (dense analytic Jacobian) up to this many states (2 · agents ·
dimension); above, RK45, switching to BDF with the sparse analytic Jacobian in a segment that
turns out stiff."""
_SWITCH = "+"
_STIFF_SWITCH_STEPS = 200
"""Accepted explicit steps in one dwell segment after which ``auto`` switches to BDF."""

_METHODS: dict[str, type[OdeSolver]] = {
    "LSODA": LSODA, "BDF": BDF, "Radau": Radau, "RK45": RK45, "RK23": RK23, "DOP853": DOP853,
}
_IMPLICIT = {"BDF", "Radau", "LSODA"}


# ---------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class IntegratorStats:
    """What the integrator did: right-hand side and Jacobian evaluations, LU decompositions,
    accepted steps, dwell segments integrated, wall time in seconds."""

    method: str
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    steps: int = 0
    segments: int = 0
    wall_time: float = 0.0


@dataclass(frozen=True)
class SegmentTrace:
    """Normalized errors of the edges active on one dwell segment ``[start, end]``.

    ``edges`` (shape (M, 2)) are written as in the graph; ``edge_index`` points into
    ``SimulationResult.edges``;
    ``yhat``/``zhat`` have shape ``(len(times), len(edges), dimension)``."""

    start: float
    end: float
    graph: str
    edges: np.ndarray
    edge_index: np.ndarray
    times: np.ndarray
    yhat: np.ndarray
    zhat: np.ndarray


@dataclass(frozen=True)
class Trajectories:
    """The trajectory: ``x``, ``v`` of shape ``(len(times), agents, dimension)``.

    ``times`` is non-decreasing; a switching instant appears twice (end of one segment, start of
    the next: the state is continuous there, the active graph is not)."""

    times: np.ndarray
    x: np.ndarray
    v: np.ndarray
    segments: tuple[SegmentTrace, ...]
    switching_instants: tuple[float, ...]

    def normalized_errors(self, n_edges: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``ŷ``, ``ẑ`` of shape ``(len(times), n_edges, dimension)`` aligned with ``times`` (0 where
        the edge is inactive) and the mask ``active`` of shape ``(len(times), n_edges)``."""
        d = self.x.shape[2]
        yhat = np.zeros((len(self.times), n_edges, d))
        zhat = np.zeros_like(yhat)
        active = np.zeros((len(self.times), n_edges), dtype=bool)
        row = 0
        for seg in self.segments:
            rows = slice(row, row + len(seg.times))
            yhat[rows, seg.edge_index] = seg.yhat
            zhat[rows, seg.edge_index] = seg.zhat
            active[rows, seg.edge_index] = True
            row += len(seg.times)
        return yhat, zhat, active


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of one closed-loop simulation (outcomes are data: a breach is not an exception).

    ``status``: ``ok`` (every active edge stayed inside both funnels up to ``horizon``),
    ``funnel-breach`` (``|ŝ| → 1`` inside a dwell segment), ``assumption3-violated`` (an edge of an
    incoming graph starts outside a funnel at ``t = 0`` or at a switching instant) or ``error``
    (the work budget ran out, the integrator failed, ``ρ`` was not positive, …; see ``message``).
    ``t_event``, ``edge`` (as written in ``graph``), ``which``, ``coordinate`` and ``value`` (the
    signed ``ŝ``) locate a breach or violation. ``edges`` (shape (M, 2)) lists every edge of every
    graph once, as first written; the per-edge maxima are 0 for edges that were never active
    (``edge_active``)."""

    status: Status
    message: str
    horizon: float
    t_final: float
    jacobian: str
    t_event: float | None = None
    t_event_exact: Fraction | None = None
    edge: list[int] | None = None
    which: Which | None = None
    graph: str | None = None
    coordinate: int | None = None
    value: float | None = None
    max_abs_yhat: float = 0.0
    max_abs_zhat: float = 0.0
    edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    edge_max_abs_yhat: np.ndarray = field(default_factory=lambda: np.zeros(0))
    edge_max_abs_zhat: np.ndarray = field(default_factory=lambda: np.zeros(0))
    edge_active: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    spread_x: tuple[float, ...] = ()
    spread_v: tuple[float, ...] = ()
    initial_spread_x: tuple[float, ...] = ()
    initial_spread_v: tuple[float, ...] = ()
    stats: IntegratorStats = field(default_factory=lambda: IntegratorStats("none"))
    trajectories: Trajectories | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def _repr_html_(self) -> str:
        """Jupyter display: status, maxima and the funnel plot of the normalized errors."""
        from ._html import simulation_html

        return simulation_html(self)

    def per_edge(self) -> list[dict[str, Any]]:
        """Worst ``|ŷ|``, ``|ẑ|`` of every edge that was active at some time."""
        return [
            {"edge": [int(i), int(j)], "max_abs_yhat": float(my), "max_abs_zhat": float(mz)}
            for (i, j), my, mz, active in zip(
                self.edges, self.edge_max_abs_yhat, self.edge_max_abs_zhat, self.edge_active, strict=True
            )
            if active
        ]

    def summary(self) -> str:
        """A few lines of text for a terminal (the CLI's text format)."""
        s = self.stats
        lines = [
            f"simulation: {self.status} ({self.jacobian} J, horizon {self.horizon:g} s)",
            f"  {self.message}",
            f"  max |ŷ| = {self.max_abs_yhat:.6g}, max |ẑ| = {self.max_abs_zhat:.6g}"
            if self.t_final > 0 else "  max |ŷ|, max |ẑ|: none (the run did not start)",
            self._spread_line("x", self.initial_spread_x, self.spread_x),
            self._spread_line("v", self.initial_spread_v, self.spread_v),
            f"  integrator: {s.method}, {s.steps} steps, {s.nfev} evaluations, {s.segments} segments, "
            f"{s.wall_time:.3g} s",
        ]
        return "\n".join(lines)

    def _spread_line(self, which: str, start: tuple[float, ...], end: tuple[float, ...]) -> str:
        if self.t_final <= 0:  # the run stopped before its first step: no "3 → 3"
            return f"  spread {which}: " + ", ".join(f"{a:.3g}" for a in start) + " (at t = 0; the run did not start)"
        return f"  spread {which}: " + ", ".join(f"{a:.3g} → {b:.3g}" for a, b in zip(start, end, strict=True))

    def to_json(self, *, per_edge: bool | None = None) -> dict[str, Any]:
        """JSON-ready dict (no trajectories; every number finite). ``per_edge`` (default: when
        there are at most 1000 edges) adds each active edge's worst ``|ŷ|``, ``|ẑ|``."""
        if per_edge is None:
            per_edge = len(self.edges) <= 1000
        out: dict[str, Any] = {
            "status": self.status,
            "message": self.message,
            "t_event": self.t_event,
            "t_event_exact": None if self.t_event_exact is None else format_exact(self.t_event_exact),
            "edge": self.edge,
            "which": self.which,
            "graph": self.graph,
            "coordinate": self.coordinate,
            "value": self.value,
            "horizon": self.horizon,
            "t_final": self.t_final,
            "jacobian": self.jacobian,
            "max_abs_yhat": self.max_abs_yhat,
            "max_abs_zhat": self.max_abs_zhat,
            "spread_x": list(self.spread_x),
            "spread_v": list(self.spread_v),
            "initial_spread_x": list(self.initial_spread_x),
            "initial_spread_v": list(self.initial_spread_v),
            "stats": {
                "method": self.stats.method, "nfev": self.stats.nfev, "njev": self.stats.njev,
                "nlu": self.stats.nlu, "steps": self.stats.steps, "segments": self.stats.segments,
                "wall_time": self.stats.wall_time,
            },
        }
        if per_edge:
            out["edges"] = self.per_edge()
        return out


@dataclass(frozen=True)
class ValidationOutcome:
    """Aggregate of the validation runs (the ``simulation`` object of the check report).

    ``status`` is ``ok`` only if every run is; otherwise the first failing run's status and
    location. Runs stop at the first failure, so ``runs`` counts the runs made and the maxima are
    over those runs."""

    status: Status
    max_abs_yhat: float
    max_abs_zhat: float
    t_event: float | None
    edge: list[int] | None
    which: Which | None
    runs: int
    message: str
    results: tuple[SimulationResult, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """The report's ``simulation`` object; no maxima (``null``) when no run got past t = 0."""
        started = not self.results or any(r.t_final > 0 for r in self.results)
        my, mz = (self.max_abs_yhat, self.max_abs_zhat) if started else (None, None)
        return {
            "status": self.status, "max_abs_yhat": my, "max_abs_zhat": mz,
            "t_event": self.t_event, "edge": self.edge, "which": self.which, "runs": self.runs,
            "message": self.message,
        }


# ---------------------------------------------------------------------------------------------
# Performance functions, evaluated numerically


def _float_of(value: Any, path: str) -> float:
    """``float(value)``, or an :class:`InputError` at ``path`` when it is beyond the float range."""
    try:
        return float(value)
    except OverflowError:
        raise InputError("too large for a float (the simulation computes in floats)", path=path) from None


class _FunnelTable:
    """The distinct ρ of one of y/z; ``values(t)`` gives them all (exponentials vectorized)."""

    def __init__(self, funcs: list[PerformanceFunction]) -> None:
        exps = [(f.path, f.spec) for f in funcs if isinstance(f.spec, ExponentialPerformance)]
        self.n_exp = len(exps)
        self.r0 = np.array([_float_of(s.rho0, f"{p}.rho0") for p, s in exps])
        self.ri = np.array([_float_of(s.rho_inf, f"{p}.rho_inf") for p, s in exps])
        self.rate = np.array([_float_of(s.rate, f"{p}.rate") for p, s in exps])
        self.exprs: list[tuple[str, Callable[[float], Any]]] = []
        for f in funcs:
            if not isinstance(f.spec, ExponentialPerformance):
                self.exprs.append((f.path, _lambdify(f)))
        self.paths = [f.path for f in funcs if isinstance(f.spec, ExponentialPerformance)]
        self.paths += [p for p, _ in self.exprs]

    def values(self, t: float) -> np.ndarray:
        out = np.empty(self.n_exp + len(self.exprs))
        with np.errstate(all="ignore"):
            out[: self.n_exp] = (self.r0 - self.ri) * np.exp(-self.rate * t) + self.ri
            for k, (_, fn) in enumerate(self.exprs):
                try:
                    out[self.n_exp + k] = float(fn(t))
                except (ArithmeticError, ValueError, TypeError, OverflowError):
                    out[self.n_exp + k] = math.nan
        if not (np.isfinite(out).all() and (out > 0).all()):
            bad = int(np.flatnonzero(~(np.isfinite(out) & (out > 0)))[0])
            raise _Abort(
                f"ρ given at {self.paths[bad]} is not a positive finite number at t = {t:.12g} "
                f"(value {float(out[bad])!r}); a performance function must satisfy ρ(t) > 0"
            )
        return out


def _lambdify(func: PerformanceFunction) -> Callable[[float], Any]:
    import sympy

    from ._expressions import T

    expr = func.sympy_expr()
    # the tree comes from the allow-listed parser, so the generated code is plain numpy arithmetic
    fn: Callable[[float], Any] = sympy.lambdify([T], expr, "numpy")
    return fn


def _function_codes(
    design: Design, which: Which, union_keys: np.ndarray, key_order: np.ndarray, n: int
) -> tuple[_FunnelTable, np.ndarray]:
    """The funnel table for y or z and, for every union edge, its column in the table.

    Mirrors `ppc_verify._performance.edge_functions` (the default function, replaced on the edges
    listed in ``performance.edges``) without building a dict over all edges."""
    default = PerformanceFunction(getattr(design.performance, which), f"performance.{which}")
    distinct: dict[str, PerformanceFunction] = {default.key: default}
    overrides: list[tuple[int, str]] = []
    for key, override in design.performance.edges.items():
        spec = getattr(override, which)
        pair = parse_edge_key(key)
        if spec is None or pair is None or len(pair) != 2:
            continue
        func = PerformanceFunction(spec, f"performance.edges.{key}.{which}")
        distinct.setdefault(func.key, func)
        lo, hi = sorted(pair)
        k = int(np.searchsorted(union_keys, lo * (n + 1) + hi))
        if k < len(union_keys) and union_keys[k] == lo * (n + 1) + hi:
            overrides.append((int(key_order[k]), func.key))
    ordered = [f for f in distinct.values() if isinstance(f.spec, ExponentialPerformance)]
    ordered += [f for f in distinct.values() if not isinstance(f.spec, ExponentialPerformance)]
    position = {f.key: k for k, f in enumerate(ordered)}
    codes = np.full(len(union_keys), position[default.key], dtype=np.intp)
    for edge, fkey in overrides:
        codes[edge] = position[fkey]
    return _FunnelTable(ordered), codes


def funnel_widths(design: Design, which: Which, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``ρ`` of every edge (in the order of ``SimulationResult.edges``) at ``times``: returns
    ``(codes, table)`` with ``table`` of shape ``(len(times), K)`` for the K distinct functions and
    ``codes[l]`` the column of edge ``l`` (so ρ of edge l is ``table[:, codes[l]]``)."""
    model = _Model(design)
    table = model.table_y if which == "y" else model.table_z
    codes = model.codes_y if which == "y" else model.codes_z
    k = table.n_exp + len(table.exprs)
    values = np.zeros((len(times), k))
    for row, t in enumerate(np.asarray(times, dtype=float)):
        values[row] = table.values(float(t))
    return codes, values


# ---------------------------------------------------------------------------------------------
# The closed loop on one graph


class _Abort(Exception):
    """Ends a simulation with status ``error`` (raised inside the right-hand side or the loop)."""


def _force(s: np.ndarray) -> np.ndarray:
    """``J(ŝ) ε(ŝ)`` with ``J = 2/(1 − ŝ²)``, on a saturated copy of ``ŝ``."""
    sc = np.clip(s, -_S_MAX, _S_MAX)
    out: np.ndarray = 2.0 * (2.0 * np.arctanh(sc)) / ((1.0 - sc) * (1.0 + sc))
    return out


def _force_slope(s: np.ndarray) -> np.ndarray:
    """``d/dŝ [J(ŝ) ε(ŝ)] = 4 (1 + ŝ ε(ŝ)) / (1 − ŝ²)²`` (positive), saturated at ``_S_MAX_JACOBIAN``."""
    sc = np.clip(s, -_S_MAX_JACOBIAN, _S_MAX_JACOBIAN)
    one_minus = (1.0 - sc) * (1.0 + sc)
    out: np.ndarray = 4.0 * (1.0 + sc * 2.0 * np.arctanh(sc)) / (one_minus * one_minus)
    return out


@dataclass
class _GraphSystem:
    """Incidence matrices and funnel codes of one graph, in the union orientation."""

    name: str
    index: np.ndarray  # union edge indices
    written: np.ndarray  # (M, 2): the edges as written in the graph
    sign: np.ndarray  # +1 where written as in the union orientation, else −1
    tail: np.ndarray  # 0-based node i of y = x_i − x_j, per edge
    head: np.ndarray  # 0-based node j
    Bt: sp.csr_matrix  # (M, N): y = Bt @ x
    B: sp.csr_matrix  # (N, M)
    code_y: np.ndarray
    code_z: np.ndarray
    jac_structure: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None = None


class _Model:
    """Everything the integration needs, built once per design."""

    def __init__(self, design: Design) -> None:
        gains = design.gains
        if gains.phi is None:
            raise InputError("gains.phi is required to simulate protocol (u1)", path="gains.phi")
        self.design = design
        self.phi = float(gains.phi)
        self.chain = design.jacobian == "chain-rule"
        self.n, self.d = design.agents, design.dimension
        n = self.n
        # union of all graphs' edges as int64 keys lo·(n+1) + hi, in order of first appearance
        written_all = [np.asarray(edges, dtype=np.int64).reshape(-1, 2) for edges in design.graphs.values()]
        cat = np.concatenate(written_all) if written_all else np.zeros((0, 2), dtype=np.int64)
        keys = np.minimum(cat[:, 0], cat[:, 1]) * (n + 1) + np.maximum(cat[:, 0], cat[:, 1])
        union_keys, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")
        rank = np.empty(len(order), dtype=np.intp)
        rank[order] = np.arange(len(order))
        key_order = rank  # union_keys[k] is union edge rank[k]
        self.edges: np.ndarray = cat[first[order]]
        """Every edge of every graph once, as first written, shape (M, 2)."""
        self.table_y, codes_y = _function_codes(design, "y", union_keys, key_order, n)
        self.table_z, codes_z = _function_codes(design, "z", union_keys, key_order, n)
        ui = (self.edges[:, 0] - 1).astype(np.intp)
        uj = (self.edges[:, 1] - 1).astype(np.intp)
        self.graphs: dict[str, _GraphSystem] = {}
        offset = 0
        for name, written in zip(design.graphs, written_all, strict=True):
            m = len(written)
            idx = rank[inverse.reshape(-1)[offset:offset + m]]
            offset += m
            sign = np.where(written[:, 0] == self.edges[idx, 0], 1.0, -1.0)
            rows = np.concatenate([np.arange(m), np.arange(m)])
            cols = np.concatenate([ui[idx], uj[idx]])
            vals = np.concatenate([np.ones(m), -np.ones(m)])
            bt = sp.csr_matrix((vals, (rows, cols)), shape=(m, n))
            self.graphs[name] = _GraphSystem(
                name, idx, written, sign, ui[idx], uj[idx], bt, bt.T.tocsr(), codes_y[idx], codes_z[idx]
            )
        self.codes_y, self.codes_z = codes_y, codes_z
        self._funcs: dict[str, dict[frozenset[int], PerformanceFunction]] = {}

    def function_of(self, which: Which, i: int, j: int) -> PerformanceFunction:
        """The performance function of edge ``[i, j]`` (for exact decisions)."""
        if which not in self._funcs:
            self._funcs[which] = edge_functions(self.design, which)
        return self._funcs[which][frozenset((i, j))]

    # -- evaluation ------------------------------------------------------------------------

    def _errors(
        self, g: _GraphSystem, t: float, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Raw ŷ, ẑ (shape (M, d), union orientation) and the edges' ρ_y, ρ_z (shape (M, 1))."""
        nd = self.n * self.d
        x = state[:nd].reshape(self.n, self.d)
        v = state[nd:].reshape(self.n, self.d)
        ry = self.table_y.values(t)[g.code_y][:, None]
        rz = self.table_z.values(t)[g.code_z][:, None]
        with np.errstate(all="ignore"):
            return (g.Bt @ x) / ry, (g.Bt @ v) / rz, ry, rz

    def normalized(self, g: _GraphSystem, t: float, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw ŷ, ẑ (shape (M, d), union orientation) at one state."""
        yhat, zhat, _, _ = self._errors(g, t, state)
        return yhat, zhat

    def rhs(self, g: _GraphSystem, t: float, state: np.ndarray) -> np.ndarray:
        if not np.isfinite(state).all():
            raise _Abort(f"the state became non-finite at t = {t:.12g}")
        nd = self.n * self.d
        yhat, zhat, ry, rz = self._errors(g, t, state)
        with np.errstate(all="ignore"):
            fy = _force(yhat)
            fz = _force(zhat)
            if self.chain:
                fy /= ry
                fz /= rz
            acc = -(g.B @ (fy + self.phi * fz))
        if not np.isfinite(acc).all():
            raise _Abort(f"the control input overflowed at t = {t:.12g} (states of magnitude "
                         f"{float(np.abs(state).max()):.3g})")
        return np.concatenate([state[nd:], acc.ravel()])

    def jacobian(self, g: _GraphSystem, t: float, state: np.ndarray) -> sp.csc_matrix:
        """Sparse Jacobian ``[[0, I], [−L_y, −φ L_z]]`` with edge-weighted Laplacians."""
        nd = self.n * self.d
        yhat, zhat, ry, rz = self._errors(g, t, state)
        with np.errstate(all="ignore"):
            wy = _force_slope(yhat) / ry
            wz = self.phi * _force_slope(zhat) / rz
            if self.chain:
                wy /= ry
                wz /= rz
        wy = np.nan_to_num(wy, nan=0.0, posinf=1e200)
        wz = np.nan_to_num(wz, nan=0.0, posinf=1e200)
        slot, indices, indptr, nslots = self._jac_structure(g)
        wy, wz = wy.ravel(), wz.ravel()
        values = np.concatenate([np.ones(nd), -wy, -wy, wy, wy, -wz, -wz, wz, wz])
        data = np.bincount(slot, weights=values, minlength=nslots)
        return sp.csc_matrix((data, indices, indptr), shape=(2 * nd, 2 * nd))

    def _jac_structure(self, g: _GraphSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """CSC pattern of the Jacobian and, per COO entry, its slot (duplicates are summed)."""
        if g.jac_structure is None:
            nd, d = self.n * self.d, self.d
            n2 = 2 * nd
            ident = np.arange(nd)
            p = (g.tail[:, None] * d + np.arange(d)).ravel()
            q = (g.head[:, None] * d + np.arange(d)).ravel()
            rows = np.concatenate([ident, nd + p, nd + q, nd + p, nd + q, nd + p, nd + q, nd + p, nd + q])
            cols = np.concatenate([nd + ident, p, q, q, p, nd + p, nd + q, nd + q, nd + p])
            keys = cols.astype(np.int64) * n2 + rows
            uniq, slot = np.unique(keys, return_inverse=True)
            indices = (uniq % n2).astype(np.int32 if n2 < 2**31 else np.int64)
            counts = np.bincount(uniq // n2, minlength=n2)
            indptr = np.concatenate([[0], np.cumsum(counts)])
            g.jac_structure = (slot.ravel(), indices, indptr, len(uniq))
        return g.jac_structure


# ---------------------------------------------------------------------------------------------
# Initial states


def _as_rows(values: Sequence[Any], n: int, d: int, label: str) -> np.ndarray:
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


def _initial_arrays(
    design: Design, initial_state: Any
) -> tuple[np.ndarray, np.ndarray, tuple[list[Any], list[Any]] | None]:
    """Float arrays (N, d) and, when the numbers are exact, the exact rows for t = 0."""
    n, d = design.agents, design.dimension
    state = design.initial_state if initial_state is None else initial_state
    if state is None:
        raise InputError(
            "the design has no initial_state: pass initial_state=… or use validate(), which "
            "samples initial states inside the funnels", path="initial_state",
        )
    if isinstance(state, InitialState):
        xs, vs = list(state.x), list(state.v)
    elif isinstance(state, Mapping):
        xs, vs = state["x"], state["v"]
    else:
        xs, vs = state
    x = _array_rows(xs, n, d, "x") if isinstance(xs, np.ndarray) else _as_rows(xs, n, d, "x")
    v = _array_rows(vs, n, d, "v") if isinstance(vs, np.ndarray) else _as_rows(vs, n, d, "v")
    if not (np.isfinite(x).all() and np.isfinite(v).all()):
        raise InputError("initial_state: values must be finite", path="initial_state")
    exact = None
    if isinstance(state, InitialState):
        exact = (list(state.x), list(state.v))
    return x, v, exact


FIRST_GRAPH_BOUND = 0.9
"""Sampled ``|ŝ|`` on the first graph's edges at ``t = 0`` (they are active from the start)."""
LATER_GRAPH_BOUND = 0.5
"""Sampled ``|ŝ|`` on the other edges: they switch in later, when their funnels are narrower."""


def sample_initial_states(
    design: Design, samples: int, seed: int, *, bound: float = FIRST_GRAPH_BOUND,
    later_bound: float = LATER_GRAPH_BOUND,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded random initial states ``(x, v)``, arrays of shape (agents, dimension), with every
    edge of the first graph strictly inside both funnels at ``t = 0`` (``|ŝ| < 0.95``) and every
    other edge well inside (``|ŝ| < 0.6``).

    Construction, for x and v and each coordinate alike: a spanning forest of the union of all
    graphs that takes the first graph's edges first (Kruskal, weights 1 and 2). Along each tree edge
    the normalized error ``ŝ = (x_i − x_j)/ρ(0)`` is drawn uniformly in ``[−0.9 c, 0.9 c]`` (first
    graph) or ``[−0.5 c, 0.5 c]`` (others), and the values follow by summing down the tree (pointer
    jumping, vectorized); each tree's root is uniform in ``[−ρ̄, ρ̄]`` (ρ̄ the mean ρ(0)). Edges off
    the forest close cycles: if one of them is outside the bounds above, the draw is rejected and
    repeated with ``c`` halved, at most 40 times, after which all relative errors are 0. The later
    edges get the smaller bound so that Assumption 3 at later switching instants is not violated
    merely by the sampling (an inactive edge drifts while its funnel shrinks). On graphs with long
    cycles the rejection shrinks ``c`` (a ring of N agents needs ``c ≈ 1/√N``).
    """
    if samples < 0:
        raise InputError("samples must be ≥ 0")
    model = _Model(design)
    rng = np.random.default_rng(seed)
    n, d = design.agents, design.dimension
    m = len(model.edges)
    ui = (model.edges[:, 0] - 1).astype(np.intp)
    uj = (model.edges[:, 1] - 1).astype(np.intp)
    first = signal_of(design).cycle[0].graph
    in_first = np.zeros(m, dtype=bool)
    in_first[model.graphs[first].index] = True
    if not (0 < bound < 0.95 and 0 < later_bound < 0.9):
        raise InputError("sampling bounds must be in (0, 0.95) and (0, 0.9)")
    draw_bound = np.where(in_first, bound, later_bound)
    accept_bound = np.where(in_first, 0.95, later_bound + 0.1)
    parent, parent_edge, sign = _spanning_forest(n, ui, uj, in_first)
    tree = np.zeros(m, dtype=bool)
    tree[parent_edge[parent_edge >= 0]] = True
    off = np.flatnonzero(~tree)
    rho = {"y": model.table_y.values(0.0)[model.codes_y], "z": model.table_z.values(0.0)[model.codes_z]}
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(samples):
        pair = []
        for which in ("y", "z"):
            r = rho[which]
            scale = float(r.mean()) if m else 1.0
            values = np.empty((n, d))
            for k in range(d):
                c = 1.0
                for attempt in range(41):
                    shat = rng.uniform(-1.0, 1.0, size=m) * draw_bound * c
                    roots = rng.uniform(-scale, scale, size=n)
                    col = _sum_down(parent, parent_edge, sign, shat * r, roots)
                    off_shat = np.abs(col[ui[off]] - col[uj[off]]) / r[off]
                    if (off_shat < accept_bound[off]).all():
                        break
                    c = c / 2 if attempt < 39 else 0.0
                values[:, k] = col
            pair.append(values)
        out.append((pair[0], pair[1]))
    return out


def _spanning_forest(
    n: int, ui: np.ndarray, uj: np.ndarray, preferred: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Parent of each node (−1 at roots), the union edge to it, and the sign with which the
    node's value is its parent's plus the edge's relative error (``y = x_i − x_j``)."""
    from scipy.sparse.csgraph import breadth_first_order, connected_components, minimum_spanning_tree

    parent = np.full(n, -1, dtype=np.intp)
    parent_edge = np.full(n, -1, dtype=np.intp)
    sign = np.zeros(n)
    if len(ui) == 0:
        return parent, parent_edge, sign
    weights = np.where(preferred, 1.0, 2.0)
    graph = sp.csr_matrix((weights, (ui, uj)), shape=(n, n))
    forest = minimum_spanning_tree(graph + graph.T)
    forest = forest + forest.T
    _, labels = connected_components(forest, directed=False)
    _, roots = np.unique(labels, return_index=True)
    # node pair → 1 + union edge index, through a sparse matrix (union edges are unique pairs)
    key_mat = sp.csr_matrix((np.arange(1, len(ui) + 1), (ui, uj)), shape=(n, n))
    key_mat = (key_mat + key_mat.T).tocsr()
    for root in roots:
        order, pred = breadth_first_order(forest, int(root), directed=False, return_predecessors=True)
        children = order[1:]
        parent[children] = pred[children]
    children = np.flatnonzero(parent >= 0)
    edge_ids = np.asarray(key_mat[children, parent[children]]).ravel() - 1
    parent_edge[children] = edge_ids
    # y = x_i − x_j = ŝρ: a child at i gets x_parent + ŝρ, a child at j gets x_parent − ŝρ
    sign[children] = np.where(ui[edge_ids] == children, 1.0, -1.0)
    return parent, parent_edge, sign


def _sum_down(
    parent: np.ndarray, parent_edge: np.ndarray, sign: np.ndarray, rel: np.ndarray, roots: np.ndarray
) -> np.ndarray:
    """Values with ``value[c] = value[parent[c]] + sign[c]·rel[edge(c)]``, roots from ``roots``
    (pointer jumping: O(N log depth), vectorized)."""
    has = parent >= 0
    if not has.any():
        return roots.copy()
    inc = np.where(has, sign * rel[np.maximum(parent_edge, 0)], roots)
    anc = np.where(has, parent, -1)
    value = inc.copy()
    while (anc >= 0).any():
        # synchronous update (the right-hand sides are read before any write): after round r,
        # value[c] sums the increments of c's 2^r nearest ancestors-or-self
        live = anc >= 0
        a = anc[live]
        value[live] = value[live] + value[a]
        anc_next = np.full_like(anc, -1)
        anc_next[live] = anc[a]
        anc = anc_next
    return value


# ---------------------------------------------------------------------------------------------
# Simulation


def _as_fraction(value: Any, what: str) -> Fraction:
    if isinstance(value, Fraction):
        return value
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise InputError(f"{what} must be a number, got {value!r}")
    if isinstance(value, float):
        value = float(value)  # a numpy float's repr is "np.float64(...)", not a number
    try:
        return Fraction(repr(value)) if isinstance(value, float) else Fraction(value)
    except (ValueError, ZeroDivisionError, OverflowError):
        raise InputError(f"{what} must be a finite number, got {value!r}") from None


class _Run:
    """Bookkeeping of one simulation: per-edge maxima, counters, recorded trajectory."""

    def __init__(self, model: _Model, *, keep: bool, output_dt: float) -> None:
        m = len(model.edges)
        self.max_y = np.zeros(m)
        self.max_z = np.zeros(m)
        self.active = np.zeros(m, dtype=bool)
        self.keep = keep
        self.output_dt = output_dt
        self.times: list[float] = []
        self.states: list[np.ndarray] = []
        self.traces: list[SegmentTrace] = []
        self.nfev = self.njev = self.nlu = self.steps = self.segments = 0
        self.t_last = 0.0
        self.state: np.ndarray | None = None  # at the end of the last segment integrated
        self.methods: list[str] = []

    def grid(self, t_lo: float, t_hi: float) -> list[float]:
        """Uniform output instants strictly inside (t_lo, t_hi)."""
        if not self.keep or t_hi <= t_lo:
            return []
        k0 = math.floor(t_lo / self.output_dt) + 1
        k1 = math.ceil(t_hi / self.output_dt) - 1
        return [k * self.output_dt for k in range(k0, k1 + 1) if t_lo < k * self.output_dt < t_hi]


@dataclass(frozen=True)
class _Options:
    method: str
    rtol: float
    atol: float
    max_steps: int
    deadline: float
    wall_time: float
    limit: float
    solver_options: dict[str, Any]


def simulate(
    design: Design,
    *,
    horizon: Any = None,
    initial_state: Any = None,
    rtol: float | None = None,
    atol: float | None = None,
    method: str | None = None,
    max_steps: int | None = None,
    wall_time: float | None = None,
    keep_trajectories: bool = False,
    output_points: int = 1001,
    breach_margin: float = DEFAULT_BREACH_MARGIN,
    solver_options: Mapping[str, Any] | None = None,
) -> SimulationResult:
    """Simulate the closed loop of protocol (u1) from ``initial_state`` over ``[0, horizon]``.

    Options left at None come from ``design.simulation`` (defaults: horizon 5, ``rtol`` 1e-8,
    ``atol`` 1e-10, ``method`` "auto" — LSODA with the analytic Jacobian up to 200 states, else
    RK45, switching to BDF with the sparse analytic Jacobian in a segment that turns out stiff —,
    ``max_steps`` 200000 accepted steps in all, ``wall_time`` 120 s). ``breach_margin``: inside a
    segment ``|ŝ| ≥ 1 − breach_margin`` is a funnel breach.
    ``initial_state`` (default: the design's) is an `InitialState`, a mapping with ``x``/``v``,
    or a pair ``(x, v)`` of arrays of shape (agents,) or (agents, dimension).
    ``keep_trajectories`` records every accepted step plus ``output_points`` uniform instants.
    ``solver_options`` go to the scipy ``OdeSolver`` (e.g. ``max_step``, ``first_step``).
    Raises `InputError` on misuse; every outcome, including running out of budget, is a
    `SimulationResult`.
    """
    settings = design.simulation
    horizon_q = _as_fraction(settings.horizon if horizon is None else horizon, "horizon")
    if horizon_q <= 0:
        raise InputError("horizon must be > 0")
    rtol = float(getattr(settings, "rtol", DEFAULT_RTOL) if rtol is None else rtol)
    atol = float(getattr(settings, "atol", DEFAULT_ATOL) if atol is None else atol)
    method = str(getattr(settings, "method", "auto") if method is None else method)
    max_steps = int(getattr(settings, "max_steps", DEFAULT_MAX_STEPS) if max_steps is None else max_steps)
    wall_time = _float_of(getattr(settings, "wall_time", DEFAULT_WALL_TIME) if wall_time is None else wall_time,
                          "simulation.wall_time")
    if not (0 < rtol < 1 and 0 < atol and math.isfinite(atol)):
        raise InputError("rtol must be in (0, 1) and atol a positive number")
    if max_steps < 1:
        raise InputError("max_steps must be ≥ 1")
    if not wall_time > 0:
        raise InputError("wall_time must be > 0 seconds")
    if not 0 < breach_margin < 0.5:
        raise InputError("breach_margin must be in (0, 0.5)")
    if output_points < 2:
        raise InputError("output_points must be ≥ 2")
    if method != "auto" and method not in _METHODS:
        raise InputError(f"unknown method {method!r}; use 'auto' or one of {', '.join(_METHODS)}")
    model = _Model(design)
    x0, v0, exact = _initial_arrays(design, initial_state)
    nd = model.n * model.d
    if method == "auto":
        method = "LSODA" if 2 * nd <= _AUTO_LSODA_MAX_STATES else f"RK45{_SWITCH}BDF"
    started = time.monotonic()
    opts = _Options(
        method, rtol, atol, max_steps, started + wall_time, wall_time, 1.0 - breach_margin,
        dict(solver_options or {}),
    )
    horizon_f = _float_of(horizon_q, "simulation.horizon")
    run = _Run(model, keep=keep_trajectories, output_dt=horizon_f / (output_points - 1))
    signal = signal_of(design)
    estimate = _segment_estimate(signal, horizon_q)
    instants = signal.switching_instants(horizon_q) if estimate <= max_steps else []

    def result(
        status: Status, message: str, t_final: float, state: np.ndarray, **where: Any
    ) -> SimulationResult:
        xf = state[:nd].reshape(model.n, model.d)
        vf = state[nd:].reshape(model.n, model.d)
        traj = None
        if keep_trajectories and run.times:
            times = np.array(run.times)
            st = np.array(run.states)
            traj = Trajectories(
                times, st[:, :nd].reshape(len(times), model.n, model.d),
                st[:, nd:].reshape(len(times), model.n, model.d), tuple(run.traces),
                tuple(float(s) for s in instants if s <= t_final),
            )
        used = _SWITCH.join(run.methods) or method
        stats = IntegratorStats(
            used, run.nfev, run.njev, run.nlu, run.steps, run.segments, time.monotonic() - started
        )
        return SimulationResult(
            status=status, message=message, horizon=horizon_f, t_final=float(t_final),
            jacobian=design.jacobian,
            max_abs_yhat=float(run.max_y.max(initial=0.0)), max_abs_zhat=float(run.max_z.max(initial=0.0)),
            edges=model.edges, edge_max_abs_yhat=run.max_y, edge_max_abs_zhat=run.max_z,
            edge_active=run.active, spread_x=_spread(xf), spread_v=_spread(vf),
            initial_spread_x=_spread(x0), initial_spread_v=_spread(v0), stats=stats, trajectories=traj,
            **where,
        )

    state = np.concatenate([x0.ravel(), v0.ravel()])
    if estimate > max_steps:
        return result(
            "error",
            f"the switching signal has about {estimate:.0f} dwell segments before the horizon "
            f"{horizon_f:g}, more than max_steps = {max_steps} (each segment needs at least one step); "
            "shorten the horizon or raise max_steps",
            0.0, state,
        )
    bounds = [Fraction(0), *instants, horizon_q]
    try:
        with _single_threaded_blas():
            outcome_or_result = _run_segments(model, run, signal, bounds, state, exact, opts)
    except _Abort as exc:
        return result("error", str(exc), run.t_last, state if run.state is None else run.state)
    if isinstance(outcome_or_result, tuple):
        status, message, t_end, state, where = outcome_or_result
        return result(status, message, t_end, state, **where)
    state = outcome_or_result
    # the maxima are fields of the result (and a line of its summary), not part of the message
    return result("ok", f"every active edge stayed inside both funnels on [0, {horizon_f:g}]", horizon_f, state)


def _single_threaded_blas() -> Any:
    """Limit BLAS to one thread when threadpoolctl is installed: the solvers do many small vector
    operations (RK stages, error norms), which a multithreaded BLAS slows down several times."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def _run_segments(
    model: _Model, run: _Run, signal: Any, bounds: list[Fraction], state: np.ndarray,
    exact: tuple[list[Any], list[Any]] | None, opts: _Options,
) -> np.ndarray | tuple[Status, str, float, np.ndarray, dict[str, Any]]:
    """Assumption 3 at each instant, then the segment; the final state, or where it stopped."""
    for k in range(len(bounds) - 1):
        t0q, t1q = bounds[k], bounds[k + 1]
        g = model.graphs[signal.graph_at(t0q)]
        violation = _assumption3(model, g, t0q, state, exact if k == 0 else None)
        if violation is not None:
            message = violation.pop("message")
            return "assumption3-violated", message, float(t0q), state, violation
        outcome = _integrate_segment(model, run, g, float(t0q), float(t1q), state, opts)
        state = run.state = outcome.state
        if outcome.status != "ok":
            return outcome.status, outcome.message, outcome.t, state, outcome.where
    return state


def _spread(a: np.ndarray) -> tuple[float, ...]:
    return tuple(float(s) for s in (a.max(axis=0) - a.min(axis=0)))


def _segment_estimate(signal: Any, horizon: Fraction) -> float:
    """How many dwell segments lie before the horizon (an upper estimate)."""
    if not signal.periodic:
        return float(len(signal.cycle))
    return float(len(signal.cycle) * (horizon / signal.period + 1))


def _locate(model: _Model, g: _GraphSystem, yh: np.ndarray, zh: np.ndarray) -> dict[str, Any]:
    """The worst entry of ŷ, ẑ: edge (as written), which, coordinate, signed value (as written)."""
    ay = float(np.abs(yh).max(initial=0.0))
    az = float(np.abs(zh).max(initial=0.0))
    which: Which = "y" if ay >= az else "z"
    arr = yh if which == "y" else zh
    row, k = divmod(int(np.argmax(np.abs(arr))), model.d)
    i, j = (int(a) for a in g.written[row])
    return {
        "edge": [i, j], "which": which, "graph": g.name, "coordinate": k,
        "value": float(arr[row, k] * g.sign[row]),
    }


def _assumption3(
    model: _Model, g: _GraphSystem, tq: Fraction, state: np.ndarray, exact: tuple[list[Any], list[Any]] | None
) -> dict[str, Any] | None:
    """Assumption 3 for the edges of the incoming graph ``g`` at the instant ``tq`` (None: holds)."""
    if len(g.index) == 0:
        return None
    t = float(tq)
    yh, zh = model.normalized(g, t, state)
    mags: dict[Which, np.ndarray] = {}
    which: Which
    pairs: tuple[tuple[Which, np.ndarray], ...] = (("y", yh), ("z", zh))
    for which, arr in pairs:
        mag = np.abs(arr)
        mag = np.where(np.isfinite(mag), mag, np.inf)
        if exact is not None:
            # near the boundary, decide from the design's exact numbers (t = 0 only)
            for row, k in np.argwhere(np.abs(mag - 1.0) < 1e-9):
                verdict = _exact_inside(model, g, which, int(row), int(k), exact)
                if verdict is not None:
                    mag[row, k] = 0.5 if verdict else 1.0
        mags[which] = mag
    outside = {w: m >= 1.0 for w, m in mags.items()}
    count = int(sum(int(o.sum()) for o in outside.values()))
    if count == 0:
        return None
    which = "y" if outside["y"].any() else "z"
    row, k = divmod(int(np.flatnonzero(outside[which].ravel())[0]), model.d)
    arr = yh if which == "y" else zh
    i, j = (int(a) for a in g.written[row])
    value = float(np.clip(arr[row, k] * g.sign[row], -1e300, 1e300))
    symbol = "ŷ" if which == "y" else "ẑ"
    when = "t = 0" if tq == 0 else f"the switching instant t = {format_exact(tq)}"
    coord = f", coordinate {k + 1}" if model.d > 1 else ""
    others = f" ({count - 1} more edge values outside)" if count > 1 else ""
    return {
        "message": (
            f"Assumption 3 fails at {when}: edge [{i}, {j}] of graph {g.name!r} switches in with "
            f"|{symbol}| = {abs(value):.6g} ≥ 1{coord}{others}; the protocol is undefined there "
            f"(ε = ln((1+ŝ)/(1−ŝ)) needs |ŝ| < 1). Widen ρ_{which} at that instant, or change the "
            "initial state or the switching so that the edge enters inside its funnel"
        ),
        "t_event": t, "t_event_exact": tq, "edge": [i, j], "which": which, "graph": g.name,
        "coordinate": k, "value": value,
    }


def _exact_inside(
    model: _Model, g: _GraphSystem, which: Which, row: int, k: int, exact: tuple[list[Any], list[Any]]
) -> bool | None:
    """Exactly whether edge ``row`` of ``g`` starts strictly inside its funnel (None: undecided)."""
    i, j = (int(a) for a in g.written[row])
    rows = exact[0] if which == "y" else exact[1]

    def coord(a: Any) -> Fraction:
        return Fraction(a[k] if isinstance(a, tuple) else a)

    magnitude = abs(coord(rows[i - 1]) - coord(rows[j - 1]))
    try:
        return rho_at_zero_exceeds(model.function_of(which, i, j), magnitude)
    except Exception:  # noqa: BLE001 - an undecidable constant falls back to floating point
        return None


@dataclass
class _SegmentOutcome:
    status: Status
    message: str
    t: float
    state: np.ndarray
    where: dict[str, Any] = field(default_factory=dict)


class _Budget(Exception):
    """The wall-time budget ran out inside the right-hand side."""


def _budget_message(wall_time: float, t: float) -> str:
    return (
        f"wall-time budget of {wall_time:g} s exhausted at t = {t:.6g} before the horizon; raise "
        "simulation.wall_time (or wall_time=…), shorten the horizon or loosen rtol/atol"
    )


def _worst(yh: np.ndarray, zh: np.ndarray) -> float:
    return max(float(np.abs(yh).max(initial=0.0)), float(np.abs(zh).max(initial=0.0)))


def _integrate_segment(
    model: _Model, run: _Run, g: _GraphSystem, t0: float, t1: float, state: np.ndarray, opts: _Options
) -> _SegmentOutcome:
    """Integrate one dwell segment on graph ``g`` from the exact switching instant ``t0``."""
    run.segments += 1
    run.t_last = t0
    run.active[g.index] = True
    m, d = len(g.index), model.d
    seg_max_y = np.zeros(m)
    seg_max_z = np.zeros(m)
    trace: list[tuple[float, np.ndarray, np.ndarray]] = []
    counter = {"nfev": 0, "njev": 0}

    def record(t: float, s: np.ndarray, yh: np.ndarray, zh: np.ndarray) -> None:
        np.maximum(seg_max_y, np.abs(yh).max(axis=1, initial=0.0), out=seg_max_y)
        np.maximum(seg_max_z, np.abs(zh).max(axis=1, initial=0.0), out=seg_max_z)
        if run.keep:
            run.times.append(t)
            run.states.append(np.array(s, copy=True))
            trace.append((t, yh * g.sign[:, None], zh * g.sign[:, None]))

    def finish(
        status: Status, message: str, t: float, s: np.ndarray, where: dict[str, Any] | None = None
    ) -> _SegmentOutcome:
        run.max_y[g.index] = np.maximum(run.max_y[g.index], seg_max_y)
        run.max_z[g.index] = np.maximum(run.max_z[g.index], seg_max_z)
        run.nfev += counter["nfev"]
        run.njev += counter["njev"]
        run.t_last = t
        if run.keep:
            run.traces.append(SegmentTrace(
                t0, t, g.name, g.written, g.index.copy(), np.array([p[0] for p in trace]),
                np.array([p[1] for p in trace]).reshape(len(trace), m, d),
                np.array([p[2] for p in trace]).reshape(len(trace), m, d),
            ))
        return _SegmentOutcome(status, message, t, s, where or {})

    solvers: list[OdeSolver] = []
    try:
        return _step_segment(model, run, g, t0, t1, state, opts, record, finish, counter, solvers)
    except _Abort as exc:
        return finish("error", str(exc), run.t_last, state)
    finally:
        # scipy's solvers reference themselves through their wrapped fun/jac closures, so only the
        # cyclic GC would free them (and their (stages × states) work arrays): break the cycles
        for solver in solvers:
            solver.__dict__.clear()


def _step_segment(
    model: _Model, run: _Run, g: _GraphSystem, t0: float, t1: float, state: np.ndarray, opts: _Options,
    record: Callable[..., None], finish: Callable[..., _SegmentOutcome], counter: dict[str, int],
    solvers: list[OdeSolver],
) -> _SegmentOutcome:
    nd = model.n * model.d
    yh0, zh0 = model.normalized(g, t0, state)
    record(t0, state, yh0, zh0)
    # an edge that switched in (Assumption 3 holds) closer to the boundary than the margin gets
    # the threshold halfway between its entry value and 1
    limit = max(opts.limit, 0.5 * (1.0 + _worst(yh0, zh0)))
    if len(g.index) == 0:
        # no edge: free flight, exact
        def flight(t: float) -> np.ndarray:
            s = state.copy()
            s[:nd] += (t - t0) * state[nd:]
            return s

        for t in [*run.grid(t0, t1), t1]:
            record(t, flight(t), yh0, zh0)
        return finish("ok", "", t1, flight(t1))

    def fun(t: float, s: np.ndarray) -> np.ndarray:
        counter["nfev"] += 1
        if counter["nfev"] % 32 == 0 and time.monotonic() > opts.deadline:
            raise _Budget()
        return model.rhs(g, t, s)

    def make_solver(method: str, t_start: float, s_start: np.ndarray) -> OdeSolver:
        kwargs: dict[str, Any] = {"rtol": opts.rtol, "atol": opts.atol}
        if method in _IMPLICIT:
            dense_jac = method == "LSODA"

            def jac(t: float, s: np.ndarray) -> Any:
                counter["njev"] += 1
                matrix = model.jacobian(g, t, s)
                return matrix.toarray() if dense_jac else matrix

            kwargs["jac"] = jac
        kwargs.update(opts.solver_options)
        if method not in run.methods:
            run.methods.append(method)
        solvers.append(_METHODS[method](fun, t_start, s_start, t1, **kwargs))
        return solvers[-1]

    primary, _, fallback = opts.method.partition(_SWITCH)
    current = primary
    try:
        solver = make_solver(current, t0, state)
    except _Budget:
        return finish("error", _budget_message(opts.wall_time, t0), t0, state)

    t_prev, s_prev = t0, state
    nlu_seen = 0
    segment_steps = 0
    while solver.status == "running":
        if run.steps >= opts.max_steps:
            return finish(
                "error",
                f"max_steps = {opts.max_steps} accepted steps reached at t = {t_prev:.6g}, before the "
                "horizon; raise max_steps (simulation.max_steps) or loosen rtol/atol",
                t_prev, s_prev,
            )
        if time.monotonic() > opts.deadline:
            return finish("error", _budget_message(opts.wall_time, t_prev), t_prev, s_prev)
        if fallback and current == primary and segment_steps >= _STIFF_SWITCH_STEPS:
            # the explicit method is crawling: the segment is stiff (|ŝ| near 1), go implicit
            current, nlu_seen = fallback, 0
            try:
                solver = make_solver(current, t_prev, s_prev)
            except _Budget:
                return finish("error", _budget_message(opts.wall_time, t_prev), t_prev, s_prev)
        try:
            message = solver.step()
        except _Budget:
            return finish("error", _budget_message(opts.wall_time, t_prev), t_prev, s_prev)
        except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
            # e.g. a singular iteration matrix (superlu) when J is astronomically large
            solver.status = "failed"
            message = f"{type(exc).__name__}: {exc}"
        nlu = int(getattr(solver, "nlu", 0) or 0)
        run.nlu += nlu - nlu_seen
        nlu_seen = nlu
        if solver.status == "failed" and fallback and current == primary:
            segment_steps = _STIFF_SWITCH_STEPS
            continue
        if solver.status == "failed":
            yh, zh = model.normalized(g, t_prev, s_prev)
            near = _worst(yh, zh)
            if near > 1.0 - _STALL_NEAR:
                where = _locate(model, g, yh, zh)
                where["t_event"] = t_prev
                symbol = "ŷ" if where["which"] == "y" else "ẑ"
                return finish(
                    "funnel-breach",
                    f"the integrator stalled at t = {t_prev:.9g} with |{symbol}| = {near:.9g} on edge "
                    f"{where['edge']} of graph {g.name!r} ({message}): the closed loop is being driven "
                    "out of the funnel (J → ∞ at its boundary)",
                    t_prev, s_prev, where,
                )
            return finish(
                "error", f"the integrator ({current}) failed at t = {t_prev:.9g}: {message}",
                t_prev, s_prev,
            )
        segment_steps += 1
        run.steps += 1
        t_new, s_new = float(solver.t), np.array(solver.y, copy=True)
        dense = solver.dense_output()
        # raw (unsaturated) normalized errors at the midpoint, the output grid and the step's end
        checkpoints = sorted({0.5 * (t_prev + t_new), *run.grid(t_prev, t_new)})
        evaluated: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        breach_at: float | None = None
        for t in [*checkpoints, t_new]:
            s = s_new if t == t_new else dense(t)
            yh, zh = model.normalized(g, t, s)
            if not _worst(yh, zh) < limit:
                breach_at = t
                break
            evaluated.append((t, s, yh, zh))
        for item in evaluated:
            record(*item)
        if breach_at is None:
            t_prev, s_prev = t_new, s_new
            run.t_last = t_new
            continue
        t_lo = evaluated[-1][0] if evaluated else t_prev
        t_ev, s_ev = _root(model, g, dense, t_lo, breach_at, limit)
        yh, zh = model.normalized(g, t_ev, s_ev)
        record(t_ev, s_ev, yh, zh)
        where = _locate(model, g, yh, zh)
        where["t_event"] = t_ev
        symbol = "ŷ" if where["which"] == "y" else "ẑ"
        coord = f", coordinate {where['coordinate'] + 1}" if model.d > 1 else ""
        return finish(
            "funnel-breach",
            f"|{symbol}| reached the funnel boundary (|{symbol}| ≥ {limit:.9g}) on edge {where['edge']} "
            f"of graph {g.name!r} at t = {t_ev:.9g}{coord}: "
            f"the closed loop leaves the {where['which']} funnel inside a dwell segment, so Theorem 1's "
            "conclusion fails for this initial state (check ᾱ, the conditions and the gains)",
            t_ev, s_ev, where,
        )
    return finish("ok", "", t1, s_prev)


def _root(
    model: _Model, g: _GraphSystem, dense: Any, t_lo: float, t_hi: float, limit: float
) -> tuple[float, np.ndarray]:
    """First instant in (t_lo, t_hi] where max |ŝ| reaches ``limit`` (bisection on the dense output)."""
    from scipy.optimize import brentq

    def h(t: float) -> float:
        yh, zh = model.normalized(g, t, dense(t))
        value = max(float(np.abs(yh).max(initial=0.0)), float(np.abs(zh).max(initial=0.0)))
        return limit - value if math.isfinite(value) else -1.0

    if h(t_lo) <= 0:
        t_ev = t_lo
    elif h(t_hi) > 0:  # the breach was seen at the step's end state, the interpolant disagrees
        t_ev = t_hi
    else:
        eps = float(np.finfo(float).eps)
        t_ev = brentq(h, t_lo, t_hi, xtol=4 * eps * max(1.0, abs(t_hi)), rtol=4 * eps)
        # take the bracket side at or past the boundary so that the reported value is ≥ limit
        if h(t_ev) > 0:
            t_ev = np.nextafter(t_ev, t_hi)
            t_ev = min(t_ev, t_hi)
    return float(t_ev), np.asarray(dense(t_ev))


# ---------------------------------------------------------------------------------------------
# Validation (what ``check`` runs)


def validate(
    design: Design, *, samples: int | None = None, seed: int | None = None, horizon: Any = None,
    **options: Any,
) -> ValidationOutcome:
    """Simulate the design's ``initial_state``, or else ``samples`` seeded random initial states
    inside the funnels, and aggregate (``ok`` only if every run is ok; stops at the first failure).

    The wall-time budget (``simulation.wall_time`` or ``wall_time=``) is shared by all runs;
    other keyword options go to `simulate`."""
    settings = design.simulation
    budget = float(options.pop("wall_time", None) or getattr(settings, "wall_time", DEFAULT_WALL_TIME))
    end = time.monotonic() + budget
    if design.initial_state is not None:
        starts: list[Any] = [None]
    else:
        count = settings.samples if samples is None else samples
        starts = list(sample_initial_states(design, count, settings.seed if seed is None else seed))
    results: list[SimulationResult] = []
    for start in starts:
        left = max(end - time.monotonic(), 1e-3)
        res = simulate(design, horizon=horizon, initial_state=start, wall_time=left, **options)
        results.append(res)
        if not res.ok:
            break
    my = max((r.max_abs_yhat for r in results), default=0.0)
    mz = max((r.max_abs_zhat for r in results), default=0.0)
    failing = next((r for r in results if not r.ok), None)
    if failing is None:
        what = "the design's initial_state" if design.initial_state is not None else (
            f"{len(results)} sampled initial states (seed {settings.seed if seed is None else seed})"
        )
        return ValidationOutcome(
            "ok", my, mz, None, None, None, len(results),
            f"simulated {what}: every run stayed inside both funnels "
            f"(max |ŷ| = {my:.4g}, max |ẑ| = {mz:.4g})",
            tuple(results),
        )
    label = "the design's initial_state" if design.initial_state is not None else (
        f"sampled initial state {len(results)} of {len(starts)}"
    )
    return ValidationOutcome(
        failing.status, my, mz, failing.t_event, failing.edge, failing.which, len(results),
        f"{label}: {failing.message}", tuple(results),
    )
