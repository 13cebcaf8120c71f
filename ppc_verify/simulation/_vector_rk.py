"""A vectorized Dormand–Prince 5(4) integrator: P independent copies of one ODE, each with its
own time, step size, error control and acceptance, advanced together in numpy.

The tableau, error estimator and dense output are scipy's ``RK45`` (`ppc_verify.simulation._tableaus`), and the
step-size controller is scipy's (error norm ``rms(err / (atol + max(|y|, |y_new|) · rtol))``,
safety 0.9, factors in [0.2, 10], no growth right after a rejection, initial step by scipy's
``select_initial_step`` rule), applied row by row: a copy's steps are the ones `solve_ivp` with
``method="RK45"`` would take on that copy alone. Every copy integrates towards its own end
``t_end[c]`` and stops exactly there; `restart` sends it on to a new end (a switching instant:
the right-hand side may jump there). See docs/falsify.md, 'Batched simulation'.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ._tableaus import RK45

__all__ = ["Accepted", "VectorRK"]

Fun = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
"""``fun(rows, t, y)``: copies (k,), their times (k,) and states (k, n) → derivatives (k, n);
a NaN row means the derivative is undefined for that copy."""

_A, _B, _C, _E, _P = RK45.A, RK45.B, RK45.C, RK45.E, RK45.P
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_EXPONENT = -1.0 / (RK45.error_order + 1)


def _rms(a: np.ndarray) -> np.ndarray:
    out: np.ndarray = np.sqrt(np.mean(a * a, axis=1))
    return out


@dataclass(frozen=True)
class Accepted:
    """The copies ``rows`` that accepted a step ``[t_old, t_new]`` (all arrays indexed like rows)."""

    rows: np.ndarray
    t_old: np.ndarray
    t_new: np.ndarray
    h: np.ndarray
    y_old: np.ndarray
    y_new: np.ndarray
    q: np.ndarray  # (k, n, 4) dense-output coefficients

    def at(self, tau: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
        """States at the fractions ``tau`` (shape (k,)) of each step (rows ``which`` only)."""
        sel = slice(None) if which is None else which
        powers = np.cumprod(np.repeat(tau[:, None], 4, axis=1), axis=1)  # τ, τ², τ³, τ⁴
        out: np.ndarray = self.y_old[sel] + self.h[sel, None] * np.einsum("knj,kj->kn", self.q[sel], powers)
        return out


class VectorRK:
    """P copies integrated towards ``t_end``; `step` advances every copy still short of it.
    Run under ``np.errstate(all="ignore")``: a failed copy's NaN must not stop the others."""

    def __init__(self, fun: Fun, t0: float, y0: np.ndarray, t_end: np.ndarray, rtol: float,
                 atol: float) -> None:
        self.fun, self.rtol, self.atol = fun, rtol, atol
        p = len(y0)
        self.t_end = np.array(t_end, dtype=float)
        self.t = np.full(p, t0)
        self.y = np.array(y0, dtype=float)
        self.live = np.ones(p, dtype=bool)
        self.failed = np.zeros(p, dtype=bool)
        """Copies whose derivative became non-finite or whose step size collapsed."""
        self.rejected = np.zeros(p, dtype=bool)
        self.rejections = np.zeros(p, dtype=np.int64)
        """Rejected steps per copy since the last `restart`."""
        self.stiff_steps = np.zeros(p, dtype=np.int64)
        """Accepted steps per copy since the last `restart` with ``h·|λ| > 3.25`` (Hairer's test
        for DOPRI5: the step is limited by stability, not accuracy)."""
        self.nfev = 0
        self.all = np.arange(p)
        self.f = self._eval(self.all, self.t, self.y)
        self._fail(~np.isfinite(self.f).all(axis=1))
        self.h = self._initial_step()

    def _eval(self, rows: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        return self.fun(rows, t, y)

    def restart(self, rows: np.ndarray, t_end: np.ndarray) -> None:
        """Send the copies ``rows`` (at their current end) on towards ``t_end``: a fresh
        derivative there, the step size carried over, the rejection count reset."""
        if len(rows) == 0:
            return
        self.t_end[rows] = t_end
        self.f[rows] = self._eval(rows, self.t[rows], self.y[rows])
        self.rejected[rows] = False
        self.rejections[rows] = 0
        self.stiff_steps[rows] = 0
        self.h[rows] = np.minimum(self.h[rows], t_end - self.t[rows])
        bad = np.zeros(len(self.t), dtype=bool)
        bad[rows[~np.isfinite(self.f[rows]).all(axis=1)]] = True
        self._fail(bad)

    def _fail(self, mask: np.ndarray) -> None:
        self.failed |= mask & self.live
        self.live &= ~mask

    def drop(self, rows: np.ndarray) -> None:
        """Stop integrating the copies ``rows`` (retired by the caller)."""
        self.live[rows] = False

    @property
    def running(self) -> np.ndarray:
        """Copies still short of ``t_end``."""
        out: np.ndarray = self.live & (self.t < self.t_end)
        return out

    def _initial_step(self) -> np.ndarray:
        """scipy's ``select_initial_step``, row by row."""
        t0, y0, f0 = self.t, self.y, np.nan_to_num(self.f)
        scale = self.atol + np.abs(y0) * self.rtol  # under np.errstate(all="ignore"), as every step
        d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
        h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.maximum(d1, 1e-300))
        h0 = np.minimum(h0, self.t_end - t0)
        f1 = np.nan_to_num(self._eval(self.all, t0 + h0, y0 + h0[:, None] * f0))
        d2 = _rms((f1 - f0) / scale) / h0
        big = np.maximum(d1, d2)
        h1 = np.where(big <= 1e-15, np.maximum(1e-6, h0 * 1e-3), (0.01 / big) ** (-_EXPONENT))
        out: np.ndarray = np.minimum(np.minimum(100 * h0, h1), self.t_end - t0)
        return out

    def step(self) -> Accepted:
        """One attempt for every running copy; the copies that accepted it."""
        rows = np.flatnonzero(self.running)
        t, y, f, t_end = self.t[rows], self.y[rows], self.f[rows], self.t_end[rows]
        min_step = 10 * np.abs(np.nextafter(t, np.inf) - t)
        h = np.minimum(self.h[rows], t_end - t)
        ends = t + h >= t_end
        h = np.where(ends, t_end - t, h)
        p, n = y.shape
        k = np.empty((7, p * n))
        k[0] = f.ravel()
        hc = h[:, None]
        for s in range(1, 6):
            dy = (_A[s, :s] @ k[:s]).reshape(p, n) * hc
            k[s] = self._eval(rows, t + _C[s] * h, y + dy).ravel()
        y_new = y + hc * (_B @ k[:6]).reshape(p, n)
        t_new = np.where(ends, t_end, t + h)
        k[6] = self._eval(rows, t_new, y_new).ravel()
        f_new = k[6].reshape(p, n)
        stage6 = y + (_A[5] @ k[:5]).reshape(p, n) * hc  # the last stage's state, also at t + h
        lam = np.sqrt(np.sum((f_new - k[5].reshape(p, n)) ** 2, axis=1) / np.sum((y_new - stage6) ** 2, axis=1))
        bad = ~np.isfinite(f_new).all(axis=1)
        scale = self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol
        norm = _rms(hc * (_E @ k).reshape(p, n) / scale)
        power = _SAFETY * norm ** _EXPONENT
        grow = np.where(norm == 0, _MAX_FACTOR, np.minimum(_MAX_FACTOR, power))
        shrink = np.maximum(_MIN_FACTOR, power)
        ok = (norm < 1) & ~bad
        grow = np.where(self.rejected[rows], np.minimum(1.0, grow), grow)
        self.h[rows] = np.where(ok, h * grow, h * np.where(bad, 0.5, shrink))
        self.rejected[rows] = ~ok
        self.rejections[rows] += ~ok
        self.stiff_steps[rows] += ok & (h * lam > 3.25)
        collapsed = np.zeros(len(self.t), dtype=bool)
        collapsed[rows[~ok & (self.h[rows] < min_step)]] = True
        self._fail(collapsed)
        acc = rows[ok]
        q = (_P.T @ k).reshape(4, p, n)[:, ok].transpose(1, 2, 0)  # (k, n, 4)
        out = Accepted(acc, t[ok], t_new[ok], h[ok], y[ok], y_new[ok], q)
        self.t[acc], self.y[acc], self.f[acc] = t_new[ok], y_new[ok], f_new[ok]
        return out
