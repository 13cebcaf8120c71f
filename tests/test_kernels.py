"""The compiled kernels (numba, the ``fast`` extra) against their numpy fallbacks."""

from __future__ import annotations

import copy
import json
from typing import Any

import numba  # noqa: F401 - the test extra installs it: these tests must run
import numpy as np
import pytest

from ppc_verify.design import Design, tree_sums
from ppc_verify.simulation import DOP853, DormandPrince, simulate

from .conftest import EXAMPLE

BASE: dict[str, Any] = json.loads(EXAMPLE.read_text())


def test_tree_sums_are_bitwise_identical_and_correct() -> None:
    rng = np.random.default_rng(3)
    n = 3000
    # a random forest in BFS order: each node's parent comes earlier (or is a root)
    parent = np.array([-1 if k == 0 or rng.random() < 0.01 else int(rng.integers(0, k)) for k in range(n)])
    inc = rng.normal(size=n) * 10.0 ** rng.integers(-8, 3, size=n)
    order = np.arange(n)
    fast = tree_sums(order, parent, inc, compiled=True)
    slow = tree_sums(order, parent, inc, compiled=False)
    assert np.array_equal(fast, slow)
    direct = np.zeros(n)
    for c in range(n):
        direct[c] = inc[c] + (direct[parent[c]] if parent[c] >= 0 else 0.0)
    # fixed point: each increment is rounded to the common quantum 2^-e (e from max|inc|·n)
    assert np.allclose(slow, direct, rtol=0, atol=n * np.abs(inc).max() * 2.0**-58)


def variant(**changes: Any) -> Design:
    data = copy.deepcopy(BASE)
    data.update(changes)
    return Design.model_validate(data)


@pytest.mark.parametrize("changes", [
    {},
    {"jacobian": "chain-rule"},
    {"dimension": 2, "initial_state": {"x": [[a, a / 2] for a in (-0.5, 1, 2.5, 1.5, 2)],
                                       "v": [[b, -b] for b in (1.5, -0.5, -2.5, -3, -2)]}},
    {"performance": {"y": {"family": "exponential", "rho0": 5, "rho_inf": "1/100", "rate": 40},
                     "z": {"family": "exponential", "rho0": 5, "rho_inf": "1/100", "rate": 40}}},
    {"performance": {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
                     "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8},
                     "edges": {"2-4": {"z": {"family": "exponential", "rho0": 6, "rho_inf": 0.2, "rate": 1}}}}},
])
def test_simulation_with_and_without_the_kernel_agree(changes: dict[str, Any]) -> None:
    design = variant(**changes)
    runs = [simulate(design, horizon=2, compiled=c) for c in (True, False)]
    fast, slow = runs
    assert fast.status == slow.status and fast.stats.steps == slow.stats.steps
    assert fast.max_abs_yhat == pytest.approx(slow.max_abs_yhat, rel=1e-9)
    assert fast.max_abs_zhat == pytest.approx(slow.max_abs_zhat, rel=1e-9)
    assert np.allclose(fast.edge_max_abs_yhat, slow.edge_max_abs_yhat, rtol=1e-9, atol=1e-12)
    if slow.status != "ok":
        assert fast.edge == slow.edge and fast.which == slow.which
        assert fast.t_event == pytest.approx(slow.t_event, rel=1e-9)
    else:
        assert fast.spread_x == pytest.approx(slow.spread_x, rel=1e-9)


@pytest.mark.parametrize("stepper", [DormandPrince, DOP853])
def test_compiled_runge_kutta_steps_agree_with_numpy(stepper: Any) -> None:
    """The compiled single-pass combinations and error sums integrate like numpy's BLAS: the
    sums differ in the last bits, which the error estimate (a difference of nearly equal stages)
    amplifies to ≈ 1e-6 relative, so the step sizes differ slightly, the solution does not."""
    rng = np.random.default_rng(5)
    n = 300
    matrix = rng.normal(size=(n, n)) / 10

    def fun(t: float, y: np.ndarray, out: np.ndarray) -> None:
        out[:] = np.tanh(matrix @ y) - 0.3 * y + np.cos(2 * t)

    y0 = rng.normal(size=n)
    runs = [stepper(fun, 0.0, y0, 3.0, rtol=1e-9, atol=1e-11, compiled=c) for c in (True, False)]
    steps = []
    for r in runs:
        first = r.h_abs
        count = 0
        while r.status == "running":
            r.step()
            count += 1
        steps.append((first, count))
    assert runs[0].status == runs[1].status == "finished"
    assert steps[0][0] == pytest.approx(steps[1][0], rel=1e-12)  # the initial step: no cancellation
    assert abs(steps[0][1] - steps[1][1]) <= 1 and steps[1][1] > 5
    assert np.allclose(runs[0].y, runs[1].y, rtol=1e-8, atol=1e-10)
