"""Pins of Assumption 2's greedy ν for periodic signals whose greedy runs from t = 0 do not come
back to the first segment, and of the union of two large graphs (docs/theory.md, 'Assumption 2').
Every ν is worked out by hand beside its case: a greedy run starts where the last one ended and
is cut at the first segment after which its union is connected."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from ppc_verify.design import Design
from ppc_verify.theorem import joint_connectivity

Q = Fraction
GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}


def periodic(graphs: dict[str, Any], sequence: list[str], agents: int, dwell: str = "1/10") -> Design:
    return Design.model_validate({
        "schema_version": 1, "agents": agents, "graphs": graphs,
        "switching": {"sequence": sequence, "dwell_time": dwell, "repeat": True},
        "performance": {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
                        "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}},
        "gains": GAINS,
    })


def test_greedy_runs_that_never_return_to_the_first_segment() -> None:
    # 4 agents, τ = 1/10, the period P Q R S (no graph connected alone):
    #   P = {1-2, 3-4}, Q = {2-3, 2-4}, R = {1-4}, S = {2-4}
    # runs from t = 0: [P Q] (connected: 1-2, 2-3, 3-4) → 2 segments; then [R S P] (R ∪ S leaves 3
    # alone, P joins it) → 3; then [Q R] (Q leaves 1 alone, R joins it) → 2; then [S P] → 2; then
    # Q again, whose run is known: segments 0, 2, 1, 3, 1 … the first segment never comes back.
    # ν_shortest = 3 τ = 3/10 (R S P), ν = one period = 4 τ
    graphs = {"P": [[1, 2], [3, 4]], "Q": [[2, 3], [2, 4]], "R": [[1, 4]], "S": [[2, 4]]}
    a2 = joint_connectivity(periodic(graphs, ["P", "Q", "R", "S"], agents=4))
    assert a2.holds is True and a2.reason is None
    assert (a2.nu, a2.nu_shortest, a2.dwell_time) == (Q(4, 10), Q(3, 10), Q(1, 10))


def test_the_longest_greedy_run_is_the_one_from_t_zero() -> None:
    # 4 agents, the period A B C D: A = {2-4, 3-4}, B = {2-3}, C = {1-2, 3-4}, D = {1-2, 2-4}
    # runs from t = 0: [A B C] (A ∪ B leaves 1 alone, C joins it) → 3; [D A] (D leaves 3 alone) → 2;
    # [B C] → 2; then D again. ν_shortest = 3 τ (the run from segment 1 on would give only 2)
    graphs = {"A": [[2, 4], [3, 4]], "B": [[2, 3]], "C": [[1, 2], [3, 4]], "D": [[1, 2], [2, 4]]}
    a2 = joint_connectivity(periodic(graphs, ["A", "B", "C", "D"], agents=4, dwell="1"))
    assert (a2.holds, a2.nu, a2.nu_shortest) == (True, Q(4), Q(3))


def test_a_later_greedy_run_spans_the_whole_period() -> None:
    # 4 agents, the period E F G H: E = {2-3}, F = {2-4, 3-4}, G = {1-3, 2-3}, H = {2-4}
    # runs from t = 0: [E F G] (E ∪ F leaves 1 alone, G joins it) → 3; then [H E F G] (1 is alone
    # until G) → 4; then H again. ν_shortest = 4 τ, a whole period, the second run's
    graphs = {"E": [[2, 3]], "F": [[2, 4], [3, 4]], "G": [[1, 3], [2, 3]], "H": [[2, 4]]}
    a2 = joint_connectivity(periodic(graphs, ["E", "F", "G", "H"], agents=4, dwell="1"))
    assert (a2.holds, a2.nu, a2.nu_shortest) == (True, Q(4), Q(4))


def test_two_large_graphs_in_one_run() -> None:
    # 100 agents; L: every edge among agents 2..100 and M: every edge among 1..99 (4851 edges each,
    # beyond the small union-find): L leaves agent 1 alone, L ∪ M is connected; the run [L M]: ν = 2
    big_l = [[i, j] for i in range(2, 101) for j in range(i + 1, 101)]
    big_m = [[i, j] for i in range(1, 100) for j in range(i + 1, 100)]
    assert len(big_l) == len(big_m) == 4851
    a2 = joint_connectivity(periodic({"L": big_l, "M": big_m}, ["L", "M"], agents=100, dwell="1"))
    assert (a2.holds, a2.nu, a2.nu_shortest) == (True, Q(2), Q(2))
    # a third large graph after the two: N leaves agents 1 and 100 alone, [N L M]: L joins 100,
    # M joins 1; the runs are [N L M] (3), then [N L M] again: ν_shortest = 3 = ν
    big_n = [[i, j] for i in range(2, 100) for j in range(i + 1, 100)]
    a2 = joint_connectivity(periodic({"N": big_n, "L": big_l, "M": big_m}, ["N", "L", "M"], agents=100,
                                     dwell="1"))
    assert (a2.holds, a2.nu, a2.nu_shortest) == (True, Q(3), Q(3))


def test_a_large_graph_then_a_small_one() -> None:
    # 100 agents, the period [L S]: L (4851 edges, agent 1 alone) goes to the labels, then the one
    # edge S = {1-2} joins agent 1: one run of 2 segments, ν = 2 (the order [S L] is in
    # tests/test_pins_theorem_conditions.py)
    big_l = [[i, j] for i in range(2, 101) for j in range(i + 1, 101)]
    a2 = joint_connectivity(periodic({"L": big_l, "S": [[1, 2]]}, ["L", "S"], agents=100, dwell="1"))
    assert (a2.holds, a2.nu, a2.nu_shortest) == (True, Q(2), Q(2))


def test_more_agents_than_the_small_union_find() -> None:
    # 2100 agents (beyond 2000: the labels from the start), A: the path 1..1050, B: the path
    # 1050..2100 (each fewer than 2000 edges); neither is connected alone, the run [A B] is: ν = 2 τ
    a = [[i, i + 1] for i in range(1, 1050)]
    b = [[i, i + 1] for i in range(1050, 2100)]
    a2 = joint_connectivity(periodic({"A": a, "B": b}, ["A", "B"], agents=2100))
    assert (a2.holds, a2.nu, a2.nu_shortest, a2.dwell_time) == (True, Q(2, 10), Q(2, 10), Q(1, 10))
    # without B agent 2100 stays alone: a static A is not connected
    lone = joint_connectivity(periodic({"A": a, "B": b}, ["A"], agents=2100))
    assert lone.holds is False


def test_a_disconnected_union_keeps_the_dwell_time_and_names_the_graphs() -> None:
    # 4 agents, the period [P R] with P = {1-2}, R = {3-4}: {1, 2} and {3, 4} are never joined
    # (the graph that would join them is declared but not switched to)
    graphs = {"P": [[1, 2]], "R": [[3, 4]], "Unused": [[2, 3]]}
    a2 = joint_connectivity(periodic(graphs, ["P", "R"], agents=4, dwell="1/4"))
    assert (a2.holds, a2.nu, a2.nu_shortest, a2.dwell_time) == (False, None, None, Q(1, 4))
    assert a2.reason == "the union of the graphs of one period (P, R) is not connected"
