"""Batched simulation: P copies in one integration equal P runs of `simulate` one by one."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import ppc_verify as pv
from ppc_verify.design import design_from_data, sample_initial_states

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
Y_BREACH = (np.array([4.95, 0, 4.95, 0, 0.0]), np.zeros(5))
"""The paper's design leaves the y funnel of edge (1, 2) at t ≈ 0.018 s from here."""
Z_BREACH = (np.array([4.5, 0, 4.5, 0, 0.0]), np.array([4.5, 0, 4.5, 0, 0.0]))
"""… and the z funnel of edge (2, 3) 0.5 ms after it switches in at t = 0.1 from here."""


def _design(**changes: object) -> pv.Design:
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data.update(changes)
    return design_from_data(data)


def assert_same(batch: pv.SimulationResult, alone: pv.SimulationResult) -> None:
    assert batch.status == alone.status, (batch.message, alone.message)
    assert (batch.t_event is None) == (alone.t_event is None)
    if alone.t_event is not None:
        assert batch.t_event == pytest.approx(alone.t_event, abs=1e-6)
        # which of y, z is reported may differ where both reach the boundary within 1e-6 s
        # (as from Y_BREACH): the time and the edge are what the runs must share
        assert batch.edge == alone.edge and batch.graph == alone.graph
    assert batch.max_abs_yhat == pytest.approx(alone.max_abs_yhat, abs=1e-6)
    assert batch.max_abs_zhat == pytest.approx(alone.max_abs_zhat, abs=1e-6)
    np.testing.assert_allclose(batch.edge_max_abs_yhat, alone.edge_max_abs_yhat, atol=1e-6)
    np.testing.assert_array_equal(batch.edge_active, alone.edge_active)
    assert batch.t_final == pytest.approx(alone.t_final, abs=1e-6)


def test_batch_equals_one_by_one_on_the_paper_example() -> None:
    design = pv.load_design(EXAMPLE)
    starts = [Y_BREACH, *sample_initial_states(design, 8, 11), Z_BREACH]
    batch = pv.simulate_batch(design, starts)
    alone = [pv.simulate(design, initial_state=s) for s in starts]
    assert {r.status for r in alone} >= {"ok", "funnel-breach", "assumption3-violated"}
    for b, a in zip(batch, alone, strict=True):
        assert_same(b, a)


def test_a_breach_located_inside_the_batch_equals_one_by_one() -> None:
    # at the default margin these breaches turn stiff and are finished by simulate; with a wider
    # margin the z breach of Z_BREACH is reached while the copy is not stiff, so the batch's own
    # bisection on the dense output locates it
    design = pv.load_design(EXAMPLE)
    starts = [Z_BREACH, Y_BREACH, *sample_initial_states(design, 3, 11)]
    batch = pv.simulate_batch(design, starts, breach_margin=0.01)
    assert batch[0].status == "funnel-breach" and batch[0].stats.method.startswith("DOP5 vectorized")
    for b, s in zip(batch, starts, strict=True):
        assert_same(b, pv.simulate(design, initial_state=s, breach_margin=0.01))


def test_known_breaches_and_a_retired_copy_does_not_stop_the_others() -> None:
    design = pv.load_design(EXAMPLE)
    ok_start = (np.array([0.5, 0.0, 0.5, 0.0, 0.2]), np.zeros(5))
    first, second, third = pv.simulate_batch(design, [Y_BREACH, ok_start, Z_BREACH])
    # ŷ and ẑ of edge (1, 2) reach the boundary within 1e-6 s of each other here
    assert (first.status, first.edge) == ("funnel-breach", [1, 2]) and first.which in ("y", "z")
    assert first.t_event == pytest.approx(0.018, abs=1e-3)
    assert (third.status, third.edge, third.which) == ("funnel-breach", [2, 3], "z")
    assert 0.1 < third.t_event < 0.1 + 1e-3
    assert second.status == "ok" and second.t_final == 5.0


def test_per_edge_funnels_and_two_dimensions() -> None:
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["dimension"] = 2
    data["performance"]["edges"] = {"2-3": {"y": {"family": "exponential", "rho0": 6, "rho_inf": "1/5",
                                                  "rate": 1}}}
    data.pop("initial_state")
    design = design_from_data(data)
    starts = sample_initial_states(design, 4, 5)
    for b, a in zip(pv.simulate_batch(design, starts), [pv.simulate(design, initial_state=s) for s in starts],
                    strict=True):
        assert_same(b, a)


def test_empty_and_invalid_batches() -> None:
    design = pv.load_design(EXAMPLE)
    assert pv.simulate_batch(design, []) == []
    with pytest.raises(pv.InputError):
        pv.simulate_batch(design, [(np.zeros(4), np.zeros(4)), Y_BREACH])
    with pytest.raises(pv.InputError):
        pv.simulate_batch(design, [Y_BREACH, Y_BREACH], horizon=-1)


def test_budgets_end_every_copy_with_an_error() -> None:
    design = pv.load_design(EXAMPLE)
    starts = sample_initial_states(design, 3, 2)
    # max_steps is each run's: the copies are finished alone, and each runs out on its own
    results = pv.simulate_batch(design, starts, max_steps=60)
    assert [r.status for r in results] == ["error"] * 3
    assert all("max_steps = 60" in r.message for r in results)
    # wall_time is the whole batch's
    timed = pv.simulate_batch(design, starts, wall_time=1e-6)  # spent before the first step
    assert [r.status for r in timed] == ["error"] * 3
    assert all("wall-time budget" in r.message for r in timed)
