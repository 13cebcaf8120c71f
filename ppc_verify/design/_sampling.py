"""Seeded random initial states inside the funnels, in O(N + M) time and memory.

See docs/theory.md, 'Sampled initial states'. The values along a spanning forest are sums of
per-edge increments; they are accumulated in 64-bit fixed point, so the result is the same bit
for bit whether the compiled kernel (numba, the ``fast`` extra) or the numpy fallback runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache
from typing import TYPE_CHECKING, Any

import numpy as np

from .._compiled import use_compiled
from .._errors import InputError
from ._graphs import first_occurrences, union_keys
from ._performance import edge_function_codes, rho_at_zero_float
from ._signal import signal_of

if TYPE_CHECKING:
    from ._model import Design

__all__ = ["FIRST_GRAPH_BOUND", "LATER_GRAPH_BOUND", "sample_initial_states"]

FIRST_GRAPH_BOUND = 0.9
"""Sampled ``|ŝ|`` on the first graph's edges at ``t = 0`` (they are active from the start)."""
LATER_GRAPH_BOUND = 0.5
"""Sampled ``|ŝ|`` on the other edges: they switch in later, when their funnels are narrower."""
_MAX_HALVINGS = 40


def _union(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Every edge once (first written), and whether it belongs to the first graph."""
    n = design.agents
    edges = design.union_edges()
    unique = edges[first_occurrences(union_keys(edges, n))[0]]
    first_graph = design.graph_edges(signal_of(design).cycle[0].graph)
    in_first = np.isin(union_keys(unique, n), union_keys(first_graph, n))
    return unique, in_first


def _rho_zero(design: Design, which: str, edges: np.ndarray) -> np.ndarray:
    funcs, codes = edge_function_codes(design, which, edges)  # type: ignore[arg-type]
    values = []
    for func in funcs:
        value = rho_at_zero_float(func)
        if value is None or not value > 0:
            raise InputError(f"cannot sample initial states: ρ_{which}(0) given at {func.path} is not "
                             "a positive finite number", path=func.path)
        values.append(value)
    out: np.ndarray = np.asarray(values)[codes]
    return out


def sample_initial_states(
    design: Design, samples: int, seed: int, *, bound: float = FIRST_GRAPH_BOUND,
    later_bound: float = LATER_GRAPH_BOUND,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded random initial states ``(x, v)``, arrays of shape (agents, dimension), with every
    edge of the first graph strictly inside both funnels at ``t = 0`` (``|ŝ| < 0.95``) and every
    other edge well inside (``|ŝ| < 0.6``).

    Construction, for x and v and each coordinate alike: a spanning forest of the union of all
    graphs that takes the first graph's edges first. Along each tree edge the normalized error
    ``ŝ = (x_i − x_j)/ρ(0)`` is drawn uniformly in ``[−0.9 c, 0.9 c]`` (first graph) or
    ``[−0.5 c, 0.5 c]`` (others) and the values follow by summing down the forest; each tree's
    root is uniform in ``[−ρ̄, ρ̄]`` (ρ̄ the mean ρ(0)). Edges off the forest close cycles: if one
    of them is outside the bounds above, the draw is repeated with ``c`` a smaller power of two
    (at least halved: the power that would have fitted the rejected draw), at most 40 times,
    after which all relative errors are 0. The later edges get the smaller bound so that Assumption 3 at later
    switching instants is not violated merely by the sampling. On graphs with long cycles ``c``
    is small (a ring of N agents needs ``c ≈ 1/√N``).
    """
    if samples < 0:
        raise InputError("samples must be ≥ 0")
    if not (0 < bound < 0.95 and 0 < later_bound < 0.9):
        raise InputError("sampling bounds must be in (0, 0.95) and (0, 0.9)")
    rng = np.random.default_rng(seed)
    n, d = design.agents, design.dimension
    edges, in_first = _union(design)
    m = len(edges)
    ui, uj = edges[:, 0] - 1, edges[:, 1] - 1
    draw_bound = np.where(in_first, bound, later_bound)
    accept_bound = np.where(in_first, 0.95, later_bound + 0.1)
    forest = SpanningForest(n, ui, uj, in_first)
    off = np.flatnonzero(~forest.tree_edge(m))
    rho = {which: _rho_zero(design, which, edges) if m else np.ones(0) for which in ("y", "z")}
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(samples):
        pair = []
        for which in ("y", "z"):
            r = rho[which]
            scale = float(r.mean()) if m else 1.0
            values = np.empty((n, d))
            for k in range(d):
                values[:, k] = _draw(rng, forest, r * draw_bound, scale, ui[off], uj[off], r[off] * accept_bound[off])
            pair.append(values)
        out.append((pair[0], pair[1]))
    return out


def _draw(
    rng: np.random.Generator, forest: SpanningForest, spread: np.ndarray, scale: float,
    oi: np.ndarray, oj: np.ndarray, limit: np.ndarray,
) -> np.ndarray:
    """One coordinate: fresh draws with c = 1, then smaller powers of two until every off-forest
    edge is strictly inside ``limit`` (checked on the final floats); c = 0 after 40 draws."""
    c = 1.0
    for attempt in range(_MAX_HALVINGS + 1):
        shat = rng.uniform(-1.0, 1.0, size=len(spread)) * c
        roots = rng.uniform(-scale, scale, size=forest.n)
        col = roots[forest.root] + forest.sums(shat * spread)
        ratio = np.abs(col[oi] - col[oj]) / limit
        if (ratio < 1).all():
            break
        worst = float(ratio.max())
        # the next c: the power of two that would just have fitted this draw (at least halved)
        shrink = 2.0 ** -max(1, math.ceil(math.log2(worst))) if math.isfinite(worst) else 0.5
        c = c * shrink if attempt < _MAX_HALVINGS - 1 else 0.0
    out: np.ndarray = col
    return out


@cache
def _compiled_tree_sums() -> Callable[..., Any]:
    import numba

    @numba.njit(cache=False, nogil=True)
    def kernel(order: np.ndarray, parent: np.ndarray, inc: np.ndarray) -> np.ndarray:
        out = inc.copy()
        for c in order:
            p = parent[c]
            if p >= 0:
                out[c] += out[p]
        return out

    return kernel


def _jump_sums(parent: np.ndarray, inc: np.ndarray) -> np.ndarray:
    """Ancestor-or-self sums by pointer jumping (integers, so any order gives the same sums)."""
    value = inc.copy()
    anc = parent.copy()
    live = np.flatnonzero(anc >= 0)
    while len(live):
        # synchronous round: after round r, value[c] sums c's 2^r nearest ancestors-or-self
        a = anc[live]
        value[live] += value[a]
        anc[live] = anc[a]
        live = live[anc[live] >= 0]
    return value


def tree_sums(order: np.ndarray, parent: np.ndarray, inc: np.ndarray, *, compiled: bool | None = None) -> np.ndarray:
    """``out[c] = out[parent[c]] + inc[c]`` down a forest (``parent`` −1 at roots, ``order`` a BFS
    order). Accumulated in 64-bit fixed point (increments rounded to a common power-of-two
    quantum chosen so no sum can overflow), hence exactly reproducible."""
    n = len(inc)
    top = float(np.abs(inc).max(initial=0.0))
    if n == 0 or top == 0.0:
        return np.zeros(n)
    exponent = 61 - int(np.ceil(np.log2(top * n))) - 1
    quanta = np.rint(np.ldexp(inc, exponent)).astype(np.int64)
    if use_compiled(n, compiled):
        sums = _compiled_tree_sums()(order, parent, quanta)
    else:
        sums = _jump_sums(parent, quanta)
    out: np.ndarray = np.ldexp(sums.astype(np.float64), -exponent)
    return out


class SpanningForest:
    """A spanning forest preferring given edges: parent of each node in BFS order, the edge to
    it with its sign (``y = x_i − x_j``), and each node's root."""

    def __init__(self, n: int, ui: np.ndarray, uj: np.ndarray, preferred: np.ndarray) -> None:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import breadth_first_order, connected_components, minimum_spanning_tree

        m = len(ui)
        self.n = n
        self.order = np.arange(n)
        self.parent = np.full(n, -1, dtype=np.int64)
        self.parent_edge = np.full(n, -1, dtype=np.int64)
        self.sign = np.zeros(n)
        self.root = np.arange(n)
        if m == 0:
            return
        weights = np.where(preferred, 1.0, 2.0)
        graph = coo_matrix((weights, (ui, uj)), shape=(n, n)).tocsr()
        forest = minimum_spanning_tree(graph + graph.T)
        sym = (forest + forest.T).tocsr()
        _, labels = connected_components(sym, directed=False)
        roots = first_occurrences(labels.astype(np.int64))[0]  # in label order
        # one BFS from a virtual node n joined to every component's root
        coo = sym.tocoo()
        hubs = np.full(len(roots), n)
        rows_h = np.concatenate([coo.row, hubs, roots])
        cols_h = np.concatenate([coo.col, roots, hubs])
        hub = coo_matrix((np.ones(len(rows_h)), (rows_h, cols_h)), shape=(n + 1, n + 1)).tocsr()
        order, pred = breadth_first_order(hub, n, directed=True, return_predecessors=True)
        self.order = order[1:].astype(np.int64)
        parent = pred[:n].astype(np.int64)
        parent[parent == n] = -1
        self.parent = parent
        child = np.flatnonzero(parent >= 0)
        # the union edge joining each child to its parent, by its key (union edges are distinct)
        keys = union_keys(np.stack([ui, uj], axis=1), n)
        by_key = np.argsort(keys)
        wanted = union_keys(np.stack([child, parent[child]], axis=1), n)
        edge_of = np.full(n, -1, dtype=np.int64)
        edge_of[child] = by_key[np.searchsorted(keys[by_key], wanted)]
        self.parent_edge = edge_of
        self.sign[child] = np.where(ui[edge_of[child]] == child, 1.0, -1.0)
        self.root = roots[labels]

    def tree_edge(self, m: int) -> np.ndarray:
        mask = np.zeros(m, dtype=bool)
        mask[self.parent_edge[self.parent_edge >= 0]] = True
        return mask

    def sums(self, rel: np.ndarray) -> np.ndarray:
        """``value[c] = value[parent[c]] + sign[c]·rel[edge(c)]``, 0 at the roots."""
        has = self.parent >= 0
        inc = np.where(has, self.sign * rel[np.maximum(self.parent_edge, 0)], 0.0)
        return tree_sums(self.order, self.parent, inc)
