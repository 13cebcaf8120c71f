"""Switching signals, dwell time and Assumption 2 on hand-worked cases. The greedy search of
joint connectivity is called through `ppc_verify.theorem.greedy_periodic`.
"""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from typing import Any

from ppc_verify.design import Design, reached_graphs, signal_of
from ppc_verify.theorem import (
    edge_arrays,
    edge_sets,
    greedy_periodic,
    is_connected,
    joint_connectivity,
    unused_graphs,
)

from .conftest import EXAMPLE

BASE: dict[str, Any] = json.loads(EXAMPLE.read_text())


def design(**changes: Any) -> Design:
    data = copy.deepcopy(BASE)
    data.update(changes)
    return Design.model_validate(data)


def test_reference_signal() -> None:
    d = design()
    signal = signal_of(d)
    assert signal.periodic and signal.period == Fraction(3, 10)
    assert signal.dwell_time == Fraction(1, 10)
    assert [signal.graph_at(Fraction(k, 20)) for k in range(8)] == [
        "G1", "G1", "G2", "G2", "G3", "G3", "G1", "G1"
    ]
    a2 = joint_connectivity(d)
    # one period (G1 ∪ G2 ∪ G3) is connected: nu = 3/10; G1 ∪ G2 is already connected: 1/5
    assert a2.holds and a2.nu == Fraction(3, 10) and a2.nu_shortest == Fraction(1, 5)


def test_connectivity() -> None:
    assert is_connected(1, set())
    assert not is_connected(2, set())
    assert is_connected(3, {frozenset((1, 2)), frozenset((2, 3))})
    assert not is_connected(4, {frozenset((1, 2)), frozenset((3, 4))})


def test_repeated_graph_merges_into_one_dwell_interval() -> None:
    d = design(switching={"sequence": ["G1", "G1", "G2", "G3"], "dwell_time": 0.1})
    signal = signal_of(d)
    assert [s.graph for s in signal.cycle] == ["G1", "G2", "G3"]
    assert signal.dwell_time == Fraction(1, 10)
    # wrap-around: G3 at the end runs on into G3 at the start of the next period
    d = design(switching={"sequence": ["G3", "G1", "G2", "G3"], "dwell_time": 0.1})
    assert signal_of(d).dwell_time == Fraction(1, 10)
    d = design(switching={"sequence": ["G3", "G1", "G1", "G2", "G2", "G3"], "dwell_time": 0.1})
    assert signal_of(d).dwell_time == Fraction(2, 10)


def test_schedule_with_period() -> None:
    d = design(switching={"schedule": [{"at": 0, "graph": "G1"}, {"at": 0.3, "graph": "G2"},
                                       {"at": 0.35, "graph": "G3"}], "period": 1})
    signal = signal_of(d)
    assert signal.period == 1
    assert signal.dwell_time == Fraction(1, 20)
    assert signal.switching_instants(Fraction(3, 2)) == [
        Fraction(3, 10), Fraction(7, 20), Fraction(1), Fraction(13, 10), Fraction(27, 20)
    ]
    assert joint_connectivity(d).nu == 1


def test_disconnected_union_fails() -> None:
    d = design(graphs={"G1": [[1, 2]], "G2": [[2, 3]], "G3": [[4, 5]]})
    a2 = joint_connectivity(d)
    assert not a2.holds and "not connected" in (a2.reason or "")


def test_non_repeating_tail() -> None:
    graphs = {**BASE["graphs"], "P": [[1, 2], [2, 3], [3, 4], [4, 5]]}
    d = design(graphs=graphs, switching={"sequence": ["G1", "P"], "dwell_time": 0.5, "repeat": False})
    a2 = joint_connectivity(d)
    # G1 alone is not connected: the run [0, 0.5) joins a piece of the tail of length tau
    assert a2.holds and a2.nu == 1
    d = design(switching={"sequence": ["G1", "G2", "G3"], "dwell_time": 0.1, "repeat": False})
    a2 = joint_connectivity(d)
    assert not a2.holds and "'G3' forever" in (a2.reason or "")


def test_static_connected_graph() -> None:
    d = design(graphs={"P": [[1, 2], [2, 3], [3, 4], [4, 5]]},
               switching={"sequence": ["P"], "dwell_time": 1})
    signal = signal_of(d)
    assert signal.dwell_time is None and signal.switching_instants(Fraction(10)) == []
    assert joint_connectivity(d).holds


def test_greedy_nu_with_transient() -> None:
    # A, B, C each 1 s: A∪B disconnected, A∪B∪C connected, C∪A connected.
    graphs = {"A": [[1, 2]], "B": [[3, 4]], "C": [[2, 3], [4, 5]]}
    d = design(graphs=graphs, switching={"sequence": ["A", "B", "C"], "dwell_time": 1})
    a2 = joint_connectivity(d)
    assert a2.holds and a2.nu == 3
    # runs from 0: [A B C] (3 s), then [A B C] again: shortest is 3
    assert a2.nu_shortest == 3


# a signal over G1, G2 whose union leaves 4, 5 apart; the declared but unused G3 would join them
UNUSED = {"graphs": {"G1": [[1, 2]], "G2": [[2, 3]], "G3": [[3, 4], [4, 5]]},
          "switching": {"sequence": ["G1", "G2"], "dwell_time": 0.1}}


def test_assumption2_uses_only_the_graphs_the_signal_reaches() -> None:
    d = design(**UNUSED)
    signal = signal_of(d)
    assert reached_graphs(signal) == ("G1", "G2") and unused_graphs(d, signal) == ["G3"]
    a2 = joint_connectivity(d, signal)
    # the union of every declared graph is connected; the signal's is not
    assert is_connected(5, set().union(*edge_sets(d).values()))
    assert not a2.holds and a2.nu is None
    assert a2.reason == "the union of the graphs of one period (G1, G2) is not connected"


def _edges(d: Design) -> Any:
    """The graphs' edges in the form joint_connectivity hands to the greedy runs."""
    return edge_arrays(d)


def test_greedy_runs_are_bounded_by_one_period() -> None:
    # the input on which an unbounded greedy loop never ended: a period that is not connected
    d = design(**UNUSED)
    assert greedy_periodic(5, _edges(d), signal_of(d)) is None
    # connected period A, B, C (1 s each): runs [A B C] from every start, at most one period
    d = design(graphs={"A": [[1, 2]], "B": [[3, 4]], "C": [[2, 3], [4, 5]]},
               switching={"sequence": ["A", "B", "C"], "dwell_time": 1})
    assert greedy_periodic(5, _edges(d), signal_of(d)) == 3


def test_schedule_reaches_each_scheduled_graph_in_order() -> None:
    d = design(switching={"schedule": [{"at": 0, "graph": "G3"}, {"at": 0.5, "graph": "G1"}],
                          "period": 1})
    signal = signal_of(d)
    assert reached_graphs(signal) == ("G3", "G1") and unused_graphs(d, signal) == ["G2"]


def test_a_cycle_does_not_count_as_joining_components() -> None:
    triangle = {frozenset((1, 2)), frozenset((2, 3)), frozenset((1, 3))}
    assert not is_connected(4, triangle)
    assert is_connected(4, triangle | {frozenset((3, 4))})
    d = design(graphs={"G1": [[1, 2], [2, 3], [3, 1]], "G2": [[4, 5]]},
               switching={"sequence": ["G1", "G2"], "dwell_time": 0.1})
    assert not joint_connectivity(d).holds
