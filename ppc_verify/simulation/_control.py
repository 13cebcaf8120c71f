"""The control input and the consensus of one run, observed on the steps the integrator takes.

At the start of every dwell segment and at the end of every accepted step (inside the funnels)
the control input ``u`` — the acceleration half of the closed loop's right-hand side, defined
once in `ppc_verify.closed_loop` — is evaluated; its largest ``|u_i,k|`` is raised to the
maximum of the parabola through the step's start, midpoint and end (as the funnel checks do,
error O(h³)), and ``mean u²`` is integrated by the trapezoidal rule. The disagreement over all
agents is sampled at the same instants; the instant after which it stays below the tolerance is
located on the step's dense output (see docs/theory.md, "Control effort" and "Consensus").
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from ._model import _GraphSystem, _Model
from ._results import ConsensusSummary, ControlSummary

__all__: list[str] = []

NEAR_PEAK = 0.9
"""A step is searched inside (midpoint, parabola vertex, dense output) only when ``|u|`` at one of
its ends is at least this fraction of the peak so far."""
RATE_FRACTION = 0.5
"""The decay rate is fitted over the last half of the run."""
RATE_POINTS = 201
"""... on this many uniform instants (log disagreement interpolated linearly between samples)."""


def disagreement(state: np.ndarray, n: int, d: int) -> tuple[float, float]:
    """``max_k (max_i x_i,k − min_i x_i,k)`` and the same of ``v``, over all agents."""
    nd = n * d
    x = state[:nd].reshape(n, d)
    v = state[nd:].reshape(n, d)
    return float((x.max(axis=0) - x.min(axis=0)).max()), float((v.max(axis=0) - v.min(axis=0)).max())


class ControlTrack:
    """Peak and RMS of ``u``, and the disagreement, over the observed instants of one run."""

    def __init__(self, model: _Model, tolerance: Fraction) -> None:
        self.model = model
        self.n, self.d = model.n, model.d
        self.buffer = np.empty(2 * model.n * model.d)
        self.peak = 0.0
        self.where = (0, 0, 0.0)  # agent (0-based), coordinate, t
        self.integral = 0.0
        self.last: tuple[float, float, np.ndarray] | None = None  # t, mean u², u at the last instant
        self.tolerance = tolerance
        self.tol = float(tolerance)
        self.times: list[float] = []
        self.values: list[float] = []
        self.below_since: float | None = None
        self.final = (0.0, 0.0)

    def control(self, g: _GraphSystem, t: float, state: np.ndarray) -> np.ndarray:
        """``u`` at ``state`` on graph ``g`` (a view of the track's buffer)."""
        nd = self.n * self.d
        out: np.ndarray = self.model.rhs_into(g, t, state, self.buffer)[nd:]
        return out

    def observe(self, g: _GraphSystem, t: float, state: np.ndarray, dense: Any = None,
                t_prev: float | None = None, rhs: np.ndarray | None = None) -> None:
        """Observe the instant ``t`` (a segment's start, ``dense`` None, or the end of the accepted
        step ``[t_prev, t]`` with its dense output); ``rhs``: the right-hand side at ``(t, state)``
        when the stepper has it (first same as last), else it is evaluated."""
        nd = self.n * self.d
        u = (self.control(g, t, state) if rhs is None else rhs[nd:]).copy()
        self._peak(g, t, u, dense, t_prev)
        ms = float(np.mean(u * u)) if u.size else 0.0
        if self.last is not None and t > self.last[0]:
            self.integral += 0.5 * (ms + self.last[1]) * (t - self.last[0])
        self.last = (t, ms, u)
        self._consensus(t, state, dense, t_prev)

    def _peak(self, g: _GraphSystem, t: float, u: np.ndarray, dense: Any, t_prev: float | None) -> None:
        """Raise the peak to ``|u|`` at ``t`` and, inside the step, to its parabola's vertex."""
        a = np.abs(u)
        k = int(np.argmax(a)) if a.size else 0
        if a.size and a[k] > self.peak:
            self.peak = float(a[k])
            self.where = (k // self.d, k % self.d, t)
        if dense is None or t_prev is None or self.last is None or self.last[0] != t_prev:
            return
        start = self.last[2]
        if not max(float(a.max(initial=0.0)), float(np.abs(start).max(initial=0.0))) >= NEAR_PEAK * self.peak:
            return  # the step's ends are well below the peak: no midpoint
        t_mid = 0.5 * (t_prev + t)
        middle = self.control(g, t_mid, np.asarray(dense(t_mid)))
        c = 2.0 * (u - 2.0 * middle + start)
        b = u - start - c
        with np.errstate(all="ignore"):
            tau = -b / (2.0 * c)
            vertex = np.abs(start - b * b / (4.0 * c))
        inside = (c != 0) & (tau > 0) & (tau < 1) & np.isfinite(vertex)
        if not inside.any():
            return
        candidates = np.where(inside, vertex, 0.0)
        k = int(np.argmax(candidates))
        if candidates[k] > self.peak:
            # the vertex of the sampled parabola, then the dense output's value near it
            t_k = t_prev + float(tau[k]) * (t - t_prev)
            self._refine(g, dense, t_prev, t, t_k, k)

    def _refine(self, g: _GraphSystem, dense: Any, t_lo: float, t_hi: float, t_k: float, k: int) -> None:
        """The largest ``|u_k|`` on the step's dense output near ``t_k`` (golden-section search)."""
        from scipy.optimize import minimize_scalar

        def minus(t: float) -> float:
            return -abs(float(self.control(g, t, np.asarray(dense(t)))[k]))

        found = minimize_scalar(minus, bounds=(t_lo, t_hi), method="bounded",
                                options={"xatol": 1e-12 * max(1.0, abs(t_hi))})
        value, t_best = -float(found.fun), float(found.x)
        if value > self.peak:
            self.peak = value
            self.where = (k // self.d, k % self.d, t_best)

    def _consensus(self, t: float, state: np.ndarray, dense: Any, t_prev: float | None) -> None:
        """Sample the disagreement; locate the instant it last fell below the tolerance."""
        pos, vel = disagreement(state, self.n, self.d)
        value = max(pos, vel)
        previous = self.values[-1] if self.values else None
        self.times.append(t)
        self.values.append(value)
        self.final = (pos, vel)
        if not value < self.tol:
            self.below_since = None
        elif self.below_since is None:
            self.below_since = t
            if dense is not None and t_prev is not None and previous is not None and not previous < self.tol:
                self.below_since = self._crossing(dense, t_prev, t)

    def _crossing(self, dense: Any, t_lo: float, t_hi: float) -> float:
        """The instant in ``[t_lo, t_hi]`` where the disagreement falls to the tolerance."""
        from scipy.optimize import brentq

        def h(t: float) -> float:
            return max(disagreement(np.asarray(dense(t)), self.n, self.d)) - self.tol

        if h(t_lo) < 0 or h(t_hi) >= 0:
            return t_hi
        eps = float(np.finfo(float).eps)
        return float(brentq(h, t_lo, t_hi, xtol=4 * eps * max(1.0, abs(t_hi)), rtol=4 * eps))

    def control_summary(self, t_final: float) -> ControlSummary:
        """Peak and RMS of the run up to ``t_final``."""
        agent, k, t = self.where
        rms = math.sqrt(self.integral / t_final) if t_final > 0 else (
            math.sqrt(self.last[1]) if self.last is not None else 0.0)
        return ControlSummary(self.peak, agent + 1, k, t, rms)

    def consensus_summary(self) -> ConsensusSummary:
        """The disagreement at the end, the consensus time and the decay rate."""
        return ConsensusSummary(self.final[0], self.final[1], self.below_since, self._rate(), self.tolerance)

    def _rate(self) -> float | None:
        """``−slope`` of the least-squares line through ``log`` disagreement on uniform instants
        of the last half of the run (linear interpolation of the log between samples)."""
        if len(self.times) < 2:
            return None
        times = np.array(self.times)
        values = np.array(self.values)
        t_end = float(times[-1])
        t_start = t_end - RATE_FRACTION * (t_end - float(times[0]))
        keep = (times >= t_start) & (values > 0)
        if keep.sum() < 2 or not t_end > t_start:
            return None
        times, logs = times[keep], np.log(values[keep])
        grid = np.linspace(max(t_start, float(times[0])), t_end, RATE_POINTS)
        order = np.argsort(times, kind="stable")
        sampled = np.interp(grid, times[order], logs[order])
        slope = float(np.polyfit(grid, sampled, 1)[0])
        return -slope if math.isfinite(slope) else None
