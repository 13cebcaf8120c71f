"""Compact graph forms (generators, edge-list files), initial-state files and their confinement."""

from __future__ import annotations

import copy
import json
import os
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ppc_verify import InputError
from ppc_verify.design import Design, design_from_data, first_occurrences, load_design
from ppc_verify.theorem import joint_connectivity

from .conftest import EXAMPLE

BASE: dict[str, Any] = json.loads(EXAMPLE.read_text())


def data(agents: int, graphs: dict[str, Any], **more: Any) -> dict[str, Any]:
    out = copy.deepcopy(BASE)
    out.update(agents=agents, graphs=graphs, switching={"sequence": list(graphs), "dwell_time": 1})
    out["performance"].pop("edges", None)
    out.pop("initial_state")
    out.update(more)
    return out


def edges_of(form: Any, agents: int = 12) -> list[list[int]]:
    return design_from_data(data(agents, {"G": form})).graph_edges("G").tolist()


def problems(payload: dict[str, Any], base_dir: Path | None = None) -> list[str]:
    with pytest.raises(InputError) as info:
        design_from_data(payload, base_dir=base_dir)
    return [str(p) for p in info.value.problems]


# --- generators ----------------------------------------------------------------------------------


def test_generators_by_hand() -> None:
    assert edges_of({"ring": 4}) == [[1, 2], [2, 3], [3, 4], [4, 1]]
    assert edges_of({"path": 3}) == [[1, 2], [2, 3]]
    assert edges_of({"star": 4}) == [[1, 2], [1, 3], [1, 4]]
    assert edges_of({"complete": 4}) == [[1, 2], [1, 3], [1, 4], [2, 3], [2, 4], [3, 4]]
    # 2 x 3 grid, row by row: 1 2 3 / 4 5 6
    assert edges_of({"grid": [2, 3]}) == [[1, 2], [2, 3], [4, 5], [5, 6], [1, 4], [2, 5], [3, 6]]
    # offsets 1 and N/2 = 3 on 6 nodes: the ring plus the three diameters (3-regular)
    assert edges_of({"circulant": 6, "offsets": [1, 3]}) == [
        [1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 1], [1, 4], [2, 5], [3, 6]]


@pytest.mark.parametrize("n", [2, 3, 7, 50, 301])
def test_pair_index_matches_triu(n: int) -> None:
    """The complete graph, generated from the pair index, is numpy's upper triangle in order."""
    i, j = np.triu_indices(n, k=1)
    got = np.array(edges_of({"complete": n}, agents=n))
    assert (got[:, 0] == i + 1).all() and (got[:, 1] == j + 1).all()


def test_circulant_is_regular_and_matches_its_definition() -> None:
    edges = edges_of({"circulant": 12, "offsets": [1, 2, 5]})
    degree = np.bincount(np.array(edges).ravel(), minlength=13)[1:]
    assert (degree == 6).all()
    ours = {frozenset(e) for e in edges}
    by_definition = {frozenset((a + 1, b + 1)) for a in range(12) for b in range(12)
                     if min((a - b) % 12, (b - a) % 12) in (1, 2, 5)}
    assert ours == by_definition and len(ours) == len(edges)


def test_random_generators_are_seeded_and_correct() -> None:
    n = 40
    er = {"erdos_renyi": n, "p": "1/4", "seed": 3}
    assert edges_of(er, n) == edges_of(er, n)
    assert edges_of(er, n) != edges_of({**er, "seed": 4}, n)
    assert edges_of({"erdos_renyi": n, "p": 0}, n) == []
    assert edges_of({"erdos_renyi": 9, "p": 1}, 9) == edges_of({"complete": 9}, 9)
    edges = edges_of(er, n)
    assert len({frozenset(e) for e in edges}) == len(edges) and all(a < b for a, b in edges)
    # random geometric: brute-force distances over the same seeded points
    radius = Fraction(1, 4)
    points = np.random.default_rng(5).random((n, 2))
    dist = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    i, j = np.nonzero(np.triu(dist <= float(radius), k=1))
    expected = sorted([int(a) + 1, int(b) + 1] for a, b in zip(i, j, strict=True))
    assert edges_of({"random_geometric": n, "radius": "1/4", "seed": 5}, n) == expected


def test_generator_problems_have_paths() -> None:
    assert problems(data(5, {"G": {"ring": 6}})) == [
        "graphs.G: the generated graph has 6 nodes, more than agents = 5"]
    assert "graphs.G" in problems(data(10, {"G": {"ring": 2}}))[0]
    assert problems(data(10, {"G": {"erdos_renyi": 10, "p": 2}})) == ["graphs.G.p: must be in [0, 1], got 2"]
    assert problems(data(10, {"G": {"circulant": 10, "offsets": [1, 6]}}))[0].startswith("graphs.G.offsets:")
    # refused before anything is built: 5·10^11 edges
    big = problems(data(10**6, {"G": {"complete": 10**6}}))
    assert big == ["graphs.G: would have about 5e+11 edges, over the limit of 5000000"]
    assert "unknown key" in problems(data(10, {"G": {"ring": 10, "rings": 3}}))[0]
    assert problems(data(10, {"G": {"tree": 10}}))[0].startswith("graphs.G: expected a list of edges")


def test_generated_graphs_drive_topology() -> None:
    # two paths whose union is a ring: each disconnected-free path is connected already
    d = design_from_data(data(30, {"A": {"path": 30}, "B": {"ring": 30}}))
    assert joint_connectivity(d).holds
    # the even and odd matchings of a ring: neither is connected, their union is
    n = 30
    even = [[k, k + 1] for k in range(1, n, 2)]
    odd = [[k, k % n + 1] for k in range(2, n + 1, 2)]
    d = design_from_data(data(n, {"E": even, "O": odd}))
    a2 = joint_connectivity(d)
    assert a2.holds and a2.nu == 2


def _connected_by_search(n: int, edges: list[list[int]]) -> bool:
    neighbours: dict[int, set[int]] = {k: set() for k in range(1, n + 1)}
    for a, b in edges:
        neighbours[a].add(b)
        neighbours[b].add(a)
    seen, todo = {1}, [1]
    while todo:
        for nxt in neighbours[todo.pop()] - seen:
            seen.add(nxt)
            todo.append(nxt)
    return len(seen) == n


def test_components_agree_with_a_graph_search() -> None:
    rng = np.random.default_rng(0)
    for trial in range(20):
        n = int(rng.integers(2, 40))
        graphs = {f"G{k}": {"erdos_renyi": n, "p": float(rng.uniform(0, 0.15)), "seed": trial * 10 + k}
                  for k in range(3)}
        d = design_from_data(data(n, graphs))
        union = [e for name in graphs for e in d.graph_edges(name).tolist()]
        assert joint_connectivity(d).holds == _connected_by_search(n, union)


def test_first_occurrences_law() -> None:
    keys = np.random.default_rng(1).integers(0, 30, size=200)
    first, rank, first_of = first_occurrences(keys)
    seen: dict[int, int] = {}
    for k, key in enumerate(keys.tolist()):
        seen.setdefault(key, k)
    assert first.tolist() == list(seen.values())
    assert [first[r] for r in rank] == [seen[k] for k in keys.tolist()] == first_of.tolist()


def test_invalid_listed_edges_keep_their_paths() -> None:
    got = problems(data(4, {"G": [[1, 2], [2, 1], [3, 3], [1, 9]]}))
    assert got == [
        "graphs.G[1]: duplicate edge [2, 1] (same as graphs.G[0])",
        "graphs.G[2]: self-loop [3, 3] is not allowed",
        "graphs.G[3]: node 9 is outside 1..4",
    ]


# --- edge-list files ------------------------------------------------------------------------------


def write_design(folder: Path, payload: dict[str, Any]) -> Path:
    path = folder / "design.json"
    path.write_text(json.dumps(payload))
    return path


def test_csv_and_npy_edge_files(tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("# ring of 4\n1,2\n2, 3\n3 4\n\n4,1  # closing edge\n")
    np.save(tmp_path / "b.npy", np.array([[1, 3], [2, 4]], dtype=np.int32))
    d = load_design(write_design(tmp_path, data(4, {"A": {"file": "a.csv"}, "B": {"file": "b.npy"}})))
    assert d.graph_edges("A").tolist() == [[1, 2], [2, 3], [3, 4], [4, 1]]
    assert d.graph_edges("B").tolist() == [[1, 3], [2, 4]]
    assert json.loads(d.model_dump_json(by_alias=True))["graphs"]["A"] == {"file": "a.csv"}


@pytest.mark.parametrize(("content", "message"), [
    ("1,2\n2,x\n", "unexpected character 'x'"),
    ("1,2\n2,3,4\n", "data row 2 has 3 fields"),
    ("1.0,2\n", "whole numbers"),
    ("1,2\n2,5\n", "graphs.G: row 2: node 5 is outside 1..4"),
    ("1,2\n2,1\n", "row 2: duplicate edge [2, 1] (same as row 1)"),
    ("1_0,2\n", "unexpected character '_'"),
])
def test_bad_csv_edge_files(tmp_path: Path, content: str, message: str) -> None:
    (tmp_path / "e.csv").write_text(content)
    got = problems(data(4, {"G": {"file": "e.csv"}}), tmp_path)
    assert any(message in p for p in got), got


def test_bad_npy_edge_files(tmp_path: Path) -> None:
    np.save(tmp_path / "f.npy", np.array([[1.0, 2.0]]))
    np.save(tmp_path / "s.npy", np.array([1, 2, 3]))
    np.save(tmp_path / "o.npy", np.array([[1, 2]], dtype=object), allow_pickle=True)
    (tmp_path / "junk.npy").write_bytes(b"not an array")
    for name in ("f.npy", "s.npy", "o.npy", "junk.npy"):
        got = problems(data(4, {"G": {"file": name}}), tmp_path)
        assert got[0].startswith("graphs.G.file:"), got


@pytest.mark.parametrize("name", [
    "/etc/passwd.csv", "../outside.csv", "sub/../../outside.csv", "..", "a\\b.csv", "C:edges.csv",
    "edges.txt", "", "missing.csv",
])
def test_file_references_cannot_escape(tmp_path: Path, name: str) -> None:
    inner = tmp_path / "inner"
    (inner / "sub").mkdir(parents=True)
    (tmp_path / "outside.csv").write_text("1,2\n")
    got = problems(data(4, {"G": {"file": name}}), inner)
    assert len(got) == 1 and got[0].startswith("graphs.G.file:"), got


def test_symlinks_out_are_refused_and_in_are_allowed(tmp_path: Path) -> None:
    inner = tmp_path / "inner"
    inner.mkdir()
    (tmp_path / "secret.csv").write_text("1,2\n")
    (inner / "real.csv").write_text("1,2\n")
    os.symlink(tmp_path / "secret.csv", inner / "out.csv")
    os.symlink(tmp_path, inner / "up")
    os.symlink(inner / "real.csv", inner / "alias.csv")
    for name in ("out.csv", "up/secret.csv"):
        assert "outside the design file's directory" in problems(data(4, {"G": {"file": name}}), inner)[0]
    assert load_design(write_design(inner, data(4, {"G": {"file": "alias.csv"}}))).graph_edges("G").tolist() == [
        [1, 2]]


def test_special_files_and_sizes_are_refused(tmp_path: Path) -> None:
    (tmp_path / "dir.csv").mkdir()
    os.mkfifo(tmp_path / "pipe.csv")  # must not block
    for name in ("dir.csv", "pipe.csv"):
        assert "not a regular file" in problems(data(4, {"G": {"file": name}}), tmp_path)[0]
    from ppc_verify.design import read_data_file

    (tmp_path / "big.csv").write_text("1,2\n" * 100)
    with pytest.raises(InputError, match="over the limit of 50"):
        read_data_file(tmp_path / "big.csv", "graphs.G.file", max_bytes=50)


def test_files_need_the_design_directory() -> None:
    got = problems(data(4, {"G": {"file": "edges.csv"}}))
    assert got == ["graphs.G.file: a file reference needs the design file's directory (use load_design)"]


# --- initial states ---------------------------------------------------------------------------------


def test_initial_state_files(tmp_path: Path) -> None:
    x = np.array([-0.5, 1, 2.5, 1.5, 2])
    np.save(tmp_path / "x.npy", x)
    (tmp_path / "v.csv").write_text("1.5\n-0.5\n-2.5\n-3\n-2\n")
    payload = copy.deepcopy(BASE)
    payload["initial_state"] = {"x": {"file": "x.npy"}, "v": {"file": "v.csv"}}
    from_files = load_design(write_design(tmp_path, payload))
    listed = Design.model_validate(BASE)
    a, b = from_files.initial_values(), listed.initial_values()
    assert a is not None and b is not None
    assert (a.x == b.x).all() and (a.v == b.v).all()
    assert a.exact_v(1, 0) == Fraction(-1, 2) and a.exact_x(0, 0) == Fraction(-1, 2)
    (tmp_path / "short.csv").write_text("1\n2\n")
    payload["initial_state"]["v"] = {"file": "short.csv"}
    assert problems(payload, tmp_path) == ["initial_state.v.file: expected 5 rows of 1 numbers, got 2 rows (2 numbers)"]
    (tmp_path / "nan.csv").write_text("nan\n1\n1\n1\n1\n")
    payload["initial_state"]["v"] = {"file": "nan.csv"}
    assert "unexpected character 'n'" in problems(payload, tmp_path)[0]


def test_sampled_initial_state_is_inside_and_reproducible() -> None:
    payload = copy.deepcopy(BASE)
    payload["initial_state"] = {"sample": {"seed": 4}}
    d = Design.model_validate(payload)
    values = d.initial_values()
    assert values is not None and values is d.initial_values()  # drawn once
    again = Design.model_validate(payload).initial_values()
    assert again is not None and (again.x == values.x).all()
    from ppc_verify.theorem import assumption3_initial

    a3 = assumption3_initial(d)
    assert a3.holds and a3.max_abs_yhat is not None and a3.max_abs_yhat < 0.95


def test_assumption3_decided_exactly_from_decimal_text(tmp_path: Path) -> None:
    # 4.99999999999999999999 rounds to the float 5.0 = rho_y(0): only the exact route says inside
    from ppc_verify.theorem import assumption3_initial

    payload = copy.deepcopy(BASE)
    payload["performance"]["z"] = payload["performance"]["y"]
    for text, inside in (("4.99999999999999999999", True), ("5", False), ("5.00000000000000000001", False)):
        (tmp_path / "x.csv").write_text(f"0\n{text}\n0\n0\n0\n")
        (tmp_path / "v.csv").write_text("0\n0\n0\n0\n0\n")
        payload["initial_state"] = {"x": {"file": "x.csv"}, "v": {"file": "v.csv"}}
        a3 = assumption3_initial(load_design(write_design(tmp_path, payload)))
        assert a3.holds is inside, (text, a3)
        payload["initial_state"] = {"x": [0, text, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
        assert assumption3_initial(Design.model_validate(payload)).holds is inside


def test_fast_assumption3_agrees_with_fractions() -> None:
    """The float-with-error-bound route against a plain Fraction evaluation, near the boundary."""
    from ppc_verify.design import PerformanceFunction, state_from_rows
    from ppc_verify.theorem import assumption3_at_zero

    rng = np.random.default_rng(7)
    d = Design.model_validate(BASE)
    funcs = [PerformanceFunction(d.performance.y, "performance.y")]  # rho(0) = 5
    n = 400
    eps = [Fraction(int(k), 10**int(p)) for k, p in zip(rng.integers(-3, 4, n), rng.integers(10, 25, n), strict=True)]
    rows = [(Fraction(0),)] + [(Fraction(5) + e,) for e in eps[1:]]
    edges = np.array([[1, k] for k in range(2, n + 1)])
    values, exact = state_from_rows(rows, 1)
    decision = assumption3_at_zero(edges, values, exact, True, funcs, np.zeros(len(edges), dtype=np.intp))
    expected = [abs(rows[k - 1][0]) < 5 for k in range(2, n + 1)]
    assert decision.inside[:, 0].tolist() == [int(e) for e in expected]
    assert decision.exact_checks > 0


def test_a_hundred_thousand_agent_ring_is_prepared_quickly(tmp_path: Path) -> None:
    from ppc_verify.theorem import assumption3_initial

    n = 100_000
    payload = data(n, {"G": {"ring": n}}, initial_state={"sample": {"seed": 1}})
    path = write_design(tmp_path, payload)
    assert path.stat().st_size < 1000
    d = load_design(path)
    assert joint_connectivity(d).holds
    a3 = assumption3_initial(d)
    assert a3.holds


def test_union_switches_from_small_to_large_graphs() -> None:
    # a small graph (Python union-find), then one with more than 2000 edges (component labels)
    n = 120
    halves = [[k, k + 1] for k in range(1, 60)] + [[k, k + 1] for k in range(61, n)]
    d = design_from_data(data(n, {"A": halves, "B": {"complete": 70}, "C": [[60, 61]]}))
    assert joint_connectivity(d).holds
    d = design_from_data(data(n, {"A": halves, "B": {"complete": 59}}))
    assert not joint_connectivity(d).holds


@pytest.mark.parametrize("node", [10**30, -(10**30), 2**63])
def test_a_listed_node_beyond_int64_is_an_input_error(node: int) -> None:
    """Found by fuzzing: a node number that does not fit in int64 (once an OverflowError)."""
    data = json.loads(EXAMPLE.read_text())
    data["graphs"]["G2"] = [[node, 3], [4, 5]]
    with pytest.raises(InputError) as info:
        design_from_data(data)
    assert [p.path for p in info.value.problems] == ["graphs.G2[0]"]
    assert "is outside 1..agents" in info.value.problems[0].message
