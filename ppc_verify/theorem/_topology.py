"""Graphs and switching signals: dwell time τ, Assumption 2 (joint connectivity, ν).

All instants are exact Fractions. A switching signal is reduced to *segments*
``(start, length, graph)``; consecutive segments with the same graph are merged, since no
switch happens between them.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

from .._errors import shown_name
from ..design import Design, Segment, SwitchingSignal, reached_graphs, signal_of

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "JointConnectivity",
    "Segment",
    "SwitchingSignal",
    "edge_arrays",
    "edge_sets",
    "is_connected",
    "joint_connectivity",
    "reached_graphs",
    "signal_of",
    "unused_graphs",
]


def unused_graphs(design: Design, signal: SwitchingSignal) -> list[str]:
    """Declared graphs the switching signal never activates, in declaration order."""
    reached = set(reached_graphs(signal))
    return [name for name in design.graphs if name not in reached]


@dataclass(frozen=True)
class JointConnectivity:
    """Assumption 2. ``nu`` is the interval length reported: one period for a repeating signal
    (the natural choice), else the greedy bound; ``nu_shortest`` is the greedy bound (the
    shortest runs of whole dwell intervals, cut as early as the union is connected)."""

    holds: bool
    nu: Fraction | None
    nu_shortest: Fraction | None
    dwell_time: Fraction | None
    reason: str | None = None


_SMALL = 2000
"""Up to this many nodes (and edges per graph) the union of graphs uses a Python union-find."""


class _Union:
    """The components of a union of graphs on nodes 1..n, grown graph by graph: each ``add``
    merges through the current component labels (scipy's compiled connected components on the
    quotient graph, O(N + M) per graph)."""

    def __init__(self, n: int) -> None:
        import numpy as np

        self.labels = np.arange(n, dtype=np.int64)
        self.components = n
        # small graphs: a plain union-find (scipy's per-call overhead would dominate)
        self.parent: list[int] | None = list(range(n)) if n <= _SMALL else None

    def _find(self, a: int) -> int:
        parent = self.parent
        assert parent is not None
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def add(self, edges: np.ndarray) -> None:
        import numpy as np

        if len(edges) == 0 or self.components <= 1:
            return
        if self.parent is not None and len(edges) <= _SMALL:
            for i, j in edges.tolist():
                ri, rj = self._find(i - 1), self._find(j - 1)
                if ri != rj:
                    self.parent[ri] = rj
                    self.components -= 1
            return
        if self.parent is not None:  # a large graph after small ones: switch to labels
            self.labels = np.array([self._find(a) for a in range(len(self.parent))], dtype=np.int64)
            _, self.labels = np.unique(self.labels, return_inverse=True)
            self.parent = None
        quotient = self.labels[edges - 1]
        self.components, merged = _components(self.components, quotient)
        self.labels = merged[self.labels]


def _components(n: int, pairs: np.ndarray) -> tuple[int, np.ndarray]:
    """Number of components and the label (0 .. count − 1) of each of nodes 0..n−1 under
    0-based ``pairs``."""
    import numpy as np
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    ones = np.ones(len(pairs), dtype=np.int8)
    graph = coo_matrix((ones, (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
    count, labels = connected_components(graph, directed=False)
    return int(count), labels.astype(np.int64)


def _component_count(n: int, parts: list[np.ndarray]) -> int:
    union = _Union(n)
    for edges in parts:
        union.add(edges)
    return union.components


def is_connected(agents: int, edges: set[frozenset[int]] | np.ndarray) -> bool:
    """Whether the graph on nodes 1..agents with these edges is connected."""
    import numpy as np

    if not isinstance(edges, np.ndarray):
        edges = np.array([sorted(e) for e in edges], dtype=np.int64).reshape(-1, 2)
    return _component_count(agents, [edges]) <= 1


def edge_sets(design: Design) -> dict[str, set[frozenset[int]]]:
    """Each graph's edges as unordered pairs (small designs; the checks use `edge_arrays`)."""
    return {name: {frozenset(e) for e in design.graph_edges(name).tolist()} for name in design.graphs}


def edge_arrays(design: Design) -> dict[str, np.ndarray]:
    """Each graph's edges as an int64 array (M, 2)."""
    return {name: design.graph_edges(name) for name in design.graphs}


def joint_connectivity(design: Design, signal: SwitchingSignal | None = None) -> JointConnectivity:
    """Check Assumption 2 (docs/theory.md) and give ν."""
    signal = signal or signal_of(design)
    edges = edge_arrays(design)
    n = design.agents
    tau = signal.dwell_time
    cycle = signal.cycle
    if not signal.periodic:
        tail = cycle[-1]
        if not is_connected(n, edges[tail.graph]):
            return JointConnectivity(
                False, None, None, tau,
                f"the signal stays in graph {tail.graph!r} forever from t = {tail.start}, and that "
                "graph is not connected, so no later interval is jointly connected",
            )
        piece = tau if tau is not None else Fraction(1)
        lengths, leftover = _greedy_prefix(n, edges, list(cycle[:-1]))
        lengths.append(piece if leftover is None else tail.start - leftover + piece)
        nu = max(lengths)
        return JointConnectivity(True, nu, nu, tau)
    period_graphs = list(dict.fromkeys(s.graph for s in cycle))
    names = ", ".join(shown_name(g) for g in period_graphs)
    if _component_count(n, [edges[g] for g in period_graphs]) > 1:
        return JointConnectivity(
            False, None, None, tau, f"the union of the graphs of one period ({names}) is not connected"
        )
    shortest = _greedy_periodic(n, edges, signal)
    if shortest is None:  # cannot happen when the period's union is connected; never loop on it
        return JointConnectivity(
            False, None, None, tau, f"no run of one period ({names}) has a connected union"
        )
    return JointConnectivity(True, signal.period, shortest, tau)


def _greedy_prefix(
    n: int, edges: dict[str, np.ndarray], segments: list[Segment]
) -> tuple[list[Fraction], Fraction | None]:
    """Lengths of the shortest connected runs over finite segments, and the start of the
    unfinished last run (None if there is none)."""
    lengths: list[Fraction] = []
    start: Fraction | None = None
    uf = _Union(n)
    for seg in segments:
        assert seg.length is not None
        if start is None:
            start, uf = seg.start, _Union(n)
        uf.add(edges[seg.graph])
        if uf.components <= 1:
            lengths.append(seg.start + seg.length - start)
            start = None
    return lengths, start


def _greedy_periodic(n: int, edges: dict[str, np.ndarray], signal: SwitchingSignal) -> Fraction | None:
    """Longest of the greedy runs from t = 0 of a periodic signal, or None when a run of one
    whole period is not connected.

    A run starting at segment k spans at most one period (m segments), so each run is cut after
    m segments; the start index modulo m eventually repeats, after which the runs repeat: at most
    m runs of at most m segments each."""
    cycle, period = signal.cycle, signal.period
    assert period is not None
    m = len(cycle)

    def start_of(j: int) -> Fraction:
        return cycle[j % m].start + (j // m) * period

    seen: set[int] = set()
    longest = Fraction(0)
    k = 0
    while k % m not in seen:
        seen.add(k % m)
        uf = _Union(n)
        for j in range(k, k + m):
            uf.add(edges[cycle[j % m].graph])
            if uf.components <= 1:
                break
        else:
            return None
        longest = max(longest, start_of(j + 1) - start_of(k))
        k = j + 1
    return longest
