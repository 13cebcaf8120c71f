"""Graph forms of a design: an edge list, a generator (``{"ring": N}`` …) or an edge-list file.

Every form resolves to one int64 array of shape (M, 2) (1-based nodes, as written); generators
are vectorized numpy, so a 10⁶-agent ring costs milliseconds and no Python object per edge (see
docs/design-format.md, 'Graphs').
"""

from __future__ import annotations

import math
from collections.abc import Collection
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

from pydantic import Discriminator, Field, StrictInt, Tag

from .._errors import InputError, Problem, key_path
from .._limits import MAX_AGENTS, MAX_EDGES, MAX_PROBLEMS
from .._numbers import format_exact
from ._datafiles import load_npy, parse_csv_numbers, read_data_file, resolve_data_file
from ._fields import Exact, StrictModel

if TYPE_CHECKING:
    import numpy as np

__all__ = ["GraphSpec", "edge_array", "edge_problems", "first_occurrences", "union_keys"]

Nodes = Annotated[StrictInt, Field(ge=1, le=MAX_AGENTS)]
Edge = Annotated[list[StrictInt], Field(min_length=2, max_length=2)]
"""Problems listed per graph (the rest are counted)."""


class _Form(StrictModel):
    def nodes(self) -> int:
        """The largest node the form uses (nodes are 1 .. nodes())."""
        raise NotImplementedError

    def expected_edges(self) -> float:
        raise NotImplementedError

    def generate(self) -> np.ndarray:
        raise NotImplementedError


class RingGraph(_Form):
    """Nodes 1..N in a cycle: [1, 2], [2, 3], …, [N, 1] (N ≥ 3)."""

    ring: Annotated[StrictInt, Field(ge=3, le=MAX_AGENTS)]

    def nodes(self) -> int:
        return self.ring

    def expected_edges(self) -> float:
        return self.ring

    def generate(self) -> np.ndarray:
        import numpy as np

        k = np.arange(1, self.ring + 1, dtype=np.int64)
        return np.stack([k, k % self.ring + 1], axis=1)


class PathGraph(_Form):
    """[1, 2], [2, 3], …, [N−1, N]."""

    path: Annotated[StrictInt, Field(ge=2, le=MAX_AGENTS)]

    def nodes(self) -> int:
        return self.path

    def expected_edges(self) -> float:
        return self.path - 1

    def generate(self) -> np.ndarray:
        import numpy as np

        k = np.arange(1, self.path, dtype=np.int64)
        return np.stack([k, k + 1], axis=1)


class StarGraph(_Form):
    """Node 1 joined to each of 2..N."""

    star: Annotated[StrictInt, Field(ge=2, le=MAX_AGENTS)]

    def nodes(self) -> int:
        return self.star

    def expected_edges(self) -> float:
        return self.star - 1

    def generate(self) -> np.ndarray:
        import numpy as np

        k = np.arange(2, self.star + 1, dtype=np.int64)
        return np.stack([np.ones_like(k), k], axis=1)


def _pairs_of(index: np.ndarray, n: int) -> np.ndarray:
    """Pair ``[i, j]`` (1 ≤ i < j ≤ n) of each row-major index into the upper triangle."""
    import numpy as np

    index = index.astype(np.int64)
    # row i (0-based) starts at s(i) = i·n − i(i+1)/2; invert with a float root, then correct
    b = 2 * n - 1
    i = np.floor((b - np.sqrt(np.maximum(b * b - 8.0 * index, 0.0))) / 2).astype(np.int64)
    for _ in range(2):
        start = i * n - i * (i + 1) // 2
        i = np.where(start > index, i - 1, i)
        nxt = (i + 1) * n - (i + 1) * (i + 2) // 2
        i = np.where(nxt <= index, i + 1, i)
    start = i * n - i * (i + 1) // 2
    j = index - start + i + 1
    return np.stack([i + 1, j + 1], axis=1)


class CompleteGraph(_Form):
    """Every pair of 1..N."""

    complete: Annotated[StrictInt, Field(ge=2, le=MAX_AGENTS)]

    def nodes(self) -> int:
        return self.complete

    def expected_edges(self) -> float:
        return self.complete * (self.complete - 1) / 2

    def generate(self) -> np.ndarray:
        import numpy as np

        n = self.complete
        return _pairs_of(np.arange(n * (n - 1) // 2, dtype=np.int64), n)


class GridGraph(_Form):
    """A rows × columns lattice, nodes numbered row by row (node r·columns + c + 1)."""

    grid: Annotated[list[Annotated[StrictInt, Field(ge=1, le=MAX_AGENTS)]], Field(min_length=2, max_length=2)]

    def nodes(self) -> int:
        return self.grid[0] * self.grid[1]

    def expected_edges(self) -> float:
        r, c = self.grid
        return r * (c - 1) + c * (r - 1)

    def generate(self) -> np.ndarray:
        import numpy as np

        r, c = self.grid
        node = np.arange(1, r * c + 1, dtype=np.int64).reshape(r, c)
        across = np.stack([node[:, :-1].ravel(), node[:, 1:].ravel()], axis=1)
        down = np.stack([node[:-1, :].ravel(), node[1:, :].ravel()], axis=1)
        return np.concatenate([across, down])


class CirculantGraph(_Form):
    """Node k joined to k + o (mod N) for each offset o (1 ≤ o ≤ N/2): 2·len(offsets)-regular
    (an offset N/2 adds one edge per opposite pair)."""

    circulant: Annotated[StrictInt, Field(ge=3, le=MAX_AGENTS)]
    offsets: Annotated[list[Annotated[StrictInt, Field(ge=1)]], Field(min_length=1, max_length=1000)]

    def nodes(self) -> int:
        return self.circulant

    def expected_edges(self) -> float:
        return self.circulant * len(self.offsets)

    def generate(self) -> np.ndarray:
        import numpy as np

        n = self.circulant
        bad = [o for o in self.offsets if 2 * o > n]
        if bad or len(set(self.offsets)) != len(self.offsets):
            raise InputError(Problem("offsets", f"offsets must be distinct and ≤ {n // 2} (N/2)"))
        parts = []
        k = np.arange(n, dtype=np.int64)
        for o in self.offsets:
            base = k[: n // 2] if 2 * o == n else k
            parts.append(np.stack([base + 1, (base + o) % n + 1], axis=1))
        return np.concatenate(parts)


Seed = Annotated[StrictInt, Field(ge=0, le=2**63 - 1)]


class ErdosRenyiGraph(_Form):
    """G(N, p): each pair of 1..N independently with probability ``p`` (numpy's PCG64 with ``seed``)."""

    erdos_renyi: Annotated[StrictInt, Field(ge=2, le=MAX_AGENTS)]
    p: Exact
    seed: Seed = 0

    def _p(self) -> float:
        if not 0 <= self.p <= 1:
            raise InputError(Problem("p", f"must be in [0, 1], got {format_exact(self.p)}"))
        return float(self.p)

    def nodes(self) -> int:
        return self.erdos_renyi

    def expected_edges(self) -> float:
        n = self.erdos_renyi
        return self._p() * n * (n - 1) / 2

    def generate(self) -> np.ndarray:
        import numpy as np

        n = self.erdos_renyi
        pairs = n * (n - 1) // 2
        rng = np.random.default_rng(self.seed)
        count = int(rng.binomial(pairs, self._p()))
        chosen = np.sort(rng.choice(pairs, size=count, replace=False))
        return _pairs_of(chosen, n)


class RandomGeometricGraph(_Form):
    """N points uniform in the unit square (numpy's PCG64 with ``seed``), joined when their
    distance is at most ``radius``."""

    random_geometric: Annotated[StrictInt, Field(ge=2, le=MAX_AGENTS)]
    radius: Exact
    seed: Seed = 0

    def _radius(self) -> float:
        if not 0 < self.radius <= 2:
            raise InputError(Problem("radius", f"must be in (0, 2], got {format_exact(self.radius)}"))
        return float(self.radius)

    def nodes(self) -> int:
        return self.random_geometric

    def expected_edges(self) -> float:
        n = self.random_geometric
        return min(math.pi * self._radius() ** 2, 1.0) * n * (n - 1) / 2

    def generate(self) -> np.ndarray:
        import numpy as np
        from scipy.spatial import cKDTree

        points = np.random.default_rng(self.seed).random((self.random_geometric, 2))
        pairs = cKDTree(points).query_pairs(self._radius(), output_type="ndarray")
        pairs = np.sort(pairs.astype(np.int64), axis=1) + 1
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


class EdgeFile(_Form):
    """An edge list in a file next to the design: ``.csv`` (two node numbers a row) or ``.npy``
    (an integer array of shape (M, 2))."""

    file: Annotated[str, Field(max_length=1000)]


_FORMS: dict[str, type[_Form]] = {
    "ring": RingGraph, "path": PathGraph, "star": StarGraph, "complete": CompleteGraph,
    "grid": GridGraph, "circulant": CirculantGraph, "erdos_renyi": ErdosRenyiGraph,
    "random_geometric": RandomGeometricGraph, "file": EdgeFile,
}


def _graph_tag(value: Any) -> str | None:
    if isinstance(value, list):
        return "edges"
    if isinstance(value, dict):
        return next((key for key in _FORMS if key in value), None)
    for key, cls in _FORMS.items():
        if isinstance(value, cls):
            return key
    return None


GraphSpec = Annotated[
    Annotated[list[Edge], Tag("edges")]
    | Annotated[RingGraph, Tag("ring")] | Annotated[PathGraph, Tag("path")]
    | Annotated[StarGraph, Tag("star")] | Annotated[CompleteGraph, Tag("complete")]
    | Annotated[GridGraph, Tag("grid")] | Annotated[CirculantGraph, Tag("circulant")]
    | Annotated[ErdosRenyiGraph, Tag("erdos_renyi")]
    | Annotated[RandomGeometricGraph, Tag("random_geometric")]
    | Annotated[EdgeFile, Tag("file")],
    Discriminator(
        _graph_tag,
        custom_error_type="graph",
        custom_error_message=(
            "expected a list of edges [[i, j], ...], a generator ({\"ring\": N}, path, star, complete, "
            "grid, circulant, erdos_renyi, random_geometric) or {\"file\": \"edges.csv\"}"
        ),
    ),
]
"""One graph of a design, in any of its forms."""

GRAPH_TAGS = frozenset({"edges", *_FORMS})


def _read_edge_file(spec: EdgeFile, base_dir: Path | None, path: str) -> np.ndarray:
    import numpy as np

    where = f"{path}.file"
    real = resolve_data_file(spec.file, base_dir, where)
    raw = read_data_file(real, where)
    if real.suffix.lower() == ".npy":
        array = load_npy(raw, where)
        if array.dtype.kind not in "iu" or array.ndim != 2 or array.shape[1] != 2:
            raise InputError(Problem(where, f"expected an integer array of shape (M, 2), got "
                                            f"{array.dtype} {array.shape}"))
        if array.size and (array.max() > MAX_AGENTS or array.min() < 0):
            raise InputError(Problem(where, f"node numbers must be in 1..{MAX_AGENTS}"))
        return array.astype(np.int64)
    values, rows = parse_csv_numbers(raw, where, integers=True)
    if rows and values.size != 2 * rows:
        raise InputError(Problem(where, "each row must hold two node numbers 'i,j'"))
    return values.reshape(-1, 2)


def edge_array(spec: Any, base_dir: Path | None, path: str) -> np.ndarray:
    """The (M, 2) int64 edges of one graph form (refusing more than MAX_EDGES before building)."""
    import numpy as np

    if isinstance(spec, list):
        try:
            return np.asarray(spec, dtype=np.int64).reshape(-1, 2)
        except OverflowError:  # a node number beyond int64: outside 1..agents in any case
            k, node = next((k, node) for k, edge in enumerate(spec) for node in edge if not -2**63 <= node < 2**63)
            shown = str(node) if len(str(node)) <= 24 else f"{str(node)[:20]}… ({len(str(node))} digits)"
            raise InputError(Problem(f"{path}[{k}]", f"node {shown} is outside 1..agents")) from None
    if isinstance(spec, EdgeFile):
        return _read_edge_file(spec, base_dir, path)
    try:
        expected = spec.expected_edges()
        if expected > MAX_EDGES:
            raise InputError(Problem(path, f"would have about {expected:.3g} edges, over the limit of {MAX_EDGES}"))
        array: np.ndarray = spec.generate()
    except InputError as exc:
        raise InputError([Problem(f"{path}.{p.path}" if p.path != path else p.path, p.message)
                          for p in exc.problems]) from None
    except ValueError as exc:
        raise InputError(Problem(path, str(exc))) from None
    return array


def union_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Key ``lo·(n+1) + hi`` of each edge (the same for [i, j] and [j, i])."""
    import numpy as np

    lo = np.minimum(edges[:, 0], edges[:, 1])
    hi = np.maximum(edges[:, 0], edges[:, 1])
    out: np.ndarray = lo * (n + 1) + hi
    return out


def pair_key(pair: Collection[int], n: int) -> int:
    """The key of :func:`union_keys` for one unordered pair of agents."""
    lo, hi = sorted(pair)
    key: int = lo * (n + 1) + hi
    return key


def first_occurrences(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For int64 ``keys`` (≥ 0): the index of each distinct key's first occurrence, in order of
    appearance; for every key its distinct key's rank in that order; and for every key the index
    of its first occurrence. Sorts ``key·len + index`` (plain numpy sorts are fast; ``np.unique``
    on 10⁶ keys takes seconds)."""
    import numpy as np

    m = len(keys)
    if m == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    composite = keys.astype(np.int64) * m + np.arange(m, dtype=np.int64)
    composite.sort()
    key, index = np.divmod(composite, m)
    new = np.concatenate([[True], key[1:] != key[:-1]])
    group = np.cumsum(new) - 1
    first = index[new]
    order = np.argsort(first)
    rank = np.empty(len(first), dtype=np.int64)
    rank[order] = np.arange(len(first))
    inverse = np.empty(m, dtype=np.int64)
    inverse[index] = rank[group]
    first_of = np.empty(m, dtype=np.int64)
    first_of[index] = first[group]
    return first[order], inverse, first_of


def edge_problems(name: str, edges: np.ndarray, n: int, listed: bool) -> list[Problem]:
    """Nodes outside 1..n, self-loops, duplicate edges — vectorized, at most MAX_PROBLEMS listed.

    ``listed``: the graph was written as a JSON list (paths name the entry, ``graphs.G[k]``);
    otherwise rows are counted from 1 in the message."""
    import numpy as np

    out_of_range = np.any((edges < 1) | (edges > n), axis=1)
    loops = ~out_of_range & (edges[:, 0] == edges[:, 1])
    valid = ~(out_of_range | loops)
    first_of = np.full(len(edges), -1, dtype=np.int64)
    idx = np.flatnonzero(valid)
    first_of[idx] = idx[first_occurrences(union_keys(edges[idx], n))[2]]
    dup = valid & (first_of != np.arange(len(edges)))
    bad = np.flatnonzero(out_of_range | loops | dup)
    problems: list[Problem] = []
    for k in bad[:MAX_PROBLEMS].tolist():
        i, j = int(edges[k, 0]), int(edges[k, 1])
        path = key_path("graphs", name)
        where, label = (f"{path}[{k}]", "") if listed else (path, f"row {k + 1}: ")
        if out_of_range[k]:
            node = i if not 1 <= i <= n else j
            problems.append(Problem(where, f"{label}node {node} is outside 1..{n}"))
        elif loops[k]:
            problems.append(Problem(where, f"{label}self-loop [{i}, {j}] is not allowed"))
        else:
            first = int(first_of[k])
            same = f"{key_path('graphs', name)}[{first}]" if listed else f"row {first + 1}"
            problems.append(Problem(where, f"{label}duplicate edge [{i}, {j}] (same as {same})"))
    if len(bad) > MAX_PROBLEMS:
        problems.append(Problem(key_path("graphs", name), f"{len(bad) - MAX_PROBLEMS} more invalid edges"))
    return problems
