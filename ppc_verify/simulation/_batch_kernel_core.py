"""Primitives of the compiled batch integrator (numba): the funnel stack programs, the closed
loop's right-hand side and normalized errors of one copy, the dense output.

Imported only when numba is available; see `ppc_verify.simulation._batch_kernels` for the integrator and the
argument tuples (``net``, ``fun``, ``work``, ``par``), and docs/falsify.md, 'Compiled batch
integrator'.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from ..closed_loop import log_force, log_force_slope, saturate

__all__ = ["HELPERS_DIGEST", "dense", "errors", "force_slope", "jit", "rhos", "rhs", "rms_scaled"]

F = TypeVar("F", bound=Callable[..., Any])
jit = cast(Callable[[F], F], numba.njit(cache=True, nogil=True, error_model="numpy"))
"""The kernel's entry point (`ppc_verify.simulation._batch_kernels.run`, the one function called
from Python by the package): compiled once and cached on disk (numba's cache); numpy's error model
(1/0 is inf, not an exception), as the numpy path. numba keys a cached function on its own source
file only, so the entry point carries a digest of the files whose code and constants it embeds:
see `ppc_verify.simulation._batch_kernels.HELPERS_DIGEST`."""
helper = cast(Callable[[F], F], numba.njit(cache=False, nogil=True, error_model="numpy"))
"""A function the entry point calls: compiled when the entry point is (and linked into it), not
cached on its own — the cached entry point holds its code, and each function numba caches
writes its whole call tree once more (docs/performance.md, 'Compilation')."""
inline = cast(Callable[[F], F], numba.njit(inline="always", cache=False, nogil=True, error_model="numpy"))
"""A function called once, inlined into its caller in numba's IR: one function fewer to optimize
and link (numba re-optimizes every function's whole call tree). Only for a few large callees
called from one place: inlining many functions makes numba's inliner slower than the links."""

HELPERS_DIGEST = "f061c2f62a7c1ce847fe3672bef16a4bcd25153f547876d98661021c4e72b43b"
"""SHA-256 of ``ppc_verify/closed_loop/_formulas.py``, whose functions the compiled functions
here embed (numba keys a cached function on its own file only): after an edit there this digest
must be updated (tests/test_batch_compiled.py checks it), which invalidates this file's cache."""

_log_force = helper(log_force)
_log_force_slope = helper(log_force_slope)
_saturate = helper(saturate)


@helper
def _column(code: Any, consts: Any, lo: int, hi: int, t: float, stack: Any) -> float:
    """One performance function at ``t``: the stack program ``code[lo:hi]``."""
    sp = 0
    pc = lo
    while pc < hi:
        op, a = code[pc, 0], code[pc, 1]
        if op == 0:
            stack[sp] = consts[a]
            sp += 1
        elif op == 1:
            stack[sp] = t
            sp += 1
        elif op == 2:
            sp -= 1
            stack[sp - 1] = stack[sp - 1] + stack[sp]
        elif op == 3:
            sp -= 1
            stack[sp - 1] = stack[sp - 1] * stack[sp]
        elif op == 4:
            sp -= 1
            stack[sp - 1] = np.power(stack[sp - 1], stack[sp])
        elif op == 5:
            stack[sp - 1] = 1.0 / stack[sp - 1]
        elif op == 17:
            stack[sp] = (consts[a] - consts[a + 1]) * np.exp(-consts[a + 2] * t) + consts[a + 1]
            sp += 1
        elif op == 18 or op == 19:
            if not (t < consts[a] if op == 18 else t <= consts[a]):
                pc = code[pc, 2]
                continue
        elif op == 20:
            pc = code[pc, 2]
            continue
        elif op == 21:
            stack[sp] = np.nan
            sp += 1
        else:
            stack[sp - 1] = _unary(op, stack[sp - 1])
        pc += 1
    return float(stack[0])


@helper
def _unary(op: int, x: float) -> float:
    if op == 6:
        return float(np.sqrt(x))
    if op == 7:
        return float(np.exp(x))
    if op == 8:
        return float(np.log(x))
    if op == 9:
        return float(np.sin(x))
    if op == 10:
        return float(np.cos(x))
    if op == 11:
        return float(np.tan(x))
    if op == 12:
        return float(np.sinh(x))
    if op == 13:
        return float(np.cosh(x))
    if op == 14:
        return float(np.tanh(x))
    if op == 15:
        return float(np.arctan(x))
    return float(np.abs(x))


@helper
def rhos(fun: Any, t: float, rho: Any, stack: Any) -> bool:
    """Every funnel column at ``t`` into ``rho``; False when one is not a positive finite number."""
    code, consts, start, _ = fun
    good = True
    for k in range(start.size - 1):
        v = _column(code, consts, start[k], start[k + 1], t, stack)
        rho[k] = v
        if not (v > 0.0 and v < np.inf):
            good = False
    return good


@helper
def _force(s: float, s_max: float) -> float:
    """``F(ŝ)`` (`ppc_verify.closed_loop.log_force`) of ``ŝ`` saturated to ``±s_max``."""
    sc = _saturate(s, s_max)
    return float(_log_force(np.arctanh(sc), sc))


@helper
def force_slope(s: float, s_max: float) -> float:
    """``F'(ŝ)`` (`ppc_verify.closed_loop.log_force_slope`) of ``ŝ`` saturated to ``±s_max``."""
    sc = _saturate(s, s_max)
    return float(_log_force_slope(np.arctanh(sc), sc))


@helper
def rhs(t: float, y: Any, out: Any, g: int, net: Any, fun: Any, work: Any, par: Any, d: int) -> bool:
    """``out = [v, −B(F(ŷ) + φ F(ẑ))]`` on graph ``g``; False where it is undefined."""
    tail, head, code_y, code_z, gptr, gedge = net
    rho, stack, count = work
    count[0] += 1
    if not rhos(fun, t, rho, stack):
        return False
    ky = fun[3]
    phi, s_max, chain = par[3], par[4], par[5] != 0.0
    nd = y.size // 2
    for a in range(nd):
        out[a] = y[nd + a]
        out[nd + a] = 0.0
    for q in range(gptr[g], gptr[g + 1]):
        e = gedge[q]
        i, j = tail[e] * d, head[e] * d
        py, pz = rho[code_y[e]], rho[ky + code_z[e]]
        for k in range(d):
            fy = _force((y[i + k] - y[j + k]) / py, s_max)
            fz = _force((y[nd + i + k] - y[nd + j + k]) / pz, s_max)
            if chain:
                fy /= py
                fz /= pz
            f = fy + phi * fz
            out[nd + i + k] -= f
            out[nd + j + k] += f
    for a in range(2 * nd):
        if not np.isfinite(out[a]):
            return False
    return True


@helper
def errors(t: float, y: Any, g: int, net: Any, fun: Any, work: Any, d: int, sy: Any, sz: Any) -> float:
    """Signed ŷ, ẑ of ``g``'s edges (rows in graph order) into ``sy``, ``sz``; returns their
    largest magnitude (inf when one is NaN), or −1 when a funnel is not positive there."""
    tail, head, code_y, code_z, gptr, gedge = net
    rho, stack = work[0], work[1]
    if not rhos(fun, t, rho, stack):
        return -1.0
    ky = fun[3]
    nd = y.size // 2
    worst = 0.0
    for q in range(gptr[g], gptr[g + 1]):
        e, r = gedge[q], q - gptr[g]
        i, j = tail[e] * d, head[e] * d
        py, pz = rho[code_y[e]], rho[ky + code_z[e]]
        for k in range(d):
            a = (y[i + k] - y[j + k]) / py
            b = (y[nd + i + k] - y[nd + j + k]) / pz
            sy[r, k], sz[r, k] = a, b
            if abs(a) <= np.inf and abs(b) <= np.inf:
                worst = max(worst, abs(a), abs(b))
            else:
                worst = np.inf
    return worst


@helper
def dense(y0: Any, h: float, q: Any, tau: float, out: Any) -> None:
    """The step's quartic dense output at the fraction ``tau`` (scipy's ``RkDenseOutput``)."""
    p1 = tau
    p2 = p1 * tau
    p3 = p2 * tau
    p4 = p3 * tau
    for i in range(y0.size):
        out[i] = y0[i] + h * (q[i, 0] * p1 + q[i, 1] * p2 + q[i, 2] * p3 + q[i, 3] * p4)


@helper
def rms_scaled(a: Any, b: Any, scale: Any) -> float:
    total = 0.0
    for i in range(a.size):
        v = (a[i] - b[i]) / scale[i]
        total += v * v
    return float(np.sqrt(total / a.size))
