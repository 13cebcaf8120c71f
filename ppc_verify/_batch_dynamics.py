"""The closed loop of `ppc_verify._simulation` for P copies at once, each copy at its own time.

`simulate` evaluates the funnels at one instant; the vectorized integrator
(`ppc_verify._vector_rk`) advances every copy with its own step, so here the performance-function
table is evaluated at a vector of times and the normalized errors and forces are computed for a
(P, 2Nd) array of states. The arithmetic is `_Model`'s: the same funnel table, the same saturated
force `_force`, the same union orientation. A copy whose ρ is not a positive finite number, or
whose state or control input is not finite, gets a NaN row (the integrator then hands it back to
`simulate`, which reports the cause). See docs/falsify.md, 'Batched simulation'.
"""

from __future__ import annotations

import numpy as np

from ._simulation import _force, _FunnelTable, _GraphSystem, _Model

__all__ = ["VectorLoop", "table_at"]


def table_at(table: _FunnelTable, times: np.ndarray) -> np.ndarray:
    """Every function of ``table`` at ``times`` (shape (k,)): shape (k, K); NaN where a value is
    not a positive finite number. Call under ``np.errstate(all="ignore")``."""
    out = np.empty((len(times), table.n_exp + len(table.exprs)))
    out[:, : table.n_exp] = (table.r0 - table.ri) * np.exp(-table.rate * times[:, None]) + table.ri
    for k, (_, fn) in enumerate(table.exprs):
        try:
            out[:, table.n_exp + k] = fn(times)
        except (ArithmeticError, ValueError, TypeError, OverflowError):
            out[:, table.n_exp + k] = np.nan
    out[~(out > 0) | (out == np.inf)] = np.nan
    return out


class VectorLoop:
    """Normalized errors and right-hand side of the closed loop on one graph, per copy (call
    under ``np.errstate(all="ignore")``: saturated forces and NaN rows are the intended outcome)."""

    def __init__(self, model: _Model, g: _GraphSystem) -> None:
        self.model, self.g = model, g
        self.nd = model.n * model.d
        self.incidence_t = np.asarray(g.Bt.T.toarray())  # (N, M): acceleration = −Bᵀ·force

    def scaled(self, t: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw ŷ and ẑ stacked, shape (k, 2, M, d) (union orientation), and ρ_y, ρ_z stacked,
        shape (k, 2, M, 1)."""
        m, g = self.model, self.g
        k = len(states)
        xv = states.reshape(k, 2, m.n, m.d)
        rho = np.stack([table_at(m.table_y, t)[:, g.code_y], table_at(m.table_z, t)[:, g.code_z]], axis=1)
        rho = rho[:, :, :, None]
        return (xv[:, :, g.tail] - xv[:, :, g.head]) / rho, rho

    def normalized(self, t: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw ŷ, ẑ of shape (k, M, d) (union orientation)."""
        s, _ = self.scaled(t, states)
        return s[:, 0], s[:, 1]

    def rhs(self, t: np.ndarray, states: np.ndarray) -> np.ndarray:
        """``[v, −B(F(ŷ) + φ F(ẑ))]`` per copy, shape (k, 2Nd); NaN rows where it is undefined."""
        m = self.model
        k = len(states)
        s, rho = self.scaled(t, states)
        f = _force(s)
        if m.chain:
            f /= rho
        acc = -(self.incidence_t @ (f[:, 0] + m.phi * f[:, 1])).reshape(k, self.nd)
        out = np.concatenate([states[:, self.nd:], acc], axis=1)
        out[~np.isfinite(out).all(axis=1)] = np.nan
        return out
