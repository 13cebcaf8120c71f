"""Pins of what a search reports, through the falsifier's face: each violation re-simulated alone
(its fields are those `pv.simulate` gives for its start), at most 20 of each kind with ``--all``
(docs/falsify.md), the JSON of a one-dimensional result, the option bounds and their messages,
the message without the ``cma`` package, and the control verdict without a counterexample."""

from __future__ import annotations

import sys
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
    falsify,
)
from tests.test_pins_falsify_search import EXP, _data  # the three-agent path design, ρ = 4.9 e^{−1.5t} + 0.1

NARROW = {"family": "exponential", "rho0": 5, "rho_inf": "0.001", "rate": 200}


def _switching_design() -> pv.Design:
    # agent 3 is a free component on G; H brings in edge [2, 3] at t = 1/10, where its funnel has
    # shrunk to 0.001 + 5 e^{−20} ≈ 0.001: almost every start switches it in outside
    return design_from_data(_data(
        graphs={"G": [[1, 2]], "H": [[2, 3]]},
        switching={"sequence": ["G", "H"], "dwell_time": "1/10", "repeat": False},
        performance={"y": EXP, "z": EXP, "edges": {"2-3": {"y": NARROW, "z": NARROW}}},
        simulation={"horizon": "3/20"}))


def test_all_violations_keeps_twenty_each_as_simulate_gives_them() -> None:
    design = _switching_design()
    result = falsify(design, max_sims=24, population=24, region=0.5, all_violations=True)
    assert result.stopped is StopReason.MAX_SIMS and result.simulations == 24
    kept = result.assumption3_violations
    assert result.counts[RunKind.ASSUMPTION3_VIOLATION] > 20 and len(kept) == 20  # up to 20 of each kind
    indices = [f.simulation for f in kept]
    assert indices == sorted(set(indices)) and 0 <= indices[0] and indices[-1] < 24
    for f in kept:
        alone = pv.simulate(design, initial_state=(np.array(f.x), np.array(f.v)))
        assert alone.status == "assumption3-violated" and f.kind is RunKind.ASSUMPTION3_VIOLATION
        assert alone.value is not None and f.robustness == 1 - abs(alone.value)
        assert (f.t_event, f.edge, f.which, f.graph, f.message) == (
            alone.t_event, alone.edge, alone.which, alone.graph, alone.message)
        assert f.t_event == 0.1 and f.edge == [2, 3] and f.graph == "H"
    assert result.reported is kept[0] and result.to_json()["initial_state"] == kept[0].initial_state(1)


def test_a_violation_confirmed_under_a_time_budget() -> None:
    design = _switching_design()
    result = falsify(design, budget=30.0, max_sims=2, population=2, region=0.5, stop_on="any")
    assert result.stopped is StopReason.ASSUMPTION3_VIOLATION and result.assumption3_violations


def _found(kind: RunKind) -> Found:
    return Found(kind, -0.5, [[1.0], [3.0]], [[0.5], [0.0]], 0.25, [1, 2], "z", "G", "m", 7)


def test_the_json_of_a_one_dimensional_result_has_plain_numbers() -> None:
    # docs/falsify.md, 'The JSON output': "initial_state": {"x": [0.0, -4.57, …]} for dimension 1
    result = FalsifyResult(status=FalsifyStatus.COUNTEREXAMPLE, min_robustness=-0.5, simulations=4, seconds=1.0,
                           stopped=StopReason.COUNTEREXAMPLE, dimension=1, region=0.9, seed=0, population=2,
                           workers=1, engine="this process", search_space="s",
                           counterexamples=[_found(RunKind.COUNTEREXAMPLE)],
                           assumption3_violations=[_found(RunKind.ASSUMPTION3_VIOLATION)])
    out = result.to_json()
    plain = {"x": [1.0, 3.0], "v": [0.5, 0.0]}
    assert out["initial_state"] == plain
    assert out["counterexamples"][0]["initial_state"] == plain
    assert out["assumption3_violations"][0]["initial_state"] == plain


def test_the_control_verdict_without_a_counterexample_kept() -> None:
    result = FalsifyResult(status=FalsifyStatus.COUNTEREXAMPLE, min_robustness=-0.5, simulations=4, seconds=1.0,
                           stopped=StopReason.COUNTEREXAMPLE, dimension=1, region=0.9, seed=0, population=2,
                           workers=1, engine="this process", search_space="s", objective="control")
    assert result.message() == OBJECTIVES["control"].verdict.format(message="")
    assert result.message().startswith("counterexample (objective control): from an admissible initial state  (")


@pytest.mark.parametrize(("options", "message"), [
    ({"budget": 0.0}, "--budget must be a positive number of seconds, got 0.0"),
    ({"budget": -1.0}, "--budget must be a positive number of seconds, got -1.0"),
    ({"budget": 1e7 + 2}, "--budget must be a positive number of seconds, got 10000002.0"),
    ({"budget": float("inf")}, "--budget must be a positive number of seconds, got inf"),
    ({"budget": float("nan")}, "--budget must be a positive number of seconds, got nan"),
    ({"max_sims": 0}, "--max-sims must be at least 1"),
    ({"population": 1}, "--population must be between 2 and 4096"),
    ({"population": 4097}, "--population must be between 2 and 4096"),
    ({"seed": -1}, "--seed must be in [0, 2**32)"),
    ({"seed": 2**32}, "--seed must be in [0, 2**32)"),
    ({"stop_on": "assumption3"}, "stop_on must be 'counterexample' or 'any'"),
    ({"batch": 0}, "--batch must be between 1 and 4096"),
    ({"batch": 4097}, "--batch must be between 1 and 4096"),
])
def test_the_option_bounds_and_their_messages(options: dict[str, Any], message: str) -> None:
    with pytest.raises(pv.InputError) as caught:
        falsify(design_from_data(_data()), **{"max_sims": 1, **options})
    assert str(caught.value) == message


@pytest.mark.parametrize("options", [
    {"budget": 1e7}, {"population": 2}, {"population": 4096}, {"seed": 0}, {"seed": 2**32 - 1},
    {"stop_on": "any"}, {"batch": 1}, {"batch": 4096},
])
def test_the_bounds_of_the_options_are_accepted(options: dict[str, Any]) -> None:
    result = falsify(design_from_data(_data()), **{"max_sims": 1, "region": 0.5, **options})
    assert result.simulations == 1 and result.stopped is StopReason.MAX_SIMS


def test_without_the_cma_package_the_search_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "cma", None)  # `import cma` raises ImportError
    with pytest.raises(pv.InputError) as caught:
        falsify(design_from_data(_data()), max_sims=4, population=2, region=0.5)
    assert str(caught.value) == "falsify needs the cma package (a dependency of ppc-verify): pip install cma"
