"""Laws of the falsifier's optimizer (docs/falsify.md, 'The optimizer'), through its face.

The searches run a registered objective (`OBJECTIVES`) that simulates nothing: it records every
initial state the search asks for and scores it by a known function of its normalized errors
at ``t = 0``. So the tests see the exact sequence of candidates and can check it against a
second computation: the scrambled, seeded Halton population of scipy mapped through
`SearchSpace` (the start and every restart), every candidate admissible and inside the box (CMA-ES
is bounded to ``[−1, 1]``: no candidate is clipped), CMA-ES centred on the best start point and
minimizing the score, the same sequence for the same seed, and restarts when CMA-ES converges."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from scipy.stats import qmc

import ppc_verify as pv
from ppc_verify.design import design_from_data
from ppc_verify.falsification import OBJECTIVES, FalsifyResult, Objective, SearchSpace, StopReason, falsify
from tests.test_pins_falsify_search import _data  # the three-agent path design, ρ = 4.9 e^{−1.5t} + 0.1

REGION = 0.9
INSIDE = np.array([0.2, -0.3, 0.1, 0.4])  # a target (ŷ12, ŷ23, ẑ12, ẑ23) inside the region
CORNER = np.array([1.5, -1.5, 1.5, -1.5])  # beyond the region: the optimum is on the box's corner


def _design() -> pv.Design:
    return design_from_data(_data())


def _hats(x: Any, v: Any) -> np.ndarray:
    """(ŷ12, ŷ23, ẑ12, ẑ23) at t = 0 (ρ(0) = 5 on every edge)."""
    a, b = np.asarray(x, dtype=float)[:, 0], np.asarray(v, dtype=float)[:, 0]
    hats: np.ndarray = np.array([a[0] - a[1], a[1] - a[2], b[0] - b[1], b[1] - b[2]]) / 5.0
    return hats


class _Recorder(Objective):
    """Scores a start by ``0.5 + |ŝ − target|²`` (its robustness), or 0.5 for every start."""

    target: np.ndarray | None = None
    seen: list[np.ndarray] = []

    def simulate(self, design: pv.Design, starts: Any, wall_time: float) -> list[Any]:
        out = []
        for x, v in starts:
            hats = _hats(x, v)
            self.seen.append(hats)
            q = 0.0 if self.target is None else float(((hats - self.target) ** 2).sum())
            out.append(SimpleNamespace(status="ok", max_abs_yhat=0.5 - q, max_abs_zhat=-math.inf, t_event=None,
                                       t_final=0.1, horizon=0.1, value=None, edge=None, which=None, graph=None,
                                       message=""))
        return out


def _search(monkeypatch: pytest.MonkeyPatch, target: np.ndarray | None, **options: Any
            ) -> tuple[FalsifyResult, np.ndarray]:
    recorder = _Recorder("recorder", "test", "counterexample: {message}")
    object.__setattr__(recorder, "seen", [])
    object.__setattr__(recorder, "target", target)
    monkeypatch.setitem(OBJECTIVES, "recorder", recorder)
    result = falsify(_design(), region=REGION, objective="recorder", **options)
    return result, np.array(recorder.seen)


def _halton(seed: int, count: int) -> np.ndarray:
    """The normalized errors of the first ``count`` points of the seeded scrambled Halton sequence."""
    points = 2.0 * qmc.Halton(d=4, scramble=True, rng=seed).random(count) - 1.0
    return np.array([_hats(x, v) for x, v in SearchSpace(_design(), REGION).states(points)])


def _score(hats: np.ndarray, target: np.ndarray) -> np.ndarray:
    score: np.ndarray = 0.5 + ((hats - target) ** 2).sum(axis=-1)
    return score


def test_the_start_and_every_restart_are_the_seeded_halton_sequence(monkeypatch: pytest.MonkeyPatch) -> None:
    # a flat score: CMA-ES converges at once, so the search restarts from a fresh Halton population,
    # the next points of the same sequence
    result, seen = _search(monkeypatch, None, max_sims=48, population=6, seed=5)
    phases = [h["phase"] for h in result.history]
    assert phases[:2] == ["start", "cma-0"] and "restart-1" in phases
    for k, phase in enumerate(phases):
        if phase.startswith("restart-"):
            r = int(phase.split("-")[1])
            assert phases[k - 1] == f"cma-{r - 1}" and phases[k + 1 if k + 1 < len(phases) else k] in (
                f"cma-{r}", phase)
    # every generation is one population (CMA-ES's own default size would be 8 here)
    assert [h["simulations"] for h in result.history] == [6 * (k + 1) for k in range(len(phases))]
    halton = _halton(5, 6 * len(phases))
    assert np.allclose(seen[:6], halton[:6], rtol=0, atol=1e-15)  # the start: points 0 … P − 1
    restarts = [k for k, p in enumerate(phases) if p.startswith("restart-")]
    assert [phases[k] for k in restarts] == [f"restart-{n}" for n in range(1, len(restarts) + 1)]
    for n, k in enumerate(restarts, start=1):  # the n-th restart: points nP … (n + 1)P − 1
        assert np.allclose(seen[6 * k:6 * k + 6], halton[6 * n:6 * n + 6], rtol=0, atol=1e-15), phases[k]
    assert result.simulations == 48 and result.stopped is StopReason.MAX_SIMS


def test_every_candidate_is_admissible_and_cma_es_keeps_inside_the_box(monkeypatch: pytest.MonkeyPatch) -> None:
    # the optimum is beyond the region (on the box's corner): CMA-ES presses against its bounds,
    # yet every candidate is strictly inside them (none is clipped onto |ŝ| = c by the search space)
    result, seen = _search(monkeypatch, CORNER, max_sims=240, population=8)
    assert len(seen) == 240 and np.abs(seen).max() <= REGION * (1 + 1e-12)
    assert np.count_nonzero(np.abs(seen) >= REGION * (1 - 1e-12)) == 0
    assert np.abs(seen[-8:]).min() > 0.8 * REGION  # and it got close to the corner
    assert result.min_robustness is not None and result.min_robustness < _score(_halton(0, 8), CORNER).min()


def test_cma_es_minimizes_from_the_best_start_point(monkeypatch: pytest.MonkeyPatch) -> None:
    result, seen = _search(monkeypatch, INSIDE, max_sims=400, population=8)
    start = _halton(0, 8)
    assert np.allclose(seen[:8], start, rtol=0, atol=1e-15)
    assert _score(start, INSIDE).min() > 0.5 + 1e-2  # the start alone is far from the minimum 0.5
    assert result.min_robustness is not None and result.min_robustness < 0.5 + 1e-4
    assert result.worst is not None and result.worst.robustness == result.min_robustness
    assert np.allclose(_hats(result.worst.x, result.worst.v), INSIDE, atol=1e-2)
    # still improving: no restart (CMA-ES converges to tolfun 1e-6 only after about 500 of them)
    assert {h["phase"] for h in result.history} == {"start", "cma-0"}
    best = [h["best_robustness"] for h in result.history]
    assert best == sorted(best, reverse=True) and best[-1] == result.min_robustness


def test_the_first_cma_es_generation_is_centred_on_the_best_start_point(monkeypatch: pytest.MonkeyPatch) -> None:
    # 64 candidates around the best of 64 Halton points (step size 0.5 in u, ŝ = 0.9 u): their mean
    # is that point within a few standard errors (0.45 / 8 each coordinate)
    _, seen = _search(monkeypatch, INSIDE, max_sims=128, population=64)
    start = _halton(0, 64)
    best = start[int(np.argmin(_score(start, INSIDE)))]
    assert np.abs(seen[64:128].mean(axis=0) - best).max() < 0.2
    assert 0.2 < float(seen[64:128].std(axis=0).mean()) < 0.5


def test_the_same_seed_gives_the_same_candidates_and_another_seed_others(monkeypatch: pytest.MonkeyPatch) -> None:
    first, seen = _search(monkeypatch, INSIDE, max_sims=64, population=8, seed=3)
    again, seen_again = _search(monkeypatch, INSIDE, max_sims=64, population=8, seed=3)
    assert np.array_equal(seen, seen_again) and first.min_robustness == again.min_robustness
    _, other = _search(monkeypatch, INSIDE, max_sims=64, population=8, seed=4)
    assert not np.allclose(other[:8], seen[:8]) and not np.allclose(other[8:16], seen[8:16])
    # restarts too: each with its own seeded CMA-ES, the same on every run
    flat, flat_seen = _search(monkeypatch, None, max_sims=64, population=8, seed=3)
    flat_again, flat_seen_again = _search(monkeypatch, None, max_sims=64, population=8, seed=3)
    assert np.array_equal(flat_seen, flat_seen_again) and flat.history == [
        {**h, "seconds": flat.history[k]["seconds"]} for k, h in enumerate(flat_again.history)]


def test_the_largest_seed_restarts_deterministically(monkeypatch: pytest.MonkeyPatch) -> None:
    # seed 2³² − 1: the restarts' CMA-ES seeds wrap around inside CMA-ES's range
    _, seen = _search(monkeypatch, None, max_sims=40, population=4, seed=2**32 - 1)
    _, again = _search(monkeypatch, None, max_sims=40, population=4, seed=2**32 - 1)
    assert len(seen) == 40 and np.array_equal(seen, again)


def test_a_restart_starts_cma_es_from_the_best_of_its_fresh_population(monkeypatch: pytest.MonkeyPatch) -> None:
    # population 32: CMA-ES converges on the bowl after 42 generations (1344 runs), the search
    # restarts from 32 fresh Halton points, and the next CMA-ES generation is centred on their best
    result, seen = _search(monkeypatch, INSIDE, max_sims=1408, population=32)
    phases = [h["phase"] for h in result.history]
    k = phases.index("restart-1")
    assert phases[k + 1] == "cma-1" and len(phases) == k + 2
    fresh = _halton(0, 64)[32:]
    assert np.allclose(seen[32 * k:32 * k + 32], fresh, rtol=0, atol=1e-15)
    best = fresh[int(np.argmin(_score(fresh, INSIDE)))]
    assert np.abs(best - fresh[0]).max() > 0.4 and np.abs(best - fresh[1]).max() > 0.4  # a real choice
    assert np.abs(seen[-32:].mean(axis=0) - best).max() < 0.25


def test_a_search_prints_nothing_and_writes_no_files(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                     capfd: pytest.CaptureFixture[str]) -> None:
    # the core never prints (CMA-ES's own output and log files are off)
    monkeypatch.chdir(tmp_path)
    _search(monkeypatch, INSIDE, max_sims=40, population=4)
    _search(monkeypatch, None, max_sims=40, population=4)  # with restarts
    out, err = capfd.readouterr()
    assert out == "" and err == "" and list(tmp_path.iterdir()) == []


def test_a_time_budget_stops_the_search(monkeypatch: pytest.MonkeyPatch) -> None:
    result, seen = _search(monkeypatch, INSIDE, budget=0.3, population=4)
    assert result.stopped is StopReason.BUDGET and result.seconds >= 0.3
    assert result.simulations == len(seen) and result.simulations % 4 == 0 and result.simulations >= 8
