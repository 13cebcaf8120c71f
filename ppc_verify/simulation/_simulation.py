"""Closed-loop simulation of protocol (u1) under switching (docs/theory.md), with funnel and Assumption 3 checks.

The closed loop is ``ẋ = v``, ``v̇ = −B F_y(ŷ) − φ B F_z(ẑ)`` with ``F(ŝ) = J(ŝ) ε(ŝ)``,
``ε(ŝ) = 2 artanh(ŝ)`` and ``J = 2/(1 − ŝ²)`` (``"jacobian": "paper"``) or ``2/(ρ(1 − ŝ²))``
(``"chain-rule"``), for the graph active at ``t``; one funnel per edge and coordinate.

How it is integrated:

- one fresh integration per dwell segment, started exactly at each switching instant (the
  right-hand side jumps there), with a scipy ``OdeSolver`` (or, for RK45 and DOP853, the same
  method from `ppc_verify.simulation._dopri`) stepped by hand (what ``solve_ivp`` does inside) so that
  every accepted step is checked, counted and timed;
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
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import scipy.sparse as sp

from .._errors import InputError
from ..design._graphs import first_occurrences, union_keys
from ..design._initial import StateValues
from ..design._model import Design
from ..design._numbers import format_exact
from ..design._performance import PerformanceFunction, edge_function_codes, rho_at_zero_exceeds
from ..design._state_models import InitialState
from ..theorem._topology import signal_of
from ._dopri import DOP853, DormandPrince, Stepper
from ._kernels import COMPILE_MIN_SIZE, compiled_closed_loop, use_compiled
from ._sampling import sample_initial_states

if TYPE_CHECKING:
    from scipy.integrate._ivp.base import OdeSolver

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
dimension); above, an explicit method (RK45, or DOP853 from `_AUTO_DOP853_MIN_STATES`),
switching to BDF with the sparse analytic Jacobian in a segment that turns out stiff."""
_AUTO_DOP853_MIN_STATES = 2_000
"""``method="auto"``: DOP853 instead of RK45 from this many states: at rtol 1e-8 it needs ≈ 30 %
fewer evaluations and a third of the steps (docs/performance.md, 'Large designs'); the designs
below keep RK45, and their results."""
_SWITCH = "+"
_STIFF_SWITCH_STEPS = 200
"""Accepted explicit steps in one dwell segment after which ``auto`` may switch to BDF (RK45, 6
evaluations a step; DOP853, 12 a step, after half as many: the same evaluations)."""
_CRAWL_FACTOR = 4
"""... when, at the last step's size, the rest of the segment would take more than this many
times the steps taken so far (the explicit method crawls: the segment is stiff)."""

_METHODS = ("LSODA", "BDF", "Radau", "RK45", "RK23", "DOP853")
_IMPLICIT = {"BDF", "Radau", "LSODA"}
_OWN_STEPPERS: dict[str, type[DormandPrince] | type[DOP853]] = {"RK45": DormandPrince, "DOP853": DOP853}
_OWN_STEPPER_OPTIONS = {"first_step", "max_step"}
"""``RK45`` and ``DOP853`` are `ppc_verify.simulation._dopri`'s (the same steps as scipy's) unless other
solver options are given; the other methods are scipy's, imported when first used."""


def _solver_class(method: str) -> type[OdeSolver]:
    """scipy's ``OdeSolver`` class for ``method`` (``scipy.integrate`` costs ≈ 0.2 s to import)."""
    import scipy.integrate

    solver: type[OdeSolver] = getattr(scipy.integrate, method)
    return solver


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
        from ..report._html import simulation_html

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
        exps = [(f.path, params) for f in funcs if (params := f.spec.parameters()) is not None]
        self.n_exp = len(exps)
        self.r0 = np.array([_float_of(s[0], f"{p}.rho0") for p, s in exps])
        self.ri = np.array([_float_of(s[1], f"{p}.rho_inf") for p, s in exps])
        self.rate = np.array([_float_of(s[2], f"{p}.rate") for p, s in exps])
        self.exprs: list[tuple[str, Callable[[float], Any]]] = [
            (f.path, f.numpy_function()) for f in funcs if f.spec.parameters() is None
        ]
        self.paths = [p for p, _ in exps] + [p for p, _ in self.exprs]
        self._params = [
            (float(a - b), float(b), -float(g)) for a, b, g in zip(self.r0, self.ri, self.rate, strict=True)
        ]
        self._scalar = not self.exprs and self.n_exp <= 8

    def values(self, t: float) -> np.ndarray:
        if self._scalar:
            # a few exponentials: plain floats are several times cheaper than tiny numpy arrays
            try:
                found = [a * math.exp(g * t) + b for a, b, g in self._params]
            except OverflowError:
                found = []
            if found and all(0 < v < math.inf for v in found):
                return np.array(found)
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


def _function_codes(
    design: Design, which: Which, edges: np.ndarray
) -> tuple[_FunnelTable, np.ndarray, list[PerformanceFunction]]:
    """The funnel table for y or z (exponentials first, vectorized) and, for every edge of
    ``edges``, its column in the table (`ppc_verify.design._performance.edge_function_codes`)."""
    funcs, codes = edge_function_codes(design, which, edges)
    order = sorted(range(len(funcs)), key=lambda k: funcs[k].spec.parameters() is None)
    position = np.empty(len(funcs), dtype=np.intp)
    position[order] = np.arange(len(funcs))
    ordered = [funcs[k] for k in order]
    return _FunnelTable(ordered), position[codes], ordered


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


def _force_inplace(s: np.ndarray) -> None:
    """``s ← J(ŝ) ε(ŝ) = 4 artanh(ŝ)/((1 − ŝ)(1 + ŝ))`` of ``ŝ`` saturated to ``±_S_MAX``, in place."""
    np.clip(s, -_S_MAX, _S_MAX, out=s)
    den = 1.0 - s
    den *= 1.0 + s
    np.arctanh(s, out=s)
    s *= 4.0
    s /= den


def _force(s: np.ndarray) -> np.ndarray:
    """``J(ŝ) ε(ŝ)`` on a saturated copy of ``ŝ`` (`_force_inplace` on a copy)."""
    out = np.array(s, dtype=float, copy=True)
    _force_inplace(out)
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
    uniform_y: int = -1  # the one funnel column every edge uses, or −1
    uniform_z: int = -1
    negB: sp.csr_matrix | None = None  # −B, for the acceleration
    jac_structure: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None = None


def _column(rho: np.ndarray) -> np.ndarray:
    """ρ per edge as a column (M, 1) that broadcasts over coordinates; one shared ρ stays (1,)."""
    return rho[:, None] if len(rho) != 1 else rho


def _uniform(codes: np.ndarray) -> int:
    """The code all entries share, or −1."""
    return int(codes[0]) if len(codes) and (codes == codes[0]).all() else -1


class _Model:
    """Everything the integration needs, built once per design."""

    def __init__(self, design: Design, *, compiled: bool | None = None) -> None:
        """``compiled``: use the numba kernels (True), never (False), or above
        `ppc_verify.simulation._kernels.COMPILE_MIN_SIZE` agents when numba is installed (None)."""
        gains = design.gains
        self.compiled = compiled
        if gains.phi is None:
            raise InputError("gains.phi is required to simulate protocol (u1)", path="gains.phi")
        self.design = design
        self.phi = float(gains.phi)
        self.chain = design.jacobian == "chain-rule"
        self.n, self.d = design.agents, design.dimension
        n = self.n
        # union of all graphs' edges as int64 keys lo·(n+1) + hi, in order of first appearance
        written_all = [design.graph_edges(name) for name in design.graphs]
        cat = design.union_edges()
        first, rank_of, _ = first_occurrences(union_keys(cat, n))
        self.edges: np.ndarray = cat[first]
        """Every edge of every graph once, as first written, shape (M, 2)."""
        self.table_y, codes_y, self.funcs_y = _function_codes(design, "y", self.edges)
        self.table_z, codes_z, self.funcs_z = _function_codes(design, "z", self.edges)
        ui = (self.edges[:, 0] - 1).astype(np.intp)
        uj = (self.edges[:, 1] - 1).astype(np.intp)
        self.graphs: dict[str, _GraphSystem] = {}
        offset = 0
        for name, written in zip(design.graphs, written_all, strict=True):
            m = len(written)
            idx = rank_of[offset:offset + m].astype(np.intp)
            offset += m
            sign = np.where(written[:, 0] == self.edges[idx, 0], 1.0, -1.0)
            rows = np.concatenate([np.arange(m), np.arange(m)])
            cols = np.concatenate([ui[idx], uj[idx]])
            vals = np.concatenate([np.ones(m), -np.ones(m)])
            bt = sp.csr_matrix((vals, (rows, cols)), shape=(m, n))
            b = bt.T.tocsr()
            self.graphs[name] = _GraphSystem(
                name, idx, written, sign, ui[idx], uj[idx], bt, b, codes_y[idx], codes_z[idx],
                _uniform(codes_y[idx]), _uniform(codes_z[idx]), -b,
            )
        self.codes_y, self.codes_z = codes_y, codes_z

    def function_of(self, which: Which, edge: int) -> PerformanceFunction:
        """The performance function of union edge ``edge`` (for exact decisions)."""
        funcs, codes = (self.funcs_y, self.codes_y) if which == "y" else (self.funcs_z, self.codes_z)
        return funcs[int(codes[edge])]

    # -- evaluation ------------------------------------------------------------------------

    def _rhos(self, g: _GraphSystem, t: float) -> tuple[np.ndarray, np.ndarray]:
        """ρ_y, ρ_z of ``g``'s edges at ``t``: shape (M,), or (1,) when all edges share one."""
        vy, vz = self.table_y.values(t), self.table_z.values(t)
        ry = vy[g.uniform_y:g.uniform_y + 1] if g.uniform_y >= 0 else vy[g.code_y]
        rz = vz[g.uniform_z:g.uniform_z + 1] if g.uniform_z >= 0 else vz[g.code_z]
        return ry, rz

    def _errors(
        self, g: _GraphSystem, t: float, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Raw ŷ, ẑ (shape (M, d), union orientation) and the edges' ρ_y, ρ_z (broadcastable:
        shape (M, 1), or (1,) when all edges share one function)."""
        nd = self.n * self.d
        x = state[:nd].reshape(self.n, self.d)
        v = state[nd:].reshape(self.n, self.d)
        if self.d == 1:
            e, ry, rz = self._pair_errors(g, t, state)
            return e[0][:, None], e[1][:, None], _column(ry), _column(rz)
        ry, rz = self._rhos(g, t)
        ry, rz = _column(ry), _column(rz)
        with np.errstate(all="ignore"):
            return (g.Bt @ x) / ry, (g.Bt @ v) / rz, ry, rz

    def _pair_errors(self, g: _GraphSystem, t: float, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dimension 1: raw ŷ, ẑ as the two rows of one (2, M) array (y = x_i − x_j by gathers,
        cheaper than a sparse product's dispatch; both at once halve the numpy calls) and the
        edges' ρ_y, ρ_z (shape (M,), or (1,) when all edges share one function)."""
        ry, rz = self._rhos(g, t)
        pair = state.reshape(2, self.n)
        with np.errstate(all="ignore"):
            e = pair.take(g.tail, axis=1)
            e -= pair.take(g.head, axis=1)
            if len(ry) == 1 and len(rz) == 1:
                e /= np.array([ry, rz])
            else:
                e[0] /= ry
                e[1] /= rz
        return e, ry, rz

    def normalized(self, g: _GraphSystem, t: float, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw ŷ, ẑ (shape (M, d), union orientation) at one state."""
        yhat, zhat, _, _ = self._errors(g, t, state)
        return yhat, zhat

    def fused_scan(self, g: _GraphSystem) -> bool:
        """Whether a step's funnel check is the fused scan (from `COMPILE_MIN_SIZE` elements,
        whichever evaluates it, so that the compiled kernel and numpy give the same results)."""
        return max(self.n, len(g.index)) >= COMPILE_MIN_SIZE

    def uses_kernel(self, g: _GraphSystem) -> bool:
        """Whether ``g`` is evaluated by the compiled kernels (see ppc_verify.simulation._kernels)."""
        return use_compiled(max(self.n, len(g.index)), self.compiled)

    def rhs(self, g: _GraphSystem, t: float, state: np.ndarray) -> np.ndarray:
        """``[v, −B (F_y(ŷ) + φ F_z(ẑ))]`` on graph ``g`` (fused: compiled kernel or in-place numpy)."""
        return self.rhs_into(g, t, state, np.empty_like(state))

    def rhs_into(self, g: _GraphSystem, t: float, state: np.ndarray, out: np.ndarray) -> np.ndarray:
        """`rhs` written into ``out`` (shape of ``state``, contiguous), which is returned."""
        if self.uses_kernel(g):
            ry, rz = self._rhos(g, t)
            kernel, _ = compiled_closed_loop()
            code = kernel(state, g.tail, g.head, ry, rz, self.phi, self.chain, self.d, _S_MAX, out)
            if code:
                self._not_finite(t, state)
            return out
        if not np.isfinite(state).all():
            self._not_finite(t, state)
        nd = self.n * self.d
        if self.d == 1:
            acc = self._acceleration_d1(g, t, state)
        else:
            fy, fz, ry, rz = self._errors(g, t, state)
            with np.errstate(all="ignore"):
                _force_inplace(fy)
                _force_inplace(fz)
                if self.chain:
                    fy /= ry
                    fz /= rz
                fz *= self.phi
                fy += fz
                acc = g.negB @ fy
        if not np.isfinite(acc).all():
            self._not_finite(t, state)
        out[:nd] = state[nd:]
        out[nd:] = acc.ravel()
        return out

    def _acceleration_d1(self, g: _GraphSystem, t: float, state: np.ndarray) -> np.ndarray:
        """Dimension 1: ``−B (F_y + φ F_z)`` with ŷ and ẑ in one array (the same operations,
        element by element, as for ``d > 1``)."""
        e, ry, rz = self._pair_errors(g, t, state)
        with np.errstate(all="ignore"):
            _force_inplace(e)
            if self.chain:
                e[0] /= ry
                e[1] /= rz
            f = e[0]
            e[1] *= self.phi
            f += e[1]
            acc = np.bincount(g.head, weights=f, minlength=self.n)
            acc -= np.bincount(g.tail, weights=f, minlength=self.n)
        return acc

    def _not_finite(self, t: float, state: np.ndarray) -> None:
        if not np.isfinite(state).all():
            raise _Abort(f"the state became non-finite at t = {t:.12g}")
        raise _Abort(f"the control input overflowed at t = {t:.12g} (states of magnitude "
                     f"{float(np.abs(state).max()):.3g})")

    def scan(self, g: _GraphSystem, t: float, state: np.ndarray, max_y: np.ndarray, max_z: np.ndarray,
             limit: float) -> float:
        """Largest raw ``|ŷ|``, ``|ẑ|`` at one state (inf for NaN); below ``limit`` the per-edge
        maxima ``max_y``, ``max_z`` (shape (M,)) are raised to this state's values."""
        if self.uses_kernel(g):
            ry, rz = self._rhos(g, t)
            _, kernel = compiled_closed_loop()
            return float(kernel(state, g.tail, g.head, ry, rz, self.d, max_y, max_z, limit))
        yh, zh = self.normalized(g, t, state)
        np.abs(yh, out=yh)
        np.abs(zh, out=zh)
        worst = max(float(yh.max(initial=0.0)), float(zh.max(initial=0.0)))
        if not worst < limit:
            return worst if worst == worst else math.inf
        np.maximum(max_y, yh[:, 0] if self.d == 1 else yh.max(axis=1), out=max_y)
        np.maximum(max_z, zh[:, 0] if self.d == 1 else zh.max(axis=1), out=max_z)
        return worst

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


def _initial_arrays(design: Design, initial_state: Any) -> tuple[np.ndarray, np.ndarray, StateValues | None]:
    """Float arrays (N, d) and, for the design's own initial state, its exact values for t = 0."""
    n, d = design.agents, design.dimension
    if initial_state is None:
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
        self.next_step = math.inf  # auto: the first trial step of the next segment (see _dopri)
        self.workspace: dict[str, np.ndarray] = {}  # the own steppers' arrays, segment after segment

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
    compiled: bool | None = None,
) -> SimulationResult:
    """Simulate the closed loop of protocol (u1) from ``initial_state`` over ``[0, horizon]``.

    Options left at None come from ``design.simulation`` (defaults: horizon 5, ``rtol`` 1e-8,
    ``atol`` 1e-10, ``method`` "auto" — LSODA with the analytic Jacobian up to 200 states, else
    RK45 (DOP853 from 2000 states), switching to BDF with the sparse analytic Jacobian in a
    segment that turns out stiff —,
    ``max_steps`` 200000 accepted steps in all, ``wall_time`` 120 s). ``breach_margin``: inside a
    segment ``|ŝ| ≥ 1 − breach_margin`` is a funnel breach.
    ``initial_state`` (default: the design's) is an `InitialState`, a mapping with ``x``/``v``,
    or a pair ``(x, v)`` of arrays of shape (agents,) or (agents, dimension).
    ``keep_trajectories`` records every accepted step plus ``output_points`` uniform instants.
    ``solver_options`` go to the ``OdeSolver`` (e.g. ``max_step``, ``first_step``; RK45 and
    DOP853 are `ppc_verify.simulation._dopri`'s, the same steps as scipy's, unless other options are given).
    ``compiled``: evaluate with the numba kernels (True; needs the ``fast`` extra), with numpy
    (False), or numba from `ppc_verify.simulation._kernels.COMPILE_MIN_SIZE` agents up when installed (None).
    Raises `InputError` on misuse; every outcome, including running out of budget, is a
    `SimulationResult`.
    """
    horizon_q, rtol, atol, method, max_steps, wall_time = resolve_settings(
        design, horizon=horizon, rtol=rtol, atol=atol, method=method, max_steps=max_steps,
        wall_time=wall_time, breach_margin=breach_margin,
    )
    if output_points < 2:
        raise InputError("output_points must be ≥ 2")
    model = _Model(design, compiled=compiled)
    x0, v0, exact = _initial_arrays(design, initial_state)
    nd = model.n * model.d
    if method == "auto":
        method = _auto_method(2 * nd)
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
    return result("ok", ok_message(horizon_f), horizon_f, state)


def _auto_method(states: int) -> str:
    """What ``method="auto"`` integrates a system of ``states`` states with."""
    if states <= _AUTO_LSODA_MAX_STATES:
        return "LSODA"
    explicit = "DOP853" if states >= _AUTO_DOP853_MIN_STATES else "RK45"
    return f"{explicit}{_SWITCH}BDF"


def resolve_settings(
    design: Design, *, horizon: Any, rtol: float | None, atol: float | None, method: str | None,
    max_steps: int | None, wall_time: float | None, breach_margin: float,
) -> tuple[Fraction, float, float, str, int, float]:
    """Options left at None from ``design.simulation``, checked: ``(horizon, rtol, atol, method,
    max_steps, wall_time)``; raises `InputError` on a bad value."""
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
    if method != "auto" and method not in _METHODS:
        raise InputError(f"unknown method {method!r}; use 'auto' or one of {', '.join(_METHODS)}")
    return horizon_q, rtol, atol, method, max_steps, wall_time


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
    exact: StateValues | None, opts: _Options,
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
    model: _Model, g: _GraphSystem, tq: Fraction, state: np.ndarray, exact: StateValues | None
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
    model: _Model, g: _GraphSystem, which: Which, row: int, k: int, exact: StateValues
) -> bool | None:
    """Exactly whether edge ``row`` of ``g`` starts strictly inside its funnel (None: undecided)."""
    i, j = (int(a) for a in g.written[row])
    magnitude = abs(exact.exact(which, i - 1, k) - exact.exact(which, j - 1, k))
    try:
        return rho_at_zero_exceeds(model.function_of(which, int(g.index[row])), magnitude)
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

    def record(t: float, s: np.ndarray, yh: np.ndarray, zh: np.ndarray, *, store: bool = True) -> None:
        np.maximum(seg_max_y, np.abs(yh).max(axis=1, initial=0.0), out=seg_max_y)
        np.maximum(seg_max_z, np.abs(zh).max(axis=1, initial=0.0), out=seg_max_z)
        if store and run.keep:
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

    solvers: list[Stepper] = []
    try:
        return _step_segment(
            model, run, g, t0, t1, state, opts, record, finish, counter, solvers, (seg_max_y, seg_max_z)
        )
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
    solvers: list[Stepper], scan_into: tuple[np.ndarray, np.ndarray],
) -> _SegmentOutcome:
    nd = model.n * model.d
    yh0, zh0 = model.normalized(g, t0, state)
    record(t0, state, yh0, zh0)
    last = (yh0, zh0)
    limit = segment_limit(opts.limit, _worst(yh0, zh0))
    if len(g.index) == 0:
        # no edge: free flight, exact
        def flight(t: float) -> np.ndarray:
            s = state.copy()
            s[:nd] += (t - t0) * state[nd:]
            return s

        for t in [*run.grid(t0, t1), t1]:
            record(t, flight(t), yh0, zh0)
        return finish("ok", "", t1, flight(t1))

    def fun_into(t: float, s: np.ndarray, out: np.ndarray) -> None:
        counter["nfev"] += 1
        if counter["nfev"] % 32 == 0 and time.monotonic() > opts.deadline:
            raise _Budget()
        model.rhs_into(g, t, s, out)

    def fun(t: float, s: np.ndarray) -> np.ndarray:
        out = np.empty_like(s)
        fun_into(t, s, out)
        return out

    def make_solver(method: str, t_start: float, s_start: np.ndarray) -> Stepper:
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
        if method in _OWN_STEPPERS and set(opts.solver_options) <= _OWN_STEPPER_OPTIONS:
            if fallback and "first_step" not in kwargs and math.isfinite(carried):
                kwargs["first_step"] = min(carried, t1 - t_start)  # auto: the step size goes on over the switch
            kwargs["compiled"] = model.uses_kernel(g)
            kwargs["workspace"] = run.workspace
            solvers.append(_OWN_STEPPERS[method](fun_into, t_start, s_start, t1, **kwargs))
        else:
            solvers.append(_solver_class(method)(fun, t_start, s_start, t1, **kwargs))
        return solvers[-1]

    primary, _, fallback = opts.method.partition(_SWITCH)
    carried, run.next_step = run.next_step, math.inf
    switch_steps = _STIFF_SWITCH_STEPS // 2 if primary == "DOP853" else _STIFF_SWITCH_STEPS
    current = primary
    try:
        solver = make_solver(current, t0, state)
    except _Budget:
        return finish("error", _budget_message(opts.wall_time, t0), t0, state)

    t_prev, s_prev = t0, state
    nlu_seen = 0
    segment_steps = 0
    h_last, force_switch = t1 - t0, False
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
        crawling = force_switch or (t1 - t_prev) > _CRAWL_FACTOR * segment_steps * max(h_last, 1e-300)
        if fallback and current == primary and segment_steps >= switch_steps and crawling:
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
            segment_steps, force_switch = max(segment_steps, switch_steps), True
            continue
        if solver.status == "failed":
            yh, zh = model.normalized(g, t_prev, s_prev)
            near = _worst(yh, zh)
            if near > 1.0 - _STALL_NEAR:
                where = _locate(model, g, yh, zh)
                where["t_event"] = t_prev
                return finish("funnel-breach", stall_message(g.name, t_prev, near, where, str(message)),
                              t_prev, s_prev, where)
            return finish(
                "error", f"the integrator ({current}) failed at t = {t_prev:.9g}: {message}",
                t_prev, s_prev,
            )
        segment_steps += 1
        run.steps += 1
        t_new, s_new = float(solver.t), np.array(solver.y, copy=True)
        h_last = t_new - t_prev
        dense = solver.dense_output()
        probe = _probe(solver, dense, run.keep)
        # raw (unsaturated) normalized errors at the midpoint, the output grid and the step's end
        checkpoints_mid = 0.5 * (t_prev + t_new)
        checkpoints = sorted({checkpoints_mid, *run.grid(t_prev, t_new)})
        if model.fused_scan(g) and not run.keep:
            # fused scan (large designs, compiled or numpy alike): per-edge maxima from the
            # checked instants; smaller designs raise them to each step's parabola vertex
            breach_at, t_lo = _scan_step(model, g, (probe, dense), checkpoints, t_prev, t_new, s_new, limit,
                                         scan_into)
            if breach_at is None:
                t_prev, s_prev = t_new, s_new
                run.t_last = t_new
                continue
        else:
            evaluated: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
            breach_at = None
            for t in [*checkpoints, t_new]:
                s = s_new if t == t_new else probe(t)
                yh, zh = model.normalized(g, t, s)
                if not _worst(yh, zh) < limit and t != t_new and probe is not dense:
                    s = dense(t)  # what the probe flags, the accurate interpolant decides
                    yh, zh = model.normalized(g, t, s)
                if not _worst(yh, zh) < limit:
                    breach_at = t
                    break
                evaluated.append((t, s, yh, zh))
            for item in evaluated:
                record(*item)
            if breach_at is None:
                middle = next(item for item in evaluated if item[0] == checkpoints_mid)
                end = evaluated[-1]
                record(t_new, s_new, step_peak(last[0], middle[2], end[2], limit),
                       step_peak(last[1], middle[3], end[3], limit), store=False)
                last = (end[2], end[3])
                t_prev, s_prev = t_new, s_new
                run.t_last = t_new
                continue
            t_lo = evaluated[-1][0] if evaluated else t_prev
        t_ev, s_ev = _root(model, g, dense, t_lo, breach_at, limit)
        yh, zh = model.normalized(g, t_ev, s_ev)
        record(t_ev, s_ev, yh, zh)
        where = _locate(model, g, yh, zh)
        where["t_event"] = t_ev
        return finish("funnel-breach", breach_message(g.name, t_ev, limit, where, model.d), t_ev, s_ev, where)
    if current == primary:
        run.next_step = float(getattr(solver, "next_step", math.inf))
    return finish("ok", "", t1, s_prev)


def step_peak(start: np.ndarray, middle: np.ndarray, end: np.ndarray, limit: float | np.ndarray) -> np.ndarray:
    """Largest ``|ŝ|`` over one step, elementwise, from the signed values at its start, midpoint
    and end: the samples' maximum, raised to the vertex of the interpolating parabola where that
    lies inside the step (error O(h³) instead of the samples' O(h²)), and at most ``limit``."""
    c = 2.0 * (end - 2.0 * middle + start)
    b = end - start - c
    with np.errstate(all="ignore"):
        tau = -b / (2.0 * c)
        vertex = np.abs(start - b * b / (4.0 * c))
    peak = np.maximum(np.maximum(np.abs(start), np.abs(middle)), np.abs(end))
    inside = (c != 0) & (tau > 0) & (tau < 1) & np.isfinite(vertex)
    out: np.ndarray = np.where(inside, np.minimum(np.maximum(peak, vertex), limit), peak)
    return out


def segment_limit(opts_limit: float, worst_at_entry: float) -> float:
    """The breach threshold on a segment: an edge that switched in (Assumption 3 holds) closer to
    the boundary than the margin gets the threshold halfway between its entry value and 1."""
    return max(opts_limit, 0.5 * (1.0 + worst_at_entry))


def breach_message(graph: str, t_ev: float, limit: float, where: Mapping[str, Any], dimension: int) -> str:
    """The message of a funnel breach located by the event logic."""
    symbol = "ŷ" if where["which"] == "y" else "ẑ"
    coord = f", coordinate {where['coordinate'] + 1}" if dimension > 1 else ""
    return (
        f"|{symbol}| reached the funnel boundary (|{symbol}| ≥ {limit:.9g}) on edge {where['edge']} "
        f"of graph {graph!r} at t = {t_ev:.9g}{coord}: "
        f"the closed loop leaves the {where['which']} funnel inside a dwell segment, so Theorem 1's "
        "conclusion fails for this initial state (check ᾱ, the conditions and the gains)"
    )


def stall_message(graph: str, t: float, near: float, where: Mapping[str, Any], why: str) -> str:
    """The message of a breach seen as a stalled integrator next to the funnel boundary."""
    symbol = "ŷ" if where["which"] == "y" else "ẑ"
    return (
        f"the integrator stalled at t = {t:.9g} with |{symbol}| = {near:.9g} on edge "
        f"{where['edge']} of graph {graph!r} ({why}): the closed loop is being driven "
        "out of the funnel (J → ∞ at its boundary)"
    )


def ok_message(horizon: float) -> str:
    """The message of a run that stayed inside both funnels (the maxima are fields of the result)."""
    return f"every active edge stayed inside both funnels on [0, {horizon:g}]"


def _scan_step(
    model: _Model, g: _GraphSystem, interpolants: tuple[Any, Any], checkpoints: list[float], t_prev: float,
    t_new: float, s_new: np.ndarray, limit: float, scan_into: tuple[np.ndarray, np.ndarray],
) -> tuple[float | None, float]:
    """The compiled kernel's fused check of one step: raw ``|ŝ|`` at the checkpoints and the end,
    per-edge maxima raised in place while below ``limit``. Returns the first instant at or past
    ``limit`` (None if none) and the last instant checked before it. ``interpolants``: the probe
    of the checks and the dense output that decides what the probe flags (see `_probe`)."""
    probe, dense = interpolants
    t_lo = t_prev
    for t in [*checkpoints, t_new]:
        s = s_new if t == t_new else probe(t)
        worst = model.scan(g, t, s, *scan_into, limit)
        if not worst < limit and t != t_new and probe is not dense:
            worst = model.scan(g, t, dense(t), *scan_into, limit)
        if not worst < limit:
            return t, t_lo
        t_lo = t
    return None, t_lo


def _probe(solver: Stepper, dense: Any, keep: bool) -> Any:
    """The interpolant of a step's funnel checks: the solver's cheap ``probe`` when it has one
    (DOP853: the cubic Hermite of the step's ends, no evaluation), else — and always when
    trajectories are recorded — the dense output."""
    probe = getattr(solver, "probe", None)
    return dense if keep or probe is None else probe()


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
