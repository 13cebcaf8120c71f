"""Closed-loop simulation: laws, references derived by hand, failure modes, files."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from ppc_verify import InputError
from ppc_verify.design import Design, load_design, sample_initial_states
from ppc_verify.simulation import SimulationResult, simulate, validate

from .conftest import EXAMPLE

PAPER_GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5,
               "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
EXP_Y = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}
EXP_Z = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}


def make(**fields: Any) -> Design:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": 2, "graphs": {"G": [[1, 2]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP_Y, "z": EXP_Z}, "gains": PAPER_GAINS,
    }
    data.update(fields)
    return Design.model_validate(data)


@pytest.fixture(scope="module")
def paper() -> Design:
    return load_design(EXAMPLE)


@pytest.fixture(scope="module")
def paper_run(paper: Design) -> SimulationResult:
    return simulate(paper, keep_trajectories=True)


def no_nan(result: SimulationResult) -> None:
    json.dumps(result.to_json(), allow_nan=False)  # raises on NaN or inf
    assert np.isfinite(result.edge_max_abs_yhat).all() and np.isfinite(result.edge_max_abs_zhat).all()
    assert all(map(math.isfinite, (*result.spread_x, *result.spread_v, result.t_final)))
    if result.trajectories is not None:
        assert np.isfinite(result.trajectories.x).all() and np.isfinite(result.trajectories.v).all()


# --- the paper's example (docs/paper-example.md) ---------------------------------------------------------------


def test_paper_example_holds_both_funnels_and_spreads_shrink(paper_run: SimulationResult) -> None:
    r = paper_run
    assert r.status == "ok", r.message
    assert r.t_final == 5.0 and r.stats.segments == 50
    # worst values of this trajectory (docs/report-format.md quotes 0.76 and 0.83)
    assert r.max_abs_yhat == pytest.approx(0.7603, abs=2e-4)
    assert r.max_abs_zhat == pytest.approx(0.8345, abs=2e-4)
    assert r.edge_active.all() and (r.edge_max_abs_yhat < 1).all() and (r.edge_max_abs_zhat < 1).all()
    assert r.initial_spread_x == (3.0,) and r.initial_spread_v == (4.5,)
    assert r.spread_x[0] < 0.01 and r.spread_v[0] < 0.01
    no_nan(r)
    report = r.to_json()
    assert report["status"] == "ok" and report["t_event"] is None and len(report["edges"]) == 6
    assert "trajectories" not in report and "simulation: ok" in r.summary()


def test_paper_example_switching_instants_are_exact(paper_run: SimulationResult) -> None:
    traj = paper_run.trajectories
    assert traj is not None
    assert traj.switching_instants == tuple(float(Fraction(k, 10)) for k in range(1, 50))
    starts = [seg.start for seg in traj.segments]
    assert starts == [0.0, *traj.switching_instants]
    assert [seg.graph for seg in traj.segments[:4]] == ["G1", "G2", "G3", "G1"]


def test_average_velocity_conserved_and_average_position_linear(paper_run: SimulationResult) -> None:
    """Σ u_i = 0 on undirected graphs: mean v is constant, mean x moves linearly."""
    traj = paper_run.trajectories
    assert traj is not None
    mean_v = traj.v.mean(axis=1)[:, 0]
    mean_x = traj.x.mean(axis=1)[:, 0]
    assert mean_v[0] == pytest.approx(-1.3)
    np.testing.assert_allclose(mean_v, -1.3, rtol=0, atol=1e-11)
    np.testing.assert_allclose(mean_x, 1.3 - 1.3 * traj.times, rtol=0, atol=1e-10)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(3, 7), seed=st.integers(0, 2**16), dim=st.integers(1, 2),
    chain=st.booleans(), extra=st.lists(st.tuples(st.integers(1, 7), st.integers(1, 7)), max_size=4),
)
def test_conservation_law_on_random_switching_graphs(
    n: int, seed: int, dim: int, chain: bool, extra: list[tuple[int, int]]
) -> None:
    path = [[i, i + 1] for i in range(1, n)]
    chords = sorted({(min(i, j), max(i, j)) for i, j in extra if i != j and i <= n and j <= n} - {
        (i, i + 1) for i in range(1, n)})
    edges = path + [list(c) for c in chords]
    design = make(
        agents=n, dimension=dim, graphs={"A": edges[0::2], "B": edges[1::2]},
        switching={"sequence": ["A", "B"], "dwell_time": 0.25, "repeat": True},
        jacobian="chain-rule" if chain else "paper",
    )
    (x0, v0), = sample_initial_states(design, 1, seed)
    r = simulate(design, initial_state=(x0, v0), horizon=1, keep_trajectories=True)
    no_nan(r)
    traj = r.trajectories
    assert traj is not None
    mean_v = traj.v.mean(axis=1)
    np.testing.assert_allclose(mean_v, np.broadcast_to(v0.mean(axis=0), mean_v.shape), rtol=0, atol=1e-9)
    expected_x = x0.mean(axis=0)[None, :] + traj.times[:, None] * v0.mean(axis=0)[None, :]
    np.testing.assert_allclose(traj.x.mean(axis=1), expected_x, rtol=0, atol=1e-8)


# --- two agents, one edge: against an independent high-accuracy integration -----------------------


def two_agent_reference(x0: tuple[float, float], v0: tuple[float, float], chain: bool,
                        times: np.ndarray) -> np.ndarray:
    """ÿ = −2 F_y(y) − 2 φ F_z(ẏ) for y = x1 − x2 (φ = 1), integrated at rtol 1e-12."""
    def rho(t: float, g: float) -> float:
        return 4.9 * math.exp(-g * t) + 0.1

    def force(s: float, r: float) -> float:
        j = 2.0 / (1.0 - s * s) / (r if chain else 1.0)
        return j * math.log((1.0 + s) / (1.0 - s))

    def rhs(t: float, w: np.ndarray) -> list[float]:
        ry, rz = rho(t, 1.5), rho(t, 0.8)
        sy = min(max(w[0] / ry, -0.999999), 0.999999)  # trial steps only; the solution stays inside
        sz = min(max(w[1] / rz, -0.999999), 0.999999)
        return [w[1], -2.0 * force(sy, ry) - 2.0 * force(sz, rz)]

    sol = solve_ivp(rhs, (0.0, float(times[-1])), [x0[0] - x0[1], v0[0] - v0[1]], method="DOP853",
                    rtol=1e-12, atol=1e-13, t_eval=times)
    assert sol.success
    return sol.y[0]


@pytest.mark.parametrize("chain", [False, True])
def test_two_agents_single_edge_matches_reference(chain: bool) -> None:
    design = make(jacobian="chain-rule" if chain else "paper",
                  initial_state={"x": [1.5, -1.0], "v": [-1.0, 2.0]})
    r = simulate(design, keep_trajectories=True, output_points=51)
    assert r.status == "ok", r.message
    traj = r.trajectories
    assert traj is not None
    grid = np.linspace(0.0, 5.0, 51)
    keep = np.isin(traj.times, grid)
    times = traj.times[keep]
    y = (traj.x[keep, 0, 0] - traj.x[keep, 1, 0])
    expected = two_agent_reference((1.5, -1.0), (-1.0, 2.0), chain, times)
    np.testing.assert_allclose(y, expected, rtol=0, atol=2e-7)
    # the pair's centre moves with the constant mean velocity 1/2
    np.testing.assert_allclose(traj.x[:, :, 0].mean(axis=1), 0.25 + 0.5 * traj.times, atol=1e-10)


@pytest.mark.parametrize("method", ["LSODA", "BDF", "Radau", "RK45", "DOP853"])
def test_methods_agree_on_the_paper_example(paper: Design, paper_run: SimulationResult, method: str) -> None:
    r = simulate(paper, method=method)
    assert r.status == "ok" and r.stats.method == method
    assert r.spread_x[0] == pytest.approx(paper_run.spread_x[0], rel=1e-4)
    assert r.max_abs_zhat == pytest.approx(paper_run.max_abs_zhat, abs=1e-5)


def test_auto_uses_explicit_steps_for_large_systems_and_agrees() -> None:
    n = 150  # 300 states: above the LSODA limit of "auto"
    edges = [[i, i + 1] for i in range(1, n)]
    design = make(agents=n, graphs={"A": edges[0::2], "B": edges[1::2]},
                  switching={"sequence": ["A", "B"], "dwell_time": 0.2, "repeat": True})
    state = sample_initial_states(design, 1, 7, bound=0.3, later_bound=0.15)[0]
    auto = simulate(design, initial_state=state, horizon=1)
    lsoda = simulate(design, initial_state=state, horizon=1, method="LSODA")
    assert auto.stats.method.startswith("RK45")
    assert auto.status == lsoda.status
    assert auto.max_abs_yhat == pytest.approx(lsoda.max_abs_yhat, abs=1e-5)
    assert auto.spread_v[0] == pytest.approx(lsoda.spread_v[0], rel=1e-5)


# --- dimension, conventions ------------------------------------------------------------------------


def test_dimension_two_is_componentwise(paper: Design, paper_run: SimulationResult) -> None:
    data = paper.model_dump(mode="json", by_alias=True, exclude_none=True)
    xs = [-0.5, 1, 2.5, 1.5, 2]
    vs = [1.5, -0.5, -2.5, -3, -2]
    data.update(dimension=2, initial_state={"x": [[a, a / 2] for a in xs], "v": [[b, b / 2] for b in vs]})
    r = simulate(Design.model_validate(data), keep_trajectories=True)
    assert r.status == "ok", r.message
    traj, ref = r.trajectories, paper_run.trajectories
    assert traj is not None and ref is not None
    assert traj.x.shape[2] == 2 and len(r.spread_x) == 2
    # coordinate 1 is the paper's run; coordinate 2 is a smaller, independent copy
    assert r.max_abs_yhat == pytest.approx(paper_run.max_abs_yhat, abs=1e-5)
    np.testing.assert_allclose(traj.x[-1, :, 0], ref.x[-1, :, 0], atol=1e-6)
    assert r.spread_x[1] < 0.01


def test_chain_rule_convention_differs_and_is_reported(paper: Design) -> None:
    """With J = 2/(ρ(1−ŝ²)) the gains grow as ρ shrinks; from the paper's initial state edge (1, 5)
    then enters G3 at t = 0.8 with |ẑ| > 1 (checked against an independent integration)."""
    data = paper.model_dump(mode="json", by_alias=True, exclude_none=True)
    r = simulate(Design.model_validate({**data, "jacobian": "chain-rule"}))
    assert r.jacobian == "chain-rule"
    assert r.status == "assumption3-violated"
    assert r.t_event_exact == Fraction(4, 5) and r.graph == "G3" and r.edge == [1, 5] and r.which == "z"
    assert r.value is not None and abs(r.value) == pytest.approx(1.00714, abs=1e-4)
    no_nan(r)


# --- Assumption 3 ---------------------------------------------------------------------------------


def test_assumption3_violated_at_the_switching_instant() -> None:
    """Agents 3, 4 move together at speed 5 (their edge has y = z = 0, so no force acts), 1, 2 rest:
    the motion is exact. Edge (2, 3) switches in at t = 1/4 with z = −5 and ρ_z(1/4) = 4.9 e^{−0.2}
    + 0.1 < 5, so |ẑ| > 1 there (ŷ = −1.25/ρ_y(1/4) is inside)."""
    design = make(
        agents=4, graphs={"G1": [[1, 2], [3, 4]], "G2": [[2, 3]]},
        switching={"schedule": [{"at": 0, "graph": "G1"}, {"at": 0.25, "graph": "G2"}]},
        initial_state={"x": [0, 0, 0, 0], "v": [0, 0, 5, 5]},
    )
    r = simulate(design)
    assert r.status == "assumption3-violated"
    assert r.t_event_exact == Fraction(1, 4) and r.t_event == 0.25
    assert (r.graph, r.edge, r.which) == ("G2", [2, 3], "z")
    assert r.value == pytest.approx(-5 / (4.9 * math.exp(-0.2) + 0.1), rel=1e-9)
    assert "t = 1/4" in r.message and "[2, 3]" in r.message
    no_nan(r)


def test_assumption3_after_free_flight_with_an_empty_first_graph() -> None:
    """No edge until t = 1/2: y = x1 − x2 = 2t exactly; with ρ_y ≡ 0.8 the edge enters at ŷ = 1.25."""
    design = make(
        graphs={"none": [], "G": [[2, 1]]},
        switching={"schedule": [{"at": 0, "graph": "none"}, {"at": 0.5, "graph": "G"}]},
        performance={"y": {"family": "exponential", "rho0": 0.8, "rho_inf": 0.8, "rate": 1}, "z": EXP_Z},
        initial_state={"x": [0, 0], "v": [1, -1]},
    )
    r = simulate(design)
    assert r.status == "assumption3-violated" and r.t_event_exact == Fraction(1, 2)
    assert r.edge == [2, 1] and r.which == "y"
    assert r.value == pytest.approx(-1.25, rel=1e-12)  # as written: y = x2 − x1


def test_assumption3_at_t0_is_decided_exactly_on_the_boundary() -> None:
    # |y| = 5 = ρ_y(0): the open funnel excludes it; 4.9999999999 is inside
    bad = simulate(make(initial_state={"x": [5, 0], "v": [0, 0]}))
    assert bad.status == "assumption3-violated" and bad.t_event == 0.0 and bad.value == 1.0
    ok = simulate(make(initial_state={"x": ["4.9999999999", 0], "v": [0, 0]}), horizon=0.5)
    assert ok.status != "assumption3-violated"
    no_nan(ok)


# --- failures inside a segment: breaches, errors, budgets --------------------------------------------


@pytest.mark.parametrize("chain", [False, True])
@pytest.mark.parametrize("rate", [5, 100])
def test_funnel_too_fast_is_a_breach_not_a_crash(rate: int, chain: bool) -> None:
    fast = {"family": "exponential", "rho0": 5, "rho_inf": 0.01, "rate": rate}
    design = make(performance={"y": fast, "z": fast}, jacobian="chain-rule" if chain else "paper",
                  initial_state={"x": [0, 2], "v": [0, 0]})
    r = simulate(design, keep_trajectories=True)
    assert r.status == "funnel-breach", r.message
    assert r.t_event is not None and 0 < r.t_event < 5 / rate + 0.05
    assert r.edge == [1, 2] and r.which in ("y", "z")
    assert r.value is not None and 0.999 < abs(r.value) <= 1.0
    assert max(r.max_abs_yhat, r.max_abs_zhat) <= 1.0
    no_nan(r)


def test_breach_time_is_method_independent() -> None:
    fast = {"family": "exponential", "rho0": 5, "rho_inf": 0.01, "rate": 20}
    design = make(performance={"y": fast, "z": fast}, initial_state={"x": [0, 2], "v": [0, 0]})
    times = [simulate(design, method=m).t_event for m in ("LSODA", "BDF", "Radau")]
    assert all(t is not None for t in times)
    assert max(times) - min(times) < 1e-8  # type: ignore[operator]


def test_y_funnel_faster_than_the_z_funnel_allows() -> None:
    """|ρ̇_y(0)| = 12 but |ẏ| = |z| < ρ_z ≡ 1: y cannot follow its funnel, whatever φ (tiny here)."""
    design = make(gains={**PAPER_GAINS, "phi": "1/1000"}, performance={
        "y": {"family": "exponential", "rho0": 3, "rho_inf": 0.01, "rate": 4},
        "z": {"family": "exponential", "rho0": 1, "rho_inf": 1, "rate": 1}},
        initial_state={"x": [0, 2], "v": [0, 0]})
    r = simulate(design, wall_time=20)
    assert r.status == "funnel-breach", r.message
    assert r.t_event is not None and r.t_event < 0.5
    no_nan(r)


def test_per_edge_funnel_breach_names_the_edge(paper: Design) -> None:
    data = paper.model_dump(mode="json", by_alias=True, exclude_none=True)
    narrow = {"family": "exponential", "rho0": 5, "rho_inf": "1/100", "rate": 30}
    data["performance"]["edges"] = {"3-4": {"y": narrow}}
    r = simulate(Design.model_validate(data))
    assert r.status in ("funnel-breach", "assumption3-violated")
    assert r.edge == [3, 4] and r.which == "y"
    no_nan(r)


def test_max_steps_and_wall_time_end_in_error(paper: Design) -> None:
    few = simulate(paper, max_steps=60)
    assert few.status == "error" and "max_steps = 60" in few.message
    assert few.stats.steps == 60 and few.t_final < 5
    tiny = simulate(paper, wall_time=1e-4)
    assert tiny.status == "error" and "wall-time budget" in tiny.message
    # too many dwell segments for the step budget is refused before integrating
    many = simulate(paper, max_steps=10)
    assert many.status == "error" and "dwell segments" in many.message and many.stats.steps == 0
    for r in (few, tiny, many):
        no_nan(r)


def test_non_positive_rho_is_an_error_outcome() -> None:
    design = make(performance={"y": {"expr": "1 - t"}, "z": EXP_Z}, initial_state={"x": [0, 0], "v": [0, 0]})
    r = simulate(design, horizon=2)
    assert r.status == "error" and "ρ(t) > 0" in r.message and r.t_final <= 1.0
    no_nan(r)


def test_misuse_raises_input_error(paper: Design) -> None:
    with pytest.raises(InputError):
        simulate(paper, horizon=0)
    with pytest.raises(InputError):
        simulate(paper, method="Euler")
    with pytest.raises(InputError):
        simulate(paper, initial_state=([0.0, 1.0], [0.0, 1.0]))
    with pytest.raises(InputError):
        simulate(make())  # no initial_state


# --- sampled initial states and validation ------------------------------------------------------------


def test_sampled_states_are_inside_and_reproducible(paper: Design) -> None:
    samples = sample_initial_states(paper, 6, 11)
    again = sample_initial_states(paper, 6, 11)
    other = sample_initial_states(paper, 6, 12)
    for a, b in zip(samples, again, strict=True):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(samples[0][0], other[0][0])
    first = {frozenset(e) for e in paper.graphs["G1"]}
    for x, v in samples:
        assert x.shape == v.shape == (5, 1)
        for edges in paper.graphs.values():
            for i, j in edges:
                sy, sz = abs(x[i - 1, 0] - x[j - 1, 0]) / 5, abs(v[i - 1, 0] - v[j - 1, 0]) / 5
                bound = 0.95 if frozenset((i, j)) in first else 0.6
                assert sy < bound and sz < bound
        r = simulate(paper, initial_state=(x, v), horizon=0.1)
        assert r.status == "ok"


def test_sampling_on_a_graph_with_cycles() -> None:
    ring = [[i, i % 6 + 1] for i in range(1, 7)] + [[1, 4]]
    design = make(agents=6, dimension=2, graphs={"G": ring})
    for x, v in sample_initial_states(design, 5, 3):
        for i, j in ring:
            assert (np.abs(x[i - 1] - x[j - 1]) / 5 < 0.95).all()
            assert (np.abs(v[i - 1] - v[j - 1]) / 5 < 0.95).all()


def test_validate_with_the_design_state(paper: Design) -> None:
    outcome = validate(paper)
    assert outcome.status == "ok" and outcome.runs == 1
    assert set(outcome.to_json()) == {
        "status", "max_abs_yhat", "max_abs_zhat", "t_event", "edge", "which", "runs", "message", "control",
        "consensus"}
    assert outcome.max_abs_zhat == pytest.approx(0.8345, abs=2e-4)


@pytest.mark.slow
def test_validate_samples_and_reports_the_first_failure(paper: Design) -> None:
    data = paper.model_dump(mode="json", by_alias=True, exclude_none=True)
    del data["initial_state"]
    sampled = Design.model_validate(data)
    outcome = validate(sampled, samples=3, seed=0)
    assert outcome.status == "ok" and outcome.runs == 3 and "3 sampled" in outcome.message
    fast = {"family": "exponential", "rho0": 5, "rho_inf": "1/100", "rate": 40}
    data["performance"] = {"y": fast, "z": fast}
    failing = validate(Design.model_validate(data), samples=3, seed=0)
    assert failing.status == "funnel-breach" and failing.runs == 1
    assert failing.edge is not None and failing.t_event is not None and failing.which in ("y", "z")
    json.dumps(failing.to_json(), allow_nan=False)


def test_simulation_settings_come_from_the_design(paper: Design) -> None:
    data = paper.model_dump(mode="json", by_alias=True, exclude_none=True)
    data["simulation"] = {"horizon": 1, "method": "RK45", "rtol": "1e-6", "max_steps": 100000}
    r = simulate(Design.model_validate(data))
    assert r.status == "ok" and r.horizon == 1.0 and r.stats.method == "RK45" and r.stats.segments == 10


# --- plots and files ----------------------------------------------------------------------------------


def test_save_npz_and_csv(paper_run: SimulationResult, tmp_path: Path) -> None:
    from ppc_verify.report import save_simulation

    npz = save_simulation(paper_run, tmp_path / "run.npz")
    data = np.load(npz)
    traj = paper_run.trajectories
    assert traj is not None
    assert data["x"].shape == traj.x.shape and data["yhat"].shape == (len(traj.times), 6, 1)
    assert data["active"][0].tolist() == [True, True, False, False, False, False]
    assert str(data["status"]) == "ok"
    csv_path = save_simulation(paper_run, tmp_path / "run.csv")
    lines = csv_path.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# ppc-verify simulation: status ok")
    assert lines[1].split(",")[:3] == ["t", "x1", "x2"] and "zhat2-4" in lines[1]
    assert len(lines) == 2 + len(traj.times)
    with pytest.raises(InputError):
        save_simulation(paper_run, tmp_path / "run.txt")
    with pytest.raises(InputError):
        save_simulation(simulate(make(initial_state={"x": [0, 1], "v": [0, 0]}), horizon=0.1), npz)


@pytest.mark.slow
def test_plot_simulation(paper: Design, paper_run: SimulationResult, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from ppc_verify.report import plot_simulation

    for panels in ("all", "relative", "states"):
        out = plot_simulation(paper_run, paper, tmp_path / f"{panels}.png", panels=panels)  # type: ignore[arg-type]
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    breach = make(performance={"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.01, "rate": 20},
                               "z": EXP_Z}, initial_state={"x": [0, 2], "v": [0, 0]})
    r = simulate(breach, keep_trajectories=True)
    plot_simulation(r, breach, tmp_path / "breach.png")


def test_a_run_that_never_started_claims_no_maximum() -> None:
    """Edge [1, 2] starts at ŷ = 10/5 = 2 outside its funnel: the run stops at t = 0 before any
    step, so the summary must not print "max |ŷ| = 0" (the state at t = 0 has |ŷ| = 2)."""
    r = simulate(make(initial_state={"x": [10, 0], "v": [0, 0]}))
    assert r.status == "assumption3-violated" and r.t_final == 0
    text = r.summary()
    assert "max |ŷ| = 0," not in text and "the run did not start" in text


def test_a_numpy_state_of_another_shape_is_refused_not_reshaped() -> None:
    """Three agents in the plane: a transposed (d, n) = (2, 3) array must not be read row-major as
    (3, 2), which would mix agents and coordinates; a wrong length or text is an InputError too."""
    design = make(agents=3, dimension=2, graphs={"G": [[1, 2], [2, 3]]})
    x = np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]])
    v = np.zeros((3, 2))
    assert simulate(design, initial_state=(x, v), horizon=0.1).status == "ok"
    for bad in (x.T, np.zeros(6), np.zeros(3), np.array(["a", "b", "c"])):
        with pytest.raises(InputError) as info:
            simulate(design, initial_state=(bad, v), horizon=0.1)
        assert info.value.problems[0].path == "initial_state.x"
    assert simulate(make(), initial_state=(np.array([0.0, 0.3]), np.zeros(2)), horizon=0.1).status == "ok"


def test_a_validation_that_never_started_reports_no_maxima() -> None:
    """The check report's simulation object: |ŷ| = 2 at t = 0, so "max |ŷ| = 0" would be false."""
    outcome = validate(make(initial_state={"x": [10, 0], "v": [0, 0]}))
    assert outcome.status == "assumption3-violated"
    data = outcome.to_json()
    assert data["max_abs_yhat"] is None and data["max_abs_zhat"] is None
    started = validate(make(initial_state={"x": [0, 0.3], "v": [0, 0]}), horizon=0.2).to_json()
    assert started["max_abs_yhat"] is not None and started["max_abs_yhat"] >= 0.3 / 5 - 1e-12


def test_a_number_beyond_the_float_range_is_an_input_error_or_decided_exactly() -> None:
    """1e400 is an exact number of the design, but no float. In the initial state, Assumption 3
    at t = 0 is decided from the exact numbers (|ŷ| = 1e400/ρ(0) ≥ 1: violated, never a crash);
    in a setting the simulation needs as a float, one InputError naming the path."""
    design = make(initial_state={"x": ["1e400", 0], "v": [0, 0]})
    result = simulate(design)
    assert result.status == "assumption3-violated" and result.edge == [1, 2] and result.which == "y"
    for field, path in ((("simulation", "horizon"), "simulation.horizon"),
                        (("simulation", "wall_time"), "simulation.wall_time"),
                        (("performance", "y"), "performance.y.rho0")):
        data: dict[str, Any] = {"initial_state": {"x": [0, 0.1], "v": [0, 0]}}
        value: Any = "1e400" if field[0] == "simulation" else {**EXP_Y, "rho0": "1e400"}
        data[field[0]] = {field[1]: value} if field[0] == "simulation" else {"y": value, "z": EXP_Z}
        with pytest.raises(InputError) as info:
            simulate(make(**data))
        assert [p.path for p in info.value.problems] == [path]
