"""Integrating one dwell segment: a fresh solver started exactly at the switching instant (the
right-hand side jumps there), stepped by hand so that every accepted step is checked, counted
and timed; ``auto`` switches from the explicit method to BDF in a segment that turns out stiff
(see docs/theory.md and docs/performance.md).

A scipy ``OdeSolver`` (or, for RK45 and DOP853, the same method from
`ppc_verify.simulation._dopri`) is stepped as ``solve_ivp`` does inside; after every accepted
step the raw normalized errors are evaluated at the step's midpoint and end, and a value with
``|ŝ| ≥ 1 − breach_margin`` is located by root finding on the step's dense output
(`ppc_verify.simulation._step_checks`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from ._control import ControlTrack
from ._dopri import Stepper, _ExplicitRK
from ._events import _STALL_NEAR, _locate, breach_message, segment_limit, stall_message
from ._model import _Abort, _GraphSystem, _Model
from ._results import SegmentTrace, Status
from ._settings import _IMPLICIT, _OWN_STEPPER_OPTIONS, _OWN_STEPPERS, _SWITCH, _solver_class
from ._step_checks import _probe, _root, _scan_step, _worst, step_peak

__all__: list[str] = []

_STIFF_SWITCH_STEPS = 200
"""Accepted explicit steps in one dwell segment after which ``auto`` may switch to BDF (RK45, 6
evaluations a step; DOP853, 12 a step, after half as many: the same evaluations)."""
_CRAWL_FACTOR = 4
"""... when, at the last step's size, the rest of the segment would take more than this many
times the steps taken so far (the explicit method crawls: the segment is stiff)."""


class _Run:
    """Bookkeeping of one simulation: per-edge maxima, counters, recorded trajectory."""

    def __init__(self, model: _Model, *, keep: bool, output_dt: float, tolerance: Fraction) -> None:
        m = len(model.edges)
        self.track = ControlTrack(model, tolerance)
        self.controls: list[np.ndarray] = []  # u at the recorded instants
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
    """The resolved options of one run: method, tolerances, budgets (``deadline`` on
    ``time.monotonic``), the breach threshold ``limit`` and the solver's own options."""

    method: str
    rtol: float
    atol: float
    max_steps: int
    deadline: float
    wall_time: float
    limit: float
    solver_options: dict[str, Any]


@dataclass
class _SegmentOutcome:
    """How a segment ended: its status, message, final instant and state, and where it stopped."""

    status: Status
    message: str
    t: float
    state: np.ndarray
    where: dict[str, Any] = field(default_factory=dict)


class _Budget(Exception):
    """The wall-time budget ran out inside the right-hand side."""


def _budget_message(wall_time: float, t: float) -> str:
    """The message of a run stopped by its wall-time budget."""
    return (
        f"wall-time budget of {wall_time:g} s exhausted at t = {t:.6g} before the horizon; raise "
        "simulation.wall_time (or wall_time=…), shorten the horizon or loosen rtol/atol"
    )


def _integrate_segment(
    model: _Model, run: _Run, g: _GraphSystem, t0: float, t1: float, state: np.ndarray, opts: _Options
) -> _SegmentOutcome:
    """Integrate one dwell segment on graph ``g`` from the exact switching instant ``t0``."""
    segment = _DwellSegment(model, run, g, t0, t1, opts)
    try:
        return segment.step_through(state)
    except _Abort as exc:
        return segment.finish("error", str(exc), run.t_last, state)
    finally:
        # scipy's solvers reference themselves through their wrapped fun/jac closures, so only the
        # cyclic GC would free them (and their (stages × states) work arrays): break the cycles
        for solver in segment.solvers:
            solver.__dict__.clear()


class _DwellSegment:
    """One dwell segment ``[t0, t1]`` on graph ``g``: its solvers, its per-edge maxima and trace,
    the accepted steps and their funnel checks."""

    def __init__(self, model: _Model, run: _Run, g: _GraphSystem, t0: float, t1: float, opts: _Options) -> None:
        run.segments += 1
        run.t_last = t0
        run.active[g.index] = True
        self.model, self.run, self.g, self.t0, self.t1, self.opts = model, run, g, t0, t1, opts
        self.seg_max_y = np.zeros(len(g.index))
        self.seg_max_z = np.zeros(len(g.index))
        self.trace: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.nfev = self.njev = 0
        self.solvers: list[Stepper] = []
        self.primary, _, self.fallback = opts.method.partition(_SWITCH)
        self.carried = math.inf  # auto: the step size carried over the switch
        self.limit = opts.limit
        self.last: tuple[np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0))  # ŷ, ẑ at the last step's end
        self.dense: Any = None  # the dense output of the last accepted step

    # -- bookkeeping -------------------------------------------------------------------------

    def record(self, t: float, s: np.ndarray, yh: np.ndarray, zh: np.ndarray, *, store: bool = True) -> None:
        """Raise the segment's per-edge maxima to ``|ŷ|``, ``|ẑ|``; store the point when recording."""
        np.maximum(self.seg_max_y, np.abs(yh).max(axis=1, initial=0.0), out=self.seg_max_y)
        np.maximum(self.seg_max_z, np.abs(zh).max(axis=1, initial=0.0), out=self.seg_max_z)
        run, g = self.run, self.g
        if store and run.keep:
            run.times.append(t)
            run.states.append(np.array(s, copy=True))
            try:
                run.controls.append(run.track.control(g, t, s).copy())
            except _Abort:  # a breach's state past the boundary: no finite input to record
                run.controls.append(np.full(self.model.n * self.model.d, np.nan))
            self.trace.append((t, yh * g.sign[:, None], zh * g.sign[:, None]))

    def finish(
        self, status: Status, message: str, t: float, s: np.ndarray, where: dict[str, Any] | None = None
    ) -> _SegmentOutcome:
        """Fold the segment's maxima, counters and trace into the run; the segment's outcome."""
        run, g = self.run, self.g
        run.max_y[g.index] = np.maximum(run.max_y[g.index], self.seg_max_y)
        run.max_z[g.index] = np.maximum(run.max_z[g.index], self.seg_max_z)
        run.nfev += self.nfev
        run.njev += self.njev
        run.t_last = t
        if run.keep:
            m, d, trace = len(g.index), self.model.d, self.trace
            run.traces.append(SegmentTrace(
                self.t0, t, g.name, g.written, g.index.copy(), np.array([p[0] for p in trace]),
                np.array([p[1] for p in trace]).reshape(len(trace), m, d),
                np.array([p[2] for p in trace]).reshape(len(trace), m, d),
            ))
        return _SegmentOutcome(status, message, t, s, where or {})

    # -- the solver --------------------------------------------------------------------------

    def fun_into(self, t: float, s: np.ndarray, out: np.ndarray) -> None:
        """The right-hand side into ``out``, counted; raises `_Budget` when the time is up."""
        self.nfev += 1
        if self.nfev % 32 == 0 and time.monotonic() > self.opts.deadline:
            raise _Budget()
        self.model.rhs_into(self.g, t, s, out)

    def fun(self, t: float, s: np.ndarray) -> np.ndarray:
        """The right-hand side in a new array (scipy's solvers)."""
        out = np.empty_like(s)
        self.fun_into(t, s, out)
        return out

    def make_solver(self, method: str, t_start: float, s_start: np.ndarray) -> Stepper:
        """A solver of ``method`` from ``(t_start, s_start)`` to the segment's end."""
        opts, run = self.opts, self.run
        kwargs: dict[str, Any] = {"rtol": opts.rtol, "atol": opts.atol}
        if method in _IMPLICIT:
            kwargs["jac"] = self._jacobian_function(dense=method == "LSODA")
        kwargs.update(opts.solver_options)
        if method not in run.methods:
            run.methods.append(method)
        if method in _OWN_STEPPERS and set(opts.solver_options) <= _OWN_STEPPER_OPTIONS:
            if self.fallback and "first_step" not in kwargs and math.isfinite(self.carried):
                # auto: the step size goes on over the switch
                kwargs["first_step"] = min(self.carried, self.t1 - t_start)
            kwargs["compiled"] = self.model.uses_kernel(self.g)
            kwargs["workspace"] = run.workspace
            self.solvers.append(_OWN_STEPPERS[method](self.fun_into, t_start, s_start, self.t1, **kwargs))
        else:
            self.solvers.append(_solver_class(method)(self.fun, t_start, s_start, self.t1, **kwargs))
        return self.solvers[-1]

    def _jacobian_function(self, *, dense: bool) -> Any:
        """The analytic Jacobian for an implicit solver, counted (dense for LSODA)."""
        def jac(t: float, s: np.ndarray) -> Any:
            self.njev += 1
            matrix = self.model.jacobian(self.g, t, s)
            return matrix.toarray() if dense else matrix

        return jac

    # -- stepping ----------------------------------------------------------------------------

    def step_through(self, state: np.ndarray) -> _SegmentOutcome:
        """Step from ``state`` at ``t0`` to ``t1``, checking every accepted step."""
        model, run, g, opts, t0, t1 = self.model, self.run, self.g, self.opts, self.t0, self.t1
        yh0, zh0 = model.normalized(g, t0, state)
        self.record(t0, state, yh0, zh0)
        run.track.observe(g, t0, state)
        self.last = (yh0, zh0)
        self.limit = segment_limit(opts.limit, _worst(yh0, zh0))
        if len(g.index) == 0:
            return self._free_flight(state, yh0, zh0)
        primary, fallback = self.primary, self.fallback
        self.carried, run.next_step = run.next_step, math.inf
        switch_steps = _STIFF_SWITCH_STEPS // 2 if primary == "DOP853" else _STIFF_SWITCH_STEPS
        current = primary
        try:
            solver = self.make_solver(current, t0, state)
        except _Budget:
            return self.finish("error", _budget_message(opts.wall_time, t0), t0, state)
        t_prev, s_prev = t0, state
        nlu_seen = 0
        segment_steps = 0
        h_last, force_switch = t1 - t0, False
        while solver.status == "running":
            stopped = self._out_of_budget(t_prev, s_prev)
            if stopped is not None:
                return stopped
            crawling = force_switch or (t1 - t_prev) > _CRAWL_FACTOR * segment_steps * max(h_last, 1e-300)
            if fallback and current == primary and segment_steps >= switch_steps and crawling:
                # the explicit method is crawling: the segment is stiff (|ŝ| near 1), go implicit
                current, nlu_seen = fallback, 0
                try:
                    solver = self.make_solver(current, t_prev, s_prev)
                except _Budget:
                    return self.finish("error", _budget_message(opts.wall_time, t_prev), t_prev, s_prev)
            try:
                message = solver.step()
            except _Budget:
                return self.finish("error", _budget_message(opts.wall_time, t_prev), t_prev, s_prev)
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
                return self._failed(current, str(message), t_prev, s_prev)
            segment_steps += 1
            run.steps += 1
            t_new, s_new = float(solver.t), np.array(solver.y, copy=True)
            h_last = t_new - t_prev
            breach = self._check_step(solver, t_prev, t_new, s_new)
            if breach is not None:
                return breach
            # the explicit steppers' last stage is the right-hand side at the step's end (FSAL)
            run.track.observe(g, t_new, s_new, self.dense, t_prev,
                              solver.f if isinstance(solver, _ExplicitRK) else None)
            t_prev, s_prev = t_new, s_new
            run.t_last = t_new
        if current == primary:
            run.next_step = float(getattr(solver, "next_step", math.inf))
        return self.finish("ok", "", t1, s_prev)

    def _free_flight(self, state: np.ndarray, yh0: np.ndarray, zh0: np.ndarray) -> _SegmentOutcome:
        """A graph without edges: free flight, exact."""
        nd, t0, t1 = self.model.n * self.model.d, self.t0, self.t1

        def flight(t: float) -> np.ndarray:
            s = state.copy()
            s[:nd] += (t - t0) * state[nd:]
            return s

        for t in [*self.run.grid(t0, t1), t1]:
            self.record(t, flight(t), yh0, zh0)
            self.run.track.observe(self.g, t, flight(t))
        return self.finish("ok", "", t1, flight(t1))

    def _out_of_budget(self, t_prev: float, s_prev: np.ndarray) -> _SegmentOutcome | None:
        """The outcome when ``max_steps`` or the wall time is used up before the next step."""
        opts = self.opts
        if self.run.steps >= opts.max_steps:
            return self.finish(
                "error",
                f"max_steps = {opts.max_steps} accepted steps reached at t = {t_prev:.6g}, before the "
                "horizon; raise max_steps (simulation.max_steps) or loosen rtol/atol",
                t_prev, s_prev,
            )
        if time.monotonic() > opts.deadline:
            return self.finish("error", _budget_message(opts.wall_time, t_prev), t_prev, s_prev)
        return None

    def _failed(self, method: str, message: str, t_prev: float, s_prev: np.ndarray) -> _SegmentOutcome:
        """A failed solver: a breach when it stalled next to the funnel boundary, else an error."""
        model, g = self.model, self.g
        yh, zh = model.normalized(g, t_prev, s_prev)
        near = _worst(yh, zh)
        if near > 1.0 - _STALL_NEAR:
            where = _locate(model, g, yh, zh)
            where["t_event"] = t_prev
            return self.finish("funnel-breach", stall_message(g.name, t_prev, near, where, message),
                               t_prev, s_prev, where)
        return self.finish(
            "error", f"the integrator ({method}) failed at t = {t_prev:.9g}: {message}", t_prev, s_prev,
        )

    def _check_step(self, solver: Stepper, t_prev: float, t_new: float, s_new: np.ndarray) -> _SegmentOutcome | None:
        """The funnel checks of the accepted step ``[t_prev, t_new]``: None while inside, else the
        located breach."""
        model, g, run = self.model, self.g, self.run
        dense = self.dense = solver.dense_output()
        probe = _probe(solver, dense, run.keep)
        # raw (unsaturated) normalized errors at the midpoint, the output grid and the step's end
        checkpoints_mid = 0.5 * (t_prev + t_new)
        checkpoints = sorted({checkpoints_mid, *run.grid(t_prev, t_new)})
        if model.fused_scan(g) and not run.keep:
            # fused scan (large designs, compiled or numpy alike): per-edge maxima from the
            # checked instants; smaller designs raise them to each step's parabola vertex
            breach_at, t_lo = _scan_step(model, g, (probe, dense), checkpoints, t_prev, t_new, s_new, self.limit,
                                         (self.seg_max_y, self.seg_max_z))
        else:
            breach_at, t_lo = self._sampled_check((probe, dense), checkpoints, checkpoints_mid, t_prev, t_new, s_new)
        if breach_at is None:
            return None
        t_ev, s_ev = _root(model, g, dense, t_lo, breach_at, self.limit, s_new if breach_at == t_new else None)
        yh, zh = model.normalized(g, t_ev, s_ev)
        self.record(t_ev, s_ev, yh, zh)
        where = _locate(model, g, yh, zh)
        where["t_event"] = t_ev
        return self.finish("funnel-breach", breach_message(g.name, t_ev, self.limit, where, model.d), t_ev, s_ev,
                           where)

    def _sampled_check(
        self, interpolants: tuple[Any, Any], checkpoints: list[float], checkpoints_mid: float, t_prev: float,
        t_new: float, s_new: np.ndarray,
    ) -> tuple[float | None, float]:
        """The checks of smaller designs (and of recorded runs): ŷ, ẑ at the checkpoints and the
        end, recorded, and the maxima raised to the step's parabola vertex. Returns the first
        instant at or past the limit (None if none) and the last instant checked before it."""
        model, g, limit = self.model, self.g, self.limit
        probe, dense = interpolants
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
            self.record(*item)
        if breach_at is not None:
            return breach_at, evaluated[-1][0] if evaluated else t_prev
        middle = next(item for item in evaluated if item[0] == checkpoints_mid)
        end = evaluated[-1]
        self.record(t_new, s_new, step_peak(self.last[0], middle[2], end[2], limit),
                    step_peak(self.last[1], middle[3], end[3], limit), store=False)
        self.last = (end[2], end[3])
        return None, t_new
