"""Explicit Runge–Kutta pairs of Dormand & Prince with scipy's step control, for large designs
(see docs/performance.md, 'Large designs').

`DormandPrince` (5(4), scipy's ``RK45``) and `DOP853` (8(5,3)) use the same tableaus
(`ppc_verify.simulation._tableaus`), error
norms, step-size controller and initial step as ``scipy.integrate`` (the same floating-point
operations in the same order: for the same right-hand side the steps and states are identical),
without scipy's per-call layers: the right-hand side writes each stage into a preallocated row
(``fun(t, y, out)``), stage states and error estimates reuse buffers, and ``scipy.integrate``
(≈ 0.2 s to import) is not imported. They have the stepping interface the simulation uses
(``step``, ``status``, ``t``, ``y``, ``dense_output``), so `ppc_verify.simulation._simulation` steps them
like a scipy ``OdeSolver``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from ._tableaus import DOP853 as _D8
from ._tableaus import RK45

__all__ = ["DOP853", "DormandPrince", "Stepper"]


class Stepper(Protocol):
    """What the simulation needs of an integrator stepped by hand (scipy's ``OdeSolver`` too)."""

    status: str
    t: float
    y: np.ndarray

    def step(self) -> str | None: ...

    def dense_output(self) -> Callable[[Any], np.ndarray]: ...

Fun = Callable[[float, np.ndarray, np.ndarray], None]
"""``fun(t, y, out)`` writes ``dy/dt`` at ``(t, y)`` into ``out``."""

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_TOO_SMALL_STEP = "Required step size is less than spacing between numbers."


def _compiled_rk() -> tuple[Callable[..., Any], Callable[..., Any]]:
    from ._kernels import compiled_rk

    return compiled_rk()


@functools.cache
def _used_rows_of(coeffs: tuple[float, ...]) -> np.ndarray:
    return np.flatnonzero(np.asarray(coeffs))


def _used_rows(*coeffs: np.ndarray) -> np.ndarray:
    """The stages (rows of K) with a nonzero coefficient in any of ``coeffs``."""
    return _used_rows_of(tuple(np.logical_or.reduce([c != 0 for c in coeffs]).astype(float)))


def _rms(x: np.ndarray) -> float:
    return float(np.linalg.norm(x)) / float(x.size ** 0.5)


class _ExplicitRK:
    """An embedded explicit Runge–Kutta pair stepped by hand from ``t0`` towards ``t_bound > t0``.

    ``first_step``: the first trial step (default: scipy's ``select_initial_step``, two
    evaluations); ``max_step`` bounds every step. ``status`` is ``running``, ``finished`` or
    ``failed``; `step` returns None or the reason of a failure. ``workspace``: a dict whose
    arrays (stages, states) are reused and refilled, so that a new integration from the end of
    the last one (the next dwell segment) allocates nothing — at 10⁶ agents its 256 MB of
    stages would be fresh pages each time; only one integration may use it at a time."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray  # the nodes of the step's stages
    C_all: np.ndarray  # ... and of the dense output's extra stages
    error_order: int
    extra_rows = 0

    def __init__(
        self, fun: Fun, t0: float, y0: np.ndarray, t_bound: float, *, rtol: float, atol: float,
        first_step: float | None = None, max_step: float = math.inf, compiled: bool = False,
        workspace: dict[str, np.ndarray] | None = None,
    ) -> None:
        if not t_bound > t0:
            raise ValueError("the integration runs forward: t_bound must exceed t0")
        if not max_step > 0:
            raise ValueError("`max_step` must be positive.")
        self.fun = fun
        self.t, self.t_old, self.t_bound = float(t0), float(t0), float(t_bound)
        self.n = int(np.size(y0))
        self._workspace = {} if workspace is None else workspace
        self._states = [self._buffer(f"state{k}", (self.n,)) for k in range(3)]  # y, y_old, y_new rotate
        self.y = self._states[0]
        np.copyto(self.y, y0)
        self.y_old = self.y
        self.rtol, self.atol, self.max_step = float(rtol), float(atol), float(max_step)
        self.status = "running"
        self.next_step = math.inf
        """Once finished: the step the controller proposed before it was cut to end at t_bound
        (where an integration continuing past t_bound may start)."""
        self.exponent = -1 / (self.error_order + 1)
        self.K_extended = self._buffer("K", (len(self.C) + 1 + self.extra_rows, self.n))
        self.K = self.K_extended[: len(self.C) + 1]
        self._stage = self._buffer("stage", (self.n,))
        self._scale = self._buffer("scale", (self.n,))
        self._spare = self._states[1]  # the next step's y_new
        self._kernels = _compiled_rk() if compiled else None
        fun(self.t, self.y, self.K[0])
        self.f = self._buffer("f", (self.n,))  # K[0] of the last step stays intact for its dense output
        np.copyto(self.f, self.K[0])
        if first_step is None:
            self.h_abs = self._initial_step()
        else:
            if not 0 < first_step <= t_bound - t0:
                raise ValueError("`first_step` must be positive and at most t_bound - t0.")
            self.h_abs = float(first_step)

    def _initial_step(self) -> float:
        """scipy's ``select_initial_step`` (Hairer, Nørsett & Wanner, II.4)."""
        y0, f0 = self.y, self.f
        interval = self.t_bound - self.t
        scale = self.atol + np.abs(y0) * self.rtol
        d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, interval)
        y1 = y0 + h0 * f0
        f1 = self._stage
        self.fun(self.t + h0, y1, f1)
        d2 = _rms((f1 - f0) / scale) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1 / (self.error_order + 1))
        return min(100 * h0, h1, interval, self.max_step)

    def _stages(self, t: float, y: np.ndarray, h: float, first: int, last: int) -> None:
        """Stages ``first..last − 1`` into the rows of K (``y + h Σ a_j K_j`` in the stage buffer)."""
        K, stage = self.K_extended, self._stage
        for s in range(first, last):
            self._combine(K[:s], self.A[s, :s], h, y, stage)
            self.fun(t + self.C_all[s] * h, stage, K[s])

    def _combine(self, rows: np.ndarray, coeffs: np.ndarray, h: float, y: np.ndarray, out: np.ndarray) -> None:
        """``out = (Σ_j coeffs[j] rows[j]) h + y``: scipy's gemv, or the compiled single pass over
        the rows with a nonzero coefficient."""
        if self._kernels is None:
            np.dot(rows.T, coeffs, out=out)
            out *= h
            out += y
        else:
            used = _used_rows(coeffs)
            self._kernels[0](rows, used, coeffs[used], h, y, out)

    def _trial(self, h: float) -> tuple[np.ndarray, float]:
        """One trial step of size ``h``: the new state (in the spare buffer; its derivative in the
        last row of K) and the error norm."""
        t, y, K = self.t, self.y, self.K
        K[0] = self.f
        self._stages(t, y, h, 1, len(self.C))
        y_new = self._spare
        self._combine(K[:-1], self.B, h, y, y_new)
        self.fun(t + h, y_new, K[-1])
        if self._kernels is not None:
            return y_new, self._compiled_error_norm(h, y, y_new)
        scale = self._scale
        np.abs(y, out=scale)
        np.maximum(scale, np.abs(y_new, out=self._stage), out=scale)
        scale *= self.rtol
        scale += self.atol
        return y_new, self._error_norm(h, scale)

    def _error_norm(self, h: float, scale: np.ndarray) -> float:
        raise NotImplementedError

    def _compiled_error_norm(self, h: float, y: np.ndarray, y_new: np.ndarray) -> float:
        raise NotImplementedError

    def _error_sums(self, e1: np.ndarray, e2: np.ndarray, y: np.ndarray, y_new: np.ndarray) -> tuple[float, float]:
        """The compiled kernel's ``Σ (e_k · K / scale)²`` for two error vectors, in one pass."""
        assert self._kernels is not None
        used = _used_rows(e1, e2)
        s1, s2 = self._kernels[1](self.K, used, e1[used], e2[used], y, y_new, self.rtol, self.atol)
        return float(s1), float(s2)

    def step(self) -> str | None:
        """One accepted step (rejected trials retried with a smaller step, as scipy's)."""
        if self.status != "running":
            raise RuntimeError("Attempt to step on a failed or finished solver.")
        t = self.t
        min_step = 10 * abs(float(np.nextafter(t, math.inf)) - t)
        h_abs = self.max_step if self.h_abs > self.max_step else max(self.h_abs, min_step)
        proposed, rejected = h_abs, False
        while True:
            if h_abs < min_step:
                self.status = "failed"
                return _TOO_SMALL_STEP
            t_new = min(t + h_abs, self.t_bound)
            h = t_new - t
            h_abs = abs(h)
            y_new, error_norm = self._trial(h)
            if error_norm < 1:
                factor = _MAX_FACTOR if error_norm == 0 else min(_MAX_FACTOR, _SAFETY * error_norm ** self.exponent)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(_MIN_FACTOR, _SAFETY * error_norm ** self.exponent)
            rejected = True
        # rotate the buffers: the old state stays valid for the dense output of this step
        self.y_old, self.y = self.y, y_new
        self._spare = next(b for b in self._states if b is not self.y and b is not self.y_old)
        self.t_old, self.t = t, t_new
        self.h_abs = h_abs
        np.copyto(self.f, self.K[-1])
        if self.t >= self.t_bound:
            self.status = "finished"
            self.next_step = proposed
        return None

    def _buffer(self, name: str, shape: tuple[int, ...]) -> np.ndarray:
        """The workspace's array ``name`` of ``shape`` (made once; contents undefined)."""
        found = self._workspace.get(name)
        if found is None or found.shape != shape:
            found = self._workspace[name] = np.empty(shape)
        return found

    def dense_output(self) -> Callable[[float], np.ndarray]:
        """The interpolant over the last accepted step, valid until the next `step` (it reads
        the stages in place)."""
        raise NotImplementedError

    def probe(self) -> Callable[[float], np.ndarray]:
        """An interpolant for checks only (`dense_output` unless a cheaper one exists)."""
        return self.dense_output()


class DormandPrince(_ExplicitRK):
    """Dormand–Prince 5(4): scipy's ``RK45``, with its quartic dense output."""

    C = C_all = RK45.C
    A, B, E, P = RK45.A, RK45.B, RK45.E, RK45.P
    error_order = RK45.error_order

    def _error_norm(self, h: float, scale: np.ndarray) -> float:
        err = self._stage
        np.dot(self.K.T, self.E, out=err)
        err *= h
        err /= scale
        return _rms(err)

    def _compiled_error_norm(self, h: float, y: np.ndarray, y_new: np.ndarray) -> float:
        total, _ = self._error_sums(self.E, self.E, y, y_new)
        return abs(h) * math.sqrt(total / self.n)

    def dense_output(self) -> Callable[[float], np.ndarray]:
        t_old, h, y_old, K, P = self.t_old, self.t - self.t_old, self.y_old, self.K, self.P

        def at(t: float) -> np.ndarray:
            weights = P @ np.cumprod(np.full(4, (t - t_old) / h))
            out: np.ndarray = np.dot(K.T, weights)
            out *= h
            out += y_old
            return out

        return at


class DOP853(_ExplicitRK):
    """Dormand–Prince 8(5,3): scipy's ``DOP853``, with its dense output of order 7 (three more
    evaluations, made when the interpolant is first used) and a free cubic Hermite `probe`."""

    C, C_all = _D8.C[:_D8.n_stages], _D8.C
    A = _D8.A
    B = _D8.B
    E3, E5, D = _D8.E3, _D8.E5, _D8.D
    error_order = _D8.error_order
    extra_rows = _D8.n_stages_extended - _D8.n_stages - 1

    def _error_norm(self, h: float, scale: np.ndarray) -> float:
        err5 = np.dot(self.K.T, self.E5)
        err5 /= scale
        err3 = self._stage
        np.dot(self.K.T, self.E3, out=err3)
        err3 /= scale
        err5_norm_2 = float(np.linalg.norm(err5)) ** 2
        err3_norm_2 = float(np.linalg.norm(err3)) ** 2
        if err5_norm_2 == 0 and err3_norm_2 == 0:
            return 0.0
        denom = err5_norm_2 + 0.01 * err3_norm_2
        return abs(h) * err5_norm_2 / math.sqrt(denom * len(scale))

    def _compiled_error_norm(self, h: float, y: np.ndarray, y_new: np.ndarray) -> float:
        err5_norm_2, err3_norm_2 = self._error_sums(self.E5, self.E3, y, y_new)
        if err5_norm_2 == 0 and err3_norm_2 == 0:
            return 0.0
        return abs(h) * err5_norm_2 / math.sqrt((err5_norm_2 + 0.01 * err3_norm_2) * self.n)

    def dense_output(self) -> Callable[[float], np.ndarray]:
        t_old, t_new, y_old, y_new = self.t_old, self.t, self.y_old, self.y
        h = t_new - t_old
        K = self.K_extended
        table: list[np.ndarray] = []

        def at(t: float) -> np.ndarray:
            if not table:  # the three extra stages, once per step
                self._stages(t_old, y_old, h, len(self.C) + 1, len(K))
                delta = y_new - y_old
                table.append(np.concatenate([
                    delta[None], (h * K[0] - delta)[None], (2 * delta - h * (self.f + K[0]))[None],
                    h * np.dot(self.D, K),
                ]))
            return _horner(table[0], y_old, (t - t_old) / h)

        return at

    def probe(self) -> Callable[[float], np.ndarray]:
        """The cubic Hermite interpolant of the step's end values and slopes (the first three
        terms of the order-7 one): no evaluation, error O(h⁴); used for the funnel checks."""
        t_old, y_old, y_new, h = self.t_old, self.y_old, self.y, self.t - self.t_old
        f_old, f_new = self.K[0], self.f
        out, part = self._buffer("probe", (self.n,)), self._stage

        def at(t: float) -> np.ndarray:
            """The value at ``t``, in a buffer that the next call (or `step`) overwrites."""
            x = (t - t_old) / h
            c = x * x * (3.0 - 2.0 * x)  # the Hermite basis: y_old (1 − c) + y_new c + h (…)
            value: np.ndarray = np.multiply(y_old, 1.0 - c, out=out)
            value += np.multiply(y_new, c, out=part)
            value += np.multiply(f_old, h * x * (1.0 - x) ** 2, out=part)
            value += np.multiply(f_new, -h * x * x * (1.0 - x), out=part)
            return value

        return at


def _horner(F: np.ndarray, y_old: np.ndarray, x: float) -> np.ndarray:
    """scipy's DOP853 interpolant: nested products in ``x`` and ``1 − x``."""
    y = np.zeros_like(y_old)
    for i, f in enumerate(F[::-1]):
        y += f
        y *= x if i % 2 == 0 else 1 - x
    y += y_old
    return y
