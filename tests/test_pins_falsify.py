"""Pins of the falsifier (`ppc_verify.falsification`): the score's ordering of runs,
the status and the reported run when both kinds of violation were found, what a generation
confirms, and the first *active* graph of the search space.

White-box test: it builds the private search state `falsification._search._Search` and its result,
and replaces `_Search._confirm`.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from ppc_verify.design import Design
from ppc_verify.falsification import FalsifyStatus, Found, RunKind, SearchSpace, StopReason, _search, evaluate
from ppc_verify.falsification._robustness import Evaluation
from ppc_verify.falsification._search import MAX_KEPT, _result, _Search

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
EXP = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}
WIDE = {"family": "exponential", "rho0": 50, "rho_inf": 1, "rate": 1}


def _run(status: str, *, peak: float = 0.5, t_event: float | None = None, horizon: float = 4.0,
         value: float | None = None) -> Any:
    return SimpleNamespace(status=status, max_abs_yhat=peak, max_abs_zhat=0.0, t_event=t_event, t_final=horizon,
                           horizon=horizon, value=value, edge=[1, 2], which="y", graph="G", message="m")


def test_scores_order_counterexamples_then_robustness_then_a3_then_errors() -> None:
    ok = evaluate(_run("ok", peak=0.7))
    assert ok.kind is RunKind.OK and ok.robustness == pytest.approx(0.3) and ok.score == pytest.approx(0.3)
    early = evaluate(_run("funnel-breach", t_event=1.0))  # 3/4 of the horizon left: −1 − 3/4
    late = evaluate(_run("funnel-breach", t_event=3.0))   # 1/4 left: −1 − 1/4
    assert early.kind is RunKind.COUNTEREXAMPLE and early.robustness == 0.0
    assert early.score == -1.75 and late.score == -1.25
    a3 = evaluate(_run("assumption3-violated", peak=0.4, value=-1.25))  # r = 1 − 1.25, score 2 − 0.4
    assert a3.kind is RunKind.ASSUMPTION3_VIOLATION and a3.robustness == -0.25 and a3.score == pytest.approx(1.6)
    near = evaluate(_run("assumption3-violated", peak=3.0, value=None))  # peak capped at 1; |ŝ| unknown: −inf
    assert near.score == 1.0 and near.robustness == -1e300
    error = evaluate(_run("error"))
    assert error.kind is RunKind.ERROR and math.isnan(error.robustness) and error.score == 3.0
    assert early.score < late.score < ok.score < near.score < a3.score < error.score


def test_a_breach_without_an_event_time_counts_the_final_time() -> None:
    ev = evaluate(_run("funnel-breach", t_event=None, horizon=4.0))  # t_final = horizon: nothing left
    assert ev.score == -1.0
    assert evaluate(_run("funnel-breach", t_event=0.0, horizon=0.0)).score == -1.0


def _design(**fields: Any) -> Design:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": 3, "graphs": {"G": [[1, 2], [2, 3]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP, "z": EXP}, "gains": GAINS,
    }
    data.update(fields)
    return Design.model_validate(data)


def _found(kind: RunKind, simulation: int) -> Found:
    return Found(kind, 0.0, [[0.0]], [[0.0]], 1.0, [1, 2], "y", "G", "m", simulation)


def test_both_kinds_found_is_a_counterexample_and_it_is_reported() -> None:
    space = SearchSpace(_design())
    search = _Search(_design(), space, True, "counterexample", None, math.inf)
    search.found[RunKind.ASSUMPTION3_VIOLATION].append(_found(RunKind.ASSUMPTION3_VIOLATION, 0))
    search.found[RunKind.COUNTEREXAMPLE].append(_found(RunKind.COUNTEREXAMPLE, 5))
    result = _result(search, space, StopReason.MAX_SIMS, 0.0, 0, 4, 1, "serial", [])
    assert result.status is FalsifyStatus.COUNTEREXAMPLE
    assert result.reported is not None and result.reported.simulation == 5
    only_a3 = _Search(_design(), space, True, "counterexample", None, math.inf)
    only_a3.found[RunKind.ASSUMPTION3_VIOLATION].append(_found(RunKind.ASSUMPTION3_VIOLATION, 2))
    result = _result(only_a3, space, StopReason.MAX_SIMS, 0.0, 0, 4, 1, "serial", [])
    assert result.status is FalsifyStatus.ASSUMPTION3_VIOLATION and result.reported is not None
    assert result.reported.simulation == 2 and result.message().startswith("no counterexample; assumption-3")
    none = _result(_Search(_design(), space, True, "counterexample", None, math.inf), space,
                   StopReason.BUDGET, 0.0, 0, 4, 1, "serial", [])
    assert none.status is FalsifyStatus.NONE_FOUND and none.reported is None


def _ev(kind: RunKind, score: float, robustness: float | None = None) -> Evaluation:
    return Evaluation(kind, score if robustness is None else robustness, score, None, None, None, None, "")


def _search_with_confirm(monkeypatch: pytest.MonkeyPatch, all_violations: bool) -> tuple[_Search, list[int]]:
    space = SearchSpace(_design())
    search = _Search(_design(), space, all_violations, "counterexample", None, math.inf)
    confirmed: list[int] = []

    def confirm(self: _Search, u: np.ndarray, index: int, new: dict[RunKind, list[Found]]) -> Evaluation:
        kind = RunKind.COUNTEREXAMPLE if u[0] < 0 else RunKind.ASSUMPTION3_VIOLATION
        confirmed.append(index)
        new[kind].append(_found(kind, index))
        return _ev(kind, -1.5 if kind is RunKind.COUNTEREXAMPLE else 1.5, 0.0)

    monkeypatch.setattr(_Search, "_confirm", confirm)
    return search, confirmed


def test_a_generation_confirms_counterexamples_first(monkeypatch: pytest.MonkeyPatch) -> None:
    search, confirmed = _search_with_confirm(monkeypatch, all_violations=False)
    points = np.array([[1.0], [-1.0], [0.5], [-0.5]])
    evals = [_ev(RunKind.ASSUMPTION3_VIOLATION, 1.5, -0.1), _ev(RunKind.COUNTEREXAMPLE, -1.5, 0.0),
             _ev(RunKind.OK, 0.25), _ev(RunKind.COUNTEREXAMPLE, -1.2, 0.0)]
    scores = search.take(points, evals)
    # the counterexamples (indices 1, 3) are confirmed; the A3 violation is not: the search stops
    assert confirmed == [1, 3] and search.done() is StopReason.COUNTEREXAMPLE
    assert [f.simulation for f in search.found[RunKind.COUNTEREXAMPLE]] == [1, 3]
    assert search.found[RunKind.ASSUMPTION3_VIOLATION] == []
    assert scores.tolist() == [1.5, -1.5, 0.25, -1.5] and search.sims == 4
    assert search.counts[RunKind.COUNTEREXAMPLE] == 2 and search.counts[RunKind.OK] == 1
    assert search.min_r == -0.1
    assert search.worst is not None and search.worst[0] == 0.25 and search.worst[1].tolist() == [0.5]


def test_all_violations_confirms_both_kinds_and_keeps_at_most_max_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    search, confirmed = _search_with_confirm(monkeypatch, all_violations=True)
    k = MAX_KEPT + 3
    points = np.array([[1.0]] * k)
    search.take(points, [_ev(RunKind.ASSUMPTION3_VIOLATION, 1.5, -0.1)] * k)
    assert len(confirmed) == MAX_KEPT == len(search.found[RunKind.ASSUMPTION3_VIOLATION]) == 20
    assert search.done() is None  # a3 violations alone do not stop the default search
    assert search.counts[RunKind.ASSUMPTION3_VIOLATION] == k


def test_stop_on_any_stops_at_an_assumption3_violation(monkeypatch: pytest.MonkeyPatch) -> None:
    space = SearchSpace(_design())
    search = _Search(_design(), space, False, "any", 10, math.inf)
    search.found[RunKind.ASSUMPTION3_VIOLATION].append(_found(RunKind.ASSUMPTION3_VIOLATION, 0))
    assert search.done() is StopReason.ASSUMPTION3_VIOLATION
    counting = _Search(_design(), space, False, "counterexample", 10, math.inf)
    counting.sims = 10
    assert counting.done() is StopReason.MAX_SIMS and counting.remaining() == 0
    assert counting.wall_time(0.5) is None  # no time bound: the design's own wall time per run


def test_the_search_space_starts_on_the_first_active_graph() -> None:
    # "H" is declared first but "G" switches in first: the search space lives on G's edge [1, 3]
    # (agent 2 is a free component, shifted by u · max ρ(0) = u · 50 over all edges)
    d = _design(graphs={"H": [[1, 2]], "G": [[1, 3]]},
                switching={"sequence": ["G", "H"], "dwell_time": 1, "repeat": False},
                performance={"y": EXP, "z": EXP, "edges": {"1-2": {"y": WIDE, "z": WIDE}}})
    space = SearchSpace(d, region=0.5)
    assert space.dimension == 4 and "1 spanning-forest edges of the first graph and 1 free components" in (
        space.describe())
    x, v = space.state(np.ones(4))
    # the root, agent 1, at 0; tree edge [1, 3] as written: x1 − x3 = c · u · ρ_y(0) = 0.5 · 1 · 5;
    # agent 2 free: u · 50 (on H, the first declared graph, it would be x = [0, −25, 50])
    assert x[:, 0].tolist() == [0.0, 50.0, -2.5] and v[:, 0].tolist() == [0.0, 50.0, -2.5]


def test_search_budget() -> None:
    assert _search.search_budget(3.0, None) == 3.0 and _search.search_budget(3.0, 5) == 3.0
    assert _search.search_budget(None, 5) == math.inf and _search.search_budget(None, None) == 10.0
