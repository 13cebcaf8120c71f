"""The closed loop of protocol (u1) on each graph of a design, evaluated numerically (see
docs/theory.md): the funnels ρ as a table, the force ``J(ŝ) ε(ŝ)``, the incidence matrices of
every graph, the right-hand side, its sparse Jacobian and the funnel scan of one state. The
formulas are `ppc_verify.closed_loop`'s (the force in place, the slopes by `edge_force_slope`);
the fused right-hand side is the definition's `ClosedLoop.vector_field` in numpy operations,
pinned to it by tests/test_closed_loop_copies.py.

The right-hand side saturates ``ŝ`` to ``[−s_max, s_max]`` (``s_max = 1 − 1e−13``) before taking
``artanh``, so a trial state outside the funnel gives a huge but finite force and is rejected by
the error control or found by the event; ``ln`` is never evaluated outside ``(−1, 1)`` and no
NaN reaches a result. The right-hand side and its Jacobian are vectorized with incidence
matrices (``scipy.sparse``) or, for large designs, the compiled kernels of
`ppc_verify.simulation._kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._errors import InputError
from ..closed_loop import LOG, NUMPY, SATURATION, SLOPE_SATURATION, edge_force_slope, log_force_inplace
from ..design import Design, PerformanceFunction, edge_function_codes, first_occurrences, union_keys
from ._kernels import COMPILE_MIN_SIZE, compiled_closed_loop, use_compiled
from ._results import Which
from ._settings import _float_of

__all__ = ["funnel_widths"]

_S_MAX = SATURATION
"""Saturation of ``ŝ`` inside the right-hand side (`ppc_verify.closed_loop.SATURATION`)."""
_S_MAX_JACOBIAN = SLOPE_SATURATION
"""Saturation of ``ŝ`` in the Jacobian (`ppc_verify.closed_loop.SLOPE_SATURATION`)."""


class _Abort(Exception):
    """Ends a simulation with status ``error`` (raised inside the right-hand side or the loop)."""


class _FunnelTable:
    """The distinct ρ of one of y/z; ``values(t)`` gives them all (exponentials vectorized)."""

    def __init__(self, funcs: list[PerformanceFunction]) -> None:
        exps = [(f.path, params) for f in funcs if (params := f.spec.parameters()) is not None]
        self.n_exp = len(exps)
        self.r0 = np.array([_float_of(s[0], f"{p}.rho0") for p, s in exps])
        self.ri = np.array([_float_of(s[1], f"{p}.rho_inf") for p, s in exps])
        self.rate = np.array([_float_of(s[2], f"{p}.rate") for p, s in exps])
        self.exprs: list[tuple[str, Callable[[float], Any]]] = [
            (f.path, f.numpy_function()) for f in funcs if f.spec.parameters() is None
        ]
        self.paths = [p for p, _ in exps] + [p for p, _ in self.exprs]
        self._params = [
            (float(a - b), float(b), -float(g)) for a, b, g in zip(self.r0, self.ri, self.rate, strict=True)
        ]
        self._scalar = not self.exprs and self.n_exp <= 8

    def values(self, t: float) -> np.ndarray:
        if self._scalar:
            # a few exponentials: plain floats are several times cheaper than tiny numpy arrays
            try:
                found = [a * math.exp(g * t) + b for a, b, g in self._params]
            except OverflowError:
                found = []
            if found and all(0 < v < math.inf for v in found):
                return np.array(found)
        out = np.empty(self.n_exp + len(self.exprs))
        with np.errstate(all="ignore"):
            out[: self.n_exp] = (self.r0 - self.ri) * np.exp(-self.rate * t) + self.ri
            for k, (_, fn) in enumerate(self.exprs):
                try:
                    out[self.n_exp + k] = float(fn(t))
                except (ArithmeticError, ValueError, TypeError, OverflowError):
                    out[self.n_exp + k] = math.nan
        if not (np.isfinite(out).all() and (out > 0).all()):
            bad = int(np.flatnonzero(~(np.isfinite(out) & (out > 0)))[0])
            raise _Abort(
                f"ρ given at {self.paths[bad]} is not a positive finite number at t = {t:.12g} "
                f"(value {float(out[bad])!r}); a performance function must satisfy ρ(t) > 0"
            )
        return out


def _function_codes(
    design: Design, which: Which, edges: np.ndarray
) -> tuple[_FunnelTable, np.ndarray, list[PerformanceFunction]]:
    """The funnel table for y or z (exponentials first, vectorized) and, for every edge of
    ``edges``, its column in the table (`ppc_verify.design._performance.edge_function_codes`)."""
    funcs, codes = edge_function_codes(design, which, edges)
    order = sorted(range(len(funcs)), key=lambda k: funcs[k].spec.parameters() is None)
    position = np.empty(len(funcs), dtype=np.intp)
    position[order] = np.arange(len(funcs))
    ordered = [funcs[k] for k in order]
    return _FunnelTable(ordered), position[codes], ordered


def funnel_widths(design: Design, which: Which, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``ρ`` of every edge (in the order of ``SimulationResult.edges``) at ``times``: returns
    ``(codes, table)`` with ``table`` of shape ``(len(times), K)`` for the K distinct functions and
    ``codes[l]`` the column of edge ``l`` (so ρ of edge l is ``table[:, codes[l]]``)."""
    model = _Model(design)
    table = model.table_y if which == "y" else model.table_z
    codes = model.codes_y if which == "y" else model.codes_z
    k = table.n_exp + len(table.exprs)
    values = np.zeros((len(times), k))
    for row, t in enumerate(np.asarray(times, dtype=float)):
        values[row] = table.values(float(t))
    return codes, values


def _force_inplace(s: np.ndarray) -> None:
    """``s ← J(ŝ) ε(ŝ)`` (`ppc_verify.closed_loop.log_force_inplace`) of ``ŝ`` saturated to
    ``±_S_MAX``, in place."""
    np.clip(s, -_S_MAX, _S_MAX, out=s)
    log_force_inplace(s)


def _force(s: np.ndarray) -> np.ndarray:
    """``J(ŝ) ε(ŝ)`` on a saturated copy of ``ŝ`` (`_force_inplace` on a copy)."""
    out = np.array(s, dtype=float, copy=True)
    _force_inplace(out)
    return out


def _slope_saturated(s: np.ndarray) -> np.ndarray:
    """``ŝ`` saturated to ``±_S_MAX_JACOBIAN`` for the slopes (a copy)."""
    out: np.ndarray = np.clip(s, -_S_MAX_JACOBIAN, _S_MAX_JACOBIAN)
    return out


@dataclass
class _GraphSystem:
    """Incidence matrices and funnel codes of one graph, in the union orientation."""

    name: str
    index: np.ndarray  # union edge indices
    written: np.ndarray  # (M, 2): the edges as written in the graph
    sign: np.ndarray  # +1 where written as in the union orientation, else −1
    tail: np.ndarray  # 0-based node i of y = x_i − x_j, per edge
    head: np.ndarray  # 0-based node j
    Bt: sp.csr_matrix  # (M, N): y = Bt @ x
    B: sp.csr_matrix  # (N, M)
    code_y: np.ndarray
    code_z: np.ndarray
    uniform_y: int = -1  # the one funnel column every edge uses, or −1
    uniform_z: int = -1
    negB: sp.csr_matrix | None = None  # −B, for the acceleration
    jac_structure: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None = None


def _column(rho: np.ndarray) -> np.ndarray:
    """ρ per edge as a column (M, 1) that broadcasts over coordinates; one shared ρ stays (1,)."""
    return rho[:, None] if len(rho) != 1 else rho


def _uniform(codes: np.ndarray) -> int:
    """The code all entries share, or −1."""
    return int(codes[0]) if len(codes) and (codes == codes[0]).all() else -1


class _Model:
    """Everything the integration needs, built once per design."""

    def __init__(self, design: Design, *, compiled: bool | None = None) -> None:
        """``compiled``: use the numba kernels (True), never (False), or above
        `ppc_verify.simulation._kernels.COMPILE_MIN_SIZE` agents when numba is installed (None)."""
        gains = design.gains
        self.compiled = compiled
        if gains.phi is None:
            raise InputError("gains.phi is required to simulate protocol (u1)", path="gains.phi")
        self.design = design
        self.phi = float(gains.phi)
        self.chain = design.jacobian == "chain-rule"
        self.eps_y = design.transformation.of("y")
        self.eps_z = design.transformation.of("z")
        self.log_only = self.eps_y is LOG and self.eps_z is LOG
        """The paper's ε on both errors: the fused paths (compiled kernels, in place); any other
        transformation takes the generic numpy path (`generic_forces`)."""
        self.n, self.d = design.agents, design.dimension
        n = self.n
        # union of all graphs' edges as int64 keys lo·(n+1) + hi, in order of first appearance
        written_all = [design.graph_edges(name) for name in design.graphs]
        cat = design.union_edges()
        first, rank_of, _ = first_occurrences(union_keys(cat, n))
        self.edges: np.ndarray = cat[first]
        """Every edge of every graph once, as first written, shape (M, 2)."""
        self.table_y, codes_y, self.funcs_y = _function_codes(design, "y", self.edges)
        self.table_z, codes_z, self.funcs_z = _function_codes(design, "z", self.edges)
        ui = (self.edges[:, 0] - 1).astype(np.intp)
        uj = (self.edges[:, 1] - 1).astype(np.intp)
        self.graphs: dict[str, _GraphSystem] = {}
        offset = 0
        for name, written in zip(design.graphs, written_all, strict=True):
            m = len(written)
            idx = rank_of[offset:offset + m].astype(np.intp)
            offset += m
            sign = np.where(written[:, 0] == self.edges[idx, 0], 1.0, -1.0)
            rows = np.concatenate([np.arange(m), np.arange(m)])
            cols = np.concatenate([ui[idx], uj[idx]])
            vals = np.concatenate([np.ones(m), -np.ones(m)])
            bt = sp.csr_matrix((vals, (rows, cols)), shape=(m, n))
            b = bt.T.tocsr()
            self.graphs[name] = _GraphSystem(
                name, idx, written, sign, ui[idx], uj[idx], bt, b, codes_y[idx], codes_z[idx],
                _uniform(codes_y[idx]), _uniform(codes_z[idx]), -b,
            )
        self.codes_y, self.codes_z = codes_y, codes_z

    def function_of(self, which: Which, edge: int) -> PerformanceFunction:
        """The performance function of union edge ``edge`` (for exact decisions)."""
        funcs, codes = (self.funcs_y, self.codes_y) if which == "y" else (self.funcs_z, self.codes_z)
        return funcs[int(codes[edge])]

    # -- evaluation ------------------------------------------------------------------------

    def _rhos(self, g: _GraphSystem, t: float) -> tuple[np.ndarray, np.ndarray]:
        """ρ_y, ρ_z of ``g``'s edges at ``t``: shape (M,), or (1,) when all edges share one."""
        vy, vz = self.table_y.values(t), self.table_z.values(t)
        ry = vy[g.uniform_y:g.uniform_y + 1] if g.uniform_y >= 0 else vy[g.code_y]
        rz = vz[g.uniform_z:g.uniform_z + 1] if g.uniform_z >= 0 else vz[g.code_z]
        return ry, rz

    def _errors(
        self, g: _GraphSystem, t: float, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Raw ŷ, ẑ (shape (M, d), union orientation) and the edges' ρ_y, ρ_z (broadcastable:
        shape (M, 1), or (1,) when all edges share one function)."""
        nd = self.n * self.d
        x = state[:nd].reshape(self.n, self.d)
        v = state[nd:].reshape(self.n, self.d)
        if self.d == 1:
            e, ry, rz = self._pair_errors(g, t, state)
            return e[0][:, None], e[1][:, None], _column(ry), _column(rz)
        ry, rz = self._rhos(g, t)
        ry, rz = _column(ry), _column(rz)
        with np.errstate(all="ignore"):
            return (g.Bt @ x) / ry, (g.Bt @ v) / rz, ry, rz

    def _pair_errors(self, g: _GraphSystem, t: float, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dimension 1: raw ŷ, ẑ as the two rows of one (2, M) array (y = x_i − x_j by gathers,
        cheaper than a sparse product's dispatch; both at once halve the numpy calls) and the
        edges' ρ_y, ρ_z (shape (M,), or (1,) when all edges share one function)."""
        ry, rz = self._rhos(g, t)
        pair = state.reshape(2, self.n)
        with np.errstate(all="ignore"):
            e = pair.take(g.tail, axis=1)
            e -= pair.take(g.head, axis=1)
            if len(ry) == 1 and len(rz) == 1:
                e /= np.array([ry, rz])
            else:
                e[0] /= ry
                e[1] /= rz
        return e, ry, rz

    def normalized(self, g: _GraphSystem, t: float, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw ŷ, ẑ (shape (M, d), union orientation) at one state."""
        yhat, zhat, _, _ = self._errors(g, t, state)
        return yhat, zhat

    def fused_scan(self, g: _GraphSystem) -> bool:
        """Whether a step's funnel check is the fused scan (from `COMPILE_MIN_SIZE` elements,
        whichever evaluates it, so that the compiled kernel and numpy give the same results)."""
        return max(self.n, len(g.index)) >= COMPILE_MIN_SIZE

    def uses_kernel(self, g: _GraphSystem) -> bool:
        """Whether ``g`` is evaluated by the compiled kernels (see ppc_verify.simulation._kernels)."""
        return use_compiled(max(self.n, len(g.index)), self.compiled)

    def rhs(self, g: _GraphSystem, t: float, state: np.ndarray) -> np.ndarray:
        """``[v, −B (F_y(ŷ) + φ F_z(ẑ))]`` on graph ``g`` (fused: compiled kernel or in-place numpy)."""
        return self.rhs_into(g, t, state, np.empty_like(state))

    def rhs_into(self, g: _GraphSystem, t: float, state: np.ndarray, out: np.ndarray) -> np.ndarray:
        """`rhs` written into ``out`` (shape of ``state``, contiguous), which is returned."""
        if self.log_only and self.uses_kernel(g):
            ry, rz = self._rhos(g, t)
            kernel, _ = compiled_closed_loop()
            code = kernel(state, g.tail, g.head, ry, rz, self.phi, self.chain, self.d, _S_MAX, out)
            if code:
                self._not_finite(t, state)
            return out
        if not np.isfinite(state).all():
            self._not_finite(t, state)
        nd = self.n * self.d
        if self.d == 1 and self.log_only:
            acc = self._acceleration_d1(g, t, state)
        else:
            fy, fz, ry, rz = self._errors(g, t, state)
            with np.errstate(all="ignore"):
                if self.log_only:
                    _force_inplace(fy)
                    _force_inplace(fz)
                else:
                    fy, fz = self.generic_forces(fy, fz)
                if self.chain:
                    fy /= ry
                    fz /= rz
                fz *= self.phi
                fy += fz
                acc = g.negB @ fy
        if not np.isfinite(acc).all():
            self._not_finite(t, state)
        out[:nd] = state[nd:]
        out[nd:] = acc.ravel()
        return out

    def generic_forces(self, y_hat: np.ndarray, z_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``F_y(ŷ)``, ``F_z(ẑ)`` of ŷ, ẑ saturated to ``±_S_MAX``, by the closed loop's
        `Transformation.force` in numpy (new arrays)."""
        with np.errstate(all="ignore"):
            fy = np.asarray(self.eps_y.force(NUMPY, np.clip(y_hat, -_S_MAX, _S_MAX)), dtype=float)
            fz = np.asarray(self.eps_z.force(NUMPY, np.clip(z_hat, -_S_MAX, _S_MAX)), dtype=float)
        return fy, fz

    def _acceleration_d1(self, g: _GraphSystem, t: float, state: np.ndarray) -> np.ndarray:
        """Dimension 1: ``−B (F_y + φ F_z)`` with ŷ and ẑ in one array (the same operations,
        element by element, as for ``d > 1``)."""
        e, ry, rz = self._pair_errors(g, t, state)
        with np.errstate(all="ignore"):
            _force_inplace(e)
            if self.chain:
                e[0] /= ry
                e[1] /= rz
            f = e[0]
            e[1] *= self.phi
            f += e[1]
            acc = np.bincount(g.head, weights=f, minlength=self.n)
            acc -= np.bincount(g.tail, weights=f, minlength=self.n)
        return acc

    def _not_finite(self, t: float, state: np.ndarray) -> None:
        if not np.isfinite(state).all():
            raise _Abort(f"the state became non-finite at t = {t:.12g}")
        raise _Abort(f"the control input overflowed at t = {t:.12g} (states of magnitude "
                     f"{float(np.abs(state).max()):.3g})")

    def scan(self, g: _GraphSystem, t: float, state: np.ndarray, max_y: np.ndarray, max_z: np.ndarray,
             limit: float) -> float:
        """Largest raw ``|ŷ|``, ``|ẑ|`` at one state (inf for NaN); below ``limit`` the per-edge
        maxima ``max_y``, ``max_z`` (shape (M,)) are raised to this state's values."""
        if self.uses_kernel(g):
            ry, rz = self._rhos(g, t)
            _, kernel = compiled_closed_loop()
            return float(kernel(state, g.tail, g.head, ry, rz, self.d, max_y, max_z, limit))
        yh, zh = self.normalized(g, t, state)
        np.abs(yh, out=yh)
        np.abs(zh, out=zh)
        worst = max(float(yh.max(initial=0.0)), float(zh.max(initial=0.0)))
        if not worst < limit:
            return worst if worst == worst else math.inf
        np.maximum(max_y, yh[:, 0] if self.d == 1 else yh.max(axis=1), out=max_y)
        np.maximum(max_z, zh[:, 0] if self.d == 1 else zh.max(axis=1), out=max_z)
        return worst

    def jacobian(self, g: _GraphSystem, t: float, state: np.ndarray) -> sp.csc_matrix:
        """Sparse Jacobian ``[[0, I], [−L_y, −φ L_z]]`` with edge-weighted Laplacians."""
        nd = self.n * self.d
        yhat, zhat, ry, rz = self._errors(g, t, state)
        with np.errstate(all="ignore"):  # the edges' slopes (ppc_verify.closed_loop.edge_force_slope)
            wy, wz = edge_force_slope(NUMPY, _slope_saturated(yhat), _slope_saturated(zhat), ry, rz, self.phi,
                                      self.chain, self.eps_y, self.eps_z)
        wy = np.nan_to_num(wy, nan=0.0, posinf=1e200)
        wz = np.nan_to_num(wz, nan=0.0, posinf=1e200)
        slot, indices, indptr, nslots = self._jac_structure(g)
        wy, wz = wy.ravel(), wz.ravel()
        values = np.concatenate([np.ones(nd), -wy, -wy, wy, wy, -wz, -wz, wz, wz])
        data = np.bincount(slot, weights=values, minlength=nslots)
        return sp.csc_matrix((data, indices, indptr), shape=(2 * nd, 2 * nd))

    def _jac_structure(self, g: _GraphSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """CSC pattern of the Jacobian and, per COO entry, its slot (duplicates are summed)."""
        if g.jac_structure is None:
            nd, d = self.n * self.d, self.d
            n2 = 2 * nd
            ident = np.arange(nd)
            p = (g.tail[:, None] * d + np.arange(d)).ravel()
            q = (g.head[:, None] * d + np.arange(d)).ravel()
            rows = np.concatenate([ident, nd + p, nd + q, nd + p, nd + q, nd + p, nd + q, nd + p, nd + q])
            cols = np.concatenate([nd + ident, p, q, q, p, nd + p, nd + q, nd + q, nd + p])
            keys = cols.astype(np.int64) * n2 + rows
            uniq, slot = np.unique(keys, return_inverse=True)
            indices = (uniq % n2).astype(np.int32 if n2 < 2**31 else np.int64)
            counts = np.bincount(uniq // n2, minlength=n2)
            indptr = np.concatenate([[0], np.cumsum(counts)])
            g.jac_structure = (slot.ravel(), indices, indptr, len(uniq))
        return g.jac_structure
