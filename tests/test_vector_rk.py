"""The vectorized Dormand–Prince integrator: each copy takes the steps scipy's RK45 takes alone."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import RK45

from ppc_verify.simulation import VectorRK

RATES = np.array([0.5, 3.0, 20.0])
"""One decay rate per copy: the copies need very different step sizes."""


def _fun_one(rate: float) -> object:
    def fun(t: float, y: np.ndarray) -> np.ndarray:
        return np.array([y[1], -rate * y[0] - 0.3 * y[1] + np.sin(3 * t)])
    return fun


def _fun(rows: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    rate = RATES[rows]
    return np.stack([y[:, 1], -rate * y[:, 0] - 0.3 * y[:, 1] + np.sin(3 * t)], axis=1)


def _scipy_steps(rate: float, y0: np.ndarray, t_end: float) -> tuple[list[float], list[np.ndarray], list[object]]:
    solver = RK45(_fun_one(rate), 0.0, y0, t_end, rtol=1e-8, atol=1e-10)  # type: ignore[arg-type]
    times, states, dense = [], [], []
    while solver.status == "running":
        solver.step()
        times.append(solver.t)
        states.append(solver.y.copy())
        dense.append(solver.dense_output())
    return times, states, dense


def test_each_copy_takes_scipys_rk45_steps_and_dense_output() -> None:
    y0 = np.array([[1.0, 0.0], [0.5, -1.0], [0.0, 2.0]])
    rk = VectorRK(_fun, 0.0, y0, np.full(3, 2.0), 1e-8, 1e-10)
    times: list[list[float]] = [[], [], []]
    mids: list[list[tuple[float, np.ndarray]]] = [[], [], []]
    with np.errstate(all="ignore"):
        while rk.running.any():
            step = rk.step()
            middle = step.at(np.full(len(step.rows), 0.5))
            for k, c in enumerate(step.rows):
                times[c].append(float(step.t_new[k]))
                mids[c].append((float(step.t_old[k] + 0.5 * step.h[k]), middle[k]))
    for c, rate in enumerate(RATES):
        ref_t, ref_y, ref_dense = _scipy_steps(float(rate), y0[c], 2.0)
        assert len(times[c]) == len(ref_t)
        # the same steps up to rounding in the error norm (which the step factor amplifies)
        np.testing.assert_allclose(times[c], ref_t, rtol=1e-6, atol=1e-14)
        np.testing.assert_allclose(rk.y[c], ref_y[-1], rtol=1e-10, atol=1e-13)
        for (t, y), dense in zip(mids[c], ref_dense, strict=True):
            np.testing.assert_allclose(y, dense(t), rtol=1e-10, atol=1e-13)  # type: ignore[operator]
    assert len({len(t) for t in times}) == 3  # the copies really stepped differently
    assert np.all(rk.t == 2.0)  # every copy stops exactly at its end


def test_a_failing_copy_stops_alone_and_restart_goes_on() -> None:
    def fun(rows: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        out = -y.copy()
        out[(rows == 1) & (t > 0.5)] = np.nan  # copy 1's derivative is undefined after t = 0.5
        return out

    rk = VectorRK(fun, 0.0, np.ones((3, 1)), np.array([1.0, 1.0, 0.25]), 1e-9, 1e-12)
    with np.errstate(all="ignore"):
        while rk.running.any():
            rk.step()
        assert list(rk.failed) == [False, True, False]
        assert rk.t[0] == 1.0 and rk.t[2] == 0.25 and rk.t[1] <= 0.5
        rk.restart(np.array([2]), np.array([1.0]))
        while rk.running.any():
            rk.step()
    assert rk.t[2] == 1.0
    np.testing.assert_allclose(rk.y[[0, 2], 0], np.exp(-1.0), rtol=1e-8)


def test_dropped_copies_are_not_stepped() -> None:
    rk = VectorRK(lambda rows, t, y: -y, 0.0, np.ones((2, 1)), np.full(2, 1.0), 1e-6, 1e-9)
    rk.drop(np.array([0]))
    with np.errstate(all="ignore"):
        while rk.running.any():
            step = rk.step()
            assert list(step.rows) == [1]
    assert rk.t[0] == 0.0 and rk.t[1] == 1.0
    assert rk.y[1, 0] == pytest.approx(np.exp(-1.0), rel=1e-5)
