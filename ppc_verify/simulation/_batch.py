"""Batched simulation: P initial states of one design integrated together, each at its own pace.

The P copies are advanced by one vectorized Dormand–Prince 5(4) integrator
(`ppc_verify.simulation._vector_rk`) over a (P, 2Nd) state array, with the closed loop evaluated for every
copy at its own time (`ppc_verify.simulation._batch_dynamics`). What `simulate` does for one run is done
here per copy (see docs/falsify.md, 'Batched simulation'):

- each copy has its own time, step size, error control (scipy's rtol/atol semantics) and
  acceptance, so one copy's small steps near its boundary cost the others nothing;
- every copy stops exactly at each switching instant and restarts there; Assumption 3 is checked
  per copy at every instant (exactly at t = 0 where a value is within 1e-9 of 1) and a violating
  copy is retired;
- each accepted step is sampled at eight points of its dense output; a copy that reaches its
  threshold ``1 − breach_margin`` is located by a vectorized bisection on its own dense output and
  **retired** at once; the per-edge maxima take the parabola peak of each quarter step;
- a copy whose derivative becomes undefined (ρ not positive, a non-finite state), whose step size
  collapses (stiff near its boundary) or that reaches ``max_steps`` is handed to `simulate` and
  finished there, alone (in the batch's remaining wall time), so every outcome is one a single
  run gives.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from .._errors import InputError
from ..design import Design, signal_of
from ._batch_compiled import kernel_inputs, prepare, run_compiled
from ._batch_dynamics import VectorLoop
from ._events import A3_CANDIDATE, _assumption3, _locate, breach_message, ok_message, segment_limit
from ._kernels import numba_available
from ._model import _Abort, _GraphSystem, _Model
from ._results import IntegratorStats, SimulationResult, Status
from ._segment import _budget_message
from ._settings import _AUTO_LSODA_MAX_STATES, DEFAULT_BREACH_MARGIN, resolve_settings
from ._simulation import _segment_estimate, _single_threaded_blas, simulate
from ._states import _initial_arrays, _spread
from ._step_checks import step_peak
from ._vector_rk import Accepted, VectorRK

__all__ = ["prepare_batch_kernel", "simulate_batch"]

"""Copies whose entry value is within this of 1 get the exact per-copy Assumption 3 check."""


@dataclass
class _Copy:
    """What one copy's `SimulationResult` needs, filled while the batch runs."""

    status: Status | None = None
    message: str = ""
    t_final: float = 0.0
    state: np.ndarray | None = None
    where: dict[str, Any] = field(default_factory=dict)


class _Batch:
    """The P copies: states (copy by copy), who is still running, per-edge maxima, counters."""

    def __init__(self, model: _Model, states: list[np.ndarray], settings: tuple[Any, ...],
                 breach_margin: float) -> None:
        self.horizon_q, self.rtol, self.atol, _, self.max_steps, self.wall_time = settings
        self.single = model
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
        self.limits = np.full(self.p, self.limit0)
        """Each copy's breach threshold on its current segment (`segment_limit`)."""
        self.last_y = np.zeros((self.p, m, self.single.d))
        self.last_z = np.zeros((self.p, m, self.single.d))
        """Each copy's ŷ, ẑ (every edge, 0 off its graph) at the start of its current step."""
        self.segments = np.zeros(self.p, dtype=np.int64)
        """Dwell segments each copy entered."""
        self.nfev = self.steps = 0

    def worst(self, yh: np.ndarray, zh: np.ndarray) -> np.ndarray:
        """max(|ŷ|, |ẑ|) over the last two axes ... per leading index (NaN propagates)."""
        if yh.shape[-2] == 0:
            return np.zeros(yh.shape[:-2])
        w: np.ndarray = np.maximum(np.abs(yh).max(axis=(-2, -1)), np.abs(zh).max(axis=(-2, -1)))
        return w

    def record(self, rows: np.ndarray, yh: np.ndarray, zh: np.ndarray) -> None:
        """Per-edge maxima of the copies ``rows`` from ``yh``, ``zh`` of shape (len(rows), M, d)
        over every edge (0 off a copy's graph)."""
        if len(rows) == 0 or yh.shape[1] == 0:
            return
        self.max_y[rows] = np.maximum(self.max_y[rows], np.abs(yh).max(axis=2))
        self.max_z[rows] = np.maximum(self.max_z[rows], np.abs(zh).max(axis=2))

    def record_graph(self, g1: _GraphSystem, c: int, yh: np.ndarray, zh: np.ndarray) -> None:
        """Per-edge maxima of copy ``c`` from ŷ, ẑ of the edges of ``g1`` (shape (M_g, d))."""
        if len(g1.index):
            self.max_y[c, g1.index] = np.maximum(self.max_y[c, g1.index], np.abs(yh).max(axis=1))
            self.max_z[c, g1.index] = np.maximum(self.max_z[c, g1.index], np.abs(zh).max(axis=1))

    def retire(self, c: int, status: Status, message: str, t: float, state: np.ndarray,
               where: dict[str, Any] | None = None) -> None:
        self.alive[c] = False
        self.copies[c] = _Copy(status, message, t, np.array(state, copy=True), where or {})

    def hand_over(self, rows: np.ndarray) -> None:
        """The copies ``rows`` are finished by `simulate` alone."""
        self.alive[rows] = False
        self.alone[rows] = True


@dataclass(frozen=True)
class _Plan:
    """The switching instants up to the horizon (shared by all copies) and their graphs."""

    bounds: list[Fraction]
    starts: np.ndarray
    ends: np.ndarray
    names: list[str]


class _Schedule:
    """The switching instants and each copy's place in them."""

    def __init__(self, plan: _Plan, copies: int) -> None:
        self.bounds, self.starts, self.ends, self.names = plan.bounds, plan.starts, plan.ends, plan.names
        self.segment = np.zeros(copies, dtype=np.intp)


_PREPARED: OrderedDict[tuple[int, Fraction], tuple[Design, _Model, _Plan]] = OrderedDict()
_PREPARED_SIZE = 4
"""Designs whose model and switching plan are kept (by identity: designs are frozen): the
falsifier simulates one design in many batches, and building them costs ≈ 20 ms a batch."""


def _prepare(design: Design, horizon: Fraction) -> tuple[_Model, _Plan]:
    """The closed-loop model and switching plan of ``design`` up to ``horizon`` (cached)."""
    key = (id(design), horizon)
    hit = _PREPARED.get(key)
    if hit is not None and hit[0] is design:
        _PREPARED.move_to_end(key)
        return hit[1], hit[2]
    signal = signal_of(design)
    bounds = [Fraction(0), *signal.switching_instants(horizon), horizon]
    plan = _Plan(bounds, np.array([float(t) for t in bounds[:-1]]), np.array([float(t) for t in bounds[1:]]),
                 [signal.graph_at(t) for t in bounds[:-1]])
    model = _Model(design)
    _PREPARED[key] = (design, model, plan)
    while len(_PREPARED) > _PREPARED_SIZE:
        _PREPARED.popitem(last=False)
    return model, plan


def _enter(b: _Batch, loop: VectorLoop, sched: _Schedule, rows: np.ndarray, exact: list[Any]) -> np.ndarray:
    """The copies ``rows`` start their segments ``sched.segment[rows]`` (at that segment's
    switching instant): Assumption 3 for the incoming graph's edges, then its forces, threshold
    and entry values. Returns the copies that go on."""
    ks = sched.segment[rows]
    for k in np.unique(ks):
        loop.switch(rows[ks == k], b.single.graphs[sched.names[k]])
    yh, zh = loop.normalized(rows, sched.starts[ks], b.y[rows])
    entry = b.worst(yh, zh)
    for local in np.flatnonzero(~(np.nan_to_num(entry, nan=np.inf) < 1.0 - A3_CANDIDATE)):
        c, k = int(rows[local]), int(ks[local])
        g1 = b.single.graphs[sched.names[k]]
        violation = _assumption3(b.single, g1, sched.bounds[k], b.y[c], exact[c] if k == 0 else None)
        if violation is not None:
            b.retire(c, "assumption3-violated", violation.pop("message"), float(sched.bounds[k]), b.y[c],
                     violation)
    on = b.alive[rows]
    rows, yh, zh, entry = rows[on], yh[on], zh[on], entry[on]
    b.segments[rows] += 1
    b.active[rows] |= loop.weight[rows] > 0
    b.record(rows, yh, zh)
    b.last_y[rows], b.last_z[rows] = yh, zh
    b.limits[rows] = [segment_limit(b.limit0, float(w)) for w in np.nan_to_num(entry)]
    return rows


def _run(b: _Batch, sched: _Schedule, exact: list[Any]) -> None:
    """Every copy over the whole horizon, each with its own steps and switching instants."""
    loop = VectorLoop(b.single, b.p)
    _enter(b, loop, sched, np.arange(b.p), exact)
    rk = VectorRK(loop.rhs, 0.0, b.y, np.full(b.p, sched.ends[0]), b.rtol, b.atol)
    rk.drop(np.flatnonzero(~b.alive))
    try:
        while rk.running.any():
            if time.monotonic() > b.deadline:
                b.y[rk.live] = rk.y[rk.live]
                _out_of_budget(b, float(rk.t[rk.live].min(initial=0.0)))
                return
            step = rk.step()
            b.steps += 1
            b.copy_steps[step.rows] += 1
            rk.drop(_events(b, loop, sched, step))
            alone = rk.live & ((b.copy_steps >= b.max_steps) | (rk.rejections >= _STIFF_REJECTIONS)
                               | (rk.stiff_steps >= _STIFF_STEPS))
            rk.drop(np.flatnonzero(alone))
            b.hand_over(np.flatnonzero((alone | rk.failed) & b.alive))
            _switch(b, loop, sched, rk, exact)
    finally:
        b.nfev = rk.nfev
        b.y[rk.live] = rk.y[rk.live]


def _switch(b: _Batch, loop: VectorLoop, sched: _Schedule, rk: VectorRK, exact: list[Any]) -> None:
    """The copies that reached their switching instant (or the horizon) go on (or finish)."""
    arrived = np.flatnonzero(rk.live & ~rk.running)
    if len(arrived) == 0:
        return
    b.y[arrived] = rk.y[arrived]
    sched.segment[arrived] += 1
    done = sched.segment[arrived] >= len(sched.names)
    rk.drop(arrived[done])
    b.alive[arrived[done]] = False
    group = arrived[~done]
    if len(group):
        going = _enter(b, loop, sched, group, exact)
        rk.drop(np.setdiff1d(group, going))
        rk.restart(going, sched.ends[sched.segment[going]])


_STIFF_REJECTIONS = 20
_STIFF_STEPS = 15
"""Rejected steps, or accepted steps that Hairer's test finds limited by stability, in one dwell
segment after which a copy counts as stiff (near its funnel boundary) and is finished by
`simulate`, whose implicit LSODA takes it there in few steps; a non-stiff copy rarely has
either."""

_TAUS = np.arange(1, 9) / 8.0
"""Where each accepted step is sampled (fractions of the step): breach detection and the peak."""


def _events(b: _Batch, loop: VectorLoop, sched: _Schedule, step: Accepted) -> np.ndarray:
    """Check one accepted step per copy; record maxima, retire the copies that breach.
    Returns the retired copies."""
    rows = step.rows
    if len(rows) == 0:
        return rows
    k, s = len(rows), len(_TAUS)
    taus = np.tile(_TAUS, k)
    which = np.repeat(np.arange(k), s)
    states = step.at(taus, which)
    states[s - 1::s] = step.y_new
    yh, zh = loop.normalized(rows[which], step.t_old[which] + taus * step.h[which], states)
    shape = (k, s, *yh.shape[1:])
    yh, zh = yh.reshape(shape), zh.reshape(shape)
    lim = b.limits[rows]
    hit = ~(b.worst(yh, zh) < lim[:, None])  # (k, s)
    breached = hit.any(axis=1)
    first = np.where(breached, hit.argmax(axis=1), s)
    samples_y = np.concatenate([b.last_y[rows][:, None], yh], axis=1)  # (k, s + 1, M, d)
    samples_z = np.concatenate([b.last_z[rows][:, None], zh], axis=1)
    inside = np.arange(s + 1)[None, :] <= first[:, None]  # the start and the samples before a hit
    b.record(rows, _peak(samples_y, inside, lim), _peak(samples_z, inside, lim))
    b.last_y[rows], b.last_z[rows] = yh[:, -1], zh[:, -1]
    hits = np.flatnonzero(breached)
    if len(hits):
        _breaches(b, loop, sched, step, hits, first[hits], lim[hits])
    return rows[hits]


def _peak(samples: np.ndarray, inside: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Largest |ŝ| of each step from its samples (the start and those at `_TAUS`): the samples'
    maximum raised to the vertex of the parabola through each quarter step's three samples (as
    `step_peak`); only the samples flagged ``inside`` count (not those past a breach)."""
    lim = limit[:, None, None]
    full = np.asarray(inside.all(axis=1))
    abs_inside = np.where(inside[:, :, None, None], np.abs(samples), 0.0).max(axis=1)
    parts = [step_peak(samples[:, j], samples[:, j + 1], samples[:, j + 2], lim)
             for j in range(0, samples.shape[1] - 2, 2)]
    out: np.ndarray = np.where(full[:, None, None], np.max(parts, axis=0), abs_inside)
    return out


def _breaches(b: _Batch, loop: VectorLoop, sched: _Schedule, step: Accepted, hits: np.ndarray,
              first: np.ndarray, lim: np.ndarray) -> None:
    """Locate each breach on its step's dense output (vectorized bisection to the last bit of
    the step) and retire the copy."""
    lo = np.where(first == 0, 0.0, _TAUS[np.maximum(first - 1, 0)])
    hi = _TAUS[first]
    t_old, h, rows = step.t_old[hits], step.h[hits], step.rows[hits]
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        yh, zh = loop.normalized(rows, t_old + mid * h, step.at(mid, hits))
        out = ~(b.worst(yh, zh) < lim)
        hi, lo = np.where(out, mid, hi), np.where(out, lo, mid)
    end: np.ndarray = hi >= 1.0
    t_ev = np.where(end, step.t_new[hits], t_old + hi * h)
    s_ev = step.at(hi, hits)
    s_ev[end] = step.y_new[hits][end]
    for c, t, s, limit in zip(rows, t_ev, s_ev, lim, strict=True):
        retire_breach(b, b.single.graphs[sched.names[sched.segment[c]]], int(c), float(t), s, float(limit))


def retire_breach(b: _Batch, g1: _GraphSystem, c: int, t: float, s: np.ndarray, limit: float) -> None:
    """Copy ``c`` left its funnel on graph ``g1`` at ``(t, s)``: its maxima, location and message."""
    yh1, zh1 = b.single.normalized(g1, t, s)
    b.record_graph(g1, c, yh1, zh1)
    where = _locate(b.single, g1, yh1, zh1)
    where["t_event"] = t
    message = breach_message(g1.name, t, limit, where, b.single.d)
    b.retire(c, "funnel-breach", message, t, s, where)


_BISECTIONS = 52
"""Halvings of the bracket (an eighth of a step): the event time to the last bit of the step."""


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
        message = ok_message(horizon)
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


def prepare_batch_kernel(design: Design, notify: Callable[[float], None] | None = None) -> float:
    """Make the compiled batch integrator ready when `simulate_batch` would use it for
    ``design`` (`ppc_verify.simulation._batch_compiled.prepare`: loaded from numba's cache, or
    compiled after ``notify(estimated seconds)``). Returns the seconds spent compiling (0.0 when
    nothing was compiled), which a caller keeps out of its time budget."""
    settings = resolve_settings(design, horizon=None, rtol=None, atol=None, method=None, max_steps=None,
                                wall_time=None, breach_margin=DEFAULT_BREACH_MARGIN)
    if (not numba_available() or settings[3] not in ("auto", "LSODA")
            or 2 * design.agents * design.dimension > _AUTO_LSODA_MAX_STATES):
        return 0.0
    model, _ = _prepare(design, settings[0])
    return 0.0 if kernel_inputs(model) is None else prepare(notify)


def simulate_batch(
    design: Design, initial_states: Sequence[Any], *, horizon: Any = None, rtol: float | None = None,
    atol: float | None = None, max_steps: int | None = None, wall_time: float | None = None,
    breach_margin: float = DEFAULT_BREACH_MARGIN, compiled: bool | None = None,
) -> list[SimulationResult]:
    """Simulate many initial states of one design in one vectorized integration.

    Parameters
    ----------
    design
        The design.
    initial_states
        Anything :func:`ppc_verify.simulate` accepts as ``initial_state``, one per run.
    horizon, rtol, atol, breach_margin
        As for :func:`ppc_verify.simulate`.
    max_steps
        Steps of each run (a copy that reaches it is simulated alone).
    wall_time
        Seconds for the whole batch.
    compiled
        Integrate with the numba kernel (the ``fast`` extra) when it is installed and every
        funnel has a program (None, True), or with the numpy integrator (False); both give the
        same results within the tolerances.

    Returns
    -------
    list[SimulationResult]
        The i-th is what ``simulate(design, initial_state=initial_states[i])`` gives (status,
        event time and location, maxima; integrator statistics are the shared ones). Designs with
        more than 200 states per copy, or a ``simulation.method`` other than ``auto``/``LSODA``,
        are simulated one at a time. See docs/falsify.md, 'Batched simulation'.
    """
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
    if compiled and not numba_available():
        raise InputError("compiled=True needs numba: pip install 'ppc-verify[fast]'")
    model, plan = _prepare(design, settings[0])
    b = _Batch(model, states, settings, breach_margin)
    sched = _Schedule(plan, b.p)
    # the compiled kernels hard-code the paper's ε: another transformation integrates in numpy
    inputs = None if compiled is False or not model.log_only else kernel_inputs(b.single)
    try:
        with np.errstate(all="ignore"):
            if inputs is None:
                with _single_threaded_blas():
                    _run(b, sched, [e for _, _, e in arrays])
            else:
                run_compiled(b, sched, [e for _, _, e in arrays], inputs)
    except _Abort:
        b.hand_over(np.flatnonzero(b.alive))
    segments = int(b.segments.max(initial=0))
    engine = "numpy" if inputs is None else "compiled"
    stats = IntegratorStats(f"DOP5 vectorized ({b.p} copies, {engine})", b.nfev, 0, 0, b.steps, segments,
                            time.monotonic() - b.started)
    results = [_result(b, c, x, v, design, stats) for c, (x, v, _) in enumerate(arrays)]
    for c in map(int, np.flatnonzero(b.alone)):
        options["wall_time"] = max(b.deadline - time.monotonic(), 1e-3)
        results[c] = simulate(design, initial_state=initial_states[c], **options)
    return results
