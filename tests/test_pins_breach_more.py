"""More pins of the simulation's breach logic through its face (`ppc_verify.simulation`): an edge
that starts closer to the funnel boundary than the breach margin gets the threshold halfway
between its entry value and 1 (`|ŝ| ≥ (1 + w)/2`), not an immediate breach at its entry."""

from __future__ import annotations

import re
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify.simulation import SimulationStatus, simulate

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
EXP = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}


def _design(**fields: Any) -> pv.Design:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": 3, "graphs": {"G": [[1, 2], [2, 3]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP, "z": EXP}, "gains": GAINS, "simulation": {"horizon": "1/10"},
    }
    data.update(fields)
    return pv.Design.model_validate(data)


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
