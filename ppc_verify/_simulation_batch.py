"""Batched simulation: P initial states of one design integrated together, each at its own pace.

The P copies are advanced by one vectorized Dormand–Prince 5(4) integrator
(`ppc_verify._vector_rk`) over a (P, 2Nd) state array, with the closed loop evaluated for every
copy at its own time (`ppc_verify._batch_dynamics`). What `simulate` does for one run is done
here per copy (see docs/falsify.md, 'Batched simulation'):

- each copy has its own time, step size, error control (scipy's rtol/atol semantics) and
  acceptance, so one copy's small steps near its boundary cost the others nothing;
- every copy stops exactly at each switching instant and restarts there; Assumption 3 is checked
  per copy at every instant (exactly at t = 0 where a value is within 1e-9 of 1) and a violating
  copy is retired;
- each accepted step is sampled at four points of its dense output; a copy that reaches its
  threshold ``1 − breach_margin`` is located by a vectorized bisection on its own dense output and
  **retired** at once; the per-edge maxima take the parabola peak of each half step;
- a copy whose derivative becomes undefined (ρ not positive, a non-finite state), whose step size
  collapses (stiff near its boundary) or that reaches ``max_steps`` is handed to `simulate` and
  finished there, alone (in the batch's remaining wall time), so every outcome is one a single
  run gives.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from ._batch_dynamics import VectorLoop
from ._design import Design
from ._simulation import (
    _AUTO_LSODA_MAX_STATES,
    DEFAULT_BREACH_MARGIN,
    IntegratorStats,
    SimulationResult,
    Status,
    _Abort,
    _assumption3,
    _budget_message,
    _GraphSystem,
    _initial_arrays,
    _locate,
    _Model,
    _segment_estimate,
    _single_threaded_blas,
    _spread,
    breach_message,
    ok_message,
    resolve_settings,
    segment_limit,
    simulate,
    step_peak,
)
from ._topology import signal_of
from ._vector_rk import Accepted, VectorRK

__all__ = ["simulate_batch"]

_A3_CANDIDATE = 1e-9
"""Copies whose entry value is within this of 1 get the exact per-copy Assumption 3 check."""


@dataclass
class _Copy:
    """What one copy's `SimulationResult` needs, filled while the batch runs."""

    status: Status | None = None
    message: str = ""
    t_final: float = 0.0
    state: np.ndarray | None = None
    where: dict[str, Any] = field(default_factory=dict)
    segments: int = 0


class _Batch:
    """The P copies: states (copy by copy), who is still running, per-edge maxima, counters."""

    def __init__(self, design: Design, states: list[np.ndarray], settings: tuple[Any, ...],
                 breach_margin: float) -> None:
        self.horizon_q, self.rtol, self.atol, _, self.max_steps, self.wall_time = settings
        self.single = _Model(design)
        self.p = len(states)
        self.nd = self.single.n * self.single.d
        self.y = np.stack(states)  # (P, 2Nd)
        self.alive = np.ones(self.p, dtype=bool)
        self.alone = np.zeros(self.p, dtype=bool)
        """Copies handed to `simulate` (stiff, failed, out of steps): finished one at a time."""
        m = len(self.single.edges)
        self.max_y = np.zeros((self.p, m))
        self.max_z = np.zeros((self.p, m))
        self.active = np.zeros((self.p, m), dtype=bool)
        self.copies = [_Copy() for _ in range(self.p)]
        self.limit0 = 1.0 - breach_margin
        self.started = time.monotonic()
        self.deadline = self.started + self.wall_time
        self.copy_steps = np.zeros(self.p, dtype=np.int64)
        self.h: np.ndarray | None = None  # each copy's step size, carried across switching instants
        self.nfev = self.steps = self.segments = 0

    def worst(self, yh: np.ndarray, zh: np.ndarray) -> np.ndarray:
        """max(|ŷ|, |ẑ|) over the last two axes ... per leading index (NaN propagates)."""
        if yh.shape[-2] == 0:
            return np.zeros(yh.shape[:-2])
        w: np.ndarray = np.maximum(np.abs(yh).max(axis=(-2, -1)), np.abs(zh).max(axis=(-2, -1)))
        return w

    def record(self, g1: _GraphSystem, rows: np.ndarray, yh: np.ndarray, zh: np.ndarray) -> None:
        """Per-edge maxima of the copies ``rows`` (indices) from ``yh``, ``zh`` of shape
        (len(rows), M, d)."""
        if len(rows) == 0 or len(g1.index) == 0:
            return
        ay = np.abs(yh).max(axis=2)
        az = np.abs(zh).max(axis=2)
        sel = rows[:, None]
        self.max_y[sel, g1.index] = np.maximum(self.max_y[sel, g1.index], ay)
        self.max_z[sel, g1.index] = np.maximum(self.max_z[sel, g1.index], az)

    def retire(self, c: int, status: Status, message: str, t: float, state: np.ndarray,
               where: dict[str, Any] | None = None) -> None:
        self.alive[c] = False
        self.copies[c] = _Copy(status, message, t, np.array(state, copy=True), where or {},
                               self.copies[c].segments)

    def hand_over(self, rows: np.ndarray) -> None:
        """The copies ``rows`` are finished by `simulate` alone."""
        self.alive[rows] = False
        self.alone[rows] = True


def _segment(b: _Batch, name: str, t0q: Fraction, t1: float, first: bool,
             exact: list[Any]) -> None:
    """Assumption 3 at the switching instant and one dwell segment for the live copies."""
    g1 = b.single.graphs[name]
    loop = VectorLoop(b.single, g1)
    t0 = float(t0q)
    yh, zh = loop.normalized(np.full(b.p, t0), b.y)
    entry = b.worst(yh, zh)
    suspects = b.alive & ~(np.nan_to_num(entry, nan=np.inf) < 1.0 - _A3_CANDIDATE)
    for c in np.flatnonzero(suspects):
        violation = _assumption3(b.single, g1, t0q, b.y[c], exact[c] if first else None)
        if violation is not None:
            b.retire(int(c), "assumption3-violated", violation.pop("message"), t0, b.y[c], violation)
    live = b.alive.copy()
    if not live.any():
        return
    b.segments += 1
    for c in np.flatnonzero(live):
        b.copies[c].segments += 1
    b.active[np.ix_(live, g1.index)] = True
    b.record(g1, np.flatnonzero(live), yh[live], zh[live])
    if len(g1.index) == 0:
        b.y[:, : b.nd] += (t1 - t0) * b.y[:, b.nd:]
        return
    limits = np.array([segment_limit(b.limit0, float(w)) for w in np.nan_to_num(entry)])
    _step_loop(b, g1, loop, t0, t1, limits, (yh, zh))


def _step_loop(b: _Batch, g1: _GraphSystem, loop: VectorLoop, t0: float, t1: float,
               limits: np.ndarray, entry: tuple[np.ndarray, np.ndarray]) -> None:
    """Every live copy from ``t0`` to ``t1`` with its own steps, retired at its events."""
    rows = np.flatnonzero(b.alive)
    rk = VectorRK(loop.rhs, t0, b.y[rows], t1, b.rtol, b.atol, None if b.h is None else b.h[rows])
    last_y, last_z = entry[0][rows], entry[1][rows]  # per copy ŷ, ẑ at the start of its step
    alone = np.zeros(len(rows), dtype=bool)
    while rk.running.any():
        if time.monotonic() > b.deadline:
            b.y[rows], b.nfev = rk.y, b.nfev + rk.nfev
            _out_of_budget(b, rk.t.min(initial=t0))
            return
        step = rk.step()
        b.steps += 1
        local = step.rows
        b.copy_steps[rows[local]] += 1
        over = rk.live & ((b.copy_steps[rows] >= b.max_steps) | (rk.rejections >= _STIFF_REJECTIONS))
        rk.drop(np.flatnonzero(over))
        alone |= over
        done = _events(b, g1, loop, step, rows, limits, (last_y, last_z))
        rk.drop(done)
    b.nfev += rk.nfev
    b.y[rows] = rk.y
    b.hand_over(rows[(rk.failed | alone) & b.alive[rows]])
    if b.h is None:
        b.h = np.zeros(b.p)
    b.h[rows] = rk.h


_STIFF_REJECTIONS = 20
"""Rejected steps in one dwell segment after which a copy counts as stiff and is finished by
`simulate` (whose implicit LSODA takes it to its boundary in a few steps); a non-stiff copy
rarely rejects a step at all."""

_TAUS = np.array([0.25, 0.5, 0.75, 1.0])
"""Where each accepted step is sampled (fractions of the step): breach detection and the peak."""


def _events(b: _Batch, g1: _GraphSystem, loop: VectorLoop, step: Accepted, rows: np.ndarray,
            limits: np.ndarray, last: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Check one accepted step per copy; record maxima, retire the copies that breach.
    Returns the local indices of the retired copies."""
    local = step.rows
    if len(local) == 0:
        return local
    k, s = len(local), len(_TAUS)
    taus = np.tile(_TAUS, k)
    which = np.repeat(np.arange(k), s)
    states = step.at(taus, which)
    states[s - 1::s] = step.y_new
    yh, zh = loop.normalized(step.t_old[which] + taus * step.h[which], states)
    shape = (k, s, *yh.shape[1:])
    yh, zh = yh.reshape(shape), zh.reshape(shape)
    lim = limits[rows[local]]
    hit = ~(b.worst(yh, zh) < lim[:, None])  # (k, s)
    breached = hit.any(axis=1)
    first = np.where(breached, hit.argmax(axis=1), s)
    start_y, start_z = last[0][local], last[1][local]
    samples_y = np.concatenate([start_y[:, None], yh], axis=1)  # (k, s + 1, M, d)
    samples_z = np.concatenate([start_z[:, None], zh], axis=1)
    inside = np.arange(s + 1)[None, :] <= first[:, None]  # the start and the samples before a hit
    peak_y = _peak(samples_y, inside, lim)
    peak_z = _peak(samples_z, inside, lim)
    b.record(g1, rows[local], peak_y, peak_z)
    last[0][local], last[1][local] = yh[:, -1], zh[:, -1]
    hits = np.flatnonzero(breached)
    if len(hits):
        _breaches(b, g1, loop, step, rows, hits, first[hits], lim[hits])
    return local[hits]


def _peak(samples: np.ndarray, inside: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Largest |ŝ| of each step from its samples (the start and the four of `_TAUS`): the
    samples' maximum raised to the vertex of the parabola through each half-step's three samples
    (as `step_peak`); only the samples flagged ``inside`` count (not those past a breach)."""
    lim = limit[:, None, None]
    full = inside.all(axis=1)
    abs_inside = np.where(inside[:, :, None, None], np.abs(samples), 0.0).max(axis=1)
    halves = np.maximum(step_peak(samples[:, 0], samples[:, 1], samples[:, 2], lim),
                        step_peak(samples[:, 2], samples[:, 3], samples[:, 4], lim))
    out: np.ndarray = np.where(full[:, None, None], halves, abs_inside)
    return out


def _breaches(b: _Batch, g1: _GraphSystem, loop: VectorLoop, step: Accepted, rows: np.ndarray,
              hits: np.ndarray, first: np.ndarray, lim: np.ndarray) -> None:
    """Locate each breach on its step's dense output (vectorized bisection to the last bit of
    the step) and retire the copy."""
    lo = np.where(first == 0, 0.0, _TAUS[np.maximum(first - 1, 0)])
    hi = _TAUS[first]
    t_old, h = step.t_old[hits], step.h[hits]
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        yh, zh = loop.normalized(t_old + mid * h, step.at(mid, hits))
        out = ~(b.worst(yh, zh) < lim)
        hi, lo = np.where(out, mid, hi), np.where(out, lo, mid)
    t_ev = np.where(hi >= 1.0, step.t_new[hits], t_old + hi * h)
    s_ev = step.at(hi, hits)
    s_ev[hi >= 1.0] = step.y_new[hits][hi >= 1.0]
    for c_local, t, s, limit in zip(step.rows[hits], t_ev, s_ev, lim, strict=True):
        c = int(rows[c_local])
        yh1, zh1 = b.single.normalized(g1, float(t), s)
        b.record(g1, np.array([c]), yh1[None], zh1[None])
        where = _locate(b.single, g1, yh1, zh1)
        where["t_event"] = float(t)
        message = breach_message(g1.name, float(t), float(limit), where, b.single.d)
        b.retire(c, "funnel-breach", message, float(t), s, where)


_BISECTIONS = 52
"""Halvings of the bracket (a quarter step): the event time to the last bit of the step."""


def _out_of_budget(b: _Batch, t: float) -> None:
    message = _budget_message(b.wall_time, t)
    for c in np.flatnonzero(b.alive):
        b.retire(int(c), "error", message, t, b.y[c])


def _result(b: _Batch, c: int, x0: np.ndarray, v0: np.ndarray, design: Design,
            stats: IntegratorStats) -> SimulationResult:
    copy = b.copies[c]
    horizon = float(b.horizon_q)
    state = b.y[c] if copy.state is None else copy.state
    status: Status = copy.status or "ok"
    message = copy.message
    if copy.status is None:
        message = ok_message(horizon, float(b.max_y[c].max(initial=0.0)), float(b.max_z[c].max(initial=0.0)))
    n, d = b.single.n, b.single.d
    return SimulationResult(
        status=status, message=message, horizon=horizon,
        t_final=horizon if copy.status is None else float(copy.t_final), jacobian=design.jacobian,
        max_abs_yhat=float(b.max_y[c].max(initial=0.0)), max_abs_zhat=float(b.max_z[c].max(initial=0.0)),
        edges=b.single.edges, edge_max_abs_yhat=b.max_y[c].copy(), edge_max_abs_zhat=b.max_z[c].copy(),
        edge_active=b.active[c].copy(), spread_x=_spread(state[: b.nd].reshape(n, d)),
        spread_v=_spread(state[b.nd:].reshape(n, d)), initial_spread_x=_spread(x0),
        initial_spread_v=_spread(v0), stats=stats, **copy.where,
    )


def simulate_batch(
    design: Design, initial_states: Sequence[Any], *, horizon: Any = None, rtol: float | None = None,
    atol: float | None = None, max_steps: int | None = None, wall_time: float | None = None,
    breach_margin: float = DEFAULT_BREACH_MARGIN,
) -> list[SimulationResult]:
    """Simulate ``initial_states`` (anything `simulate` accepts as ``initial_state``) in one
    vectorized integration; the i-th result is what ``simulate(design, initial_state=s_i)`` gives
    (status, event time and location, maxima; integrator statistics are the shared ones).

    ``wall_time`` bounds the whole batch; ``max_steps`` each run (a copy that reaches it is
    simulated alone). Designs with more than 200 states per
    copy, or a ``simulation.method`` other than ``auto``/``LSODA``, are simulated one at a time.
    See docs/falsify.md, 'Batched simulation'."""
    settings = resolve_settings(design, horizon=horizon, rtol=rtol, atol=atol, method=None,
                                max_steps=max_steps, wall_time=wall_time, breach_margin=breach_margin)
    options = {"horizon": horizon, "rtol": rtol, "atol": atol, "max_steps": max_steps,
               "wall_time": wall_time, "breach_margin": breach_margin}
    if not initial_states:
        return []
    arrays = [_initial_arrays(design, s) for s in initial_states]
    nd = design.agents * design.dimension
    signal = signal_of(design)
    if (settings[3] not in ("auto", "LSODA") or 2 * nd > _AUTO_LSODA_MAX_STATES or len(arrays) == 1
            or _segment_estimate(signal, settings[0]) > settings[4]):
        return [simulate(design, initial_state=s, **options) for s in initial_states]
    states = [np.concatenate([x.ravel(), v.ravel()]) for x, v, _ in arrays]
    b = _Batch(design, states, settings, breach_margin)
    bounds = [Fraction(0), *signal.switching_instants(b.horizon_q), b.horizon_q]
    exact = [e for _, _, e in arrays]
    try:
        with _single_threaded_blas(), np.errstate(all="ignore"):
            for k in range(len(bounds) - 1):
                if not b.alive.any():
                    break
                _segment(b, signal.graph_at(bounds[k]), bounds[k], float(bounds[k + 1]), k == 0, exact)
    except _Abort:
        b.hand_over(np.flatnonzero(b.alive))
    stats = IntegratorStats(f"DOP5 vectorized ({b.p} copies)", b.nfev, 0, 0, b.steps, b.segments,
                            time.monotonic() - b.started)
    results = [_result(b, c, x, v, design, stats) for c, (x, v, _) in enumerate(arrays)]
    for c in map(int, np.flatnonzero(b.alone)):
        options["wall_time"] = max(b.deadline - time.monotonic(), 1e-3)
        results[c] = simulate(design, initial_state=initial_states[c], **options)
    return results
