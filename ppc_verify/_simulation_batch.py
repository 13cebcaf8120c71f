"""Batched simulation: P initial states of one design integrated as ONE system.

The P copies are the same closed loop on a graph of ``P · N`` agents (the design's graphs
repeated P times, copy ``c`` on agents ``c·N + 1 … c·N + N``), so the right-hand side and its
Jacobian are those of `ppc_verify._simulation` — no second copy of the dynamics. What is per
copy is the event logic (see docs/falsify.md, 'Batched simulation'):

- the state is ordered copy by copy (``[x_c, v_c]`` for c = 0 … P−1), so the Jacobian is block
  diagonal with bandwidth ``2·N·d − 1`` and LSODA factorizes it as a banded matrix;
- after every accepted step each copy's normalized errors are checked at the step's midpoint and
  end, exactly as `simulate` checks one run; a copy that reaches its threshold is located by root
  finding on the shared dense output and **retired**: its derivative is masked to zero from then
  on and the integrator restarts at the step's end for the others;
- Assumption 3 is checked per copy at every switching instant; a violating copy is retired;
- if the shared integrator fails without a copy near its boundary, the right-hand side aborts or
  the shared steps reach ``max_steps``, the copies still running are simulated one at a time by
  `simulate` (in the batch's remaining wall time), so every outcome stays the one a single run
  gives.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
from scipy.integrate import LSODA

from ._design import Design, design_from_data, parse_edge_key
from ._simulation import (
    _AUTO_LSODA_MAX_STATES,
    _STALL_NEAR,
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
    _root,
    _segment_estimate,
    _single_threaded_blas,
    _spread,
    breach_message,
    ok_message,
    resolve_settings,
    segment_limit,
    simulate,
    stall_message,
    step_peak,
)
from ._topology import signal_of

__all__ = ["replicated_design", "simulate_batch"]

_A3_CANDIDATE = 1e-9
"""Copies whose entry value is within this of 1 get the exact per-copy Assumption 3 check."""


def replicated_design(design: Design, copies: int) -> Design:
    """The design on ``copies · N`` agents: every graph (and per-edge funnel) repeated once per
    copy, copy ``c`` on agents ``c·N + 1 … c·N + N``; no initial state.

    Built from the design's data and validated again (a model copy would keep the original's
    resolved edge arrays)."""
    n = design.agents
    data = design.model_dump(mode="json", by_alias=True, exclude_unset=True)
    data["agents"] = n * copies
    data["graphs"] = {
        name: np.concatenate([design.graph_edges(name) + c * n for c in range(copies)]).tolist()
        for name in design.graphs
    }
    overrides = {}
    for key, spec in data.get("performance", {}).get("edges", {}).items():
        pair = parse_edge_key(key)
        if pair is None or len(pair) != 2:
            continue
        lo, hi = sorted(pair)
        for c in range(copies):
            overrides[f"{lo + c * n}-{hi + c * n}"] = spec
    if overrides:
        data["performance"]["edges"] = overrides
    data.pop("initial_state", None)
    return design_from_data(data)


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
    """The shared integration of P copies (state ordered copy by copy)."""

    def __init__(self, design: Design, states: list[np.ndarray], settings: tuple[Any, ...],
                 breach_margin: float) -> None:
        self.horizon_q, self.rtol, self.atol, _, self.max_steps, self.wall_time = settings
        self.single = _Model(design)
        self.p = len(states)
        self.rep = _Model(replicated_design(design, self.p))
        self.nd = self.single.n * self.single.d
        self.y = np.stack(states)  # (P, 2Nd)
        self.alive = np.ones(self.p, dtype=bool)
        m = len(self.single.edges)
        self.max_y = np.zeros((self.p, m))
        self.max_z = np.zeros((self.p, m))
        self.active = np.zeros((self.p, m), dtype=bool)
        self.copies = [_Copy() for _ in range(self.p)]
        self.limit0 = 1.0 - breach_margin
        self.started = time.monotonic()
        self.deadline = self.started + self.wall_time
        self.nfev = self.njev = self.nlu = self.steps = self.segments = 0
        half = self.p * self.nd
        k = np.arange(2 * half)
        copy, rest = np.divmod(k % half, self.nd)
        self.position = copy * 2 * self.nd + rest + np.where(k >= half, self.nd, 0)
        """Copy-major index of each index of the model's ``[x; v]`` layout."""
        self.last: tuple[np.ndarray, np.ndarray] = (np.zeros((self.p, 0, 1)), np.zeros((self.p, 0, 1)))
        """Per-copy ŷ, ẑ at the start of the current step (for `step_peak`)."""

    # -- layout --------------------------------------------------------------------------

    def to_model(self, yp: np.ndarray) -> np.ndarray:
        """Copy-major state (P·2Nd) → the replicated model's ``[x; v]`` layout."""
        blocks = yp.reshape(self.p, 2 * self.nd)
        return np.concatenate([blocks[:, : self.nd].ravel(), blocks[:, self.nd:].ravel()])

    def to_copies(self, f: np.ndarray) -> np.ndarray:
        """The replicated model's ``[x; v]`` layout → (P, 2Nd)."""
        half = self.p * self.nd
        return np.concatenate([f[:half].reshape(self.p, self.nd), f[half:].reshape(self.p, self.nd)], axis=1)

    def errors(self, g: _GraphSystem, t: float, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ŷ, ẑ per copy, shape (P, M, d), union orientation."""
        yh, zh = self.rep.normalized(g, t, self.to_model(yp))
        shape = (self.p, -1, self.single.d)
        return yh.reshape(shape), zh.reshape(shape)

    def worst(self, yh: np.ndarray, zh: np.ndarray) -> np.ndarray:
        """Per copy max(|ŷ|, |ẑ|) (NaN propagates, as in a single run)."""
        if yh.shape[1] == 0:
            return np.zeros(self.p)
        w: np.ndarray = np.maximum(np.abs(yh).max(axis=(1, 2)), np.abs(zh).max(axis=(1, 2)))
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

    # -- the shared integrator -----------------------------------------------------------

    def solver(self, g: _GraphSystem, t0: float, t1: float) -> LSODA:
        mask = np.repeat(self.alive.astype(float), 2 * self.nd).reshape(self.p, 2 * self.nd)

        def fun(t: float, yp: np.ndarray) -> np.ndarray:
            self.nfev += 1
            out: np.ndarray = (self.to_copies(self.rep.rhs(g, t, self.to_model(yp))) * mask).ravel()
            return out

        def jac(t: float, yp: np.ndarray) -> np.ndarray:
            self.njev += 1
            matrix = self.rep.jacobian(g, t, self.to_model(yp)).tocsc()
            band_row, column, row = self.pattern(matrix)
            packed = np.zeros((4 * self.nd - 1, self.p * 2 * self.nd))
            np.add.at(packed, (band_row, column), matrix.data * mask.ravel()[row])
            return packed

        band = 2 * self.nd - 1
        return LSODA(fun, t0, self.y.ravel().copy(), t1, rtol=self.rtol, atol=self.atol, jac=jac,
                     lband=band, uband=band)

    def pattern(self, matrix: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Banded-storage row and column of each stored entry of the model's CSC Jacobian, and
        its copy-major row (for the mask). Computed per call: the model may change its pattern."""
        matrix = matrix.tocsc()
        rows = matrix.indices.astype(np.intp)
        cols = np.repeat(np.arange(matrix.shape[1]), np.diff(matrix.indptr))
        prow, pcol = self.position[rows], self.position[cols]
        return 2 * self.nd - 1 + prow - pcol, pcol, prow


def _segment(b: _Batch, name: str, t0q: Fraction, t1: float, first: bool,
             exact: list[Any]) -> bool:
    """Assumption 3 and one dwell segment for the live copies; False: fall back to `simulate`."""
    g1, gp = b.single.graphs[name], b.rep.graphs[name]
    t0 = float(t0q)
    yh, zh = b.errors(gp, t0, b.y.ravel())
    entry = b.worst(yh, zh)
    suspects = b.alive & ~(np.nan_to_num(entry, nan=np.inf) < 1.0 - _A3_CANDIDATE)
    for c in np.flatnonzero(suspects):
        violation = _assumption3(b.single, g1, t0q, b.y[c], exact[c] if first else None)
        if violation is not None:
            b.retire(int(c), "assumption3-violated", violation.pop("message"), t0, b.y[c], violation)
    live = b.alive.copy()
    if not live.any():
        return True
    b.segments += 1
    for c in np.flatnonzero(live):
        b.copies[c].segments += 1
    b.active[np.ix_(live, g1.index)] = True
    b.record(g1, np.flatnonzero(live), yh[live], zh[live])
    b.last = (yh, zh)
    if len(g1.index) == 0:
        b.y[:, : b.nd] += (t1 - t0) * b.y[:, b.nd:]
        return True
    limits = np.array([segment_limit(b.limit0, float(w)) for w in np.nan_to_num(entry)])
    return _step_loop(b, g1, gp, t0, t1, limits)


def _step_loop(b: _Batch, g1: _GraphSystem, gp: _GraphSystem, t0: float, t1: float,
               limits: np.ndarray) -> bool:
    """Step the shared integrator over one segment, retiring copies at their events."""
    solver = b.solver(gp, t0, t1)
    t_prev = t0
    nlu_seen = 0
    while solver.status == "running" and b.alive.any():
        if b.steps >= b.max_steps:
            return False  # shared steps: each copy gets its own max_steps alone
        if time.monotonic() > b.deadline:
            _out_of_budget(b, t_prev)
            return True
        try:
            why = solver.step()
        except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
            solver.status, why = "failed", f"{type(exc).__name__}: {exc}"
        nlu = int(getattr(solver, "nlu", 0) or 0)
        b.nlu += nlu - nlu_seen
        nlu_seen = nlu
        if solver.status == "failed":
            if not _stalled(b, g1, gp, t_prev, str(why)):
                return False
            solver, nlu_seen = b.solver(gp, t_prev, t1), 0
            continue
        b.steps += 1
        t_new = float(solver.t)
        b.y = np.asarray(solver.y, dtype=float).reshape(b.p, -1).copy()
        if _events(b, g1, gp, solver.dense_output(), t_prev, t_new, limits) and t_new < t1:
            solver, nlu_seen = b.solver(gp, t_new, t1), 0
        t_prev = t_new
    return True


def _events(b: _Batch, g1: _GraphSystem, gp: _GraphSystem, dense: Any, t_prev: float, t_new: float,
            limits: np.ndarray) -> bool:
    """Check one accepted step per copy (midpoint and end); retire the copies that breach."""
    pending = b.alive.copy()
    brackets: dict[int, tuple[float, float]] = {}
    t_lo = t_prev
    samples = [b.last]
    late = np.zeros(b.p, dtype=bool)
    for t in (0.5 * (t_prev + t_new), t_new):
        yp = b.y.ravel() if t == t_new else np.asarray(dense(t))
        yh, zh = b.errors(gp, t, yp)
        samples.append((yh, zh))
        hit = pending & ~(b.worst(yh, zh) < limits)
        for copy in np.flatnonzero(hit):
            brackets[int(copy)] = (t_lo, t)
        pending &= ~hit
        late = hit
        t_lo = t
    if late.any():  # breached at the step's end: the midpoint was inside and counts
        b.record(g1, np.flatnonzero(late), samples[1][0][late], samples[1][1][late])
    if pending.any():  # the peak covers the step's samples
        rows = np.flatnonzero(pending)
        start, middle, end = (np.stack([y[rows], z[rows]]) for y, z in samples)
        peak = step_peak(start, middle, end, limits[rows][None, :, None, None])
        b.record(g1, rows, peak[0], peak[1])
    b.last = samples[-1]
    for c, (lo, hi) in brackets.items():
        def dense_c(t: float, c: int = c) -> np.ndarray:
            out: np.ndarray = np.asarray(dense(t)).reshape(b.p, -1)[c]
            return out

        t_ev, s_ev = _root(b.single, g1, dense_c, lo, hi, float(limits[c]))
        yh1, zh1 = b.single.normalized(g1, t_ev, s_ev)
        b.record(g1, np.array([c]), yh1[None], zh1[None])
        where = _locate(b.single, g1, yh1, zh1)
        where["t_event"] = t_ev
        message = breach_message(g1.name, t_ev, float(limits[c]), where, b.single.d)
        b.retire(c, "funnel-breach", message, t_ev, s_ev, where)
    return bool(brackets)


def _stalled(b: _Batch, g1: _GraphSystem, gp: _GraphSystem, t: float, why: str) -> bool:
    """After a failed step: retire the copies next to their boundary (a stall is a breach).
    False when none is: the failure is not explained by one copy."""
    yh, zh = b.errors(gp, t, b.y.ravel())
    near = b.alive & (np.nan_to_num(b.worst(yh, zh), nan=np.inf) > 1.0 - _STALL_NEAR)
    for c in np.flatnonzero(near):
        yh1, zh1 = b.single.normalized(g1, t, b.y[c])
        where = _locate(b.single, g1, yh1, zh1)
        where["t_event"] = t
        worst = max(float(np.abs(yh1).max(initial=0.0)), float(np.abs(zh1).max(initial=0.0)))
        b.retire(int(c), "funnel-breach", stall_message(g1.name, t, worst, where, why), t, b.y[c], where)
    return bool(near.any())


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


def simulate_batch(
    design: Design, initial_states: Sequence[Any], *, horizon: Any = None, rtol: float | None = None,
    atol: float | None = None, max_steps: int | None = None, wall_time: float | None = None,
    breach_margin: float = DEFAULT_BREACH_MARGIN,
) -> list[SimulationResult]:
    """Simulate ``initial_states`` (anything `simulate` accepts as ``initial_state``) in one
    vectorized integration; the i-th result is what ``simulate(design, initial_state=s_i)`` gives
    (status, event time and location, maxima; integrator statistics are the shared ones).

    ``wall_time`` bounds the whole batch; ``max_steps`` each run (copies still running when the
    shared steps reach it are simulated alone). Designs with more than 200 states per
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
    fallback = False
    try:
        with _single_threaded_blas():
            for k in range(len(bounds) - 1):
                if not b.alive.any():
                    break
                if not _segment(b, signal.graph_at(bounds[k]), bounds[k], float(bounds[k + 1]), k == 0, exact):
                    fallback = True
                    break
    except _Abort:
        fallback = True
    stats = IntegratorStats(f"LSODA (banded, {b.p} copies)", b.nfev, b.njev, b.nlu, b.steps, b.segments,
                            time.monotonic() - b.started)
    results = [_result(b, c, x, v, design, stats) for c, (x, v, _) in enumerate(arrays)]
    if fallback:
        for c in map(int, np.flatnonzero(b.alive)):
            options["wall_time"] = max(b.deadline - time.monotonic(), 1e-3)
            results[c] = simulate(design, initial_state=initial_states[c], **options)
    return results
