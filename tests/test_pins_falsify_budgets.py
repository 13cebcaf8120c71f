"""Pins of the falsifier's time rules through its face (docs/falsify.md, 'The optimizer'):
``--find-region`` makes seven probes by default, each with ``budget / 7`` seconds, or none with
``--max-sims`` and no ``--budget`` (each probe runs to the count); the control objective shares
a work unit's wall time among its runs. The probes' objective is registered in `OBJECTIVES`
and judges a run from its start: above ``THRESHOLD`` it is an assumption-3 violation."""

from __future__ import annotations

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
    RegionInterrupted,
    RunKind,
    design_payload,
    evaluate,
    evaluate_population,
    falsify,
    find_region,
    open_executor,
)
from tests.test_pins_falsify_search import _data  # the three-agent path design, ρ = 4.9 e^{−1.5t} + 0.1

THRESHOLD = 0.3


class _Threshold(Objective):
    """A run's peak is its start's; above ``THRESHOLD`` a violation. Each work unit sleeps
    ``pause`` seconds (a slow simulation)."""

    pause: float = 0.0

    def simulate(self, design: pv.Design, starts: Any, wall_time: float) -> list[Any]:
        time.sleep(self.pause)
        out = []
        for x, v in starts:
            a, b = np.asarray(x, dtype=float)[:, 0], np.asarray(v, dtype=float)[:, 0]
            peak = float(max(np.abs(np.diff(a)).max(), np.abs(np.diff(b)).max()) / 5.0)
            out.append(SimpleNamespace(status="ok", max_abs_yhat=peak, max_abs_zhat=0.0, t_event=None, t_final=0.1,
                                       horizon=0.1, value=None, edge=None, which=None, graph=None, message=""))
        return out

    def judge(self, design: pv.Design, result: Any) -> Any:
        peak = max(result.max_abs_yhat, result.max_abs_zhat)
        if peak <= THRESHOLD:
            return evaluate(result)
        violated: Any = SimpleNamespace(status="assumption3-violated", max_abs_yhat=peak, max_abs_zhat=0.0,
                                        t_event=0.0, t_final=0.0, horizon=0.1, value=1.0 + peak, edge=[1, 2],
                                        which="y", graph="G", message="above the threshold")
        return evaluate(violated)


def _register(monkeypatch: pytest.MonkeyPatch, pause: float = 0.0) -> str:
    objective = _Threshold("threshold", "test", "counterexample: {message}")
    object.__setattr__(objective, "pause", pause)
    monkeypatch.setitem(OBJECTIVES, "threshold", objective)
    return "threshold"


def _bisect(region: float, steps: int, violated: Any) -> list[float]:
    """A second implementation of the documented bisection: the regions probed."""
    lo, hi, c, probed = 0.0, region, region, []
    for _ in range(steps + 1):
        probed.append(c)
        if not violated(c):
            lo = c
            if c == region:
                break
        else:
            hi = c
        c = 0.5 * (lo + hi)
    return probed


def test_find_region_makes_seven_probes_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    name = _register(monkeypatch)
    design = design_from_data(_data())
    options: dict[str, Any] = {"max_sims": 8, "population": 4, "objective": name}

    def violated(c: float) -> bool:
        return falsify(design, region=c, stop_on="any", **options).status is not FalsifyStatus.NONE_FOUND

    expected = _bisect(0.99, 6, violated)
    assert len(expected) == 7 and violated(0.99)
    result = find_region(design, region=0.99, **options)
    assert [p["region"] for p in result.probes] == expected


def test_with_max_sims_and_no_budget_each_probe_runs_to_its_count(monkeypatch: pytest.MonkeyPatch) -> None:
    # 8 generations of 0.2 s each: more than a seventh of the default 10 s, yet the probe runs
    # to its 32 simulations (no time limit)
    name = _register(monkeypatch, pause=0.2)
    result = find_region(design_from_data(_data()), region=0.25, max_sims=32, population=4, objective=name)
    assert [(p["status"], p["simulations"]) for p in result.probes] == [("none-found", 32)]
    assert result.seconds >= 8 * 0.2


def test_each_probe_gets_a_seventh_of_the_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    # 14 s over 7 probes: 2 s each; the first probe finds nothing, so it runs its 2 s and ends
    # the bisection (with 14/5 s or 14/8 s it would run longer or shorter)
    name = _register(monkeypatch, pause=0.02)
    result = find_region(design_from_data(_data()), budget=14.0, region=0.25, population=4, objective=name)
    assert len(result.probes) == 1 and result.probes[0]["status"] == "none-found"
    assert 2.0 <= result.seconds < 2.6


def test_the_control_objective_shares_a_units_wall_time_among_its_runs() -> None:
    # no time left: each run gets the least share, 1 ms, and cannot finish (the design's own
    # wall time would let it finish)
    design = design_from_data(_data(limits={"u_max": 1}))
    starts = [(np.array([[2.0], [0.0], [0.0]]), np.zeros((3, 1)))] * 2
    with open_executor(1) as (executor, _):
        evals = evaluate_population(executor, design_payload(design), starts, 2, 1e-9, "control")
    assert [e.kind for e in evals] == [RunKind.ERROR, RunKind.ERROR]
    assert all(e.message.startswith("wall-time budget of 0.001 s exhausted") for e in evals)


def test_ctrl_c_in_find_region_says_how_long_it_ran(monkeypatch: pytest.MonkeyPatch) -> None:
    name = _register(monkeypatch, pause=0.05)

    def interrupt(progress: Any) -> None:
        raise KeyboardInterrupt

    started = time.monotonic()
    with pytest.raises(RegionInterrupted) as caught:
        find_region(design_from_data(_data()), region=0.25, max_sims=8, population=4, objective=name,
                    progress=interrupt)
    assert 0.05 <= caught.value.result.seconds <= time.monotonic() - started
