"""The compiled batch integrator (numba, the optional ``fast`` extra): every copy of a batch
integrated on its own by Dormand–Prince 5(4), with no Python per step.

Imported only when numba is available (`ppc_verify.simulation._kernels.numba_available`); the driver is
`ppc_verify.simulation._batch_compiled`. The arithmetic is that of the numpy path
(`ppc_verify.simulation._vector_rk`, `ppc_verify.simulation._batch_dynamics`, `ppc_verify.simulation._batch`), copy by
copy: scipy's RK45 tableau, error norm and step controller; an exact stop at every switching
instant; eight dense-output samples per accepted step for the breach test and the parabola peaks;
52 bisections of an eighth of a step to locate a breach; Hairer's stiffness test. The funnels
come from the stack programs of `ppc_verify.simulation._funnel_program`. See docs/falsify.md, 'Compiled
batch integrator'.

Arguments are grouped in tuples: ``net = (tail, head, code_y, code_z, gptr, gedge)`` (union
edges, and each graph's edges as ``gedge[gptr[g]:gptr[g + 1]]``); ``fun = (code, consts, start,
ky)`` (the funnel program, y columns first, then z); ``sched = (starts, ends, graph)`` per
dwell segment; ``st`` the per-copy state (see `run`); ``par = (rtol, atol, limit0, phi, s_max,
chain)``; ``ipar = (d, max_steps, stiff_rejections, stiff_steps)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._batch_kernel_core import dense, errors, helper, inline, jit, rhs, rms_scaled
from ._batch_rosenbrock import EXPONENT as ROSENBROCK_EXPONENT
from ._batch_rosenbrock import MAX_FACTOR as ROSENBROCK_MAX_FACTOR
from ._batch_rosenbrock import dense_coefficients as rodas_dense_coefficients
from ._batch_rosenbrock import rodas4
from ._events import A3_CANDIDATE
from ._tableaus import RK45

__all__ = ["BREACH", "CANDIDATE", "CHECKED", "DONE", "HANDOVER", "HELPERS_DIGEST", "NEED_ENTRY", "RETIRED", "RUNNING",
           "run", "scratch"]

NEED_ENTRY, CHECKED, RUNNING, DONE, BREACH, CANDIDATE, HANDOVER, RETIRED = range(8)
"""A copy's phase: to enter its segment (Assumption 3 first), to enter it (Assumption 3 decided
by the caller), integrating; then finished: reached the horizon, breached, an Assumption 3
candidate for the caller's exact check, handed to `simulate`, retired by the caller."""

_A = np.ascontiguousarray(RK45.A, dtype=np.float64)
_B = np.ascontiguousarray(RK45.B, dtype=np.float64)
_C = np.ascontiguousarray(RK45.C, dtype=np.float64)
_E = np.ascontiguousarray(RK45.E, dtype=np.float64)
_P = np.ascontiguousarray(RK45.P, dtype=np.float64)
_EXPONENT = -1.0 / (RK45.error_order + 1)
HELPERS_DIGEST = "af88364f2f9093fab3877a1b5c7e599b2b8e53efe242e2dda37e39911edccb3c"
"""SHA-256 of ``_batch_kernel_core.py``, ``_batch_rosenbrock.py``, ``_tableaus.py`` and
``_events.py`` (in this order). numba keys each cached function on its own file, and the
functions here embed those modules' compiled code and constants: after an edit there this digest
must be updated (a test checks it), which changes this file and so invalidates the stale cache.
The helpers carry their own digests of what they embed, so one edit of
``ppc_verify/closed_loop/_formulas.py`` changes all three files."""
_IMPLICIT_REJECTIONS = 200
"""Rejected Rosenbrock steps in one segment after which a copy is handed to `simulate`."""
_BISECTIONS = 52


@helper
def _initial_step(t0: float, y0: Any, f0: Any, t_end: float, g: int, net: Any, fun: Any, work: Any,
                  par: Any, d: int, buf: Any) -> float:
    """scipy's ``select_initial_step`` for one copy (``buf``: (4, n) scratch)."""
    rtol, atol = par[0], par[1]
    scale, zero, y1, f1 = buf[0], buf[1], buf[2], buf[3]
    for i in range(y0.size):
        scale[i] = atol + abs(y0[i]) * rtol
        zero[i] = 0.0
    d0, d1 = rms_scaled(y0, zero, scale), rms_scaled(f0, zero, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / max(d1, 1e-300)
    h0 = min(h0, t_end - t0)
    for i in range(y0.size):
        y1[i] = y0[i] + h0 * f0[i]
    if not rhs(t0 + h0, y1, f1, g, net, fun, work, par, d):
        for i in range(y0.size):
            f1[i] = 0.0  # the numpy path's NaN row, through nan_to_num
    d2 = rms_scaled(f1, f0, scale) / h0
    big = max(d1, d2)
    h1 = max(1e-6, h0 * 1e-3) if big <= 1e-15 else (0.01 / big) ** (-_EXPONENT)
    return float(min(min(100 * h0, h1), t_end - t0))


@helper
def _attempt(y0: Any, f0: Any, t: float, h: float, t_new: float, g: int, net: Any, fun: Any,
             work: Any, par: Any, d: int, kk: Any, y_new: Any, tmp: Any) -> bool:
    """One Dormand–Prince stage sequence of size ``h`` from ``(t, y0)`` (``f0`` its derivative):
    stages into ``kk`` (7, n, the last at ``(t_new, y_new)``), the new state into ``y_new``.
    False when a right-hand side is undefined."""
    n = y0.size
    good = True
    for i in range(n):
        kk[0, i] = f0[i]
    for s in range(1, 6):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * kk[j, i]
            tmp[i] = y0[i] + acc * h
        if not rhs(t + _C[s] * h, tmp, kk[s], g, net, fun, work, par, d):
            good = False
    for i in range(n):
        acc = 0.0
        for j in range(6):
            acc += _B[j] * kk[j, i]
        y_new[i] = y0[i] + h * acc
    if not rhs(t_new, y_new, kk[6], g, net, fun, work, par, d):
        good = False
    return good


@helper
def _judge(y0: Any, y_new: Any, kk: Any, h: float, par: Any) -> tuple[float, float]:
    """The step's error norm (scipy's) and Hairer's stiffness estimate ``|λ|``."""
    rtol, atol = par[0], par[1]
    n = y0.size
    total = num = den = 0.0
    for i in range(n):
        err = 0.0
        stage6 = 0.0
        for j in range(7):
            err += _E[j] * kk[j, i]
        for j in range(5):
            stage6 += _A[5, j] * kk[j, i]
        scale = atol + max(abs(y0[i]), abs(y_new[i])) * rtol
        v = h * err / scale
        total += v * v
        num += (kk[6, i] - kk[5, i]) ** 2
        den += (y_new[i] - (y0[i] + stage6 * h)) ** 2
    return float(np.sqrt(total / n)), float(np.sqrt(num / den))


@helper
def _copy(src: Any, dst: Any) -> None:
    """``dst[:] = src`` as a loop (a slice assignment compiles numba's shape-mismatch message)."""
    for i in range(src.size):
        dst[i] = src[i]


@helper
def _peak(a: float, b: float, c: float, limit: float) -> float:
    """`ppc_verify.simulation._step_checks.step_peak` of one entry (start, middle, end)."""
    c2 = 2.0 * (c - 2.0 * b + a)
    b2 = c - a - c2
    peak = max(max(abs(a), abs(b)), abs(c))
    if c2 == 0.0:
        return peak
    tau = -b2 / (2.0 * c2)
    vertex = abs(a - b2 * b2 / (4.0 * c2))
    if tau > 0.0 and tau < 1.0 and np.isfinite(vertex):
        return min(max(peak, vertex), limit)
    return peak


@helper
def _record(c: int, g: int, net: Any, st: Any, sy: Any, sz: Any, upto: int, limit: float, d: int) -> None:
    """Raise copy ``c``'s per-edge maxima from the samples ``0..upto`` of one step (``upto`` 8:
    the whole step, with the parabola peak of each quarter step; else only the samples' values)."""
    max_y, max_z = st[11], st[12]
    gptr, gedge = net[4], net[5]
    for q in range(gptr[g], gptr[g + 1]):
        e, r = gedge[q], q - gptr[g]
        best_y = best_z = 0.0
        for k in range(d):
            for s in range(upto + 1 if upto < 8 else 0):
                best_y = max(best_y, abs(sy[s, r, k]))
                best_z = max(best_z, abs(sz[s, r, k]))
            if upto == 8:
                for j in range(0, 8, 2):
                    best_y = max(best_y, _peak(sy[j, r, k], sy[j + 1, r, k], sy[j + 2, r, k], limit))
                    best_z = max(best_z, _peak(sz[j, r, k], sz[j + 1, r, k], sz[j + 2, r, k], limit))
        max_y[c, e] = max(max_y[c, e], best_y)
        max_z[c, e] = max(max_z[c, e], best_z)


@helper
def _events(c: int, t0: float, h: float, t_new: float, y0: Any, y_new: Any, g: int, net: Any,
            fun: Any, work: Any, st: Any, scr: Any, d: int) -> int:
    """Check one accepted step of copy ``c``: samples at the eighths of the step, maxima, and a
    breach located by bisection (state and time then written to the copy). Returns RUNNING,
    BREACH or HANDOVER (a funnel not positive inside the step)."""
    q, ys, sy, sz = scr[3], scr[4], scr[6], scr[7]
    last_y, last_z, limit = st[9], st[10], st[8][c]
    gptr, gedge = net[4], net[5]
    for p in range(gptr[g], gptr[g + 1]):
        for k in range(d):
            sy[0, p - gptr[g], k] = last_y[c, gedge[p], k]
            sz[0, p - gptr[g], k] = last_z[c, gedge[p], k]
    first = -1
    for i in range(1, 9):
        tau = i / 8.0
        if i < 8:
            dense(y0, h, q, tau, ys)
        w = errors(t0 + tau * h, ys if i < 8 else y_new, g, net, fun, work, d, sy[i], sz[i])
        if w < 0.0:
            return HANDOVER
        if not w < limit:
            first = i - 1
            break
    _record(c, g, net, st, sy, sz, 8 if first < 0 else first, limit, d)
    if first < 0:
        for p in range(gptr[g], gptr[g + 1]):
            for k in range(d):
                last_y[c, gedge[p], k] = sy[8, p - gptr[g], k]
                last_z[c, gedge[p], k] = sz[8, p - gptr[g], k]
        return RUNNING
    lo = 0.0 if first == 0 else first / 8.0
    hi = (first + 1) / 8.0
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        dense(y0, h, q, mid, ys)
        w = errors(t0 + mid * h, ys, g, net, fun, work, d, sy[0], sz[0])
        if w < 0.0:
            return HANDOVER
        if not w < limit:
            hi = mid
        else:
            lo = mid
    y, t = st[0], st[2]
    if hi >= 1.0:
        t[c] = t_new
        _copy(y_new, y[c])
    else:
        t[c] = t0 + hi * h
        dense(y0, h, q, hi, ys)
        _copy(ys, y[c])
    return BREACH


@helper
def _dense_coefficients(kk: Any, q: Any) -> None:
    for i in range(q.shape[0]):
        for j in range(4):
            acc = 0.0
            for s in range(7):
                acc += kk[s, i] * _P[s, j]
            q[i, j] = acc


@inline
def _try(c: int, tc: float, h: float, t_new: float, g: int, net: Any, fun: Any, work: Any, st: Any,
         scr: Any, par: Any, d: int) -> tuple[bool, float, float, float, float]:
    """One step of copy ``c`` by its current method: (defined, error norm, |λ|, step exponent,
    largest step factor)."""
    y, f, flags = st[0], st[1], st[7]
    kk, y_new, tmp = scr[0], scr[1], scr[2]
    if flags[c, 4] == 0:
        good = _attempt(y[c], f[c], tc, h, t_new, g, net, fun, work, par, d, kk, y_new, tmp)
        norm, lam = _judge(y[c], y_new, kk, h, par)
        return good, norm, lam, _EXPONENT, 10.0
    good, norm = rodas4(y[c], f[c], tc, h, t_new, g, net, fun, work, par, d, kk, y_new, tmp, scr[8])
    return good, norm, 0.0, ROSENBROCK_EXPONENT, ROSENBROCK_MAX_FACTOR


@inline
def _step(c: int, g: int, net: Any, fun: Any, work: Any, st: Any, scr: Any, par: Any, ipar: Any) -> int:
    """One attempt of copy ``c`` (scipy's controller); returns the copy's phase after it."""
    y, f, t, hs, t_end, flags = st[0], st[1], st[2], st[3], st[4], st[7]
    kk, y_new, q = scr[0], scr[1], scr[3]
    d = ipar[0]
    tc, te = t[c], t_end[c]
    min_step = 10.0 * abs(np.nextafter(tc, np.inf) - tc)
    h = min(hs[c], te - tc)
    ends = tc + h >= te
    if ends:
        h = te - tc
    t_new = te if ends else tc + h
    good, norm, lam, exponent, max_factor = _try(c, tc, h, t_new, g, net, fun, work, st, scr, par, d)
    power = 0.9 * norm ** exponent
    grow = max_factor if norm == 0.0 else min(max_factor, power)
    ok = norm < 1.0 and good
    if flags[c, 0] != 0:
        grow = min(1.0, grow)
    if ok:
        hs[c] = h * grow
    else:
        hs[c] = h * (max(0.2, power) if good else 0.5)
    flags[c, 0] = 0 if ok else 1
    if not ok:
        flags[c, 1] += 1
        return HANDOVER if hs[c] < min_step else RUNNING
    if h * lam > 3.25:
        flags[c, 2] += 1
    flags[c, 3] += 1
    if flags[c, 4] == 0:
        _dense_coefficients(kk, q)
    else:
        rodas_dense_coefficients(y[c], y_new, kk, h, q)
    phase = _events(c, tc, h, t_new, y[c], y_new, g, net, fun, work, st, scr, d)
    if phase != RUNNING:
        return phase
    t[c] = t_new
    _copy(y_new, y[c])
    _copy(kk[6], f[c])
    return RUNNING


@inline
def _enter(c: int, net: Any, fun: Any, work: Any, st: Any, scr: Any, sched: Any, par: Any, d: int) -> int:
    """Copy ``c`` at the start of its segment: Assumption 3 candidates go back to the caller;
    else the entry values are recorded, the threshold set and the integration restarted."""
    y, f, t, hs, t_end, seg, phase, flags = st[0], st[1], st[2], st[3], st[4], st[5], st[6], st[7]
    starts, ends, graph = sched
    sy, sz = scr[6], scr[7]
    k = seg[c]
    g = graph[k]
    t[c] = starts[k]
    w = errors(t[c], y[c], g, net, fun, work, d, sy[0], sz[0])
    if w < 0.0:
        return HANDOVER
    if phase[c] == NEED_ENTRY and not w < 1.0 - A3_CANDIDATE:
        return CANDIDATE
    st[14][c] += 1
    gptr, gedge = net[4], net[5]
    max_y, max_z = st[11], st[12]
    for p in range(gptr[g], gptr[g + 1]):
        e, r = gedge[p], p - gptr[g]
        st[13][c, e] = True
        best_y = best_z = 0.0
        for i in range(d):
            st[9][c, e, i] = sy[0, r, i]
            st[10][c, e, i] = sz[0, r, i]
            best_y = max(best_y, abs(sy[0, r, i]))  # the entry values into the maxima
            best_z = max(best_z, abs(sz[0, r, i]))
        max_y[c, e] = max(max_y[c, e], best_y)
        max_z[c, e] = max(max_z[c, e], best_z)
    st[8][c] = max(par[2], 0.5 * (1.0 + w))
    t_end[c] = ends[k]
    if not rhs(t[c], y[c], f[c], g, net, fun, work, par, d):
        return HANDOVER
    flags[c, 0] = flags[c, 1] = flags[c, 2] = flags[c, 4] = 0
    if hs[c] == 0.0:
        hs[c] = _initial_step(t[c], y[c], f[c], t_end[c], g, net, fun, work, par, d, scr[5])
    else:
        hs[c] = min(hs[c], t_end[c] - t[c])
    return RUNNING


@inline
def _advance(c: int, budget: int, net: Any, fun: Any, work: Any, st: Any, scr: Any, sched: Any,
             par: Any, ipar: Any) -> int:
    """Copy ``c`` until it finishes, needs the caller, or ``budget`` attempts are spent; returns
    the attempts made."""
    seg, phase, flags, t, t_end = st[5], st[6], st[7], st[2], st[4]
    graph = sched[2]
    max_steps, stiff_rejections, stiff_steps = ipar[1], ipar[2], ipar[3]
    used = 0
    while used < budget:
        if phase[c] == NEED_ENTRY or phase[c] == CHECKED:
            phase[c] = _enter(c, net, fun, work, st, scr, sched, par, ipar[0])
            if phase[c] != RUNNING:
                return used
        phase[c] = _step(c, graph[seg[c]], net, fun, work, st, scr, par, ipar)
        used += 1
        if phase[c] != RUNNING:
            return used
        if flags[c, 3] >= max_steps or (flags[c, 4] == 1 and flags[c, 1] >= _IMPLICIT_REJECTIONS):
            phase[c] = HANDOVER
            return used
        if flags[c, 4] == 0 and (flags[c, 1] >= stiff_rejections or flags[c, 2] >= stiff_steps):
            flags[c, 4] = 1  # stiff: RODAS4 for the rest of the segment
            flags[c, 1] = 0
        if t[c] >= t_end[c]:
            seg[c] += 1
            if seg[c] >= graph.size:
                phase[c] = DONE
                return used
            phase[c] = NEED_ENTRY
    return used


def scratch(n: int, m: int, d: int, fun: Any, count: Any) -> tuple[Any, Any]:
    """The kernel's work arrays for states of ``n`` entries, ``m`` union edges in dimension
    ``d``: ``work = (rho, stack, count)`` and ``scr`` (allocated here, so the compiled code has
    no allocation and none of its error paths)."""
    work = (np.empty(max(fun[2].size - 1, 1)), np.empty(fun[0].shape[0] + 1), count)
    scr = (np.empty((7, n)), np.empty(n), np.empty(n), np.empty((n, 4)), np.empty(n), np.empty((4, n)),
           np.zeros((9, max(m, 1), d)), np.zeros((9, max(m, 1), d)),
           (np.empty((n, n)), np.empty((n, n)), np.empty(n, dtype=np.int64), np.empty(n)))
    return work, scr


@jit
def run(budget: int, net: Any, fun: Any, st: Any, sched: Any, par: Any, ipar: Any, work: Any, scr: Any) -> int:
    """Advance every pending copy (phase NEED_ENTRY, CHECKED or RUNNING), in order, until each
    finishes or needs the caller, or ``budget`` step attempts are spent; returns the attempts
    (``work[2][0]`` counts the right-hand sides evaluated; ``work``, ``scr`` from `scratch`).

    ``st = (y (P, n), f (P, n), t, h (0: choose the first step), t_end, segment, phase,
    flags (P, 5): rejected, rejections and stiff steps in the segment, accepted steps, method
    (0 Dormand–Prince, 1 RODAS4),
    limit, last_y, last_z (P, M, d), max_y, max_z (P, M), active (P, M), segments)``."""
    phase = st[6]
    used = 0
    for c in range(phase.size):
        if phase[c] <= RUNNING and used < budget:
            used += _advance(c, budget - used, net, fun, work, st, scr, sched, par, ipar)
    return used
