"""More pins of the simulation's breach logic through its face (`ppc_verify.simulation`): an edge
that starts closer to the funnel boundary than the breach margin gets the threshold halfway
between its entry value and 1 (`|ŝ| ≥ (1 + w)/2`), not an immediate breach at its entry; a breach
on ŷ (the paper's counterexample start) is located and named on ŷ, and in two dimensions names
its coordinate, at the instant of the one-dimensional run (the coordinates are decoupled)."""

from __future__ import annotations

import json
import re
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify.simulation import SimulationStatus, simulate
from tests.test_pins_breach import _design  # the same three-agent path design

PAPER = Path(__file__).resolve().parent / "cases" / "fail-f1-paper-counterexample" / "design.json"


@pytest.mark.parametrize(("x1", "threshold"), [
    # ŷ_12(0) = x1/ρ_y(0) = x1/5 = w, inside (Assumption 3 holds) but past the margin 1 − 10⁻⁶;
    # the segment's threshold is (1 + w)/2
    ("4.9999995", "0.99999995"),      # w = 1 − 10⁻⁷
    ("4.999999995", "0.999999999"),   # w = 1 − 10⁻⁹
])
def test_an_edge_entering_past_the_margin_gets_the_halfway_threshold(x1: str, threshold: str) -> None:
    result = simulate(_design(), initial_state=([x1, 0, 0], [0, 0, 0]))
    assert result.status is SimulationStatus.FUNNEL_BREACH
    assert result.t_event is not None and result.t_event > 0     # not at the entry value
    head = re.escape(f"reached the funnel boundary (|{'ŷ' if result.which == 'y' else 'ẑ'}| ≥ {threshold}) "
                     "on edge [1, 2] of graph 'G' at t = ")
    assert re.search(head, result.message), result.message


def test_an_edge_entering_inside_the_margin_keeps_the_margin() -> None:
    # w = 0.99999 < 1 − 10⁻⁶: the threshold is the margin's, 0.999999
    result = simulate(_design(), initial_state=(["4.99995", 0, 0], [0, 0, 0]))
    assert result.status is SimulationStatus.FUNNEL_BREACH
    assert result.t_event is not None and result.t_event > 0
    assert "≥ 0.999999) on edge [1, 2] of graph 'G'" in result.message


def _paper_breach(dimension: int) -> pv.SimulationResult:
    data = json.loads(PAPER.read_text(encoding="utf-8"))
    data["dimension"] = dimension
    # ŷ_12(0) = 4.95/ρ_y(0) = 0.99, ẑ = 0, every other edge at rest: ρ_y shrinks faster than the
    # edge can follow (F1 fails at t = 0), so ŷ reaches the boundary first (test_counterexample.py)
    x: list[Any] = [4.95, 0, 0, 0, 0] if dimension == 1 else [[0, 4.95], [0, 0], [0, 0], [0, 0], [0, 0]]
    v: list[Any] = [0] * 5 if dimension == 1 else [[0, 0]] * 5
    data["initial_state"] = {"x": x, "v": v}
    return simulate(pv.Design.model_validate(data), horizon=Fraction(1, 10))


def test_a_breach_on_yhat_is_located_and_named_on_yhat() -> None:
    one, two = _paper_breach(1), _paper_breach(2)
    for result in (one, two):
        assert result.status is SimulationStatus.FUNNEL_BREACH
        assert result.which == "y" and result.edge == [1, 2] and result.graph == "G1"
        assert result.value is not None and 0.999999 <= result.value < 1   # ŷ_12 = (x1 − x2)/ρ_y > 0
        assert result.t_event is not None and 0 < result.t_event < 0.1
    assert one.coordinate == 0 and two.coordinate == 1
    assert two.t_event == pytest.approx(one.t_event, rel=1e-9)
    head = "|ŷ| reached the funnel boundary (|ŷ| ≥ 0.999999) on edge [1, 2] of graph 'G1' at t = "
    assert one.message.startswith(head + f"{one.t_event:.9g}: the closed loop leaves the y funnel")
    assert two.message.startswith(head + f"{two.t_event:.9g}, coordinate 2: the closed loop leaves the y funnel")
