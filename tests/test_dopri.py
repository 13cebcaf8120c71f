"""The own Dormand–Prince steppers (simulation/_dopri.py) and the large-design method built on them."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.integrate import DOP853 as ScipyDOP853
from scipy.integrate import RK45 as ScipyRK45
from scipy.integrate import solve_ivp

from ppc_verify.design import Design
from ppc_verify.simulation import DOP853, DormandPrince, simulate

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
PAIRS = [(DormandPrince, ScipyRK45), (DOP853, ScipyDOP853)]


def nonlinear(n: int = 40) -> tuple[Any, np.ndarray]:
    rng = np.random.default_rng(1)
    matrix = rng.normal(size=(n, n)) / 3

    def f(t: float, y: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.tanh(matrix @ y) + np.sin(3 * t)
        return out

    return f, rng.normal(size=n)


def into(f: Any) -> Any:
    def fun(t: float, y: np.ndarray, out: np.ndarray) -> None:
        out[:] = f(t, y)

    return fun


@pytest.mark.parametrize(("own", "reference"), PAIRS)
def test_the_steps_are_scipys_bit_for_bit(own: Any, reference: Any) -> None:
    f, y0 = nonlinear()
    a = own(into(f), 0.0, y0, 4.0, rtol=1e-8, atol=1e-10)
    b = reference(f, 0.0, y0, 4.0, rtol=1e-8, atol=1e-10)
    steps = 0
    while a.status == "running":
        assert a.step() is None and b.step() is None
        steps += 1
        assert a.t == b.t and np.array_equal(a.y, b.y)
        mine, theirs = a.dense_output(), b.dense_output()
        for x in (0.1, 0.5, 0.9):
            t = a.t_old + x * (a.t - a.t_old)
            assert np.allclose(mine(t), theirs(t), rtol=1e-13, atol=1e-13)
    assert b.status == "finished" and steps > 10


@pytest.mark.parametrize(("own", "reference"), PAIRS)
def test_first_and_max_step_are_scipys(own: Any, reference: Any) -> None:
    f, y0 = nonlinear(10)
    a = own(into(f), 0.0, y0, 1.0, rtol=1e-6, atol=1e-9, first_step=1e-3, max_step=0.05)
    b = reference(f, 0.0, y0, 1.0, rtol=1e-6, atol=1e-9, first_step=1e-3, max_step=0.05)
    a.step()
    b.step()
    assert a.t == b.t == 1e-3
    while a.status == "running":
        a.step()
        b.step()
        assert a.t == b.t and a.t - a.t_old <= 0.05 + 1e-15
    with pytest.raises(ValueError):
        own(into(f), 0.0, y0, 1.0, rtol=1e-6, atol=1e-9, first_step=2.0)
    with pytest.raises(ValueError):
        own(into(f), 1.0, y0, 1.0, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(("own", "reference"), PAIRS)
def test_a_blow_up_fails_where_scipy_fails(own: Any, reference: Any) -> None:
    """y' = y², y(0) = 1 blows up at t = 1: the step size collapses and the solver fails there."""
    def f(t: float, y: np.ndarray) -> np.ndarray:
        return y * y

    a = own(into(f), 0.0, np.ones(1), 2.0, rtol=1e-8, atol=1e-10)
    b = reference(f, 0.0, np.ones(1), 2.0, rtol=1e-8, atol=1e-10)
    with np.errstate(all="ignore"):
        while a.status == "running":
            message = a.step()
            b.step()
            assert a.t == b.t
    assert a.status == b.status == "failed" and message == "Required step size is less than spacing between numbers."
    assert a.t == pytest.approx(1.0, abs=1e-6)


def test_the_probe_is_the_cubic_hermite_of_the_step() -> None:
    """On y' = 3t² (y = t³ + 1, a cubic) DOP853 and its cubic Hermite probe are exact."""
    def f(t: float, y: np.ndarray) -> np.ndarray:
        return np.full_like(y, 3 * t * t)

    solver = DOP853(into(f), 0.0, np.ones(3), 2.0, rtol=1e-10, atol=1e-12, first_step=0.5)
    solver.step()
    probe, dense = solver.probe(), solver.dense_output()
    for x in (0.0, 0.3, 0.5, 1.0):
        t = x * 0.5
        assert np.allclose(probe(t), t**3 + 1, rtol=0, atol=1e-14)
        assert np.allclose(dense(t), t**3 + 1, rtol=0, atol=1e-14)


# --- the large-design method ------------------------------------------------------------------------


def switching_ring(n: int, **changes: Any) -> tuple[Design, np.ndarray, np.ndarray]:
    """The design of benchmarks/bench_scale.py on n agents (three graphs dealt from a ring,
    dwell 0.1 s) and its small initial relative errors."""
    k = np.arange(1, n + 1)
    ring = np.stack([k, k % n + 1], axis=1)
    rng = np.random.default_rng(0)
    x, v = (np.cumsum(rng.uniform(-0.01, 0.01, size=n)) for _ in range(2))
    data: dict[str, Any] = {
        "schema_version": 1, "agents": n,
        "graphs": {f"G{r + 1}": ring[r::3].tolist() for r in range(3)},
        "switching": {"sequence": ["G1", "G2", "G3"], "dwell_time": 0.1, "repeat": True},
        "performance": {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
                        "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}},
        "gains": GAINS, "initial_state": {"x": (x - x.mean()).tolist(), "v": (v - v.mean()).tolist()},
    }
    data.update(changes)
    return Design.model_validate(data), x - x.mean(), v - v.mean()


def reference(n: int, x0: np.ndarray, v0: np.ndarray, horizon: float, rho_y: Any, rho_z: Any) -> Any:
    """The same closed loop written independently (incidence by index arithmetic) and integrated
    by scipy's solve_ivp (RK45 at rtol 1e-12), restarted at every switching instant."""
    def rhs(t: float, s: np.ndarray, r: int) -> np.ndarray:
        k = np.arange(r, n, 3)
        x, v = s[:n], s[n:]
        sy = (x[k] - x[(k + 1) % n]) / rho_y(t)
        sz = (v[k] - v[(k + 1) % n]) / rho_z(t)
        force = 4 * np.arctanh(sy) / (1 - sy * sy) + 4 * np.arctanh(sz) / (1 - sz * sz)
        acc = np.zeros(n)
        np.subtract.at(acc, k, force)
        np.add.at(acc, (k + 1) % n, force)
        return np.concatenate([v, acc])

    state = np.concatenate([x0, v0])
    pieces = []
    for seg in range(round(horizon / 0.1)):
        sol = solve_ivp(rhs, (0.1 * seg, 0.1 * (seg + 1)), state, method="RK45", rtol=1e-12, atol=1e-14,
                        args=(seg % 3,), dense_output=True)
        state = sol.y[:, -1]
        pieces.append(sol.sol)
    return state, pieces


def test_the_large_design_method_agrees_with_an_independent_integration() -> None:
    n, horizon = 1200, 1.0  # 2400 states: auto integrates with DOP853
    design, x0, v0 = switching_ring(n)
    run = simulate(design, horizon=horizon, keep_trajectories=True)
    plain = simulate(design, horizon=horizon)
    assert run.status == plain.status == "ok" and run.stats.method == "DOP853"
    assert plain.stats.steps == run.stats.steps and plain.spread_x == run.spread_x

    def rho_y(t: float) -> float:
        return 4.9 * np.exp(-1.5 * t) + 0.1

    def rho_z(t: float) -> float:
        return 4.9 * np.exp(-0.8 * t) + 0.1

    final, pieces = reference(n, x0, v0, horizon, rho_y, rho_z)
    assert run.trajectories is not None
    assert np.abs(run.trajectories.x[-1, :, 0] - final[:n]).max() < 1e-9
    assert np.abs(run.trajectories.v[-1, :, 0] - final[n:]).max() < 1e-9
    # every edge's worst |ŷ| over a fine grid of the reference against the checked maxima
    worst = np.zeros(n)  # edge [k+1, k+2] at k
    for seg, sol in enumerate(pieces):
        k = np.arange(seg % 3, n, 3)
        for t in np.linspace(0.1 * seg, 0.1 * (seg + 1), 201):
            s = sol(t)
            worst[k] = np.maximum(worst[k], np.abs(s[k] - s[(k + 1) % n]) / rho_y(t))
    assert np.allclose(plain.edge_max_abs_yhat, worst[plain.edges[:, 0] - 1], rtol=5e-5, atol=0)


def test_a_breach_on_the_large_design_method_matches_bdf() -> None:
    """The funnel shrinks too fast: DOP853 crawls near the boundary, auto goes on with BDF."""
    fast = {"family": "exponential", "rho0": 5, "rho_inf": "1/100", "rate": 8}
    design, _, _ = switching_ring(1100, performance={"y": fast, "z": fast}, graphs={"G": {"ring": 1100}},
                                  switching={"sequence": ["G"], "dwell_time": 2, "repeat": False})
    dop, bdf = (simulate(design, horizon=2, method=m) for m in ("auto", "BDF"))
    assert dop.stats.method == "DOP853+BDF"
    assert dop.status == bdf.status == "funnel-breach"
    assert dop.edge == bdf.edge and dop.which == bdf.which
    assert dop.t_event == pytest.approx(bdf.t_event, abs=1e-6)


@pytest.mark.parametrize("agents", [1200, 50_001])  # per-step checks, and the fused scan
def test_what_the_probe_flags_the_dense_output_decides(monkeypatch: pytest.MonkeyPatch, agents: int) -> None:
    """A probe that flags every checked instant changes nothing: the dense output decides."""
    design, _, _ = switching_ring(agents)
    options: dict[str, Any] = {"horizon": "0.25", "compiled": False, "method": "DOP853"}
    monkeypatch.setattr(DOP853, "probe", lambda self: self.dense_output())
    honest = simulate(design, **options)
    monkeypatch.setattr(DOP853, "probe", lambda self: (lambda t: self.y * 1e9))
    flagged = simulate(design, **options)
    assert honest.status == flagged.status == "ok"
    assert flagged.stats.steps == honest.stats.steps
    assert np.array_equal(flagged.edge_max_abs_yhat, honest.edge_max_abs_yhat)
    assert np.array_equal(flagged.edge_max_abs_zhat, honest.edge_max_abs_zhat)


def test_the_tableaus_are_scipys() -> None:
    # one tableau per method (simulation/_tableaus.py), bit for bit scipy's public classes'
    from ppc_verify.simulation import DOP853_TABLEAU as D8
    from ppc_verify.simulation import RK45

    for name in ("A", "B", "C", "E", "P"):
        np.testing.assert_array_equal(getattr(RK45, name), getattr(ScipyRK45, name), err_msg=name)
    assert RK45.error_order == ScipyRK45.error_estimator_order
    n = ScipyDOP853.n_stages
    assert D8.n_stages == n and D8.error_order == ScipyDOP853.error_estimator_order
    np.testing.assert_array_equal(D8.A[:n, :n], ScipyDOP853.A)
    np.testing.assert_array_equal(D8.A[n + 1:], ScipyDOP853.A_EXTRA)
    np.testing.assert_array_equal(D8.C[:n], ScipyDOP853.C)
    np.testing.assert_array_equal(D8.C[n + 1:], ScipyDOP853.C_EXTRA)
    for name in ("B", "E3", "E5", "D"):
        np.testing.assert_array_equal(getattr(D8, name), getattr(ScipyDOP853, name), err_msg=name)
    # the solvers step with them
    assert DormandPrince.A is RK45.A and DOP853.E5 is D8.E5
