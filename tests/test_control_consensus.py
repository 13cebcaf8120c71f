"""Control effort and consensus: the simulated peak |u| and the consensus time of the
paper's compatible example agree with an independent integration written here from the paper's
equations (not the package's simulator); ``limits.u_max`` and ``simulation.consensus.require``
are judged by ``check``, with their own failure lines and rules in every format.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ppc_verify import CheckReport
from ppc_verify.design import design_from_data
from ppc_verify.report import REPORTERS
from ppc_verify.simulation import ControlSummary, SimulationResult, ValidationOutcome, simulate
from ppc_verify.verdict import check

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
TOLERANCE = 0.01  # the example's disagreement falls below 1/100 before t = 5 (not below 1/1000)


def example(**changes: Any) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    for key, value in changes.items():
        if key == "consensus":
            data["simulation"] = {**data["simulation"], "consensus": value}
        else:
            data[key] = value
    return data


# -- the independent integration (the paper's equations (1), (u1), written out) ------------------

GRAPHS = {"G1": [(1, 2), (3, 4)], "G2": [(2, 3), (4, 5)], "G3": [(1, 5), (2, 4)]}
CYCLE = ["G1", "G2", "G3"]
DWELL, HORIZON, PHI = 0.1, 5.0, 1.0


def rho_y(t: float) -> float:
    return (5 - 0.1) * math.exp(-t) + 0.1


def rho_z(t: float) -> float:
    return (5 - 0.1) * math.exp(-0.8 * t) + 0.1


def force(s: float) -> float:
    """J(s) ε(s) with ε = ln((1 + s)/(1 − s)) and the paper's J = 2/(1 − s²)."""
    return 2.0 / (1.0 - s * s) * math.log((1.0 + s) / (1.0 - s))


def control(t: float, state: np.ndarray, graph: str) -> np.ndarray:
    """u_i = −Σ_l b_il (F(ŷ_l) + φ F(ẑ_l)), b_il = +1 at the tail i, −1 at the head j."""
    x, v = state[:5], state[5:]
    u = np.zeros(5)
    for i, j in GRAPHS[graph]:
        f = force((x[i - 1] - x[j - 1]) / rho_y(t)) + PHI * force((v[i - 1] - v[j - 1]) / rho_z(t))
        u[i - 1] -= f
        u[j - 1] += f
    return u


def independent() -> dict[str, float]:
    """Peak |u| (and its instant) and the consensus time, from solve_ivp (DOP853, rtol 1e-12)
    segment by segment, |u| sampled densely and refined, the last crossing located by brentq."""
    data = example()
    state = np.array(data["initial_state"]["x"] + data["initial_state"]["v"], dtype=float)
    segments = round(HORIZON / DWELL)
    peak, t_peak = 0.0, 0.0
    last_above: tuple[Any, float, float] | None = None  # (dense output, t_lo, t_hi) of the last crossing

    def disagreement(s: np.ndarray) -> float:
        return max(float(s[:5].max() - s[:5].min()), float(s[5:].max() - s[5:].min()))

    for k in range(segments):
        t0, t1, graph = k * DWELL, (k + 1) * DWELL, CYCLE[k % 3]
        sol = solve_ivp(lambda t, s, g=graph: np.concatenate([s[5:], control(t, s, g)]), (t0, t1), state,
                        method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
        grid = np.linspace(t0, t1, 401)
        states = sol.sol(grid)
        mags = [float(np.abs(control(t, states[:, n], graph)).max()) for n, t in enumerate(grid)]
        n = int(np.argmax(mags))
        best, t_best = mags[n], float(grid[n])
        if 0 < n < len(grid) - 1:  # an interior maximum: refine on the dense output
            found = minimize_scalar(lambda t, d=sol.sol, g=graph: -float(np.abs(control(t, d(t), g)).max()),
                                    bounds=(grid[n - 1], grid[n + 1]), method="bounded",
                                    options={"xatol": 1e-13})
            best, t_best = max((best, t_best), (-float(found.fun), float(found.x)))
        if best > peak:
            peak, t_peak = best, t_best
        values = [disagreement(states[:, m]) for m in range(len(grid))]
        for m in range(1, len(grid)):
            if values[m - 1] >= TOLERANCE > values[m]:
                last_above = (sol.sol, float(grid[m - 1]), float(grid[m]))
            elif values[m] >= TOLERANCE:
                last_above = None
        state = sol.y[:, -1]
    assert last_above is not None
    dense, lo, hi = last_above
    crossing = brentq(lambda t: disagreement(dense(t)) - TOLERANCE, lo, hi, xtol=1e-14, rtol=1e-14)
    return {"peak": peak, "t_peak": t_peak, "time": crossing}


@pytest.fixture(scope="module")
def reference() -> dict[str, float]:
    return independent()


def test_peak_and_consensus_time_agree_with_an_independent_integration(reference: dict[str, float]) -> None:
    design = design_from_data(example(consensus={"tolerance": TOLERANCE}))
    result = simulate(design, rtol=1e-10, atol=1e-12)
    assert result.ok and result.control is not None and result.consensus is not None
    assert result.control.peak == pytest.approx(reference["peak"], rel=1e-6)
    assert result.control.t == pytest.approx(reference["t_peak"], abs=1e-6)
    # at the peak (t = 0.2, edge (1, 5) of G3) agents 1 and 5 receive ∓ the same force
    assert result.control.agent in (1, 5) and result.control.coordinate == 0
    assert result.consensus.time == pytest.approx(reference["time"], rel=1e-6)
    assert result.consensus.tolerance == Fraction(1, 100)
    assert result.consensus.position < TOLERANCE and result.consensus.velocity < TOLERANCE
    assert result.consensus.rate is not None and result.consensus.rate > 0


def test_rms_is_the_time_average_of_the_recorded_control() -> None:
    """The RMS of the summary (trapezoid on the steps) against the recorded u (a second estimate)."""
    result = simulate(design_from_data(example()), keep_trajectories=True, output_points=5001)
    traj = result.trajectories
    assert traj is not None and traj.u is not None and result.control is not None
    mean_square = (traj.u ** 2).mean(axis=(1, 2))
    rms = math.sqrt(float(np.trapezoid(mean_square, traj.times)) / result.t_final)
    assert result.control.rms == pytest.approx(rms, rel=1e-3)
    assert float(np.abs(traj.u).max()) <= result.control.peak * (1 + 1e-12)


def test_the_limit_is_an_exact_comparison_of_the_float_peak() -> None:
    """``within``: the float peak's exact value against the exact u_max (equal is within)."""
    run = SimulationResult("ok", "", 1.0, 1.0, "paper", control=ControlSummary(0.5, 2, 0, 0.25, 0.1))

    def within(u_max: Fraction) -> Any:
        outcome = ValidationOutcome("ok", 0.1, 0.1, None, None, None, 1, "", (run,), u_max=u_max)
        return outcome.control_json()

    assert within(Fraction(1, 2))["within"] is True
    assert within(Fraction(1, 2) - Fraction(1, 10**30))["within"] is False
    assert within(Fraction(1, 2))["u_max"] == "1/2" and within(Fraction(1, 2))["agent"] == 2


@pytest.fixture(scope="module")
def reports() -> dict[str, CheckReport]:
    return {
        "below": check(design_from_data(example(limits={"u_max": 13})), file="below.json"),
        "above": check(design_from_data(example(limits={"u_max": 14}))),
        "unreached": check(design_from_data(example(consensus={"require": True}))),
        "reached": check(design_from_data(example(consensus={"tolerance": "1/100", "require": True}))),
    }


def test_u_max_below_the_peak_fails_above_passes(reports: dict[str, CheckReport]) -> None:
    below, above = reports["below"], reports["above"]
    assert below.verdict == "fail" and [f.rule for f in below.failure_records] == ["UMAX"]
    assert below.failures[0].startswith("limits.u_max: the simulated peak |u| = 13.27")
    assert below.simulation.control is not None and below.simulation.control.within is False
    assert below.simulation.status == "ok"  # the funnels hold: the limit fails on its own
    assert above.verdict == "pass" and above.simulation.control is not None
    assert above.simulation.control.within is True and above.simulation.control.u_max == "14"


def test_required_consensus_not_reached_fails(reports: dict[str, CheckReport]) -> None:
    unreached, reached = reports["unreached"], reports["reached"]
    assert unreached.verdict == "fail" and [f.rule for f in unreached.failure_records] == ["CONS"]
    assert unreached.simulation.consensus is not None and unreached.simulation.consensus.reached is False
    assert unreached.simulation.consensus.time is None
    assert reached.verdict == "pass" and reached.simulation.consensus is not None
    assert reached.simulation.consensus.reached is True and reached.simulation.consensus.tolerance == "1/100"


def test_default_consensus_is_reported_not_judged() -> None:
    report = check(design_from_data(example()))
    assert report.verdict == "pass" and report.simulation.consensus is not None
    assert report.simulation.consensus.tolerance == "1/1000" and report.simulation.consensus.required is False
    assert report.simulation.control is not None and report.simulation.control.u_max is None


@pytest.mark.parametrize("fmt", sorted(REPORTERS))
def test_every_format_carries_the_limit_failure(reports: dict[str, CheckReport], fmt: str) -> None:
    text = REPORTERS[fmt]().render([reports["below"]])
    if fmt == "verdicts":
        assert "limits.u_max" in text
    elif fmt == "sarif":
        log = json.loads(text)
        rules = [r["id"] for r in log["runs"][0]["tool"]["driver"]["rules"]]
        assert "UMAX" in rules and "CONS" in rules
        assert [r["ruleId"] for r in log["runs"][0]["results"]] == ["UMAX"]
    else:
        assert "limits.u_max" in text and "13.27" in text, fmt


def test_report_round_trips_with_the_new_blocks(reports: dict[str, CheckReport]) -> None:
    from ppc_verify.verdict import failure_records

    data = reports["below"].model_dump(mode="json")
    assert set(data["simulation"]["control"]) == {"peak", "agent", "coordinate", "t", "rms", "run", "u_max", "within"}
    assert set(data["simulation"]["consensus"]) == {"position", "velocity", "time", "rate", "tolerance", "required",
                                                    "reached"}
    back = CheckReport.model_validate(data)
    assert back == reports["below"] and [f.rule for f in failure_records(back)] == ["UMAX"]
