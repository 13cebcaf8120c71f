"""The falsifier: search space, robustness, the search, its CLI and `check --falsify`."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import ppc_verify as pv
from ppc_verify.cli import main
from ppc_verify.design import design_from_data
from ppc_verify.falsification import FalsifyStatus, RunKind, SearchSpace, evaluate
from ppc_verify.simulation import SimulationStatus

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"


def _data() -> dict[str, object]:
    data: dict[str, object] = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    return data


def compatible_design(horizon: int = 5) -> pv.Design:
    """The paper's design with ρ_y decaying at rate 1.0 instead of 1.5 (compatible funnels)."""
    data = _data()
    data["simulation"] = {"horizon": horizon}
    data["performance"]["y"]["rate"] = 1  # type: ignore[index]
    data["alpha_bar"] = {"y": 1, "z": 0.8}
    return design_from_data(data)


# ---------------------------------------------------------------------------------------------
# An independent simulator, written from the paper's equations


@dataclass(frozen=True)
class Loop:
    """What the independent simulator needs: agents, graphs in switching order, dwell time and
    exponential funnels ``ρ(t) = (ρ0 − ρ∞) e^(−rate t) + ρ∞`` for y and z; φ = 1, paper J."""

    agents: int
    graphs: list[list[tuple[int, int]]]
    dwell: float
    y: tuple[float, float, float]
    z: tuple[float, float, float]

    def rho(self, which: str, t: float) -> float:
        rho0, rho_inf, rate = self.y if which == "y" else self.z
        return (rho0 - rho_inf) * math.exp(-rate * t) + rho_inf


PAPER = Loop(5, [[(1, 2), (3, 4)], [(2, 3), (4, 5)], [(1, 5), (2, 4)]], 0.1, (5, 0.1, 1.5), (5, 0.1, 0.8))


def independent_breach(loop: Loop, x0: list[float], v0: list[float],
                       horizon: float) -> tuple[float, tuple[int, int]] | None:
    """First time and edge where max(|ŷ|, |ẑ|) reaches 1 − 1e-6 (or an incoming edge starts
    outside): u_i = −Σ_j [J(ŷ_ij) ε(ŷ_ij) + J(ẑ_ij) ε(ẑ_ij)], ε(s) = ln((1+s)/(1−s)),
    J(s) = 2/(1 − s²); one dwell segment after the other; scipy Radau, rtol 1e-10."""
    n = loop.agents
    state = np.array([*x0, *v0], dtype=float)
    k, t0 = 0, 0.0
    while t0 < horizon:
        edges = loop.graphs[k % len(loop.graphs)]
        t1 = min(round(t0 + loop.dwell, 10), horizon)

        def shat(t: float, s: np.ndarray, edges: list[tuple[int, int]] = edges) -> np.ndarray:
            return np.array([[(s[i - 1] - s[j - 1]) / loop.rho("y", t),
                              (s[n + i - 1] - s[n + j - 1]) / loop.rho("z", t)] for i, j in edges])

        if np.abs(shat(t0, state)).max() >= 1:
            return t0, edges[int(np.abs(shat(t0, state)).max(axis=1).argmax())]

        def rhs(t: float, s: np.ndarray, edges: list[tuple[int, int]] = edges) -> np.ndarray:
            acc = np.zeros(n)
            for (i, j), pair in zip(edges, shat(t, s), strict=True):
                force = sum(2 / (1 - e * e) * math.log((1 + e) / (1 - e)) for e in np.clip(pair, -1 + 1e-13, 1 - 1e-13))
                acc[i - 1] -= force
                acc[j - 1] += force
            return np.concatenate([s[n:], acc])

        def leave(t: float, s: np.ndarray) -> float:
            return float(1 - 1e-6 - np.abs(shat(t, s)).max())

        leave.terminal = True  # type: ignore[attr-defined]
        with np.errstate(all="ignore"):  # Radau's finite-difference Jacobian next to the boundary
            sol = solve_ivp(rhs, (t0, t1), state, method="Radau", rtol=1e-10, atol=1e-12, events=leave)
        if sol.t_events[0].size:
            t_ev = float(sol.t_events[0][0])
            return t_ev, edges[int(np.abs(shat(t_ev, sol.y_events[0][0])).max(axis=1).argmax())]
        state = sol.y[:, -1]
        t0, k = t1, k + 1
    return None


def assert_reproduced(design: pv.Design, loop: Loop, result: pv.FalsifyResult) -> None:
    """Every counterexample reported: the same breach alone in `simulate` and independently."""
    assert result.counterexamples
    for found in result.counterexamples:
        alone = pv.simulate(design, initial_state=(np.array(found.x), np.array(found.v)))
        assert alone.status == "funnel-breach" and alone.t_event == pytest.approx(found.t_event, abs=1e-9)
        independent = independent_breach(loop, [r[0] for r in found.x], [r[0] for r in found.v],
                                         horizon=found.t_event + 0.05)
        assert independent is not None
        t_ev, edge = independent
        assert t_ev == pytest.approx(found.t_event, abs=1e-4) and sorted(edge) == sorted(found.edge)


# ---------------------------------------------------------------------------------------------
# Search space and robustness


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=8, max_size=8), st.floats(0.05, 0.999))
def test_every_point_is_admissible(u: list[float], c: float) -> None:
    design = pv.load_design(EXAMPLE)
    space = SearchSpace(design, c)
    x, v = space.state(np.array(u))
    for i, j in design.graphs["G1"]:
        assert abs(x[i - 1, 0] - x[j - 1, 0]) / 5 <= c * (1 + 1e-12)
        assert abs(v[i - 1, 0] - v[j - 1, 0]) / 5 <= c * (1 + 1e-12)


def test_tree_coordinates_are_the_normalized_errors() -> None:
    space = SearchSpace(pv.load_design(EXAMPLE), 0.5)
    assert space.dimension == 8  # x, v × (2 forest edges of G1 + 2 free components)
    x, v = space.state(np.array([1, -1, 0, 0, 0, 0, 0.5, 0]))
    assert (x[0, 0] - x[1, 0]) / 5 == pytest.approx(0.5 * np.sign(x[0, 0] - x[1, 0]))
    assert abs(x[2, 0] - x[3, 0]) / 5 == pytest.approx(0.5)
    # the first tree (agents 1, 2) sits at 0; the free component of agents 3, 4 is shifted by
    # 0.5 · max ρ_z(0) = 2.5, the one of agent 5 by 0
    np.testing.assert_allclose(v[:, 0], [0, 0, 2.5, 2.5, 0], atol=1e-12)
    assert x[0, 0] == 0 and x[4, 0] == 0


def test_a_cycle_in_the_first_graph_is_scaled_inside() -> None:
    data = _data()
    data["graphs"] = {"G1": [[1, 2], [2, 3], [3, 1], [4, 5]], "G2": [[3, 4], [5, 1]]}
    data["switching"] = {"sequence": ["G1", "G2"], "dwell_time": 0.1, "repeat": True}
    design = design_from_data(data)
    space = SearchSpace(design, 0.9)
    rng = np.random.default_rng(1)
    for _ in range(200):
        x, v = space.state(rng.choice([-1.0, 1.0], size=space.dimension))
        for i, j in design.graphs["G1"]:
            assert abs(x[i - 1, 0] - x[j - 1, 0]) / 5 <= 0.9 + 1e-12
            assert abs(v[i - 1, 0] - v[j - 1, 0]) / 5 <= 0.9 + 1e-12


def test_robustness_of_each_kind() -> None:
    design = pv.load_design(EXAMPLE)
    ok = pv.simulate(design)
    assert evaluate(ok).kind is RunKind.OK
    assert evaluate(ok).robustness == pytest.approx(1 - max(ok.max_abs_yhat, ok.max_abs_zhat))
    breach = evaluate(pv.simulate(design, initial_state=([4.95, 0, 4.95, 0, 0], [0] * 5)))
    assert breach.kind is RunKind.COUNTEREXAMPLE and breach.robustness <= 0 and breach.score < -1
    violated = pv.simulate(design, initial_state=([0, 0, 0, 0, 4.99], [0] * 5), horizon=1)
    assert violated.status is SimulationStatus.ASSUMPTION3_VIOLATED
    a3 = evaluate(violated)
    assert a3.kind is RunKind.ASSUMPTION3_VIOLATION and a3.robustness <= 0 and 1 <= a3.score <= 2


# ---------------------------------------------------------------------------------------------
# The search


@pytest.mark.slow
def test_finds_a_reproducible_counterexample_on_the_paper_design() -> None:
    design = pv.load_design(EXAMPLE)
    result = pv.falsify(design, budget=60, seed=0)
    assert result.status is FalsifyStatus.COUNTEREXAMPLE and result.simulations <= 64
    assert_reproduced(design, PAPER, result)


@pytest.mark.slow
def test_counterexamples_on_another_design_are_reproduced() -> None:
    """A ring of four agents whose y funnel shrinks faster than the protocol can follow."""
    loop = Loop(4, [[(1, 2), (3, 4)], [(2, 3), (4, 1)]], 0.2, (3, 0.2, 3.0), (4, 0.3, 1.0))
    data = {"schema_version": 1, "agents": 4, "graphs": {"A": [[1, 2], [3, 4]], "B": [[2, 3], [4, 1]]},
            "switching": {"sequence": ["A", "B"], "dwell_time": 0.2, "repeat": True},
            "performance": {"y": {"family": "exponential", "rho0": 3, "rho_inf": 0.2, "rate": 3},
                            "z": {"family": "exponential", "rho0": 4, "rho_inf": 0.3, "rate": 1}},
            "gains": {"phi": 1}, "simulation": {"horizon": 2}}
    design = design_from_data(data)
    result = pv.falsify(design, budget=120, max_sims=64, seed=1, population=16)
    assert_reproduced(design, loop, result)


@pytest.mark.slow
def test_compatible_design_has_no_counterexample() -> None:
    result = pv.falsify(compatible_design(), budget=120, max_sims=32, seed=3)
    assert result.status in (FalsifyStatus.NONE_FOUND, FalsifyStatus.ASSUMPTION3_VIOLATION)
    assert result.counterexamples == [] and result.counts[RunKind.COUNTEREXAMPLE] == 0
    for found in result.assumption3_violations:
        assert found.kind is RunKind.ASSUMPTION3_VIOLATION and found.t_event > 0
    assert "evidence, not a proof" in result.message()


def test_same_seed_same_search_on_one_or_two_processes() -> None:
    design = compatible_design(horizon=1)
    one = pv.falsify(design, budget=300, max_sims=12, seed=5, population=6, batch=3, region=0.5).to_json()
    two = pv.falsify(design, budget=300, max_sims=12, seed=5, population=6, batch=3, region=0.5,
                     workers=2).to_json()
    for key in ("status", "min_robustness", "simulations", "initial_state", "counts", "t_event"):
        assert one[key] == two[key]
    other = pv.falsify(design, budget=300, max_sims=6, seed=6, population=6, batch=3, region=0.5).to_json()
    assert other["initial_state"] != one["initial_state"]


def test_bad_options_are_input_errors() -> None:
    design = pv.load_design(EXAMPLE)
    for options in ({"region": 1.0}, {"region": 0}, {"budget": -1}, {"population": 1}, {"max_sims": 0},
                    {"workers": 0}, {"seed": -1}, {"batch": 0}):
        with pytest.raises(pv.InputError):
            pv.falsify(design, **options)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------------------------
# CLI and check --falsify


def test_cli_writes_a_counterexample_that_check_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ce.json"
    assert main(["falsify", str(EXAMPLE), "--budget", "60", "-o", str(out), "--format", "json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "counterexample" and data["edge"] is not None
    assert set(data) >= {"status", "min_robustness", "simulations", "seconds", "initial_state", "t_event",
                         "edge", "which", "history"}
    written = pv.load_design(out)
    assert [float(a) for a in written.initial_state.x] == data["initial_state"]["x"]
    assert main(["check", str(out)]) == 1
    assert "funnel-breach" in capsys.readouterr().out


def test_cli_none_found_is_exit_0_and_says_evidence(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    design = tmp_path / "compatible.json"
    design.write_text(json.dumps(compatible_design().model_dump(mode="json", by_alias=True, exclude_unset=True)))
    code = main(["falsify", str(design), "--max-sims", "8", "--population", "8", "--region", "0.3"])
    captured = capsys.readouterr()
    assert code == 0 and "evidence, not a proof" in captured.out
    assert "simulations/s" in captured.err


@pytest.mark.parametrize("argv", [
    ["--region", "1.5"], ["--population", "1"], ["--budget", "0"], ["--max-sims", "0"], ["--workers", "0"],
    ["-o", "/nonexistent-dir/x.json"],
])
def test_cli_invalid_input_is_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["falsify", str(EXAMPLE), *argv]) == 2
    assert "ppc-verify falsify:" in capsys.readouterr().err


def test_cli_missing_file_is_exit_2(tmp_path: Path) -> None:
    assert main(["falsify", str(tmp_path / "none.json")]) == 2


def test_check_falsify_fails_the_paper_design() -> None:
    report = pv.check(pv.load_design(EXAMPLE), falsify_seconds=60)
    assert report.verdict == "fail" and report.falsification is not None
    assert report.falsification.status == "counterexample"
    assert any(line.startswith("falsify: counterexample") for line in report.failures)


def test_find_region_is_below_the_full_region() -> None:
    design = pv.load_design(EXAMPLE)
    region = pv.find_region(design, budget=600, steps=1, max_sims=8, population=8, batch=8)
    assert region.probes[0]["status"] != "none-found"
    assert region.safe_region is None or region.safe_region < 0.999
    assert region.to_json()["probes"] == region.probes


def test_fresh_interpreter_cli(tmp_path: Path) -> None:
    """The console entry point end to end (exit code, JSON on stdout, only progress on stderr)."""
    design = tmp_path / "compatible.json"
    design.write_text(json.dumps(compatible_design(1).model_dump(mode="json", by_alias=True, exclude_unset=True)))
    proc = subprocess.run(
        [sys.executable, "-m", "ppc_verify", "falsify", str(design), "--max-sims", "4", "--population", "4",
         "--region", "0.2", "--format", "json"],
        capture_output=True, text=True, cwd=tmp_path, check=False,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["status"] in ("none-found", "assumption3-violation")
    assert proc.stderr and all(line.startswith("falsify: ") for line in proc.stderr.splitlines())


def test_cli_find_region_and_check_falsify_options(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["falsify", str(EXAMPLE), "--find-region", "--max-sims", "8", "--population", "8", "--format", "json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "region" and data["probes"][0]["region"] == 0.999
    assert data["probes"][0]["status"] != "none-found" and data["violation_above"] is not None
    assert main(["check", "--falsify", "0", str(EXAMPLE)]) == 2
    assert main(["check", "--falsify", "nan", str(EXAMPLE)]) == 2


def test_runs_that_cannot_complete_are_never_violations() -> None:
    data = _data()
    data["simulation"] = {"horizon": 5, "max_steps": 10}
    result = pv.falsify(design_from_data(data), max_sims=4, population=4, seed=0)
    assert result.status is FalsifyStatus.NONE_FOUND and result.counts[RunKind.ERROR] == 4
    assert result.min_robustness is None and "could not be completed" in result.message()
