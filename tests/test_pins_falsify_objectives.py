"""Pins of the falsifier's objectives through its face (`ppc_verify.falsification.OBJECTIVES`):
the control objective's kind, robustness and score of a run (docs/falsify.md, 'Objectives'),
its refusal of a design without ``limits.u_max``, its runs simulated one by one as `simulate`
runs them, the funnels' robustness of a run as JSON, and the objective of a result."""

from __future__ import annotations

import math
from fractions import Fraction
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import ppc_verify as pv
from ppc_verify.design import design_from_data
from ppc_verify.falsification import (
    OBJECTIVES,
    FalsifyResult,
    FalsifyStatus,
    Found,
    RunKind,
    StopReason,
    design_payload,
    evaluate,
    evaluate_population,
    falsify,
    open_executor,
)
from tests.test_pins_falsify_search import _data  # the three-agent path design, ρ = 4.9 e^{−1.5t} + 0.1

CONTROL = OBJECTIVES["control"]


def _limited(u_max: Any) -> pv.Design:
    return design_from_data(_data(limits={"u_max": u_max}))


def _run(status: str = "ok", *, peak: float | None = 2.0, agent: int = 2, coordinate: int = 0, t: float = 0.25,
         yhat: float = 0.5, t_event: float | None = None) -> Any:
    control = None if peak is None else SimpleNamespace(peak=peak, agent=agent, coordinate=coordinate, t=t, rms=1.0)
    return SimpleNamespace(status=status, max_abs_yhat=yhat, max_abs_zhat=0.0, t_event=t_event, t_final=4.0,
                           horizon=4.0, value=None, edge=[1, 2], which="y", graph="G", message="funnel m",
                           control=control)


def test_the_registry_names_its_two_objectives_and_how_they_run() -> None:
    # docs/falsify.md 'Objectives': funnels in batches (the default), control one run at a time
    assert list(OBJECTIVES) == ["funnels", "control"]
    assert OBJECTIVES["funnels"].name == "funnels" and OBJECTIVES["funnels"].batched is True
    assert CONTROL.name == "control" and CONTROL.batched is False


def test_a_peak_above_the_limit_is_a_counterexample_scored_by_how_far() -> None:
    # u_max = 4, peak 5: robustness 4 − 5 = −1; score −1 − min(5/4 − 1, 1) = −1.25
    ev = CONTROL.judge(_limited(4), _run(peak=5.0, agent=3, coordinate=0, t=0.0625))
    assert ev.kind is RunKind.COUNTEREXAMPLE and ev.robustness == -1.0 and ev.score == -1.25
    assert ev.t_event == 0.0625 and ev.edge is None and ev.which is None and ev.graph is None
    assert ev.message == "peak |u| = 5 (agent 3, coordinate 0, t = 0.0625) exceeds limits.u_max = 4"
    # three times the limit: the score's excess is capped at 1
    far = CONTROL.judge(_limited(4), _run(peak=12.0))
    assert far.kind is RunKind.COUNTEREXAMPLE and far.robustness == -8.0 and far.score == -2.0
    # the exact limit in the message: u_max = 1/3 is written as a fraction
    third = CONTROL.judge(_limited("1/3"), _run(peak=0.5, agent=1, coordinate=0, t=1.5))
    assert third.message == "peak |u| = 0.5 (agent 1, coordinate 0, t = 1.5) exceeds limits.u_max = 1/3"
    assert third.score == pytest.approx(-1.5) and third.robustness == pytest.approx(1 / 3 - 0.5)


def test_the_peak_is_compared_exactly_with_the_limit() -> None:
    # the float 0.1 is 0.1000000000000000055…: above the exact limit 1/10 (a float comparison
    # with float(1/10) would call it equal); a peak equal to the limit is inside
    above = CONTROL.judge(_limited("0.1"), _run(peak=0.1))
    assert above.kind is RunKind.COUNTEREXAMPLE and Fraction(0.1) > Fraction(1, 10)
    equal = CONTROL.judge(_limited(4), _run(peak=4.0))
    assert equal.kind is RunKind.OK and equal.robustness == 0.0 and equal.score == 0.0
    # an infinite peak is not compared (no exact value): the run keeps its funnel kind
    inf = CONTROL.judge(_limited(4), _run(peak=math.inf))
    assert inf.kind is RunKind.OK and inf.robustness == -math.inf


def test_inside_the_limit_a_run_scores_its_relative_margin_and_keeps_its_funnel_data() -> None:
    ev = CONTROL.judge(_limited(4), _run(peak=1.0, t_event=None))  # (4 − 1) / 4
    assert ev.kind is RunKind.OK and ev.robustness == 3.0 and ev.score == 0.75
    assert (ev.t_event, ev.edge, ev.which, ev.graph, ev.message) == (None, [1, 2], "y", "G", "funnel m")


def test_a_funnel_violation_inside_the_limit_keeps_its_funnel_kind() -> None:
    breach = _run("funnel-breach", peak=1.0, t_event=1.0)
    ev = CONTROL.judge(_limited(4), breach)
    assert ev == evaluate(breach) and ev.kind is RunKind.COUNTEREXAMPLE and ev.score == -1.75
    a3 = _run("assumption3-violated", peak=1.0)
    assert CONTROL.judge(_limited(4), a3) == evaluate(a3)
    # a breach whose peak exceeds the limit is the control's counterexample (its own message)
    over = CONTROL.judge(_limited(4), _run("funnel-breach", peak=6.0, t_event=1.0))
    assert over.kind is RunKind.COUNTEREXAMPLE and over.robustness == -2.0 and over.message.startswith("peak |u| = 6")


def test_an_unfinished_run_or_one_without_a_control_summary_is_the_funnels_verdict() -> None:
    error = _run("error", peak=9.0)  # an error run is never a control counterexample
    ev = CONTROL.judge(_limited(4), error)
    assert ev.kind is RunKind.ERROR and math.isnan(ev.robustness) and ev.score == 3.0
    plain = _run("ok", peak=None)
    assert CONTROL.judge(_limited(4), plain) == evaluate(plain)


def test_the_control_objective_refuses_a_design_without_a_limit() -> None:
    # docs/falsify.md: a design without limits.u_max is refused (exit 2, naming limits.u_max)
    with pytest.raises(pv.InputError) as caught:
        falsify(design_from_data(_data()), max_sims=2, objective="control")
    assert str(caught.value) == ("limits.u_max: --objective control needs the design's limits.u_max (the control "
                                 "input's limit): the design declares none")
    CONTROL.refuse(_limited(4))  # a design with a limit is accepted
    OBJECTIVES["funnels"].refuse(design_from_data(_data()))  # the funnels need none


def test_an_unknown_objective_names_the_registered_ones() -> None:
    with pytest.raises(pv.InputError) as caught:
        falsify(design_from_data(_data()), max_sims=2, objective="speed")
    assert str(caught.value) == f"--objective must be one of {', '.join(OBJECTIVES)}, got 'speed'"


def test_control_runs_are_the_peaks_simulate_computes_one_by_one() -> None:
    # a second path: each start simulated alone by pv.simulate, robustness u_max − control.peak
    design = _limited(1)
    starts = [(np.array([[2.0], [0.0], [0.0]]), np.zeros((3, 1))), (np.array([[0.1], [0.0], [0.0]]), np.zeros((3, 1)))]
    with open_executor(1) as (executor, _):
        evals = evaluate_population(executor, design_payload(design), starts, 4, 30.0, "control")
    alone = [pv.simulate(design, initial_state=s) for s in starts]
    assert [a.control is not None for a in alone] == [True, True]
    peaks = [a.control.peak for a in alone if a.control is not None]
    assert peaks[0] > 1 > peaks[1]  # the first start needs more than u_max = 1, the second not
    assert [e.kind for e in evals] == [RunKind.COUNTEREXAMPLE, RunKind.OK]
    assert [e.robustness for e in evals] == pytest.approx([1 - p for p in peaks], rel=1e-9)
    # no time bound: each run keeps the design's own wall time
    with open_executor(1) as (executor, _):
        unbounded = evaluate_population(executor, design_payload(design), starts, 1, None, "control")
    assert [e.kind for e in unbounded] == [RunKind.COUNTEREXAMPLE, RunKind.OK]


def test_a_control_search_finds_the_start_beyond_the_limit_and_says_so() -> None:
    # u_max = 1/100: every start near the funnel's edge needs more; the result keeps its objective
    design = _limited("1/100")
    result = falsify(design, max_sims=2, population=2, region=0.9, objective="control")
    assert result.status is FalsifyStatus.COUNTEREXAMPLE and result.stopped is StopReason.COUNTEREXAMPLE
    assert result.objective == "control" and result.to_json()["objective"] == "control"
    found = result.counterexamples[0]
    alone = pv.simulate(design, initial_state=(np.array(found.x), np.array(found.v)))
    assert alone.control is not None and Fraction(alone.control.peak) > Fraction(1, 100)
    assert result.message().startswith(f"counterexample (objective control): from an admissible initial state "
                                       f"{found.message} (check fails on it: rule UMAX")
    assert found.message.endswith("exceeds limits.u_max = 1/100")


def _found() -> Found:
    return Found(RunKind.COUNTEREXAMPLE, -0.5, [[1.0]], [[0.0]], 0.25, None, None, None, "peak |u| = 2", 3)


def test_the_default_objective_adds_no_key_and_the_control_one_its_name() -> None:
    base: dict[str, Any] = dict(status=FalsifyStatus.COUNTEREXAMPLE, min_robustness=-0.5, simulations=4, seconds=1.0,
                                stopped=StopReason.COUNTEREXAMPLE, dimension=1, region=0.9, seed=0, population=2,
                                workers=1, engine="this process", search_space="s", counterexamples=[_found()])
    assert "objective" not in FalsifyResult(**base).to_json()
    assert FalsifyResult(**base, objective="control").to_json()["objective"] == "control"


def test_the_json_of_an_evaluation() -> None:
    ok = evaluate(_run("ok", yhat=0.25))
    assert ok.to_json() == {"kind": "ok", "robustness": 0.75, "t_event": None, "edge": [1, 2], "which": "y",
                            "graph": "G", "message": "funnel m"}
    error = evaluate(_run("error", t_event=2.0))  # no robustness: null
    assert error.to_json() == {"kind": "error", "robustness": None, "t_event": 2.0, "edge": [1, 2], "which": "y",
                               "graph": "G", "message": "funnel m"}
