"""Pins of the conditions as data (`Term`, `Condition.posynomial`, `fold`, `Condition.linear`) and of
Assumption 2's ν for a signal that stops switching; answers derived by hand beside each."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import pytest

from ppc_verify.design import Design
from ppc_verify.theorem import HOLDS, THEOREM_1, Condition, ConditionSet, Term, fold, joint_connectivity, term

Q = Fraction
GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}


def test_a_term_is_a_monomial() -> None:
    t = term(2, "h6", ("phi", -1))
    assert t == Term(Q(2), (("h6", 1), ("phi", -1)))
    assert t.exponent("phi") == -1 and t.exponent("h6") == 1 and t.exponent("h1") == 0
    assert t.value({"h6": Q(3), "phi": Q(4)}) == Q(3, 2)  # 2 · 3 / 4
    assert t.without("phi") == Term(Q(2), (("h6", 1),))


def test_c1_as_a_posynomial() -> None:
    # 4 h1 h4 > |d|²  ⟺  |d|² / (4 h1 h4) < 1: one monomial (1/4) abs_d² h1⁻¹ h4⁻¹
    assert THEOREM_1["C1"].posynomial({}) == [Term(Q(1, 4), (("abs_d", 2), ("h1", -1), ("h4", -1)))]
    # a negative constant under an even power keeps its side (C1 with abs_d = −2 held constant)
    assert THEOREM_1["C1"].posynomial({"abs_d": Q(-2)}) == [
        Term(Q(1, 4), (("abs_d", 2), ("h1", -1), ("h4", -1)))]


def test_c2_with_a_negative_alpha_or_d() -> None:
    # ᾱ_y = −1/2 < 0 (odd power): −2 ᾱ_y h5 > 0 moves to the positive side, nothing is left
    # negative: C2 holds whatever the gains
    assert THEOREM_1["C2"].posynomial({"alpha_y": Q(-1, 2)}) is HOLDS
    # d = −3 < 0 and ᾱ_y = 1: d − 2 h5 < 0 always: no positive side
    assert THEOREM_1["C2"].posynomial({"alpha_y": Q(1), "d": Q(-3)}) is None
    # ᾱ_y = 0: the negative term is dropped: holds identically
    assert THEOREM_1["C2"].posynomial({"alpha_y": Q(0)}) is HOLDS


def test_a_negative_coefficient_changes_side() -> None:
    # h1 − (−1)·h2 = h1 + h2 > 0: both terms positive, nothing negative
    cond = Condition("X", "h1 + h2 > 0", "", positive=term(1, "h1"), negative=(term(-1, "h2"),))
    assert cond.posynomial({}) is HOLDS
    # h1 − 3 h2 > 0 ⟺ 3 h2 / h1 < 1
    cond = Condition("Y", "h1 - 3 h2 > 0", "", positive=term(1, "h1"), negative=(term(3, "h2"),))
    assert cond.posynomial({}) == [Term(Q(3), (("h2", 1), ("h1", -1)))]


def test_fold_multiplies_the_constants_magnitudes_in() -> None:
    # (1/4) abs_d² h1⁻¹ h4⁻¹ with h4 = −3 held: coefficient (1/4)·|−3|⁻¹ = 1/12; abs_d is d there
    t = Term(Q(1, 4), (("abs_d", 2), ("h1", -1), ("h4", -1)))
    assert fold(t, {"h4": Q(-3)}) == (Q(1, 12), (("d", 2), ("h1", -1)))
    assert fold(t, {}) == (Q(1, 4), (("d", 2), ("h1", -1), ("h4", -1)))


def test_with_condition_keeps_or_renames_the_set() -> None:
    extra = Condition("X", "h1 > 0", "", positive=term(1, "h1"))
    base = ConditionSet("A", ())
    assert base.with_condition(extra).name == "A" and base.with_condition(extra, "B").name == "B"
    assert base.with_condition(extra).ids == ("X",)


def test_linear_requires_alpha_to_the_first_power() -> None:
    square = Condition("X", "h1 - alpha_y^2 > 0", "", positive=term(1, "h1"), negative=(term(1, ("alpha_y", 2)),))
    with pytest.raises(AssertionError, match="exponent 1"):
        square.linear({n: Q(v) for n, v in {"h1": 1, "h2": 1, "h3": 2}.items()})


@pytest.mark.parametrize("cid", ["C1", "C2", "C3", "C4", "C5"])
def test_linear_is_the_slack_as_an_affine_function_of_alpha(cid: str) -> None:
    # law: slack(ᾱ) = Σ sign · term at the gains and ᾱ; linear gives (c, k) with slack = c − k ᾱ
    cond = THEOREM_1[cid]
    g = {n: Q(str(v)) for n, v in GAINS.items()}
    d = g["h3"] - g["h2"]
    constant, coefficient = cond.linear(g)
    for a in (Q(0), Q(1, 3), Q(7, 2)):
        values = {**g, "d": d, "abs_d": abs(d), "alpha_y": a, "alpha_z": a}
        assert constant - coefficient * a == sum(s * t.value(values) for s, t in cond.terms)


# --- Assumption 2 for a signal that stops switching -------------------------------------------


def _design(graphs: dict[str, Any], switching: dict[str, Any], agents: int = 3) -> Design:
    return Design.model_validate({
        "schema_version": 1, "agents": agents, "graphs": graphs, "switching": switching,
        "performance": {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
                        "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}},
        "gains": GAINS,
    })


PATHS = {"A": [[1, 2]], "B": [[2, 3]], "C": [[1, 2], [2, 3]]}


def test_a_disconnected_last_graph_fails_assumption2() -> None:
    d = _design(PATHS, {"sequence": ["C", "A"], "dwell_time": 1, "repeat": False})
    a2 = joint_connectivity(d)
    assert a2.holds is False and a2.nu is None and a2.nu_shortest is None and a2.dwell_time == 1
    assert a2.reason == ("the signal stays in graph 'A' forever from t = 1, and that graph is not connected, "
                         "so no later interval is jointly connected")


def test_nu_of_a_signal_that_stops_switching() -> None:
    # A B A B then C forever, τ = 1: greedy runs [0, 2) and [2, 4) (A ∪ B is connected), then the
    # connected tail gives τ: ν = max(2, 2, 1) = 2
    d = _design(PATHS, {"sequence": ["A", "B", "A", "B", "C"], "dwell_time": 1, "repeat": False})
    a2 = joint_connectivity(d)
    assert a2.holds is True and a2.nu == 2 and a2.nu_shortest == 2 and a2.dwell_time == 1
    # A B A then C, τ = 3/2: the run [0, 3), then the unfinished run from 3 (A alone is not
    # connected) closes τ into the tail C, which starts at 9/2: 9/2 − 3 + 3/2 = 3
    d = _design(PATHS, {"sequence": ["A", "B", "A", "C"], "dwell_time": "3/2", "repeat": False})
    assert joint_connectivity(d).nu == 3


def test_nu_of_a_schedule() -> None:
    # A on [0, 1/2), then C (connected) forever; a schedule's dwell time is its shortest interval,
    # 1/2: the run from 0 closes 1/2 into the tail: ν = 1/2 − 0 + 1/2 = 1
    d = _design(PATHS, {"schedule": [{"at": 0, "graph": "A"}, {"at": "1/2", "graph": "C"}]})
    a2 = joint_connectivity(d)
    assert a2.holds is True and a2.nu == 1 and a2.dwell_time == Q(1, 2)
    # one graph forever: no dwell time at all, the tail's piece is 1
    d = _design(PATHS, {"schedule": [{"at": 0, "graph": "C"}]})
    a2 = joint_connectivity(d)
    assert a2.holds is True and a2.nu == 1 and a2.dwell_time is None


# --- evaluation with an irrational ᾱ ----------------------------------------------------------


class Sqrt2:
    """ᾱ = √2, irrational: known by its exact form, a certified upper bound 2 and exact comparisons."""

    def __init__(self, sup: str | None = "sqrt(2)") -> None:
        self._sup = sup

    @property
    def upper_bound(self) -> Fraction | None:
        return Q(2)

    @property
    def problem(self) -> str | None:
        return None

    @property
    def sup(self) -> str | None:
        return self._sup

    @property
    def rational(self) -> Fraction | None:
        return None

    def compare(self, q: Fraction) -> int | None:
        # sign(√2 − q), exactly
        return 1 if q < 0 or q * q < 2 else -1


def test_an_irrational_alpha_is_reported_by_its_form_and_a_lower_bound_on_the_slack() -> None:
    seen: list[object] = []

    def suggest(g: Any, alpha: Any) -> str:
        seen.append(alpha)
        return "fix"

    cond = Condition("X", "h1 - h2 alpha_y > 0", "", positive=term(1, "h1"), negative=(term(1, "alpha_y", "h2"),),
                     suggest=suggest)
    bar = Sqrt2()
    # 3 − √2 > 0: holds; the slack is shown from ᾱ's form, its value the lower bound 3 − 1·2 = 1
    r = cond.evaluate({"h1": Q(3), "h2": Q(1), "h3": Q(2)}, {"y": bar})
    assert r.holds is True and r.slack == "3 - 1*(sqrt(2))" and r.slack_value == 1.0 and r.exact is False
    assert r.suggestion is None and seen == [bar]
    # 1 − √2 < 0: fails, with the suggestion; lower bound 1 − 2 = −1
    r = cond.evaluate({"h1": Q(1), "h2": Q(1), "h3": Q(2)}, {"y": bar})
    assert r.holds is False and r.slack_value == -1.0 and r.suggestion == "fix"
    # without an exact form: the lower bound as text
    r = cond.evaluate({"h1": Q(3), "h2": Q(1), "h3": Q(2)}, {"y": Sqrt2(sup=None)})
    assert r.holds is True and r.slack == ">= 1" and r.slack_value == 1.0
    # without a suggestion function a failure suggests nothing
    bare = Condition("Y", "h1 - h2 alpha_y > 0", "", positive=term(1, "h1"), negative=(term(1, "alpha_y", "h2"),))
    assert bare.evaluate({"h1": Q(1), "h2": Q(1), "h3": Q(2)}, {"y": bar}).suggestion == ""


def test_a_condition_without_alpha_reports_its_exact_slack_and_suggestion() -> None:
    cond = Condition("X", "h1 - h2 > 0", "", positive=term(1, "h1"), negative=(term(1, "h2"),),
                     suggest=lambda g, a: "raise h1")
    failing = cond.evaluate({"h1": Q(1), "h2": Q(3, 2), "h3": Q(2)}, {})
    assert failing.holds is False and failing.slack == "-1/2" and failing.slack_value == -0.5
    assert failing.suggestion == "raise h1" and failing.exact is True
    holding = cond.evaluate({"h1": Q(2), "h2": Q(1), "h3": Q(2)}, {})
    assert holding.holds is True and holding.slack_value == 1.0 and holding.suggestion is None


def test_connectivity_of_graphs_with_more_edges_than_the_small_path() -> None:
    # 100 agents; L: every edge among agents 2..100 (99·98/2 = 4851 > 2000 edges, the compiled
    # path), agent 1 isolated; S: the one edge [1, 2]. L alone is not connected, L ∪ S is.
    import numpy as np

    from ppc_verify.theorem import is_connected

    big = [[i, j] for i in range(2, 101) for j in range(i + 1, 101)]
    assert len(big) == 4851
    assert is_connected(100, np.array(big, dtype=np.int64)) is False
    assert is_connected(100, np.array([[1, 2], *big], dtype=np.int64)) is True
    # a small graph first, then the large one (the union-find hands over to the labels): the
    # union of one period [S, L] (τ = 1) is connected, and the greedy run from 0 needs both: ν = 2
    def periodic(sequence: list[str]) -> Design:
        return _design({"S": [[1, 2]], "L": big}, {"sequence": sequence, "dwell_time": 1, "repeat": True},
                       agents=100)

    a2 = joint_connectivity(periodic(["S", "L"]))
    assert a2.holds is True and a2.nu == 2 and a2.nu_shortest == 2
    # without S in the period the union is L alone: not connected
    assert joint_connectivity(periodic(["L"])).holds is False
