"""The closed loop of `ppc_verify.simulation._model` for P copies at once, each copy at its own time.

`simulate` evaluates the funnels at one instant; the vectorized integrator
(`ppc_verify.simulation._vector_rk`) advances every copy with its own step, so here the performance-function
table is evaluated at a vector of times and the normalized errors and forces are computed for a
(P, 2Nd) array of states. The arithmetic is `_Model`'s: the same funnel table, the same saturated
force `_force`, the same union orientation. A copy whose ρ is not a positive finite number, or
whose state or control input is not finite, gets a NaN row (the integrator then hands it back to
`simulate`, which reports the cause). See docs/falsify.md, 'Batched simulation'.
"""

from __future__ import annotations

import numpy as np

from ._model import _force, _FunnelTable, _GraphSystem, _Model

__all__ = ["VectorLoop", "table_at"]


def table_at(table: _FunnelTable, times: np.ndarray) -> np.ndarray:
    """Every function of ``table`` at ``times`` (shape (k,)): shape (k, K); NaN where a value is
    not a positive finite number. Call under ``np.errstate(all="ignore")``."""
    out = np.empty((len(times), table.n_exp + len(table.exprs)))
    out[:, : table.n_exp] = (table.r0 - table.ri) * np.exp(-table.rate * times[:, None]) + table.ri
    for k, (_, fn) in enumerate(table.exprs):
        try:
            out[:, table.n_exp + k] = fn(times)  # type: ignore[arg-type]  # numpy code, array-safe
        except (ArithmeticError, ValueError, TypeError, OverflowError):
            out[:, table.n_exp + k] = np.nan
    out[~(out > 0) | (out == np.inf)] = np.nan
    return out


class VectorLoop:
    """Normalized errors and right-hand side of the closed loop of P copies, each copy on its own
    graph: every edge of every graph (`_Model.edges`, union orientation) is computed, and
    ``weight[c, l]`` (1 where edge l is in copy c's current graph, else 0) switches its force
    on. Call under ``np.errstate(all="ignore")``: saturated forces and NaN rows are the intended
    outcome there."""

    def __init__(self, model: _Model, copies: int) -> None:
        self.model = model
        self.nd = model.n * model.d
        self.tail = (model.edges[:, 0] - 1).astype(np.intp)
        self.head = (model.edges[:, 1] - 1).astype(np.intp)
        m = len(model.edges)
        incidence_t = np.zeros((model.n, m))  # acceleration = −Bᵀ·force, B = [+1 at tail, −1 at head]
        incidence_t[self.tail, np.arange(m)] += 1.0
        incidence_t[self.head, np.arange(m)] -= 1.0
        self.incidence_t = incidence_t
        self.weight = np.zeros((copies, m))

    def switch(self, rows: np.ndarray, g: _GraphSystem) -> None:
        """The copies ``rows`` now run on graph ``g``."""
        self.weight[rows] = 0.0
        self.weight[np.ix_(rows, g.index)] = 1.0

    def scaled(self, t: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw ŷ and ẑ of every edge stacked, shape (k, 2, M, d), and ρ_y, ρ_z stacked, shape
        (k, 2, M, 1)."""
        m = self.model
        k = len(states)
        xv = states.reshape(k, 2, m.n, m.d)
        rho = np.stack([table_at(m.table_y, t)[:, m.codes_y], table_at(m.table_z, t)[:, m.codes_z]], axis=1)
        rho = rho[:, :, :, None]
        return (xv[:, :, self.tail] - xv[:, :, self.head]) / rho, rho

    def normalized(self, rows: np.ndarray, t: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ŷ, ẑ of every edge, shape (k, M, d), 0 on the edges off each copy's graph."""
        s, _ = self.scaled(t, states)
        s = s * self.weight[rows][:, None, :, None]
        return s[:, 0], s[:, 1]

    def rhs(self, rows: np.ndarray, t: np.ndarray, states: np.ndarray) -> np.ndarray:
        """``[v, −B(F(ŷ) + φ F(ẑ))]`` per copy, shape (k, 2Nd); NaN rows where it is undefined."""
        m = self.model
        k = len(states)
        s, rho = self.scaled(t, states)
        f = _force(s) if m.log_only else np.stack(m.generic_forces(s[:, 0], s[:, 1]), axis=1)
        if m.chain:
            f /= rho
        f = (f[:, 0] + m.phi * f[:, 1]) * self.weight[rows][:, :, None]
        acc = -(self.incidence_t @ f).reshape(k, self.nd)
        out = np.concatenate([states[:, self.nd:], acc], axis=1)
        out[~np.isfinite(out).all(axis=1)] = np.nan
        return out
