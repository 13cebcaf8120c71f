"""Pins of the simulation's breach and Assumption 3 checks: the breach value is at or past the
threshold it claims to cross, and the exact Assumption 3 check at t = 0 also runs when the
design's own state is passed as an argument."""

from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import ppc_verify as pv
from ppc_verify.design import InitialState
from ppc_verify.simulation import event_root, simulate

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "examples" / "hou-cheng-2024.json"


def _boundary_state(design: pv.Design, agent: int, x0: Fraction) -> InitialState:
    """Every agent at 0 but ``agent``, whose position is ``x0`` (velocities 0)."""
    xs: list[Fraction | tuple[Fraction, ...]] = [Fraction(0)] * design.agents
    xs[agent - 1] = x0
    return InitialState(x=xs, v=[Fraction(0) for _ in range(design.agents)])


@pytest.mark.parametrize("agent", [2, 4])
def test_breach_value_is_at_or_past_the_threshold_it_claims(agent: int) -> None:
    # the paper's design with agent `agent` at 99 % of x0 = 4.95 (the counterexample's start,
    # 1 % inside): the closed loop leaves the y funnel before t = 1/10; before the fix brentq's
    # answer moved one ulp and the reported |ŷ| was 0.9999989999999999 < 0.999999
    design = pv.load_design(PAPER)
    x0 = Fraction(495, 100) * Fraction(99, 100)
    cx = design.model_copy(update={"initial_state": _boundary_state(design, agent, x0)})
    result = simulate(cx, horizon=Fraction(1, 10))
    assert result.status == "funnel-breach"
    claimed = re.search(r"≥ ([0-9.]+)\)", result.message)
    assert claimed is not None
    assert result.value is not None and abs(result.value) >= float(claimed.group(1))


class _Scalar:
    """A stand-in model whose one edge value ŷ is the dense output's one number (no ẑ)."""

    def normalized(self, g: object, t: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(s, dtype=float).reshape(1, 1), np.zeros((0, 1))


@pytest.mark.parametrize("limit", [0.3, 0.999999, 1 / 3])
def test_root_returns_the_first_float_at_or_past_the_limit(limit: float) -> None:
    # ŷ(t) = t crosses `limit` at t = limit itself: the located instant is that float exactly
    # (at or past the limit, and the float before it is below)
    t_ev, s_ev = event_root(_Scalar(), None, lambda t: np.array([t]), 0.0, 1.0, limit)  # type: ignore[arg-type]
    assert t_ev == limit and float(s_ev[0]) >= limit
    assert np.nextafter(t_ev, 0.0) < limit


def test_root_keeps_the_flagging_state_when_the_interpolant_disagrees() -> None:
    # the step's end state flagged |ŷ| = 1 but the dense output there says 0.5: the state
    # reported is the flagging one (its value is at the limit), at the step's end
    flagged = np.array([1.0])
    t_ev, s_ev = event_root(_Scalar(), None, lambda t: np.array([0.5]), 0.0, 2.0, 0.9, flagged)  # type: ignore[arg-type]
    assert t_ev == 2.0 and s_ev.tolist() == [1.0]
    t_ev, s_ev = event_root(_Scalar(), None, lambda t: np.array([0.5]), 0.0, 2.0, 0.9)  # type: ignore[arg-type]
    assert t_ev == 2.0 and s_ev.tolist() == [0.5]  # no flagging state given: the interpolant's


def test_root_at_the_lower_end_when_already_past() -> None:
    t_ev, s_ev = event_root(_Scalar(), None, lambda t: np.array([0.95]), 0.25, 2.0, 0.9)  # type: ignore[arg-type]
    assert t_ev == 0.25 and s_ev.tolist() == [0.95]


_GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5,
          "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
_EXP = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}


def _two_agents(x1: str) -> pv.Design:
    return pv.Design.model_validate({
        "schema_version": 1, "agents": 2, "graphs": {"G": [[1, 2]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": _EXP, "z": _EXP}, "gains": _GAINS,
        "initial_state": {"x": [x1, 0], "v": [0, 0]},
    })


@pytest.mark.parametrize("how", ["none", "same object", "equal copy"])
def test_exact_assumption3_at_zero_also_for_the_designs_own_state_passed_in(how: str) -> None:
    # x1 = 5 − 10⁻²⁰ is 5.0 as a float (|ŷ| = 1: outside by floats) but strictly inside the open
    # funnel ρ_y(0) = 5 exactly: the design's state passes Assumption 3 at t = 0 however it is given
    design = _two_agents("4.99999999999999999999")
    assert float(Fraction("4.99999999999999999999")) == 5.0
    state = {"none": None, "same object": design.initial_state,
             "equal copy": InitialState.model_validate({"x": ["4.99999999999999999999", 0], "v": [0, 0]})}[how]
    result = simulate(design, initial_state=state, horizon=Fraction(1, 100))
    assert result.status != "assumption3-violated", result.message


def test_a_float_state_on_the_boundary_is_outside() -> None:
    # the same numbers as floats (x1 = 5.0 = ρ_y(0)) are on the boundary: violated, |ŷ| = 1
    design = _two_agents("4.99999999999999999999")
    result = simulate(design, initial_state=([5.0, 0.0], [0.0, 0.0]), horizon=Fraction(1, 100))
    assert result.status == "assumption3-violated" and result.value == 1.0 and result.t_event == 0.0


def test_the_sampler_accepts_a_closed_cycle_strictly_inside_its_bounds() -> None:
    # a triangle in the first graph: the forest draws two edges in [−0.9, 0.9]·ρ(0); the third
    # closes the cycle (the sum of the two, up to 1.8) and is accepted only strictly below 0.95;
    # the later graph's edges [3, 4], [4, 2]: one is a tree edge (drawn within 0.5), the other
    # closes a cycle and is accepted strictly below 0.5 + 0.1
    from ppc_verify.design import sample_initial_states

    design = pv.Design.model_validate({
        "schema_version": 1, "agents": 4, "graphs": {"G": [[1, 2], [2, 3], [1, 3]], "H": [[3, 4], [4, 2]]},
        "switching": {"sequence": ["G", "H"], "dwell_time": 1, "repeat": True},
        "performance": {"y": _EXP, "z": _EXP}, "gains": _GAINS,
    })
    states = sample_initial_states(design, 300, 7)
    first = np.array([[abs(x[i - 1, 0] - x[j - 1, 0]) / 5 for i, j in ((1, 2), (2, 3), (1, 3))] for x, _ in states])
    later = np.array([[abs(x[i - 1, 0] - x[j - 1, 0]) / 5 for i, j in ((3, 4), (4, 2))] for x, _ in states])
    assert first.max() < 0.95 and first.max() > 0.9  # the acceptance bound, not the draw's, is the limit
    assert 0.5 < later.max() < 0.6 and min(later[:, 0].max(), later[:, 1].max()) <= 0.5
