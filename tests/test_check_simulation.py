"""check with its validation simulation: the verdict needs every run to stay in its funnels."""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify.cli import main

from .conftest import COMPATIBLE, EXAMPLE

BASE: dict[str, Any] = json.loads(EXAMPLE.read_text())


def design(**changes: Any) -> pv.Design:
    data = copy.deepcopy(BASE)
    data.update(changes)
    return pv.Design.model_validate(data)


def test_reference_simulation_holds_but_the_counterexample_does_not(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["check", "--format", "json", str(EXAMPLE)])
    report = json.loads(capsys.readouterr().out)
    sim = report["simulation"]
    assert sim["status"] == "ok" and sim["runs"] == 1
    # the paper's Fig. 2: from its own initial state both funnels hold with room to spare ...
    assert 0.5 < sim["max_abs_yhat"] < 0.9 and 0.5 < sim["max_abs_zhat"] < 0.95
    # ... but from x = (4.95, 0, 0, 0, 0), v = 0 edge [1, 2] leaves its y funnel in the first dwell segment
    found = report["compatibility"]["counterexample"]
    assert found["status"] == "funnel-breach" and found["which"] == "y" and found["edge"] == [1, 2]
    assert 0 < found["t_event"] <= found["t_bound"] < 0.1
    assert code == 1 and report["verdict"] == "fail"


def test_compatible_variant_passes_with_simulation(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["check", "--format", "json", str(COMPATIBLE)])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["verdict"] == "pass" and report["warnings"] == []
    assert report["simulation"]["status"] == "ok" and report["compatibility"]["holds"] is True


def test_edge_switching_in_outside_its_funnel_fails_at_that_instant() -> None:
    # Two agents, no coupling on [0, 1): y = 2t and z = 2 drift freely. At t = 1 the edge
    # switches in with y = 2 > rho_y(1) = 4.9 e^{-1.5} + 0.1 = 1.193: Assumption 3 fails there.
    d = design(
        agents=2, graphs={"E": [], "G": [[1, 2]]},
        switching={"sequence": ["E", "G"], "dwell_time": 1, "repeat": False},
        initial_state={"x": [0, 0], "v": [1, -1]},
    )
    report = pv.check(d)
    assert report.verdict == "fail"
    assert all(c.holds for c in report.conditions)
    assert report.assumptions is not None and report.assumptions.A2.holds
    assert report.assumptions.A3_initial.holds          # the first graph has no edge
    sim = report.simulation
    assert sim.status == "assumption3-violated"
    assert sim.t_event == pytest.approx(1.0, abs=1e-12)
    assert sim.edge == [1, 2] and sim.which == "y"
    assert any("simulation" in line for line in report.failures)


def test_funnel_too_fast_for_the_protocol_fails_without_crashing() -> None:
    d = design(performance={
        "y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
        "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.001, "rate": 40},
    })
    report = pv.check(d)
    assert report.verdict == "fail"
    assert report.simulation.status in ("funnel-breach", "error", "assumption3-violated")
    dumped = json.dumps(report.model_dump(mode="json"), allow_nan=False)
    assert "NaN" not in dumped


def test_no_simulate_skips() -> None:
    report = pv.check(pv.load_design(COMPATIBLE), simulate=False)
    assert report.simulation.status == "skipped" and report.verdict == "pass"


def test_without_initial_state_samples_are_simulated() -> None:
    data = json.loads(COMPATIBLE.read_text())
    del data["initial_state"]
    data["simulation"] = {"horizon": 2, "samples": 3, "seed": 1}
    report = pv.check(pv.Design.model_validate(data))
    assert report.simulation.runs in (1, 2, 3)
    if report.simulation.status == "ok":
        assert report.simulation.runs == 3 and report.verdict == "pass"
    assert report.assumptions is not None and report.assumptions.A3_initial.holds is None
