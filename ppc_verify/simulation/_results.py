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
    "ConsensusSummary",
    "ControlSummary",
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
class ControlSummary:
    """The simulated control input ``u_i(t) = −Σ_l b_il f_l`` (the acceleration half of the
    right-hand side) over the accepted steps: the largest ``|u_i,k|`` (``peak``, at ``agent``,
    1-based, ``coordinate``, 0-based, and ``t``) and the RMS
    ``sqrt(∫ mean_i,k u_i,k² dt / t_final)`` (trapezoidal rule on the steps). Floats from the
    integration: evidence, not a bound (docs/theory.md, "Control effort")."""

    peak: float
    agent: int
    coordinate: int
    t: float
    rms: float

    def to_json(self) -> dict[str, Any]:
        return {"peak": self.peak, "agent": self.agent, "coordinate": self.coordinate, "t": self.t,
                "rms": self.rms}


@dataclass(frozen=True)
class ConsensusSummary:
    """The disagreement over all agents (``max_i s_i,k − min_i s_i,k``, largest over the
    coordinates ``k``): ``position`` and ``velocity`` at the end of the run; ``time``, after which
    both stayed below ``tolerance`` up to the end (None: not below at the end); ``rate``, the
    least-squares decay rate of ``log max(position, velocity disagreement)`` over the second half
    of the run (None: too few positive samples); docs/theory.md, "Consensus"."""

    position: float
    velocity: float
    time: float | None
    rate: float | None
    tolerance: Fraction

    def to_json(self) -> dict[str, Any]:
        return {"position": self.position, "velocity": self.velocity, "time": self.time, "rate": self.rate,
                "tolerance": format_exact(self.tolerance)}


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
    u: np.ndarray | None = None
    """The control input at ``times``, shape of ``x`` (after a switching instant: the incoming
    graph's)."""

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
    control: ControlSummary | None = None
    consensus: ConsensusSummary | None = None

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
            "control": None if self.control is None else self.control.to_json(),
            "consensus": None if self.consensus is None else self.consensus.to_json(),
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
    u_max: Fraction | None = None
    require_consensus: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", SimulationStatus(self.status))

    def control_json(self) -> dict[str, Any] | None:
        """The largest peak ``|u|`` over the runs (with its run, agent, coordinate, instant), the
        largest RMS, and — when the design declares ``limits.u_max`` — whether the simulated peak
        is at most ``u_max`` (the float peak compared exactly with the exact limit)."""
        runs = [(k, r.control) for k, r in enumerate(self.results, start=1) if r.control is not None]
        if not runs:
            return None
        run, worst = max(runs, key=lambda item: item[1].peak)
        out = {**worst.to_json(), "rms": max(c.rms for _, c in runs), "run": run,
               "u_max": None if self.u_max is None else format_exact(self.u_max), "within": None}
        if self.u_max is not None:
            out["within"] = Fraction(worst.peak) <= self.u_max
        return out

    def consensus_json(self) -> dict[str, Any] | None:
        """The largest disagreement at the end and the latest consensus time over the runs (null
        when a run did not reach consensus), the slowest rate; ``reached``: every run got to the
        horizon with its disagreement below the tolerance from ``time`` on."""
        runs = [r for r in self.results if r.consensus is not None]
        if not runs:
            return None
        summaries = [r.consensus for r in runs if r.consensus is not None]
        reached = len(runs) == len(self.results) and all(
            c.time is not None and r.t_final >= r.horizon for r, c in zip(runs, summaries, strict=True))
        rates = [c.rate for c in summaries if c.rate is not None]
        return {
            "position": max(c.position for c in summaries), "velocity": max(c.velocity for c in summaries),
            "time": max(c.time for c in summaries if c.time is not None) if reached else None,
            "rate": min(rates) if len(rates) == len(summaries) else None,
            "tolerance": format_exact(summaries[0].tolerance), "required": self.require_consensus,
            "reached": reached,
        }

    def to_json(self) -> dict[str, Any]:
        """The report's ``simulation`` object; no maxima (``null``) when no run got past t = 0."""
        started = not self.results or any(r.t_final > 0 for r in self.results)
        my, mz = (self.max_abs_yhat, self.max_abs_zhat) if started else (None, None)
        return {
            "status": self.status, "max_abs_yhat": my, "max_abs_zhat": mz,
            "t_event": self.t_event, "edge": self.edge, "which": self.which, "runs": self.runs,
            "message": self.message, "control": self.control_json(), "consensus": self.consensus_json(),
        }
