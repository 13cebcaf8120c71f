"""Pins of ``find_region`` and of Ctrl-C through the falsifier's face: the bisection of the
empirical safe region (docs/falsify.md, 'The optimizer'), its JSON, its budget shared by the
probes, and the partial results `SearchInterrupted` and `RegionInterrupted` carry.

The probes run a registered objective (`OBJECTIVES`, the registry ``--objective`` reads) whose
runs are judged from their start alone: a run is an assumption-3 violation exactly when its
peak ``max(|ŷ|, |ẑ|)`` exceeds ``THRESHOLD``. A search with region ``c`` starts every run with
``|ŷ|, |ẑ| ≤ c`` (the search space's law), so it finds nothing when ``c ≤ THRESHOLD``."""

from __future__ import annotations

import json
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
    Progress,
    RegionInterrupted,
    SearchInterrupted,
    StopReason,
    evaluate,
    falsify,
    find_region,
)
from tests.test_pins_falsify_search import _data  # the three-agent path design, ρ = 4.9 e^{−1.5t} + 0.1

THRESHOLD = 0.3
RHO0 = 5.0  # ρ(0) of every funnel of the design below


def _design() -> pv.Design:
    return design_from_data(_data())


def _start_peak(x: Any, v: Any) -> float:
    x, v = np.asarray(x, dtype=float), np.asarray(v, dtype=float)
    return float(max(np.abs(x[:-1] - x[1:]).max(), np.abs(v[:-1] - v[1:]).max()) / RHO0)


class _Threshold(Objective):
    """A run's peak is its start's (no integration); above ``THRESHOLD`` it is a violation."""

    def simulate(self, design: pv.Design, starts: Any, wall_time: float) -> list[Any]:
        return [SimpleNamespace(status="ok", max_abs_yhat=_start_peak(x, v), max_abs_zhat=0.0, t_event=None,
                                t_final=0.1, horizon=0.1, value=None, edge=None, which=None, graph=None,
                                message="") for x, v in starts]

    def judge(self, design: pv.Design, result: Any) -> Any:
        # a confirmation re-simulates alone (pv.simulate): its peak is at least its start's
        peak = max(result.max_abs_yhat, result.max_abs_zhat)
        if peak <= THRESHOLD:
            return evaluate(result)
        violated: Any = SimpleNamespace(status="assumption3-violated", max_abs_yhat=peak, max_abs_zhat=0.0,
                                        t_event=0.0, t_final=0.0, horizon=0.1, value=1.0 + peak, edge=[1, 2],
                                        which="y", graph="G", message="above the threshold")
        return evaluate(violated)


@pytest.fixture
def threshold(monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setitem(OBJECTIVES, "threshold", _Threshold("threshold", "test", "counterexample: {message}"))
    return "threshold"


def test_the_bisection_of_the_safe_region(threshold: str) -> None:
    # region 0.8: 0.8 and 0.4 exceed the threshold (a violation is found), 0.2 and 0.3 do not:
    # lo, hi = 0, 0.8 → c = 0.4 → 0.2 → 0.3 (four probes: steps = 3)
    result = find_region(_design(), region=0.8, steps=3, max_sims=8, population=4, objective=threshold)
    probes = [(p["region"], p["status"]) for p in result.probes]
    assert probes == [(0.8, "assumption3-violation"), (0.4, "assumption3-violation"), (0.2, "none-found"),
                      (0.30000000000000004, "none-found")]
    assert result.safe_region == pytest.approx(0.3)
    # each probe stops at its first violation (stop_on "any") or runs to its count
    assert [p["simulations"] for p in result.probes][2:] == [8, 8]
    assert result.simulations == sum(p["simulations"] for p in result.probes)
    # the violation found just above the safe region is the one at 0.4
    assert result.violation is not None and result.violation.region == 0.4
    assert result.violation.stopped is StopReason.ASSUMPTION3_VIOLATION
    out = result.to_json()
    assert out == {"status": "region", "safe_region": result.safe_region, "probes": result.probes,
                   "simulations": result.simulations, "seconds": round(result.seconds, 3),
                   "message": ("the largest region |ŷ|, |ẑ| ≤ c (first graph, t = 0) in which no violation "
                               "was found within each probe's budget: evidence, not a proof"),
                   "violation_above": result.violation.to_json()}
    json.dumps(out)


def test_a_region_without_a_violation_is_probed_once(threshold: str) -> None:
    result = find_region(_design(), region=0.25, max_sims=8, population=4, objective=threshold)
    assert [(p["region"], p["status"], p["simulations"]) for p in result.probes] == [(0.25, "none-found", 8)]
    assert result.safe_region == 0.25 and result.violation is None and result.simulations == 8
    assert result.to_json()["violation_above"] is None


def test_a_violation_at_every_probe_leaves_no_safe_region(threshold: str) -> None:
    # steps = 1: probes 0.99 and 0.495, both above the threshold: no region is safe
    result = find_region(_design(), region=0.99, steps=1, max_sims=8, population=4, objective=threshold)
    assert [p["region"] for p in result.probes] == [0.99, 0.495]
    assert all(p["status"] == "assumption3-violation" for p in result.probes)
    assert result.safe_region is None and result.violation is not None and result.violation.region == 0.495
    assert result.to_json()["safe_region"] is None


def test_the_budget_is_shared_by_the_probes(threshold: str) -> None:
    # 0.7 s over 7 probes: 0.1 s each; the first probe finds nothing and ends the bisection,
    # so the whole call takes about a tenth of a second (a probe that got the whole budget, or
    # more, would take 0.7 s or longer)
    result = find_region(_design(), budget=0.7, region=0.25, population=4, objective=threshold)
    assert len(result.probes) == 1 and result.probes[0]["status"] == "none-found"
    assert result.seconds < 0.6


def test_ctrl_c_in_a_search_carries_the_finished_generations(threshold: str) -> None:
    def interrupt(progress: Progress) -> None:
        if progress.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(SearchInterrupted) as caught:
        falsify(_design(), max_sims=40, population=4, region=0.25, progress=interrupt, objective=threshold)
    assert isinstance(caught.value, KeyboardInterrupt) and str(caught.value) == "the search was interrupted"
    partial = caught.value.result
    assert partial.stopped is StopReason.INTERRUPTED and partial.status is FalsifyStatus.NONE_FOUND
    assert partial.simulations == 8 and [h["generation"] for h in partial.history] == [0, 1]
    assert partial.objective == threshold and partial.to_json()["objective"] == threshold


def _interrupt_at(generation_call: int) -> Any:
    calls = []

    def interrupt(progress: Progress) -> None:
        calls.append(progress)
        if len(calls) == generation_call:
            raise KeyboardInterrupt

    return interrupt


def test_ctrl_c_in_find_region_keeps_the_finished_probes_and_a_violation_found(threshold: str) -> None:
    # first probe (0.8): its first generation (4 starts above the threshold) is interrupted
    # after it was recorded: its violation counts; nothing is safe yet
    with pytest.raises(RegionInterrupted) as caught:
        find_region(_design(), region=0.8, max_sims=16, population=4, objective=threshold,
                    progress=_interrupt_at(1))
    assert isinstance(caught.value, KeyboardInterrupt) and str(caught.value) == "the search was interrupted"
    part = caught.value.result
    assert [(p["region"], p["status"]) for p in part.probes] == [(0.8, "assumption3-violation")]
    assert part.probes[0]["simulations"] == 4 and part.simulations == 4
    assert part.safe_region is None and part.violation is not None and part.violation.region == 0.8


def test_ctrl_c_in_a_probe_that_found_nothing_yet_is_not_evidence(threshold: str) -> None:
    # region 0.25: the first probe's second generation is interrupted; "none found so far" is
    # not a probe: no probe is kept, nothing is safe, the simulations of that probe are counted
    with pytest.raises(RegionInterrupted) as caught:
        find_region(_design(), region=0.25, max_sims=16, population=4, objective=threshold,
                    progress=_interrupt_at(2))
    part = caught.value.result
    assert part.probes == [] and part.safe_region is None and part.violation is None
    assert part.simulations == 8


def test_ctrl_c_after_a_safe_probe_keeps_it(threshold: str) -> None:
    # 0.8 and 0.4 violated, then 0.2 safe (16 sims); interrupted in the fourth probe (0.3)
    # after its first generation (a probe's first generation is generation 0)
    seen = {"probes": 0}

    def interrupt(progress: Progress) -> None:
        seen["probes"] += progress.generation == 0
        if seen["probes"] == 4:
            raise KeyboardInterrupt

    with pytest.raises(RegionInterrupted) as caught:
        find_region(_design(), region=0.8, steps=3, max_sims=16, population=4, objective=threshold,
                    progress=interrupt)
    part = caught.value.result
    assert [p["status"] for p in part.probes] == ["assumption3-violation", "assumption3-violation", "none-found"]
    assert part.safe_region == 0.2 and part.violation is not None and part.violation.region == 0.4
    first_two = sum(p["simulations"] for p in part.probes[:2])
    assert part.probes[2]["simulations"] == 16 and part.simulations == first_two + 16 + 4
