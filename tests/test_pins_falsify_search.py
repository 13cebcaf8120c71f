"""Pins of the falsifier through its face (`ppc_verify.falsification`): what a work unit carries
to an executor (file and generator graphs as edge lists, an initial state only when inline),
the executors and the order of their results, the option bounds, a small search run to its
count, and the JSON and message of a result."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import ppc_verify as pv
from ppc_verify.design import design_from_data
from ppc_verify.falsification import (
    FalsifyResult,
    FalsifyStatus,
    Found,
    Progress,
    RunKind,
    SearchSpace,
    StopReason,
    design_payload,
    evaluate_population,
    falsify,
    open_executor,
)

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
EXP = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}


def _data(**fields: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": 3, "graphs": {"G": [[1, 2], [2, 3]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP, "z": EXP}, "gains": GAINS, "simulation": {"horizon": "1/10"},
    }
    data.update(fields)
    return data


def test_file_and_generator_graphs_travel_as_edge_lists(tmp_path: Path) -> None:
    # a worker may have no design directory: the file graph and the generator arrive as edges
    (tmp_path / "edges.csv").write_text("1,3\n3,4\n", encoding="utf-8")
    data = _data(agents=4, graphs={"F": {"file": "edges.csv"}, "R": {"path": 4}, "L": [[2, 4]]},
                 switching={"sequence": ["F", "R", "L"], "dwell_time": 1, "repeat": False},
                 initial_state={"sample": {"seed": 3}})
    (tmp_path / "d.json").write_text(json.dumps(data), encoding="utf-8")
    design = pv.load_design(tmp_path / "d.json")
    sent = json.loads(design_payload(design))
    assert sent["graphs"] == {"F": [[1, 3], [3, 4]], "R": [[1, 2], [2, 3], [3, 4]], "L": [[2, 4]]}
    assert "initial_state" not in sent  # sampled, not inline: the falsifier supplies its states
    worker = design_from_data(sent)  # no base directory needed
    assert worker.graph_edges("F").tolist() == [[1, 3], [3, 4]]


def test_an_inline_initial_state_is_sent_as_written() -> None:
    design = design_from_data(_data(initial_state={"x": ["0.1", 0, 0], "v": [0, 0, 0]}))
    sent = json.loads(design_payload(design))
    state = sent["initial_state"]
    assert [Fraction(str(a)) for a in state["x"]] == [Fraction(1, 10), 0, 0] and state["v"] == [0, 0, 0]
    assert sent["graphs"] == {"G": [[1, 2], [2, 3]]}


def test_executors_and_their_descriptions() -> None:
    with pytest.raises(pv.InputError, match="--workers must be at least 1"):
        with open_executor(0):
            pass
    with open_executor(1) as (executor, engine):
        assert engine == "this process"
        assert executor.submit(divmod, 7, 2).result() == (3, 1)
        assert executor.submit(int, "ff", base=16).result() == 255  # keyword arguments too
        failed = executor.submit(divmod, 1, 0)  # delivered through the future, not raised
        assert isinstance(failed.exception(), ZeroDivisionError)


def test_a_population_is_judged_in_order_whatever_the_batch() -> None:
    # three states: two inside (each its own peak |ŷ| = c), one with an edge outside the
    # funnel at t = 0 (an assumption-3 violation): the same kinds in the same order for any batch
    design = design_from_data(_data())
    inside = (np.array([[0.5], [0.0], [0.0]]), np.zeros((3, 1)))   # |ŷ_12| = 0.1
    outside = (np.array([[6.0], [0.0], [0.0]]), np.zeros((3, 1)))  # |ŷ_12| = 1.2 ≥ 1
    states = [inside, outside, inside]
    payload = design_payload(design)
    with open_executor(1) as (executor, _):
        for batch in (1, 2, 4):
            evals = evaluate_population(executor, payload, states, batch, None)
            kinds = [e.kind for e in evals]
            assert kinds == [RunKind.OK, RunKind.ASSUMPTION3_VIOLATION, RunKind.OK], batch
            assert evals[1].robustness == pytest.approx(1 - 1.2) and evals[1].edge == [1, 2]
            assert 0 < evals[0].robustness <= 1 - 0.1 + 1e-12  # the run's peak is at least its start


@pytest.mark.parametrize(("options", "message"), [
    ({"budget": 1e7 + 1}, "--budget"), ({"budget": math.inf}, "--budget"), ({"budget": 0}, "--budget"),
    ({"population": 4097}, "--population"), ({"seed": 2**32}, "--seed"), ({"batch": 4097}, "--batch"),
    ({"stop_on": "all"}, "stop_on"), ({"region": 1.0}, "--region"),
])
def test_option_bounds(options: dict[str, Any], message: str) -> None:
    design = design_from_data(_data())
    with pytest.raises(pv.InputError, match=message):
        falsify(design, **options)


def test_phi_is_required() -> None:
    gains = {k: v for k, v in GAINS.items() if k != "phi"}
    with pytest.raises(pv.InputError, match="gains.phi"):
        falsify(design_from_data(_data(gains=gains)), max_sims=2)


def test_a_search_runs_to_its_count_at_the_bounds_of_its_options() -> None:
    # population 2, seed 2³² − 1, batch 1: the largest seed and the smallest sizes are accepted;
    # 3 simulations: the Halton start (2), then one of CMA-ES's first generation (cut to the count)
    seen: list[Progress] = []
    result = falsify(design_from_data(_data()), max_sims=3, population=2, seed=2**32 - 1, batch=1,
                     region=0.5, progress=seen.append)
    assert result.simulations == 3 and result.stopped is StopReason.MAX_SIMS
    assert result.status is FalsifyStatus.NONE_FOUND and result.counterexamples == []
    assert [h["simulations"] for h in result.history] == [2, 3]
    assert [h["phase"] for h in result.history] == ["start", "cma-0"]
    assert [p.simulations for p in seen if p.phase != "compiling"] == [2, 3]
    assert sum(result.counts.values()) == 3 and result.counts[RunKind.OK] == 3
    assert result.engine == "this process" and result.workers == 1 and result.population == 2
    assert result.coordinates == 4 and result.region == 0.5 and result.dimension == 1
    # every run started with |ŷ|, |ẑ| ≤ 1/2 and stayed inside: 0 < r
    assert result.min_robustness is not None and 0 < result.min_robustness < 1
    assert result.worst is not None and result.worst.robustness == result.min_robustness
    assert result.message().startswith("no counterexample was found within the budget")
    assert "tried 3 admissible" in result.message()
    out = result.to_json()
    assert out["status"] == "none-found" and out["edge"] is None and out["t_event"] is None
    assert out["search"]["coordinates"] == 4 and out["search"]["seed"] == 2**32 - 1
    assert len(out["initial_state"]["x"]) == 3 and not isinstance(out["initial_state"]["x"][0], list)


def _found(kind: RunKind) -> Found:
    return Found(kind, -0.5, [[1.0, 2.0], [3.0, 4.0]], [[0.0, 0.0], [0.0, 0.0]], 0.25, [1, 2], "z", "G", "m", 7)


def _result(**fields: Any) -> FalsifyResult:
    base: dict[str, Any] = dict(status=FalsifyStatus.NONE_FOUND, min_robustness=None, simulations=9, seconds=1.23456,
                                stopped=StopReason.BUDGET, dimension=2, region=0.9, seed=1, population=4, workers=1,
                                engine="this process", search_space="s")
    base.update(fields)
    return FalsifyResult(**base)


def test_found_initial_state_keeps_rows_for_a_dimension_above_one() -> None:
    found = _found(RunKind.ASSUMPTION3_VIOLATION)
    assert found.initial_state(2) == {"x": [[1.0, 2.0], [3.0, 4.0]], "v": [[0.0, 0.0], [0.0, 0.0]]}
    assert found.initial_state(1) == {"x": [1.0, 3.0], "v": [0.0, 0.0]}
    assert found.to_json(2)["kind"] == "assumption3-violation" and found.to_json(2)["simulation"] == 7


def test_result_json_of_an_assumption3_search_and_the_unfinished_note() -> None:
    a3 = _found(RunKind.ASSUMPTION3_VIOLATION)
    result = _result(status=FalsifyStatus.ASSUMPTION3_VIOLATION, assumption3_violations=[a3],
                     counts={RunKind.ERROR: 2, RunKind.OK: 7}, compile_seconds=0.5)
    out = result.to_json()
    assert out["t_event"] == 0.25 and out["edge"] == [1, 2] and out["which"] == "z"
    assert out["initial_state"] == a3.initial_state(2) and out["seconds"] == 1.235
    assert out["compile_seconds"] == 0.5 and out["counterexamples"] == []
    assert "this does not refute the theorem" in out["message"]
    assert out["message"].endswith("; 2 of the runs could not be completed (work or time budget, integrator "
                                   "failure: see simulation.max_steps, simulation.wall_time)")
    assert "compile_seconds" not in _result().to_json() and _result().to_json()["initial_state"] is None
    ok = _found(RunKind.OK)
    plain = _result(worst=ok).to_json()
    assert plain["initial_state"] == ok.initial_state(2) and plain["edge"] is None and plain["which"] is None
    assert _result().message() == ("no counterexample was found within the budget: this is evidence, not a "
                                   "proof — the search tried 9 admissible initial states")


def test_progress_rate() -> None:
    assert Progress(0, "start", 10, 0.5, 4.0).rate == 2.5
    assert Progress(0, "start", 10, 0.5, 0.0).rate == 0.0


def test_region_bounds_of_the_search_space() -> None:
    design = design_from_data(_data())
    for region in (0.0, 1.0, -0.5):
        with pytest.raises(pv.InputError, match="--region must be in"):
            SearchSpace(design, region)
    space = SearchSpace(design, 0.999)
    x, v = space.state(np.array([1.0, 1.0, -1.0, 1.0]))
    # path 1–2–3 rooted at agent 1: x1 − x2 = c·ρ, x2 − x3 = c·ρ (the forest's own orientation
    # up to sign): |ŷ| = c on both edges, exactly at the region's bound
    assert abs(x[0, 0] - x[1, 0]) / 5 == pytest.approx(0.999) and abs(x[1, 0] - x[2, 0]) / 5 == pytest.approx(0.999)
    assert np.abs(space.state(np.full(4, 7.0))[0]).max() == pytest.approx(np.abs(space.state(np.ones(4))[0]).max())


def test_the_json_of_a_result_and_of_a_violation_key_by_key() -> None:
    # the keys of docs/falsify.md, 'The JSON output', each with the value it carries
    a3 = _found(RunKind.ASSUMPTION3_VIOLATION)
    history = [{"generation": 0, "phase": "start", "simulations": 9, "best_robustness": -0.5, "seconds": 1.2}]
    result = _result(status=FalsifyStatus.ASSUMPTION3_VIOLATION, min_robustness=-0.5, assumption3_violations=[a3],
                     counts={RunKind.OK: 8, RunKind.ASSUMPTION3_VIOLATION: 1}, history=history, coordinates=4,
                     compile_seconds=0.5004)
    found = {"kind": "assumption3-violation", "robustness": -0.5,
             "initial_state": {"x": [[1.0, 2.0], [3.0, 4.0]], "v": [[0.0, 0.0], [0.0, 0.0]]}, "t_event": 0.25,
             "edge": [1, 2], "which": "z", "graph": "G", "simulation": 7, "message": "m"}
    assert a3.to_json(2) == found
    assert result.to_json() == {
        "status": "assumption3-violation", "min_robustness": -0.5, "simulations": 9, "seconds": 1.235,
        "compile_seconds": 0.5, "initial_state": found["initial_state"], "t_event": 0.25, "edge": [1, 2],
        "which": "z", "message": result.message(), "stopped": "budget",
        "counts": {"ok": 8, "assumption3-violation": 1}, "counterexamples": [], "assumption3_violations": [found],
        "search": {"coordinates": 4, "region": 0.9, "seed": 1, "population": 4, "workers": 1,
                   "engine": "this process", "space": "s"},
        "history": history,
    }


def _switching_design() -> pv.Design:
    # agent 3 is a free component on G (shifted by u · 5); H brings in edge [2, 3] at t = 1, where
    # that edge's funnel has shrunk to ρ(1) = 0.001 + 5 e^{−20} ≈ 0.001: almost every state
    # switches it in outside (an assumption-3 violation), none breaches on G first
    narrow = {"family": "exponential", "rho0": 5, "rho_inf": "0.001", "rate": 20}
    return design_from_data(_data(
        graphs={"G": [[1, 2]], "H": [[2, 3]]}, switching={"sequence": ["G", "H"], "dwell_time": 1, "repeat": False},
        performance={"y": EXP, "z": EXP, "edges": {"2-3": {"y": narrow, "z": narrow}}},
        simulation={"horizon": "3/2"}))


def test_assumption3_violations_alone_do_not_stop_the_default_search_and_stop_on_any_does() -> None:
    design = _switching_design()
    default = falsify(design, max_sims=4, population=2, region=0.5)
    assert default.status is FalsifyStatus.ASSUMPTION3_VIOLATION and default.stopped is StopReason.MAX_SIMS
    assert default.simulations == 4 and default.counterexamples == []
    assert default.assumption3_violations and all(f.t_event == 1.0 and f.edge == [2, 3]
                                                  for f in default.assumption3_violations)
    any_kind = falsify(design, max_sims=4, population=2, region=0.5, stop_on="any")
    assert any_kind.stopped is StopReason.ASSUMPTION3_VIOLATION and any_kind.simulations == 2
    assert any_kind.status is FalsifyStatus.ASSUMPTION3_VIOLATION


def test_the_verdict_lines_of_each_status() -> None:
    # docs/falsify.md: a counterexample refutes Theorem 1's conclusion; assumption-3 violations
    # only break its hypothesis; nothing found is evidence, not a proof — with the count tried
    ce = _result(status=FalsifyStatus.COUNTEREXAMPLE, counterexamples=[_found(RunKind.COUNTEREXAMPLE)])
    assert ce.message() == ("counterexample: from an admissible initial state the closed loop leaves a funnel "
                            "inside a dwell segment with Assumption 3 holding at every switch before: "
                            "Theorem 1's conclusion fails for this design")
    a3 = _result(status=FalsifyStatus.ASSUMPTION3_VIOLATION, simulations=12)
    assert a3.message() == ("no counterexample; assumption-3 violations only: from some admissible initial "
                            "states an edge switches in outside its funnel, so the theorem's hypothesis "
                            "fails there (this does not refute the theorem). no counterexample was found "
                            "within the budget: this is evidence, not a proof — the search tried 12 "
                            "admissible initial states")
