"""A run that comes within 1e-5 of the funnel boundary and turns back must stay ``ok``: the
breach threshold is 1 − 1e-6, not looser (a looser one reports a breach that never happens)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ppc_verify.design import design_from_data
from ppc_verify.simulation import simulate, validate

PHI, RHO_Z, V0 = 0.1, 100.0, 17.27
# two agents, one edge, constant funnels ρ_y = 1, ρ_z = 100: y = x1 − x2 rises from 0 with
# z = v1 − v2 = 17.27 and is turned back by the ρ_y barrier at about 1 − 1e-5
NEAR_MISS: dict[str, Any] = {
    "schema_version": 1, "name": "near-miss", "agents": 2, "dimension": 1,
    "graphs": {"G": [[1, 2]]}, "switching": {"sequence": ["G"], "dwell_time": 1},
    "performance": {"y": {"family": "exponential", "rho0": 1, "rho_inf": 1, "rate": 0},
                    "z": {"family": "exponential", "rho0": 100, "rho_inf": 100, "rate": 0}},
    "gains": {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a4": 0.1,
              "phi": PHI},
    "initial_state": {"x": [0, 0], "v": [V0, 0]},
    "simulation": {"horizon": 0.5},
}


def _independent_peak() -> float:
    """Peak of ŷ by a separate integration of the edge's own ODE (protocol (u1), paper J):
    ẏ = z, ż = u1 − u2 = −2 (J(ŷ) ε(ŷ) + φ J(ẑ) ε(ẑ)), with DOP853 at rtol 1e-13, stopped at z = 0."""

    def transform(s: float) -> float:
        return 2 / (1 - s * s) * math.log((1 + s) / (1 - s))

    def rhs(_t: float, u: np.ndarray) -> list[float]:
        y, z = u
        return [z, -2 * (transform(y) + PHI * transform(z / RHO_Z))]

    def turn(_t: float, u: np.ndarray) -> float:
        return float(u[1])

    turn.terminal = True  # type: ignore[attr-defined]
    turn.direction = -1  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0, 0.5), [0.0, V0], method="DOP853", rtol=1e-13, atol=1e-15, events=turn)
    return float(sol.y_events[0][0][0])


def test_a_near_miss_stays_ok() -> None:
    peak = _independent_peak()
    assert 1 - 1e-4 < peak < 1 - 1e-6  # the run really is a near miss, between the thresholds
    design = design_from_data(NEAR_MISS)
    outcome = validate(design)
    assert outcome.status == "ok", outcome.to_json()
    result = simulate(design)
    assert result.status == "ok"
    # the reported maximum agrees with the independent peak, to what the tolerances resolve
    assert abs(result.max_abs_yhat - peak) < 1e-8
    # a threshold of 1 − 1e-4 would call this run a breach
    assert simulate(design, breach_margin=1e-4).status == "funnel-breach"


def test_check_lists_a_breach_and_not_a_near_miss() -> None:
    from ppc_verify.verdict import check, failure_items

    near = check(design_from_data(NEAR_MISS))
    assert near.simulation.status == "ok"
    assert "simulation" not in [cid for cid, _ in failure_items(near)]
    # 25 instead of 17.27: the barrier is reached (|ŷ| ≥ 1 − 1e-6), a breach inside the segment
    breach = check(design_from_data({**NEAR_MISS, "initial_state": {"x": [0, 0], "v": [25, 0]}}))
    assert breach.simulation.status == "funnel-breach"
    assert "simulation" in [cid for cid, _ in failure_items(breach)] and breach.verdict == "fail"
