"""Pins of the simulation's events through its face (`ppc_verify.simulation`): where and how
Assumption 3 fails (at t = 0 and at a switching instant, on ŷ or ẑ, one coordinate of several,
the count of further edges), the compiled batch's candidate test at the boundary, the side of
the threshold a breach is reported on, and the messages of a clean run and of a refused one."""

from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify.simulation import SimulationStatus, simulate, simulate_batch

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


def test_assumption3_at_zero_names_the_first_edge_and_counts_the_rest() -> None:
    # ρ(0) = 5: ŷ_12 = (x1 − x2)/5 = −6/5, ŷ_23 = (x2 − x3)/5 = 6/5 − 0 … both outside; ẑ inside
    result = simulate(_design(), initial_state=([0, 6, 0], [0, 0, 0]))
    assert result.status is SimulationStatus.ASSUMPTION3_VIOLATED
    assert result.edge == [1, 2] and result.which == "y" and result.graph == "G" and result.coordinate == 0
    assert result.value == pytest.approx(-1.2) and result.t_event == 0.0 and result.t_event_exact == 0
    assert result.message.startswith(
        "Assumption 3 fails at t = 0: edge [1, 2] of graph 'G' switches in with |ŷ| = 1.2 ≥ 1 "
        "(1 more edge values outside); the protocol is undefined there")
    assert "Widen ρ_y at that instant" in result.message


def test_assumption3_on_z_alone_and_on_the_second_coordinate() -> None:
    # ŷ inside (x = 0), ẑ_23 = (v2 − v3)/5 = −7/5 on the second coordinate only
    design = _design(dimension=2)
    result = simulate(design, initial_state=([[0, 0]] * 3, [[0, 0], [0, 0], [0, 7]]))
    assert result.status is SimulationStatus.ASSUMPTION3_VIOLATED
    assert result.edge == [2, 3] and result.which == "z" and result.coordinate == 1
    assert result.value == pytest.approx(-1.4)
    assert "|ẑ| = 1.4 ≥ 1, coordinate 2;" in result.message and "more edge values" not in result.message
    assert "Widen ρ_z" in result.message


def test_assumption3_at_a_switching_instant() -> None:
    # agent 3 is alone in G and sits at x = 100 still; H brings in edge [2, 3] at t = 1, where
    # |ŷ_23| ≈ 100/ρ(1) = 100/(4.9 e^{−1.5} + 0.1) ≫ 1 (agent 2 stays near 0)
    design = _design(graphs={"G": [[1, 2]], "H": [[2, 3]]}, switching={"sequence": ["G", "H"], "dwell_time": 1,
                                                                        "repeat": False},
                     simulation={"horizon": 2})
    result = simulate(design, initial_state=([0, 0, 100], [0, 0, 0]))
    assert result.status is SimulationStatus.ASSUMPTION3_VIOLATED
    assert result.t_event == 1.0 and result.t_event_exact == Fraction(1) and result.graph == "H"
    assert result.edge == [2, 3] and result.which == "y"
    rho1 = 4.9 * 2.718281828459045 ** -1.5 + 0.1
    assert result.value is not None and abs(result.value) == pytest.approx(100 / rho1, rel=1e-3)
    assert "at the switching instant t = 1: edge [2, 3] of graph 'H'" in result.message


@pytest.mark.parametrize("compiled", [False, True])
def test_the_batch_decides_entries_at_the_boundary_as_the_single_run_does(compiled: bool) -> None:
    # |ŷ_12| = 1 exactly (x1 = 5.0 = ρ(0)): on the boundary, outside; 1 ∓ 2⁻³¹ lie within 10⁻⁹ of 1,
    # the band the batch hands to the exact check: inside and outside, as simulate decides them
    on = ([5.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    inside = ([5.0 * (1 - 2.0**-31), 0.0, 0.0], [0.0, 0.0, 0.0])
    beyond = ([5.0 * (1 + 2.0**-31), 0.0, 0.0], [0.0, 0.0, 0.0])
    design = _design(simulation={"horizon": "1/100"})
    batch = simulate_batch(design, [on, inside, beyond], compiled=compiled)
    alone = [simulate(design, initial_state=s) for s in (on, inside, beyond)]
    assert [r.status for r in batch] == [r.status for r in alone]
    assert [r.status for r in batch][0] is SimulationStatus.ASSUMPTION3_VIOLATED and batch[0].value == 1.0
    assert batch[1].status is not SimulationStatus.ASSUMPTION3_VIOLATED
    assert batch[2].status is SimulationStatus.ASSUMPTION3_VIOLATED and (batch[2].value or 0.0) > 1.0


PAPER = pv.load_design(Path(__file__).resolve().parent.parent / "examples" / "hou-cheng-2024.json")


@pytest.mark.parametrize("margin", [1e-6, 1e-3])
def test_a_breach_is_reported_at_or_past_its_threshold_and_not_before(margin: float) -> None:
    # the paper's counterexample start (agent 2 at 99 % of 4.95): a breach of 1 − margin
    x = [0.0] * 5
    x[1] = 4.95 * 0.99
    result = simulate(PAPER, initial_state=(x, [0.0] * 5), horizon=Fraction(1, 10), breach_margin=margin)
    assert result.status is SimulationStatus.FUNNEL_BREACH
    limit = 1.0 - margin
    claimed = re.search(r"^\|([ŷẑ])\| reached the funnel boundary \(\|[ŷẑ]\| ≥ ([0-9.]+)\) on edge \[(\d), (\d)\] "
                        r"of graph 'G1' at t = ([0-9.e-]+): ", result.message)
    assert claimed is not None and float(claimed.group(2)) == float(f"{limit:.9g}")
    assert result.which == {"ŷ": "y", "ẑ": "z"}[claimed.group(1)]
    assert result.edge == [int(claimed.group(3)), int(claimed.group(4))]
    assert result.value is not None and abs(result.value) >= limit  # at or past the threshold
    assert result.t_event is not None and float(claimed.group(5)) == float(f"{result.t_event:.9g}")
    assert f"the closed loop leaves the {result.which} funnel inside a dwell segment" in result.message
    assert "coordinate" not in result.message  # dimension 1


def test_a_larger_margin_breaches_no_later() -> None:
    x = [0.0] * 5
    x[1] = 4.95 * 0.99
    tight = simulate(PAPER, initial_state=(x, [0.0] * 5), horizon=Fraction(1, 10), breach_margin=1e-6)
    loose = simulate(PAPER, initial_state=(x, [0.0] * 5), horizon=Fraction(1, 10), breach_margin=1e-2)
    assert tight.t_event is not None and loose.t_event is not None and loose.t_event < tight.t_event
    assert 0.99 <= abs(loose.value or 0) < 1 - 1e-6


def test_the_message_of_a_clean_run_and_of_a_refused_one() -> None:
    clean = simulate(_design(), initial_state=([0.1, 0, 0], [0, 0, 0]))
    assert clean.status is SimulationStatus.OK
    assert clean.message == "every active edge stayed inside both funnels on [0, 0.1]"
    # the upper estimate of the segments: 100 / (1/1000) + 1 = 100001, more than max_steps = 1000
    many = _design(switching={"sequence": ["G"], "dwell_time": "1/1000", "repeat": True})
    refused = simulate(many, initial_state=([0.1, 0, 0], [0, 0, 0]), horizon=100, max_steps=1000)
    assert refused.status is SimulationStatus.ERROR
    assert refused.message == ("the switching signal has about 100001 dwell segments before the horizon 100, "
                               "more than max_steps = 1000 (each segment needs at least one step); "
                               "shorten the horizon or raise max_steps")


@pytest.mark.parametrize(("x1", "x2", "outside"), [
    ("5.99999999999999999999", 1, False),  # x1 − x2 = 5 − 10⁻²⁰ < ρ_y(0) = 5: inside (floats: 6.0 − 1 = 5.0)
    ("5.00000000000000000001", 0, True),   # x1 − x2 = 5 + 10⁻²⁰ > 5: outside (floats: exactly 5.0 too)
    ("-4.99999999999999999999", 0, False),  # |x1 − x2| = 5 − 10⁻²⁰ on the other side: inside
])
def test_the_exact_check_at_zero_uses_the_written_difference(x1: str, x2: int, outside: bool) -> None:
    design = pv.Design.model_validate({
        "schema_version": 1, "agents": 2, "graphs": {"G": [[1, 2]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP, "z": EXP}, "gains": GAINS, "simulation": {"horizon": "1/100"},
        "initial_state": {"x": [x1, x2], "v": [0, 0]},
    })
    assert abs(float(Fraction(x1)) - x2) == 5.0  # the floats alone sit on the boundary
    result = simulate(design)
    assert (result.status is SimulationStatus.ASSUMPTION3_VIOLATED) is outside, result.message
