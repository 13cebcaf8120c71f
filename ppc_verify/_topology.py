"""Graphs and switching signals: dwell time τ, Assumption 2 (joint connectivity, ν).

All instants are exact Fractions. A switching signal is reduced to *segments*
``(start, length, graph)``; consecutive segments with the same graph are merged, since no
switch happens between them.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from ._design import Design, SequenceSwitching
from ._errors import shown_name

__all__ = [
    "JointConnectivity",
    "Segment",
    "SwitchingSignal",
    "edge_sets",
    "is_connected",
    "joint_connectivity",
    "reached_graphs",
    "signal_of",
    "unused_graphs",
]


@dataclass(frozen=True)
class Segment:
    """Graph ``graph`` is active on ``[start, start + length)``; ``length`` None means forever."""

    start: Fraction
    length: Fraction | None
    graph: str


@dataclass(frozen=True)
class SwitchingSignal:
    """A switching signal: ``cycle`` repeats forever when ``periodic``; otherwise its last
    segment lasts forever."""

    cycle: tuple[Segment, ...]
    periodic: bool

    @property
    def period(self) -> Fraction | None:
        if not self.periodic:
            return None
        return sum((s.length or Fraction(0) for s in self.cycle), Fraction(0))

    @property
    def dwell_time(self) -> Fraction | None:
        """The shortest time any graph stays active (None: the graph never switches)."""
        if len(self.cycle) == 1:
            return None
        lengths = [s.length for s in self.cycle if s.length is not None]
        if self.periodic and self.cycle[0].graph == self.cycle[-1].graph:
            # the last segment runs on into the first one of the next period: one interval
            first, last = lengths[0], lengths[-1]
            lengths = [first + last, *lengths[1:-1]]
        return min(lengths) if lengths else None

    def switching_instants(self, horizon: Fraction) -> list[Fraction]:
        """Instants in (0, horizon) where the active graph changes."""
        instants: list[Fraction] = []
        if not self.periodic:
            return [s.start for s in self.cycle[1:] if s.start < horizon]
        period = self.period
        assert period is not None and period > 0
        k = 0
        while k * period < horizon:
            for index, seg in enumerate(self.cycle):
                t = k * period + seg.start
                if t <= 0 or t >= horizon:
                    continue
                previous = self.cycle[index - 1].graph
                if previous != seg.graph:
                    instants.append(t)
            k += 1
        return instants

    def graph_at(self, t: Fraction) -> str:
        """The graph active at instant ``t`` (right-continuous)."""
        if self.periodic:
            period = self.period
            assert period is not None
            t = t - period * (t // period)
        for segment in self.cycle:
            if segment.length is None or t < segment.start + segment.length:
                return segment.graph
        return self.cycle[-1].graph


def _merge(segments: list[Segment]) -> tuple[Segment, ...]:
    merged: list[Segment] = []
    for seg in segments:
        if merged and merged[-1].graph == seg.graph:
            last = merged[-1]
            length = None if last.length is None or seg.length is None else last.length + seg.length
            merged[-1] = Segment(last.start, length, last.graph)
        else:
            merged.append(seg)
    return tuple(merged)


def signal_of(design: Design) -> SwitchingSignal:
    """The design's switching signal as segments (exact)."""
    sw = design.switching
    if isinstance(sw, SequenceSwitching):
        tau = sw.dwell_time
        raw = [Segment(k * tau, tau, g) for k, g in enumerate(sw.sequence)]
        if not sw.repeat:
            raw[-1] = Segment(raw[-1].start, None, raw[-1].graph)
        return SwitchingSignal(_merge(raw), sw.repeat)
    entries = sw.schedule
    raw = []
    for k, entry in enumerate(entries):
        if k + 1 < len(entries):
            length: Fraction | None = entries[k + 1].at - entry.at
        elif sw.period is not None:
            length = sw.period - entry.at
        else:
            length = None
        raw.append(Segment(entry.at, length, entry.graph))
    return SwitchingSignal(_merge(raw), sw.period is not None)


def reached_graphs(signal: SwitchingSignal) -> tuple[str, ...]:
    """The graphs the signal activates, in order of first activation (every segment of a valid
    design has a positive length, so each graph of the cycle is active for some time)."""
    return tuple(dict.fromkeys(s.graph for s in signal.cycle))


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


class _UnionFind:
    def __init__(self, n: int) -> None:
        self.parent = list(range(n + 1))
        self.components = n

    def find(self, a: int) -> int:
        parent = self.parent
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def add(self, edges: set[frozenset[int]]) -> None:
        for edge in edges:
            i, j = tuple(edge)
            ri, rj = self.find(i), self.find(j)
            if ri != rj:
                self.parent[ri] = rj
                self.components -= 1


def is_connected(agents: int, edges: set[frozenset[int]]) -> bool:
    """Whether the graph on nodes 1..agents with these edges is connected."""
    uf = _UnionFind(agents)
    uf.add(edges)
    return uf.components <= 1


def edge_sets(design: Design) -> dict[str, set[frozenset[int]]]:
    """Each graph's edges as unordered pairs."""
    return {name: {frozenset(e) for e in edges} for name, edges in design.graphs.items()}


def joint_connectivity(design: Design, signal: SwitchingSignal | None = None) -> JointConnectivity:
    """Check Assumption 2 (SPEC §1) and give ν."""
    signal = signal or signal_of(design)
    edges = edge_sets(design)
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
    union: set[frozenset[int]] = set().union(*(edges[s.graph] for s in cycle))
    names = ", ".join(shown_name(g) for g in reached_graphs(signal))
    if not is_connected(n, union):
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
    n: int, edges: dict[str, set[frozenset[int]]], segments: list[Segment]
) -> tuple[list[Fraction], Fraction | None]:
    """Lengths of the shortest connected runs over finite segments, and the start of the
    unfinished last run (None if there is none)."""
    lengths: list[Fraction] = []
    start: Fraction | None = None
    uf = _UnionFind(n)
    for seg in segments:
        assert seg.length is not None
        if start is None:
            start, uf = seg.start, _UnionFind(n)
        uf.add(edges[seg.graph])
        if uf.components <= 1:
            lengths.append(seg.start + seg.length - start)
            start = None
    return lengths, start


def _greedy_periodic(
    n: int, edges: dict[str, set[frozenset[int]]], signal: SwitchingSignal
) -> Fraction | None:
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
        uf = _UnionFind(n)
        for j in range(k, k + m):
            uf.add(edges[cycle[j % m].graph])
            if uf.components <= 1:
                break
        else:
            return None
        longest = max(longest, start_of(j + 1) - start_of(k))
        k = j + 1
    return longest
