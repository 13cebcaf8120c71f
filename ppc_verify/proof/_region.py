"""The falsifier's admissible region scaled by ``c`` as a set the prover can cover with boxes.

The falsifier's search space (`ppc_verify.falsification.SearchSpace`, docs/falsify.md, "The search
space") maps its normalized cube ``[−1, 1]^D`` onto exactly this polytope ``P_c``, for x and for v
and for every coordinate alike (``ρ`` is ``ρ_y`` for x and ``ρ_z`` for v):

- every edge ``(i, j)`` of the **first graph** has ``|x_i − x_j| ≤ c · ρ_e(0)``;
- the components of the first graph are rooted at their smallest agent (the sampler's spanning
  forest); the first component's root sits at 0, every other root in ``[−ρ̄, ρ̄]``, with ``ρ̄``
  the largest ``ρ(0)`` over all edges of all graphs and 1.

Its interval hull is the initial box: ``x_i ∈ ±(B_r + dist_c(r, i))``, ``B_r`` the bound of the
root of ``i``'s component and ``dist_c`` the shortest path with edge lengths ``c · ρ_e(0)``
(the difference-constraint system's tight bounds). Proving the hull proves ``P_c``; a piece of the
hull that misses ``P_c`` is dropped; a refuted piece refutes ``P_c`` only when it meets it
(decided exactly, in Fractions: a difference-constraint system is feasible iff its constraint
graph has no negative cycle). ``ρ_e(0)`` is an arb ball: the hull and the test for dropping use
its upper end (a larger set), the test for a refutation its lower end (a smaller set); for the
exponential family ``ρ(0) = ρ₀`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from flint import arb

from .._errors import InputError
from ._bounds_adapter import fraction_to_arb
from ._funnels import FunnelEnclosure
from ._system import ProofSystem

__all__ = ["Region", "region_of"]


def _exact(x: arb) -> Fraction:
    """The exact value of an exact arb (an endpoint)."""
    m, e = x.mid().man_exp()
    return Fraction(int(m)) * Fraction(2) ** int(e)


def _at_zero(f: FunnelEnclosure) -> tuple[Fraction, Fraction]:
    """Exact rationals ``lo ≤ ρ(0) ≤ hi``: ``ρ₀`` itself for the exponential family, else the
    ends of its arb ball."""
    if f.exponential is not None:
        return f.exponential[0], f.exponential[0]
    x = f.value(fraction_to_arb(Fraction(0)))
    return _exact(x.lower()), _exact(x.upper())


@dataclass(frozen=True)
class _Part:
    """One of x or v, one coordinate: the variables' state indices, the first graph's edges
    (pairs of agents) with their bounds ``c ρ_e(0)`` (outer, inner), and each root's bound."""

    index: tuple[int, ...]  # state index of agent a's variable
    edges: tuple[tuple[int, int], ...]
    outer: tuple[Fraction, ...]
    inner: tuple[Fraction, ...]
    roots: tuple[tuple[int, Fraction, Fraction], ...]  # (agent, outer bound, inner bound)


def _distances(n: int, edges: tuple[tuple[int, int], ...], weights: tuple[Fraction, ...],
               source: int) -> dict[int, Fraction]:
    """Shortest path lengths from ``source`` (Dijkstra over the undirected edges, exact)."""
    adj: dict[int, list[tuple[int, Fraction]]] = {a: [] for a in range(n)}
    for (i, j), w in zip(edges, weights, strict=True):
        adj[i].append((j, w))
        adj[j].append((i, w))
    dist: dict[int, Fraction] = {source: Fraction(0)}
    done: set[int] = set()
    while len(done) < len(dist):
        a = min((d, k) for k, d in dist.items() if k not in done)[1]
        done.add(a)
        for b, w in adj[a]:
            if b not in dist or dist[a] + w < dist[b]:
                dist[b] = dist[a] + w
    return dist


def _feasible(n: int, lower: list[Fraction], upper: list[Fraction], edges: tuple[tuple[int, int], ...],
              bounds: tuple[Fraction, ...], roots: list[tuple[int, Fraction]]) -> bool:
    """Whether some ``x`` has ``lower ≤ x ≤ upper``, ``|x_i − x_j| ≤ b`` on the edges and
    ``|x_r| ≤ B_r`` at the roots (Bellman–Ford on the constraint graph, node ``n`` is 0)."""
    arcs: list[tuple[int, int, Fraction]] = []  # x_v − x_u ≤ w  as an arc u → v of length w
    for a in range(n):
        arcs.append((n, a, upper[a]))
        arcs.append((a, n, -lower[a]))
    for (i, j), b in zip(edges, bounds, strict=True):
        arcs.append((i, j, b))
        arcs.append((j, i, b))
    for r, b in roots:
        arcs.append((n, r, b))
        arcs.append((r, n, b))
    dist = [Fraction(0)] * (n + 1)
    for _ in range(n + 1):
        changed = False
        for u, v, w in arcs:
            if dist[u] + w < dist[v]:
                dist[v] = dist[u] + w
                changed = True
        if not changed:
            return True
    return False


@dataclass(frozen=True)
class Region:
    """``P_c`` of a design (module docstring): its hull and exact membership tests for boxes."""

    scale: Fraction
    agents: int
    parts: tuple[_Part, ...]

    def hull(self) -> tuple[list[Fraction], list[Fraction]]:
        """The interval hull of ``P_c`` (with the outer ``ρ(0)``) in the state layout."""
        size = sum(len(p.index) for p in self.parts)
        lower, upper = [Fraction(0)] * size, [Fraction(0)] * size
        for p in self.parts:
            for root, bound, _ in p.roots:
                for agent, d in _distances(self.agents, p.edges, p.outer, root).items():
                    lower[p.index[agent]], upper[p.index[agent]] = -(bound + d), bound + d
        return lower, upper

    def _meets(self, lower: list[Fraction], upper: list[Fraction], inner: bool) -> bool:
        for p in self.parts:
            lo = [lower[k] for k in p.index]
            hi = [upper[k] for k in p.index]
            roots = [(r, b_in if inner else b_out) for r, b_out, b_in in p.roots]
            if not _feasible(self.agents, lo, hi, p.edges, p.inner if inner else p.outer, roots):
                return False
        return True

    def misses(self, lower: list[Fraction], upper: list[Fraction]) -> bool:
        """True when the box certainly holds no state of ``P_c``."""
        return not self._meets(lower, upper, inner=False)

    def meets(self, lower: list[Fraction], upper: list[Fraction]) -> bool:
        """True when the box certainly holds a state of ``P_c``."""
        return self._meets(lower, upper, inner=True)


def _components(n: int, edges: list[tuple[int, int]]) -> list[int]:
    """The root (smallest agent) of every agent's component."""
    root = list(range(n))

    def find(a: int) -> int:
        while root[a] != a:
            root[a] = root[root[a]]
            a = root[a]
        return a

    for i, j in edges:
        a, b = find(i), find(j)
        root[max(a, b)] = min(a, b)
    return [find(a) for a in range(n)]


def region_of(system: ProofSystem, scale: Fraction) -> Region:
    """``P_c`` of the design of ``system`` for ``c = scale`` (``0 < c < 1``, as the falsifier's)."""
    if not 0 < scale < 1:
        raise InputError(f"--region must be in (0, 1), got {scale}")
    n, d = system.agents, system.dimension
    g = system.graph_at(Fraction(0))
    edges: list[tuple[int, int]] = []
    for i, j in zip(g.loop_arb.tail, g.loop_arb.head, strict=True):
        edges.append((min(i, j), max(i, j)))
    all_y = [_at_zero(f) for f in system.funnels_y]
    all_z = [_at_zero(f) for f in system.funnels_z]
    rho_y = [all_y[system.codes_y[e]] for e in g.index]
    rho_z = [all_z[system.codes_z[e]] for e in g.index]
    comp = _components(n, edges)
    first = comp[0]
    parts = []
    for part, (ends, spread) in enumerate(((rho_y, all_y), (rho_z, all_z))):
        top_lo = max([Fraction(1), *(lo for lo, _ in spread)])
        top_hi = max([Fraction(1), *(hi for _, hi in spread)])
        roots = tuple((r, Fraction(0) if r == first else top_hi, Fraction(0) if r == first else top_lo)
                      for r in sorted(set(comp)))
        for k in range(d):
            parts.append(_Part(tuple(part * n * d + a * d + k for a in range(n)), tuple(edges),
                               tuple(scale * hi for _, hi in ends), tuple(scale * lo for lo, _ in ends), roots))
    return Region(scale, n, tuple(parts))
