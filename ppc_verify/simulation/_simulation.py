"""Closed-loop simulation of protocol (u1) under switching (docs/theory.md), with funnel and
Assumption 3 checks: `simulate` runs one initial state, `validate` the design's or seeded samples.

The closed loop is ``ẋ = v``, ``v̇ = −B F_y(ŷ) − φ B F_z(ẑ)`` with ``F(ŝ) = J(ŝ) ε(ŝ)``,
``ε(ŝ) = 2 artanh(ŝ)`` and ``J = 2/(1 − ŝ²)`` (``"jacobian": "paper"``) or ``2/(ρ(1 − ŝ²))``
(``"chain-rule"``), for the graph active at ``t``; one funnel per edge and coordinate.

How it is integrated, and where each part lives:

- the options, resolved against ``design.simulation``, and ``method="auto"``: `._settings`;
- the closed loop on each graph (right-hand side, Jacobian, funnels): `._model`;
- one fresh integration per dwell segment, started exactly at each switching instant (the
  right-hand side jumps there), stepped by hand so that every accepted step is checked, counted
  and timed: `._segment`, with the step's funnel checks in `._step_checks`;
- the control input ``u`` (peak, RMS) and the disagreement over all agents (consensus time,
  decay rate), observed on the same steps: `._control`;
- Assumption 3 at ``t = 0`` (exactly, from the design's numbers, when an edge is close to its
  boundary) and at every switching instant, and the wording of breaches: `._events`;
- ``max_steps`` and ``wall_time`` bound the work (status ``error``); the outcome is a
  `._results.SimulationResult`.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import numpy as np

from .._errors import InputError
from ..design import DEFAULT_CONSENSUS_TOLERANCE, Design, StateValues, sample_initial_states, signal_of
from ._events import _assumption3, ok_message, too_many_segments_message
from ._model import _Abort, _Model
from ._results import (
    IntegratorStats,
    SimulationResult,
    SimulationStatus,
    Status,
    Trajectories,
    ValidationOutcome,
    status_name,
)
from ._segment import _integrate_segment, _Options, _Run
from ._settings import (
    _OWN_STEPPERS,
    _SWITCH,
    DEFAULT_BREACH_MARGIN,
    _auto_method,
    _float_of,
    _solver_class,
    resolve_settings,
)
from ._states import _initial_arrays, _spread

if TYPE_CHECKING:
    from .._check_report import SimulationReport

__all__ = ["simulate", "validate", "validation_report"]


def simulate(
    design: Design, *, horizon: Any = None, initial_state: Any = None, rtol: float | None = None,
    atol: float | None = None, method: str | None = None, max_steps: int | None = None,
    wall_time: float | None = None, keep_trajectories: bool = False, output_points: int = 1001,
    breach_margin: float = DEFAULT_BREACH_MARGIN, solver_options: Mapping[str, Any] | None = None,
    compiled: bool | None = None,
) -> SimulationResult:
    """Simulate the closed loop of protocol (u1) from one initial state over ``[0, horizon]``.

    Parameters
    ----------
    design
        The design (``gains.phi`` is required).
    horizon, rtol, atol, method, max_steps, wall_time
        Left at None, from ``design.simulation`` (horizon 5, 1e-8, 1e-10, "auto", 200000
        accepted steps in all, 120 s). "auto": LSODA with the analytic Jacobian up to 200
        states, else RK45 (DOP853 from 2000 states), switching to BDF with the sparse analytic
        Jacobian in a segment that turns out stiff (docs/performance.md, 'Large designs').
    initial_state
        The design's when None; else an `InitialState`, a mapping with ``x``/``v``, or a pair
        ``(x, v)`` of arrays of shape (agents,) or (agents, dimension).
    keep_trajectories, output_points
        Record every accepted step plus ``output_points`` uniform instants.
    breach_margin
        Inside a segment ``|ŝ| ≥ 1 − breach_margin`` is a funnel breach.
    solver_options
        Passed to the ``OdeSolver`` (e.g. ``max_step``, ``first_step``); RK45 and DOP853 are
        `ppc_verify.simulation._dopri`'s, the same steps as scipy's, unless other options are given.
    compiled
        Evaluate with the numba kernels (True; needs the ``fast`` extra), with numpy (False), or
        numba from `ppc_verify.simulation._kernels.COMPILE_MIN_SIZE` agents up when installed (None).

    Returns
    -------
    SimulationResult
        Every outcome, including a breach and running out of budget (status ``error``).

    Raises
    ------
    InputError
        On misuse: a bad option, a malformed initial state, no ``gains.phi``.
    """
    horizon_q, rtol, atol, method, max_steps, wall_time = resolve_settings(
        design, horizon=horizon, rtol=rtol, atol=atol, method=method, max_steps=max_steps,
        wall_time=wall_time, breach_margin=breach_margin,
    )
    if output_points < 2:
        raise InputError("output_points must be ≥ 2")
    model = _Model(design, compiled=compiled)
    x0, v0, exact = _initial_arrays(design, initial_state)
    if method == "auto":
        method = _auto_method(2 * model.n * model.d)
    first = method.split(_SWITCH)[0]
    if first not in _OWN_STEPPERS:
        _solver_class(first)  # scipy.integrate's import (≈ 0.2 s) before the clock and the budget start
    started = time.monotonic()
    opts = _Options(
        method, rtol, atol, max_steps, started + wall_time, wall_time, 1.0 - breach_margin,
        dict(solver_options or {}),
    )
    horizon_f = _float_of(horizon_q, "simulation.horizon")
    consensus = design.simulation.consensus
    tolerance = DEFAULT_CONSENSUS_TOLERANCE if consensus is None else consensus.tolerance
    run = _Run(model, keep=keep_trajectories, output_dt=horizon_f / (output_points - 1), tolerance=tolerance)
    signal = signal_of(design)
    estimate = _segment_estimate(signal, horizon_q)
    instants = signal.switching_instants(horizon_q) if estimate <= max_steps else []
    result = _ResultOf(design, model, run, method, started, x0, v0, tuple(instants), horizon_f)
    state = np.concatenate([x0.ravel(), v0.ravel()])
    if estimate > max_steps:
        return result(SimulationStatus.ERROR, too_many_segments_message(estimate, horizon_f, max_steps), 0.0, state)
    bounds = [Fraction(0), *instants, horizon_q]
    try:
        with _single_threaded_blas():
            outcome_or_result = _run_segments(model, run, signal, bounds, state, exact, opts)
    except _Abort as exc:
        return result(SimulationStatus.ERROR, str(exc), run.t_last, state if run.state is None else run.state)
    if isinstance(outcome_or_result, tuple):
        status, message, t_end, state, where = outcome_or_result
        return result(status, message, t_end, state, **where)
    state = outcome_or_result
    # the maxima are fields of the result (and a line of its summary), not part of the message
    return result(SimulationStatus.OK, ok_message(horizon_f), horizon_f, state)


@dataclass(frozen=True)
class _ResultOf:
    """Builds the `SimulationResult` of one `simulate` run from its bookkeeping."""

    design: Design
    model: _Model
    run: _Run
    method: str
    started: float
    x0: np.ndarray
    v0: np.ndarray
    instants: tuple[Fraction, ...]
    horizon: float

    def __call__(
        self, status: Status, message: str, t_final: float, state: np.ndarray, **where: Any
    ) -> SimulationResult:
        """The result with ``status``, ``message`` and the final ``state`` at ``t_final``."""
        model, run = self.model, self.run
        nd = model.n * model.d
        xf = state[:nd].reshape(model.n, model.d)
        vf = state[nd:].reshape(model.n, model.d)
        traj = self._trajectories(t_final)
        used = _SWITCH.join(run.methods) or self.method
        stats = IntegratorStats(
            used, run.nfev, run.njev, run.nlu, run.steps, run.segments, time.monotonic() - self.started
        )
        return SimulationResult(
            status=status, message=message, horizon=self.horizon, t_final=float(t_final),
            jacobian=self.design.jacobian,
            max_abs_yhat=float(run.max_y.max(initial=0.0)), max_abs_zhat=float(run.max_z.max(initial=0.0)),
            edges=model.edges, edge_max_abs_yhat=run.max_y, edge_max_abs_zhat=run.max_z,
            edge_active=run.active, spread_x=_spread(xf), spread_v=_spread(vf),
            initial_spread_x=_spread(self.x0), initial_spread_v=_spread(self.v0), stats=stats,
            trajectories=traj, control=run.track.control_summary(float(t_final)) if run.track.times else None,
            consensus=run.track.consensus_summary() if run.track.times else None, **where,
        )

    def _trajectories(self, t_final: float) -> Trajectories | None:
        """The recorded trajectory up to ``t_final`` (None when nothing was recorded)."""
        model, run = self.model, self.run
        if not (run.keep and run.times):
            return None
        nd = model.n * model.d
        times = np.array(run.times)
        st = np.array(run.states)
        return Trajectories(
            times, st[:, :nd].reshape(len(times), model.n, model.d),
            st[:, nd:].reshape(len(times), model.n, model.d), tuple(run.traces),
            tuple(float(s) for s in self.instants if s <= t_final),
            np.array(run.controls).reshape(len(times), model.n, model.d),
        )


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
            return SimulationStatus.ASSUMPTION3_VIOLATED, message, float(t0q), state, violation
        outcome = _integrate_segment(model, run, g, float(t0q), float(t1q), state, opts)
        state = run.state = outcome.state
        if outcome.status != SimulationStatus.OK:
            return outcome.status, outcome.message, outcome.t, state, outcome.where
    return state


def _segment_estimate(signal: Any, horizon: Fraction) -> float:
    """How many dwell segments lie before the horizon (an upper estimate)."""
    if not signal.periodic:
        return float(len(signal.cycle))
    return float(len(signal.cycle) * (horizon / signal.period + 1))


# ---------------------------------------------------------------------------------------------
# Validation (what ``check`` runs)


def validate(
    design: Design, *, samples: int | None = None, seed: int | None = None, horizon: Any = None,
    **options: Any,
) -> ValidationOutcome:
    """Simulate the design's initial state, or else seeded random initial states inside the funnels.

    Parameters
    ----------
    design
        The design.
    samples, seed
        How many initial states to sample, and the seed, when the design has no
        ``initial_state`` (default: ``simulation.samples`` and ``simulation.seed``; see
        docs/theory.md, 'Sampled initial states').
    horizon
        As for `simulate`.
    **options
        ``wall_time`` (default ``simulation.wall_time``) is shared by all runs; the other
        keyword options go to `simulate`.

    Returns
    -------
    ValidationOutcome
        ``ok`` only if every run is ok; the runs stop at the first failure.
    """
    settings = design.simulation
    budget = float(options.pop("wall_time", None) or settings.wall_time)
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
    consensus = settings.consensus
    judged = (None if design.limits is None else design.limits.u_max,
              consensus is not None and consensus.require)
    if failing is None:
        what = "the design's initial_state" if design.initial_state is not None else (
            f"{len(results)} sampled initial states (seed {settings.seed if seed is None else seed})"
        )
        return ValidationOutcome(
            SimulationStatus.OK, my, mz, None, None, None, len(results),
            f"simulated {what}: every run stayed inside both funnels "
            f"(max |ŷ| = {my:.4g}, max |ẑ| = {mz:.4g})",
            tuple(results), *judged,
        )
    label = "the design's initial_state" if design.initial_state is not None else (
        f"sampled initial state {len(results)} of {len(starts)}"
    )
    return ValidationOutcome(
        failing.status, my, mz, failing.t_event, failing.edge, failing.which, len(results),
        f"{label}: {failing.message}", tuple(results), *judged,
    )


def validation_report(design: Design) -> SimulationReport:
    """Run the validation simulation (docs/design-format.md: the design's ``initial_state``, else seeded random
    initial states inside the funnels) and summarize it for the report."""
    from .._check_report import SimulationReport

    try:
        outcome = validate(design)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - an integrator failure is an outcome, never a traceback
        failed = f"simulation failed: {type(exc).__name__}: {exc}"
        return SimulationReport(status=status_name(SimulationStatus.ERROR), message=failed)
    return SimulationReport(**outcome.to_json())
