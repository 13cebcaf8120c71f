"""What a simulation returns: its status, the integrator's statistics, the recorded trajectory,
the result of one run and the aggregate of the validation runs (see docs/api.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from fractions import Fraction
from typing import Any, Literal

import numpy as np

from .._numbers import format_exact

__all__ = [
    "IntegratorStats",
    "SegmentTrace",
    "SimulationResult",
    "SimulationStatus",
    "Status",
    "StatusName",
    "Trajectories",
    "ValidationOutcome",
    "Which",
    "status_name",
]


class SimulationStatus(StrEnum):
    """How a closed-loop run ended; the values are the JSON spellings (``status``)."""

    OK = "ok"
    FUNNEL_BREACH = "funnel-breach"
    ASSUMPTION3_VIOLATED = "assumption3-violated"
    ERROR = "error"


StatusName = Literal["ok", "funnel-breach", "assumption3-violated", "error"]
"""The spellings of `SimulationStatus`, as the report models hold them."""
Status = SimulationStatus | StatusName
"""A status as the integrators pass it (member or spelling); results store the member."""


def status_name(status: Status) -> StatusName:
    """The JSON spelling of a status."""
    return SimulationStatus(status).value

Which = Literal["y", "z"]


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

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", SimulationStatus(self.status))

    @property
    def ok(self) -> bool:
        return self.status is SimulationStatus.OK

    def _repr_html_(self) -> str:
        """Jupyter display: status, maxima and the funnel plot of the normalized errors."""
        from .._display import View, render

        return render(View.SIMULATION_HTML, self)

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
        """The text ``ppc-verify simulate`` prints (`ppc_verify.report._run_text.render_simulation`)."""
        from .._display import View, render

        return render(View.SIMULATION_TEXT, self)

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

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", SimulationStatus(self.status))

    def to_json(self) -> dict[str, Any]:
        """The report's ``simulation`` object; no maxima (``null``) when no run got past t = 0."""
        started = not self.results or any(r.t_final > 0 for r in self.results)
        my, mz = (self.max_abs_yhat, self.max_abs_zhat) if started else (None, None)
        return {
            "status": self.status, "max_abs_yhat": my, "max_abs_zhat": mz,
            "t_event": self.t_event, "edge": self.edge, "which": self.which, "runs": self.runs,
            "message": self.message,
        }
