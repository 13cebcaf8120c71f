"""Pins of the re-simulation of a violation through the falsifier's face (and of a batch's own
wall time): a violation a batch
reports is re-simulated alone and *its own* verdict is the one kept and counted (docs/falsify.md:
"Every counterexample is re-simulated alone by `pv.simulate` before it is reported"), up to 20
of each kind. The objective (registered in `OBJECTIVES`) judges a batch run and a lone run
differently, as a batch and `simulate` could."""

from __future__ import annotations

import json
import time
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import ppc_verify as pv
from ppc_verify.design import design_from_data
from ppc_verify.falsification import (
    OBJECTIVES,
    FalsifyStatus,
    Objective,
    RunKind,
    SearchInterrupted,
    SearchSpace,
    StopReason,
    design_payload,
    evaluate,
    evaluate_population,
    falsify,
    open_executor,
)
from tests.test_pins_falsify_search import EXP, GAINS, _data  # the three-agent path design, ρ = 4.9 e^{−1.5t} + 0.1

STATUS = {RunKind.OK: "ok", RunKind.ERROR: "error", RunKind.COUNTEREXAMPLE: "funnel-breach",
          RunKind.ASSUMPTION3_VIOLATION: "assumption3-violated"}


def _design() -> pv.Design:
    return design_from_data(_data())


class _Disagreeing(Objective):
    """Every batch run is of kind ``batch``; every lone re-simulation of kind ``alone``."""

    batch: RunKind = RunKind.OK
    alone: RunKind = RunKind.OK

    def simulate(self, design: pv.Design, starts: Any, wall_time: float) -> list[Any]:
        return [SimpleNamespace(batched=True) for _ in starts]

    def judge(self, design: pv.Design, result: Any) -> Any:
        kind = self.batch if getattr(result, "batched", False) else self.alone
        run: Any = SimpleNamespace(status=STATUS[kind], max_abs_yhat=0.5, max_abs_zhat=0.0, t_event=0.05,
                                   t_final=0.1, horizon=0.1, value=1.5, edge=[1, 2], which="y", graph="G",
                                   message=f"alone: {kind}" if kind is self.alone else "batch")
        return evaluate(run)


def _search(monkeypatch: pytest.MonkeyPatch, batch: RunKind, alone: RunKind, **options: Any) -> Any:
    objective = _Disagreeing("disagreeing", "test", "counterexample: {message}")
    object.__setattr__(objective, "batch", batch)
    object.__setattr__(objective, "alone", alone)
    monkeypatch.setitem(OBJECTIVES, "disagreeing", objective)
    return falsify(_design(), region=0.5, objective="disagreeing", **options)


def test_a_violation_the_lone_run_does_not_confirm_is_not_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    result = _search(monkeypatch, RunKind.ASSUMPTION3_VIOLATION, RunKind.OK, max_sims=4, population=4)
    assert result.status is FalsifyStatus.NONE_FOUND and result.assumption3_violations == []
    assert result.counts[RunKind.OK] == 4 and result.counts[RunKind.ASSUMPTION3_VIOLATION] == 0


def test_the_lone_verdict_is_kept_under_its_own_kind_twenty_at_most(monkeypatch: pytest.MonkeyPatch) -> None:
    # 24 batch counterexamples, each re-simulated alone as an assumption-3 violation: none is a
    # counterexample, and 20 (not 21, not 24) assumption-3 violations are kept
    result = _search(monkeypatch, RunKind.COUNTEREXAMPLE, RunKind.ASSUMPTION3_VIOLATION, max_sims=24,
                     population=24, all_violations=True)
    assert result.counterexamples == [] and len(result.assumption3_violations) == 20
    assert result.status is FalsifyStatus.ASSUMPTION3_VIOLATION
    assert result.counts[RunKind.ASSUMPTION3_VIOLATION] == 24 and result.counts[RunKind.COUNTEREXAMPLE] == 0
    assert all(f.message == "alone: assumption3-violation" for f in result.assumption3_violations)


def test_a_batch_gets_the_wall_time_of_its_unit() -> None:
    # docs/falsify.md: "a batch that runs out of it reports its unfinished runs as 'not
    # completed'": no time at all, so neither run of the unit finishes (the design's own wall
    # time would let both finish)
    design = _design()
    starts = [(np.array([[2.0], [0.0], [0.0]]), np.zeros((3, 1)))] * 2
    with open_executor(1) as (executor, _):
        cut = evaluate_population(executor, design_payload(design), starts, 2, 1e-9)
        whole = evaluate_population(executor, design_payload(design), starts, 2, None)
    assert [e.kind for e in cut] == [RunKind.ERROR, RunKind.ERROR]
    assert [e.kind for e in whole] == [RunKind.OK, RunKind.OK]


def test_one_agent_has_one_admissible_state_and_the_search_is_exhausted() -> None:
    # D = 2 · dimension · (agents − 1) = 0 normalized coordinates: the start tries the one state
    # (up to translation) and the search stops, though the count allows more
    single = design_from_data({
        "schema_version": 1, "agents": 1, "graphs": {"G": []},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP, "z": EXP}, "gains": GAINS, "simulation": {"horizon": "1/10"},
    })
    result = falsify(single, max_sims=10, population=2)
    assert result.stopped is StopReason.EXHAUSTED and result.coordinates == 0
    assert result.simulations == 2 and [h["phase"] for h in result.history] == ["start"]


def test_a_first_graph_without_edges_leaves_every_agent_free() -> None:
    # no edge at t = 0: agent 1 (the first root) at 0, agents 2 and 3 free components shifted
    # by u · max ρ(0) = u · 5 (ρ of graph P's edges); D = 2 · 1 · (0 + 3 − 1) = 4
    design = design_from_data({
        "schema_version": 1, "agents": 3, "graphs": {"E": [], "P": [[1, 2], [2, 3]]},
        "switching": {"sequence": ["E", "P"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP, "z": EXP}, "gains": GAINS, "simulation": {"horizon": "1/10"},
    })
    space = SearchSpace(design, 0.5)
    x, v = space.state(np.array([1.0, -0.5, 0.5, 1.0]))
    assert space.dimension == 4 and x[:, 0].tolist() == [0.0, 5.0, -2.5] and v[:, 0].tolist() == [0.0, 2.5, 5.0]
    result = falsify(design, max_sims=2, population=2)
    assert result.simulations == 2 and result.stopped is StopReason.MAX_SIMS


def test_the_least_robust_run_is_reported_as_an_ok_run() -> None:
    result = falsify(_design(), max_sims=2, population=2, region=0.5)
    worst = result.worst
    assert result.status is FalsifyStatus.NONE_FOUND and worst is not None
    assert worst.kind is RunKind.OK and worst.robustness == result.min_robustness
    assert (worst.t_event, worst.edge, worst.which, worst.graph) == (None, None, None, None)
    assert worst.message == "the least robust run found" and worst.simulation == -1  # not a violation's index


class _Timed(Objective):
    """Records the wall time each work unit gets; every run stays inside (robustness 1/2)."""

    units: list[float] = []

    def simulate(self, design: pv.Design, starts: Any, wall_time: float) -> list[Any]:
        self.units.append(wall_time)
        return [SimpleNamespace(status="ok", max_abs_yhat=0.5, max_abs_zhat=0.0, t_event=None, t_final=0.1,
                                horizon=0.1, value=None, edge=None, which=None, graph=None, message="")
                for _ in starts]


def test_a_search_to_a_count_has_no_time_limit_and_a_budget_bounds_each_unit(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # docs/falsify.md: --max-sims without --budget: each run keeps the design's own
    # simulation.wall_time; with --budget S a unit gets what is left of S
    timed = _Timed("timed", "test", "counterexample: {message}")
    object.__setattr__(timed, "units", [])
    monkeypatch.setitem(OBJECTIVES, "timed", timed)
    design = _design()
    started = time.monotonic()
    counted = falsify(design, max_sims=4, population=2, batch=2, objective="timed")
    assert timed.units == [2 * float(design.simulation.wall_time)] * 2
    assert 0 <= counted.seconds <= time.monotonic() - started
    timed.units.clear()
    falsify(design, budget=30.0, max_sims=4, population=2, batch=2, objective="timed")
    assert len(timed.units) == 2 and all(0.5 <= w <= 30.0 for w in timed.units)
    # a budget of 0.3 s: a unit still gets at least half a second; the history records the time
    timed.units.clear()
    short = falsify(design, budget=0.3, population=2, batch=2, objective="timed")
    assert timed.units[0] == 0.5 and 0.1 < short.history[-1]["seconds"] <= short.seconds + 1e-3
    assert all(h["seconds"] == round(h["seconds"], 3) for h in short.history)  # to the millisecond
    seen: list[Any] = []
    timed_out = falsify(design, budget=0.3, population=2, batch=2, objective="timed", progress=seen.append)
    assert seen and all(0 < p.seconds <= timed_out.seconds for p in seen)
    # and the result names its search space as the space itself describes it
    assert counted.to_json()["search"]["space"] == SearchSpace(design, counted.region).describe()
    assert counted.search_space.startswith("4 normalized coordinates")


def test_a_search_whose_runs_all_fail_has_no_robustness(monkeypatch: pytest.MonkeyPatch) -> None:
    result = _search(monkeypatch, RunKind.ERROR, RunKind.ERROR, max_sims=4, population=2)
    assert result.counts[RunKind.ERROR] == 4 and result.min_robustness is None
    assert all(h["best_robustness"] is None for h in result.history)
    json.dumps(result.to_json(), allow_nan=False)  # no inf in the JSON


def test_a_missing_phi_names_its_path() -> None:
    gains = {k: v for k, v in GAINS.items() if k != "phi"}
    design = design_from_data({
        "schema_version": 1, "agents": 3, "graphs": {"G": [[1, 2], [2, 3]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP, "z": EXP}, "gains": gains})
    with pytest.raises(pv.InputError) as caught:
        falsify(design, max_sims=2)
    assert [p.path for p in caught.value.problems] == ["gains.phi"]
    assert str(caught.value) == "gains.phi: gains.phi is required to simulate protocol (u1)"


def test_all_violations_goes_on_after_the_first_counterexample(monkeypatch: pytest.MonkeyPatch) -> None:
    # docs/falsify.md: "The search stops at the first counterexample (--all: goes on …)"
    first = _search(monkeypatch, RunKind.COUNTEREXAMPLE, RunKind.COUNTEREXAMPLE, max_sims=8, population=4)
    assert first.stopped is StopReason.COUNTEREXAMPLE and first.simulations == 4
    every = _search(monkeypatch, RunKind.COUNTEREXAMPLE, RunKind.COUNTEREXAMPLE, max_sims=8, population=4,
                    all_violations=True)
    assert every.stopped is StopReason.MAX_SIMS and every.simulations == 8 and len(every.counterexamples) == 8


def test_a_dask_scheduler_is_asked_for(monkeypatch: pytest.MonkeyPatch) -> None:
    # docs/falsify.md: an unreachable Dask scheduler is invalid input
    with pytest.raises(pv.InputError, match="cannot connect to the Dask scheduler at nowhere"):
        falsify(_design(), max_sims=2, population=2, dask_scheduler="nowhere")


def test_an_interrupted_search_keeps_its_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupt(progress: Any) -> None:
        raise KeyboardInterrupt

    with pytest.raises(SearchInterrupted) as caught:
        _search(monkeypatch, RunKind.OK, RunKind.OK, max_sims=8, population=3, seed=7, progress=interrupt)
    partial = caught.value.result
    assert (partial.seed, partial.population, partial.workers, partial.simulations) == (7, 3, 1, 3)
    assert partial.engine == "this process" and [h["phase"] for h in partial.history] == ["start"]
