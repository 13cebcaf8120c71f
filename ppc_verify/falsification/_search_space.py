"""The falsifier's search space: admissible initial states as points of a cube ``[−1, 1]^D``.

Every point of the cube maps to an initial state with every edge of the first graph inside both
funnels at ``t = 0`` (``|ŷ|, |ẑ| ≤ c``), and every such state is reached (see docs/falsify.md,
'The search space'). For x and for v, and for each coordinate alike:

- a spanning forest of the **first graph** (`ppc_verify.simulation._simulation` builds it for the sampler);
  along each tree edge ``(i, j)`` the normalized error is ``ŝ = c · u_e``, so the relative value
  ``x_i − x_j = c · u_e · ρ_e(0)``, and the values follow by summing down each tree;
- the first tree's root sits at 0 (the closed loop depends only on differences); every other
  tree — a **free component**, joined to the rest only by later graphs — is shifted by
  ``u_r · ρ̄`` with ``ρ̄`` the largest ``ρ(0)`` over all edges;
- an edge of the first graph off the forest closes a cycle; where one would exceed ``c`` the
  relative values of that coordinate are scaled down by the common factor that brings the worst
  one to ``c`` (a scaling towards consensus keeps every other edge inside).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._errors import InputError
from ..design import Design, signal_of
from ..design import SpanningForest as _SpanningTree
from ..simulation import Model as _Model
from ._defaults import DEFAULT_REGION

__all__ = ["DEFAULT_REGION", "SearchSpace"]


@dataclass(frozen=True)
class _Forest:
    parent: np.ndarray
    parent_edge: np.ndarray
    sign: np.ndarray
    tree_edges: np.ndarray  # positions (in the first graph's edge list) of the forest's edges
    extra_roots: np.ndarray  # root nodes of the free components (all roots but the first)
    off: np.ndarray  # positions of the first graph's edges that close cycles
    tail: np.ndarray
    head: np.ndarray


class SearchSpace:
    """Map points of ``[−1, 1]^D`` to admissible initial states of ``design`` (region ``c``)."""

    def __init__(self, design: Design, region: float = DEFAULT_REGION) -> None:
        if not 0 < region < 1:
            raise InputError(f"--region must be in (0, 1), got {region!r}")
        self.design = design
        self.region = float(region)
        model = _Model(design)
        self.n, self.d = design.agents, design.dimension
        first = model.graphs[signal_of(design).cycle[0].graph]
        tail = first.tail.astype(np.intp)
        head = first.head.astype(np.intp)
        tree_of = _SpanningTree(self.n, tail, head, np.ones(len(tail), dtype=bool))
        self._tree = tree_of
        parent, parent_edge, sign = tree_of.parent, tree_of.parent_edge, tree_of.sign
        # written orientation of the first graph's edges: y = x_tail − x_head (union orientation)
        roots = np.flatnonzero(parent < 0)
        tree = np.unique(parent_edge[parent_edge >= 0])
        self._forest = _Forest(parent, parent_edge, sign, tree, roots[1:],
                               np.setdiff1d(np.arange(len(tail)), tree), tail, head)
        rho_y = model.table_y.values(0.0)
        rho_z = model.table_z.values(0.0)
        self._rho = {"x": rho_y[first.code_y], "v": rho_z[first.code_z]}
        spread = {"x": rho_y[model.codes_y], "v": rho_z[model.codes_z]}
        self._shift = {k: float(v.max(initial=1.0)) for k, v in spread.items()}
        per = len(tree) + len(roots) - 1
        self.per_coordinate = per
        self.dimension = 2 * self.d * per
        """D: the number of normalized coordinates."""

    def describe(self) -> str:
        f = self._forest
        return (f"{self.dimension} normalized coordinates: for x and v, per coordinate, {len(f.tree_edges)} "
                f"spanning-forest edges of the first graph and {len(f.extra_roots)} free components; "
                f"|ŷ|, |ẑ| ≤ {self.region:g} on the first graph at t = 0")

    def state(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The initial state ``(x, v)`` (arrays of shape (agents, dimension)) of one point."""
        u = np.clip(np.asarray(u, dtype=float).reshape(2, self.d, self.per_coordinate), -1.0, 1.0)
        out = []
        for part, which in enumerate(("x", "v")):
            values = np.empty((self.n, self.d))
            for k in range(self.d):
                values[:, k] = self._coordinate(u[part, k], which)
            out.append(values)
        return out[0], out[1]

    def states(self, points: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """`state` of every row of ``points`` (shape (K, D))."""
        return [self.state(row) for row in np.atleast_2d(points)]

    def _coordinate(self, u: np.ndarray, which: str) -> np.ndarray:
        f = self._forest
        rho = self._rho[which]
        t = len(f.tree_edges)
        rel = np.zeros(len(rho))
        rel[f.tree_edges] = self.region * u[:t] * rho[f.tree_edges]
        roots = np.zeros(self.n)
        roots[f.extra_roots] = u[t:] * self._shift[which]
        # a first graph without edges: every agent is a root (nothing to sum down a tree)
        values: np.ndarray = roots[self._tree.root] + (self._tree.sums(rel) if len(rel) else 0.0)
        if len(f.off):
            diff = np.abs(values[f.tail[f.off]] - values[f.head[f.off]]) / rho[f.off]
            worst = float(diff.max())
            if worst > self.region:
                values = roots[self._tree.root] + self._tree.sums(rel * (self.region / worst))
        return values
