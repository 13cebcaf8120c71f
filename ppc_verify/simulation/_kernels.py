"""Compiled kernels (numba, the optional ``fast`` extra) with numpy fallbacks giving the same
results (the right-hand side the same operations per edge, summed in
another order; the Runge–Kutta combinations to the last bits, see `compiled_rk`). numba is
used only from `COMPILE_MIN_SIZE` agents, where compiling (about 1.5 s once per process) pays;
``PPC_VERIFY_NUMBA=0`` turns it off."""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np

from .._compiled import COMPILE_MIN_SIZE as COMPILE_MIN_SIZE
from .._compiled import numba_available as numba_available
from .._compiled import use_compiled as use_compiled

__all__ = ["COMPILE_MIN_SIZE", "compiled_closed_loop", "compiled_rk", "numba_available", "use_compiled"]

@cache
def compiled_closed_loop() -> tuple[Callable[..., Any], Callable[..., Any]]:
    """The fused right-hand side and the fused funnel scan of protocol (u1) (numba).

    ``rhs(state, tail, head, ry, rz, phi, chain, d, s_max, out) -> int``: ``out = [v, −B(F_y +
    φ F_z)]``; 0, or 1 when the state is not finite, 2 when the acceleration is not. Three
    passes over the edges: the saturated ``ŝ`` (numba), their ``artanh`` by numpy (vectorized:
    several times faster than the scalar ``atanh`` a compiled loop calls) and the forces with
    their accumulation (numba), through work arrays kept between calls (one per size).
    ``scan(state, tail, head, ry, rz, d, max_y, max_z, limit) -> float``: the largest ``|ŷ|``,
    ``|ẑ|`` (inf when one is NaN); when it is below ``limit``, the per-edge running maxima
    ``max_y``, ``max_z`` are updated in place.
    ``ry``/``rz`` hold one ρ per edge, or one for all edges (length 1).

    Over 80 lines for a reason: the kernels are defined inside so that numba is imported only
    when a large design needs them (the function is a cached factory of four short kernels)."""
    import numba

    from ..closed_loop import log_force, saturate

    force = numba.njit(cache=False, nogil=True)(log_force)
    clip = numba.njit(cache=False, nogil=True)(saturate)

    @numba.njit(cache=False, nogil=True)
    def saturated(state: np.ndarray, tail: np.ndarray, head: np.ndarray, ry: np.ndarray, rz: np.ndarray,
                  d: int, s_max: float, s: np.ndarray) -> None:
        nd = state.size // 2
        per_y, per_z = ry.size > 1, rz.size > 1
        for e in range(tail.size):
            i, j = tail[e] * d, head[e] * d
            py = ry[e] if per_y else ry[0]
            pz = rz[e] if per_z else rz[0]
            for k in range(d):
                y = (state[i + k] - state[j + k]) / py
                z = (state[nd + i + k] - state[nd + j + k]) / pz
                s[0, e * d + k] = clip(y, s_max)
                s[1, e * d + k] = clip(z, s_max)

    @numba.njit(cache=False, nogil=True)
    def accumulate(state: np.ndarray, tail: np.ndarray, head: np.ndarray, ry: np.ndarray, rz: np.ndarray,
                   phi: float, chain: bool, d: int, s: np.ndarray, a: np.ndarray, out: np.ndarray) -> int:
        nd = state.size // 2
        for x in range(nd):
            if not (np.isfinite(state[x]) and np.isfinite(state[nd + x])):
                return 1
            out[x] = state[nd + x]
            out[nd + x] = 0.0
        per_y, per_z = ry.size > 1, rz.size > 1
        for e in range(tail.size):
            i, j = tail[e] * d, head[e] * d
            py = ry[e] if per_y else ry[0]
            pz = rz[e] if per_z else rz[0]
            for k in range(d):
                q = e * d + k
                fy = force(a[0, q], s[0, q])  # ppc_verify.closed_loop.log_force(artanh ŝ, ŝ)
                fz = force(a[1, q], s[1, q])
                if chain:
                    fy /= py
                    fz /= pz
                f = fy + phi * fz
                out[nd + i + k] -= f
                out[nd + j + k] += f
        for x in range(nd, 2 * nd):
            if not np.isfinite(out[x]):
                return 2
        return 0

    work: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def rhs(state: np.ndarray, tail: np.ndarray, head: np.ndarray, ry: np.ndarray, rz: np.ndarray,
            phi: float, chain: bool, d: int, s_max: float, out: np.ndarray) -> int:
        size = tail.size * d
        if size not in work:
            if len(work) > 4:  # a few graph sizes per process; never an unbounded cache
                work.clear()
            work[size] = (np.empty((2, size)), np.empty((2, size)))
        s, a = work[size]
        saturated(state, tail, head, ry, rz, d, s_max, s)
        with np.errstate(all="ignore"):  # NaN from a non-finite state: reported by accumulate
            np.arctanh(s, out=a)
        code: int = accumulate(state, tail, head, ry, rz, phi, chain, d, s, a, out)
        return code

    @numba.njit(cache=False, nogil=True)
    def scan(state: np.ndarray, tail: np.ndarray, head: np.ndarray, ry: np.ndarray, rz: np.ndarray,
             d: int, max_y: np.ndarray, max_z: np.ndarray, limit: float) -> float:
        nd = state.size // 2
        per_y, per_z = ry.size > 1, rz.size > 1
        worst = 0.0
        for update in (False, True):
            if update and not worst < limit:
                break
            for e in range(tail.size):
                i, j = tail[e] * d, head[e] * d
                py = ry[e] if per_y else ry[0]
                pz = rz[e] if per_z else rz[0]
                for k in range(d):
                    ay = abs((state[i + k] - state[j + k]) / py)
                    az = abs((state[nd + i + k] - state[nd + j + k]) / pz)
                    if update:
                        max_y[e] = max(max_y[e], ay)
                        max_z[e] = max(max_z[e], az)
                    elif ay <= np.inf and az <= np.inf:
                        worst = max(worst, ay, az)
                    else:
                        worst = np.inf
        return worst

    return rhs, scan


@cache
def compiled_rk() -> tuple[Callable[..., Any], Callable[..., Any]]:
    """The linear algebra of an explicit Runge–Kutta step in single passes (numba), reading
    only the stages a coefficient vector uses (see `ppc_verify.simulation._dopri`).

    ``combine(K, rows, coeffs, h, y, out)``: ``out = (Σ_r coeffs[r] K[rows[r]]) h + y``.
    ``error_sums(K, rows, e1, e2, y, y_new, rtol, atol) -> (s1, s2)``: ``s_k = Σ_i (Σ_r e_k[r]
    K[rows[r], i] / scale_i)²`` with ``scale = atol + max(|y|, |y_new|) rtol`` (scipy's).
    The sums run over the stages in order; they may differ from BLAS's in the last bits."""
    import numba

    block = 512  # elements per pass over the used rows: cache-resident, vectorizable

    @numba.njit(cache=False, nogil=True)
    def combine(K: np.ndarray, rows: np.ndarray, coeffs: np.ndarray, h: float, y: np.ndarray,
                out: np.ndarray) -> None:
        n = y.size
        acc = np.empty(block)
        for start in range(0, n, block):
            m = min(block, n - start)
            c, row = coeffs[0], rows[0]
            for i in range(m):
                acc[i] = c * K[row, start + i]
            for r in range(1, rows.size):
                c, row = coeffs[r], rows[r]
                for i in range(m):
                    acc[i] += c * K[row, start + i]
            for i in range(m):
                out[start + i] = acc[i] * h + y[start + i]

    @numba.njit(cache=False, nogil=True)
    def error_sums(K: np.ndarray, rows: np.ndarray, e1: np.ndarray, e2: np.ndarray, y: np.ndarray,
                   y_new: np.ndarray, rtol: float, atol: float) -> tuple[float, float]:
        n = y.size
        a1 = np.empty(block)
        a2 = np.empty(block)
        s1 = s2 = 0.0
        for start in range(0, n, block):
            m = min(block, n - start)
            for i in range(m):
                a1[i] = 0.0
                a2[i] = 0.0
            for r in range(rows.size):
                c1, c2, row = e1[r], e2[r], rows[r]
                for i in range(m):
                    k = K[row, start + i]
                    a1[i] += c1 * k
                    a2[i] += c2 * k
            for i in range(m):
                scale = atol + max(abs(y[start + i]), abs(y_new[start + i])) * rtol
                q1, q2 = a1[i] / scale, a2[i] / scale
                s1 += q1 * q1
                s2 += q2 * q2
        return s1, s2

    return combine, error_sums
