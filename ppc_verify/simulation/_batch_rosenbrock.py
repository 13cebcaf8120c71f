"""The compiled batch integrator's stiff method (numba): the Rosenbrock method RODAS4 of Hairer
and Wanner (order 4, embedded order 3, L-stable, stiffly accurate; the coefficients of their
``rodas.f``, `ppc_verify.simulation._tableaus.RODAS4`) with the closed loop's analytic Jacobian,
``∂f/∂t`` by a forward difference and a dense LU factorization per step; its dense output is the
method's own of order 3.

A copy whose explicit steps turn stiff (its funnel boundary near, where the artanh transform
steepens) goes on with this method for the rest of its dwell segment instead of being
re-simulated alone. The dense output is written as the explicit method's quartic coefficients, so
the breach search and the maxima are shared. See docs/falsify.md, 'Compiled batch integrator'.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..closed_loop import SLOPE_SATURATION as _SLOPE_MAX
from ._batch_kernel_core import force_slope, helper, rhos, rhs
from ._tableaus import RODAS4

__all__ = ["EXPONENT", "HELPERS_DIGEST", "MAX_FACTOR", "dense_coefficients", "jacobian", "rodas4"]

HELPERS_DIGEST = "0383ea6e3fc3e682d0d76b310da854ee83e02b51a55794cb42ed725381c64497"
"""SHA-256 of ``_batch_kernel_core.py`` and ``_tableaus.py`` (in this order), whose code and
coefficients the compiled functions here embed: see
`ppc_verify.simulation._batch_kernel_core.HELPERS_DIGEST`."""

_GAMMA = RODAS4.gamma
_C, _D, _A, _GC, _DENSE = RODAS4.C, RODAS4.D, RODAS4.A, RODAS4.GC, RODAS4.DENSE
EXPONENT = -1.0 / (RODAS4.error_order + 1)
"""Step-size exponent: the error estimate is of order 3."""
MAX_FACTOR = 5.0
_DELTA = math.sqrt(np.finfo(float).eps)


@helper
def _slope(s: float) -> float:
    """``d/dŝ [J(ŝ) ε(ŝ)]`` saturated at `ppc_verify.closed_loop.SLOPE_SATURATION`."""
    return force_slope(s, _SLOPE_MAX)


@helper
def _weight(w: float) -> float:
    return 0.0 if np.isnan(w) else min(w, 1e200)


@helper
def jacobian(t: float, y: Any, g: int, net: Any, fun: Any, work: Any, par: Any, d: int, jac: Any) -> bool:
    """``∂f/∂y = [[0, I], [−L_y, −φ L_z]]`` (edge-weighted Laplacians) into ``jac``."""
    tail, head, code_y, code_z, gptr, gedge = net
    rho, stack = work[0], work[1]
    if not rhos(fun, t, rho, stack):
        return False
    ky, phi, chain = fun[3], par[3], par[5] != 0.0
    nd = y.size // 2
    for a in range(2 * nd):
        for b in range(2 * nd):
            jac[a, b] = 0.0
    for a in range(nd):
        jac[a, nd + a] = 1.0
    for q in range(gptr[g], gptr[g + 1]):
        e = gedge[q]
        i, j = tail[e] * d, head[e] * d
        py, pz = rho[code_y[e]], rho[ky + code_z[e]]
        for k in range(d):
            wy = _slope((y[i + k] - y[j + k]) / py) / py
            wz = phi * _slope((y[nd + i + k] - y[nd + j + k]) / pz) / pz
            if chain:
                wy /= py
                wz /= pz
            wy, wz = _weight(wy), _weight(wz)
            for col, w in ((i + k, wy), (j + k, -wy), (nd + i + k, wz), (nd + j + k, -wz)):
                jac[nd + i + k, col] -= w
                jac[nd + j + k, col] += w
    return True


@helper
def _lu(a: Any, piv: Any) -> bool:
    """LU factorization with partial pivoting in place; False when singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        piv[k] = p
        if not (a[p, k] != 0.0 and np.isfinite(a[p, k])):
            return False
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
        for i in range(k + 1, n):
            a[i, k] /= a[k, k]
            for j in range(k + 1, n):
                a[i, j] -= a[i, k] * a[k, j]
    return True


@helper
def _solve(a: Any, piv: Any, b: Any) -> None:
    """``b ← A⁻¹ b`` from `_lu`'s factors."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        for j in range(i):
            b[i] -= a[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            b[i] -= a[i, j] * b[j]
        b[i] /= a[i, i]


@helper
def rodas4(y0: Any, f0: Any, t: float, h: float, t_new: float, g: int, net: Any, fun: Any,
           work: Any, par: Any, d: int, kk: Any, y_new: Any, tmp: Any, lin: Any) -> tuple[bool, float]:
    """One RODAS4 step of size ``h`` from ``(t, y0)``: the stages into ``kk[0:5]``, ``∂f/∂t``
    into ``kk[5]``, the new state into ``y_new`` and its derivative into ``kk[6]``; returns
    (defined, scipy-style error norm of the step)."""
    jac, w, piv, rhs_buf = lin
    n = y0.size
    dt = _DELTA * max(1.0, abs(t))
    if not (rhs(t + dt, y0, kk[5], g, net, fun, work, par, d) and jacobian(t, y0, g, net, fun, work, par, d, jac)):
        return False, np.nan
    for i in range(n):
        kk[5, i] = (kk[5, i] - f0[i]) / dt
        for j in range(n):
            w[i, j] = (1.0 / (_GAMMA * h) if i == j else 0.0) - jac[i, j]
    if not _lu(w, piv):
        return False, np.nan
    for s in range(6):
        if s == 0:
            for i in range(n):
                rhs_buf[i] = f0[i]
        elif s < 5:
            for i in range(n):
                acc = 0.0
                for j in range(s):
                    acc += _A[s, j] * kk[j, i]
                tmp[i] = y0[i] + acc
            if not rhs(t_new if s == 4 else t + _C[s] * h, tmp, rhs_buf, g, net, fun, work, par, d):
                return False, np.nan
        else:
            for i in range(n):
                tmp[i] += kk[4, i]  # the stiffly accurate stage: y0 + Σ a_5j k_j + k_5
            if not rhs(t_new, tmp, rhs_buf, g, net, fun, work, par, d):
                return False, np.nan
        dt_coef = _D[s] if s < 4 else 0.0
        row = s if s < 5 else 6  # the error stage goes to kk[6] (its state's derivative is recomputed)
        for i in range(n):
            acc = 0.0
            for j in range(min(s, 5)):
                acc += _GC[s, j] * kk[j, i]
            kk[row, i] = rhs_buf[i] + h * dt_coef * kk[5, i] + acc / h
        _solve(w, piv, kk[row])
    total = 0.0
    for i in range(n):
        y_new[i] = tmp[i] + kk[6, i]
        v = kk[6, i] / (par[1] + max(abs(y0[i]), abs(y_new[i])) * par[0])
        total += v * v
    if not rhs(t_new, y_new, kk[6], g, net, fun, work, par, d):
        return False, np.nan
    return True, float(np.sqrt(total / n))


@helper
def dense_coefficients(y0: Any, y1: Any, kk: Any, h: float, q: Any) -> None:
    """RODAS4's dense output ``y0 (1 − τ) + τ (y1 + (1 − τ)(c3 + τ c4))`` as
    ``y0 + h Σ_j q[:, j] τ^(j+1)``."""
    for i in range(y0.size):
        c3 = c4 = 0.0
        for j in range(5):
            c3 += _DENSE[0, j] * kk[j, i]
            c4 += _DENSE[1, j] * kk[j, i]
        q[i, 0] = (y1[i] - y0[i] + c3) / h
        q[i, 1] = (c4 - c3) / h
        q[i, 2] = -c4 / h
        q[i, 3] = 0.0
