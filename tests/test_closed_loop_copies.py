"""Every copy of the closed loop pinned to its one definition, `ppc_verify.closed_loop` (white-box).

The simulator evaluates `ClosedLoop` with the force taken at ``ŝ`` saturated to
``±SATURATION`` (the slope at ``±SLOPE_SATURATION``): `_Saturated` below is that transformation,
and the reference for every copy. The copies: the numpy right-hand side and Jacobian of
`_Model` (dimension 1 and d > 1 are separate code paths), the compiled right-hand side and scan
(`ppc_verify.simulation._kernels`), the numpy batch right-hand side (`_batch_dynamics`), the batch
kernels' ``rhs``, ``jacobian``, ``_force``, ``_slope``; and the formulas' in-place numpy form.
States are random, with normalized errors near the funnel's edge (``|ŝ| → 1``), beyond the
saturation and outside the funnel. Where a copy performs the definition's operations in its
order the floats agree bit for bit; where it sums in another order (the dimension-1 bincounts, a
dense product, the sparse Jacobian's slots) to a few units in the last place of the largest term.

White-box test: it pins every private copy of the closed loop to its definition.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from typing import Any

import numba  # noqa: F401 - the test extra installs it: the compiled copies must be pinned
import numpy as np
import pytest

from ppc_verify.closed_loop import (
    FLOAT,
    LOG,
    NUMPY,
    SATURATION,
    SLOPE_SATURATION,
    Arithmetic,
    ClosedLoop,
    Transformation,
    log_force,
    log_force_inplace,
    log_force_slope,
    saturate,
)
from ppc_verify.design import design_from_data
from ppc_verify.simulation import VectorLoop, _batch_compiled, _batch_kernel_core, _batch_rosenbrock
from ppc_verify.simulation._model import _force, _force_inplace, _GraphSystem, _Model

from .conftest import EXAMPLE

T = 0.37
"""The instant of every evaluation (the funnels' values there are the copies' own)."""


@dataclass(frozen=True)
class _Saturated(Transformation):
    """`LOG` at ``ŝ`` clipped to ``±bound``: the transformation as the simulator evaluates it."""

    bound: float = SATURATION

    def force(self, a: Arithmetic, s: Any) -> Any:
        return LOG.force(a, saturate(s, self.bound))

    def force_slope(self, a: Arithmetic, s: Any) -> Any:
        return LOG.force_slope(a, saturate(s, self.bound))


def _design(dimension: int, jacobian: str, per_edge: bool) -> Any:
    data: dict[str, Any] = copy.deepcopy(json.loads(EXAMPLE.read_text()))
    data.pop("initial_state")
    data["agents"] = 4
    data["graphs"] = {"G1": [[1, 2], [2, 3], [3, 4]], "G2": [[2, 1], [3, 1], [4, 3], [2, 4]]}
    data["switching"] = {"sequence": ["G1", "G2"], "dwell_time": 0.1, "repeat": True}
    data["dimension"] = dimension
    data["jacobian"] = jacobian
    data["gains"]["phi"] = 1.7
    data["performance"] = {
        "y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
        "z": {"family": "exponential", "rho0": 4, "rho_inf": 0.2, "rate": 0.8},
    }
    if per_edge:
        data["performance"]["edges"] = {
            "2-3": {"z": {"family": "exponential", "rho0": 6, "rho_inf": 0.3, "rate": 1}},
            "1-3": {"y": {"family": "exponential", "rho0": 2, "rho_inf": 0.05, "rate": 3}},
        }
    return design_from_data(data)


CASES = [(1, "paper", False), (1, "chain-rule", True), (2, "paper", True), (2, "chain-rule", False),
         (3, "chain-rule", True)]


def _edge_values(rng: np.random.Generator, size: int) -> np.ndarray:
    """Normalized errors: a third anywhere in (−1, 1), the rest at ``1 − 10⁻ᵏ`` (k up to 16),
    at the saturations, beyond them and outside the funnel, with random signs."""
    near = 1.0 - 10.0 ** -rng.integers(1, 17, size=size)
    special = rng.choice([SATURATION, SLOPE_SATURATION, 1.0 - 5e-14, 1.0, 1.0 + 1e-9, 1.3], size=size)
    s = np.where(rng.random(size) < 0.5, near, special)
    s = np.where(rng.random(size) < 0.33, rng.uniform(-1, 1, size), s)
    out: np.ndarray = s * rng.choice([-1.0, 1.0], size=size)
    return out


def _states(model: _Model, g: _GraphSystem, ry: list[float], rz: list[float], count: int,
            seed: int) -> list[np.ndarray]:
    """States of ``model`` whose normalized errors on ``g`` are `_edge_values`: set edge by edge
    along a spanning tree (positions and velocities of the first agent random), then a few
    states of random scale (on a graph with a cycle the other edges fall where they fall)."""
    rng = np.random.default_rng(seed)
    n, d = model.n, model.d
    out = []
    for _ in range(count):
        x = np.full((n, d), np.nan)
        v = np.full((n, d), np.nan)
        x[g.tail[0]] = rng.normal(size=d)
        v[g.tail[0]] = rng.normal(size=d)
        for _ in range(len(g.tail)):  # enough sweeps to reach every agent of a connected graph
            for e, (i, j) in enumerate(zip(g.tail, g.head, strict=True)):
                if np.isnan(x[j, 0]) and not np.isnan(x[i, 0]):
                    x[j] = x[i] - _edge_values(rng, d) * ry[e]
                    v[j] = v[i] - _edge_values(rng, d) * rz[e]
                elif np.isnan(x[i, 0]) and not np.isnan(x[j, 0]):
                    x[i] = x[j] + _edge_values(rng, d) * ry[e]
                    v[i] = v[j] + _edge_values(rng, d) * rz[e]
        x[np.isnan(x)] = rng.normal(size=int(np.isnan(x).sum()))
        v[np.isnan(v)] = rng.normal(size=int(np.isnan(v).sum()))
        out.append(np.concatenate([x.ravel(), v.ravel()]))
    for scale in (0.01, 0.3, 2.0):
        out.append(rng.normal(size=2 * n * d) * scale)
    return out


def _loop(model: _Model, g: _GraphSystem, bound: float) -> ClosedLoop:
    return ClosedLoop(model.n, model.d, [int(i) for i in g.tail], [int(j) for j in g.head], model.phi,
                      model.chain, _Saturated("log", bound))


def _rhos(model: _Model, g: _GraphSystem) -> tuple[list[float], list[float]]:
    ry, rz = model._rhos(g, T)
    m = len(g.index)
    return [float(r) for r in np.broadcast_to(ry, (m,))], [float(r) for r in np.broadcast_to(rz, (m,))]


def _close(got: np.ndarray, want: np.ndarray, exact: bool) -> None:
    """Bit for bit, or to 8 units in the last place of the largest term (another summation order)."""
    if exact:
        np.testing.assert_array_equal(got, want)
    else:
        np.testing.assert_allclose(got, want, rtol=0, atol=8 * np.finfo(float).eps * float(np.abs(want).max()))


@pytest.mark.parametrize(("dimension", "jacobian", "per_edge"), CASES)
@pytest.mark.parametrize("compiled", [False, True])
def test_the_models_right_hand_side_and_scan_are_the_definition(dimension: int, jacobian: str, per_edge: bool,
                                                               compiled: bool) -> None:
    model = _Model(_design(dimension, jacobian, per_edge), compiled=compiled)
    for k, g in enumerate(model.graphs.values()):
        assert model.uses_kernel(g) is compiled
        ry, rz = _rhos(model, g)
        loop = _loop(model, g, SATURATION)
        for state in _states(model, g, ry, rz, 12, seed=10 * dimension + k):
            want = np.array(loop.vector_field(FLOAT, list(state), ry, rz))
            # numba and the sparse product (d > 1) sum the edges in the definition's order
            _close(model.rhs(g, T, state), want, exact=compiled or dimension > 1)
            ys, zs = loop.normalized(list(state), ry, rz)
            max_y, max_z = np.zeros(len(g.index)), np.zeros(len(g.index))
            worst = model.scan(g, T, state, max_y, max_z, np.inf)
            assert worst == max(map(abs, ys + zs))
            np.testing.assert_array_equal(max_y, np.abs(ys).reshape(-1, dimension).max(axis=1))
            np.testing.assert_array_equal(max_z, np.abs(zs).reshape(-1, dimension).max(axis=1))


@pytest.mark.parametrize(("dimension", "jacobian", "per_edge"), CASES)
def test_the_models_jacobian_is_the_definition(dimension: int, jacobian: str, per_edge: bool) -> None:
    model = _Model(_design(dimension, jacobian, per_edge), compiled=False)
    for k, g in enumerate(model.graphs.values()):
        ry, rz = _rhos(model, g)
        loop = _loop(model, g, SLOPE_SATURATION)
        for state in _states(model, g, ry, rz, 8, seed=100 + k):
            want = np.array(loop.jacobian(FLOAT, list(state), ry, rz))
            _close(model.jacobian(g, T, state).toarray(), want, exact=False)


@pytest.mark.parametrize(("dimension", "jacobian", "per_edge"), CASES)
def test_the_batch_kernels_are_the_definition(dimension: int, jacobian: str, per_edge: bool) -> None:
    model = _Model(_design(dimension, jacobian, per_edge))
    inputs = _batch_compiled.kernel_inputs(model)
    assert inputs is not None
    tail, head, code_y, code_z, gptr, gedge = inputs.net
    fun = inputs.fun
    rho = np.empty(max(len(fun[2]) - 1, 1))
    work = (rho, np.empty(len(fun[0]) + 1), np.zeros(1, dtype=np.int64))
    assert _batch_kernel_core.rhos(fun, T, rho, work[1])
    par = np.array([1e-8, 1e-10, 1 - 1e-6, model.phi, SATURATION, float(model.chain)])
    for k, g in enumerate(model.graphs.values()):
        edges = gedge[gptr[k]:gptr[k + 1]]
        np.testing.assert_array_equal(edges, g.index)
        ry = [float(rho[code_y[e]]) for e in edges]
        rz = [float(rho[fun[3] + code_z[e]]) for e in edges]
        # the kernels' funnel programs and the model's table agree here too
        np.testing.assert_allclose([ry, rz], _rhos(model, g), rtol=1e-15)
        rhs_loop, jac_loop = _loop(model, g, SATURATION), _loop(model, g, SLOPE_SATURATION)
        for state in _states(model, g, ry, rz, 8, seed=200 + k):
            out = np.empty(state.size)
            assert _batch_kernel_core.rhs(T, state, out, k, inputs.net, fun, work, par, dimension)
            _close(out, np.array(rhs_loop.vector_field(FLOAT, list(state), ry, rz)), exact=True)
            jac = np.empty((state.size, state.size))
            assert _batch_rosenbrock.jacobian(T, state, k, inputs.net, fun, work, par, dimension, jac)
            _close(jac, np.array(jac_loop.jacobian(FLOAT, list(state), ry, rz)), exact=True)


@pytest.mark.parametrize(("dimension", "jacobian", "per_edge"), CASES)
def test_the_numpy_batch_right_hand_side_is_the_definition(dimension: int, jacobian: str, per_edge: bool) -> None:
    model = _Model(_design(dimension, jacobian, per_edge), compiled=False)
    graphs = list(model.graphs.values())
    states = [s for g in graphs for s in _states(model, g, *_rhos(model, g), 6, seed=300)]
    batch = VectorLoop(model, len(states))
    rows = np.arange(len(states))
    times, stacked = np.full(len(states), T), np.array(states)
    with np.errstate(all="ignore"):
        _, rho = batch.scaled(times, stacked)  # the batch's own funnel values, (k, 2, M, 1)
    for g in graphs:
        batch.switch(rows, g)
        with np.errstate(all="ignore"):
            got = batch.rhs(rows, times, stacked)
        loop = _loop(model, g, SATURATION)
        ry, rz = [float(r) for r in rho[0, 0, g.index, 0]], [float(r) for r in rho[0, 1, g.index, 0]]
        for state, row in zip(states, got, strict=True):
            _close(row, np.array(loop.vector_field(FLOAT, list(state), ry, rz)), exact=False)


def test_the_scalar_and_in_place_forms_are_the_transformations() -> None:
    rng = np.random.default_rng(5)
    s = np.concatenate([_edge_values(rng, 4000), [0.0, -0.0, 0.5, SATURATION, -SLOPE_SATURATION]])
    inside = s[np.abs(s) < 1]
    # the definition over floats and over numpy arrays, and the in-place form: bit for bit
    scalar = np.array([LOG.force(FLOAT, float(x)) for x in inside])
    np.testing.assert_array_equal(LOG.force(NUMPY, inside), scalar)
    work = inside.copy()
    log_force_inplace(work)
    np.testing.assert_array_equal(work, scalar)
    np.testing.assert_array_equal(np.array([LOG.force_slope(FLOAT, float(x)) for x in inside]),
                                  LOG.force_slope(NUMPY, inside))
    # the simulator's saturated forms: numpy (`_force`, `_force_inplace`) and numba (`_force`, `_slope`)
    sat = np.array([LOG.force(FLOAT, saturate(float(x), SATURATION)) for x in s])
    np.testing.assert_array_equal(_force(s), sat)
    work = s.copy()
    _force_inplace(work)
    np.testing.assert_array_equal(work, sat)
    np.testing.assert_array_equal([_batch_kernel_core._force(float(x), SATURATION) for x in s], sat)
    slope = [LOG.force_slope(FLOAT, saturate(float(x), SLOPE_SATURATION)) for x in s]
    np.testing.assert_array_equal([_batch_rosenbrock._slope(float(x)) for x in s], slope)
    # the plain functions are the definition's (Transformation calls them with a.atanh)
    assert log_force(np.arctanh(0.25), 0.25) == LOG.force(FLOAT, 0.25)
    assert log_force_slope(np.arctanh(-0.75), -0.75) == LOG.force_slope(FLOAT, -0.75)


@dataclass(frozen=True)
class _SaturatedOf(Transformation):
    """``base`` at ``ŝ`` clipped to ``±bound`` (`_Saturated` for any transformation)."""

    base: Transformation = LOG
    bound: float = SATURATION

    def force(self, a: Arithmetic, s: Any) -> Any:
        return self.base.force(a, saturate(s, self.bound))

    def force_slope(self, a: Arithmetic, s: Any) -> Any:
        return self.base.force_slope(a, saturate(s, self.bound))


NON_LOG = [("rational", "tan"), ("tan", {"expr": "s/(1 - s**2) + s**3"}), ({"expr": "tan(pi*s/2)"}, "log")]


def _non_log_design(dimension: int, jacobian: str, per_edge: bool, spec: tuple[Any, Any]) -> Any:
    data = _design(dimension, jacobian, per_edge).model_dump(mode="json", by_alias=True, exclude_unset=True)
    data["transformation"] = {"y": spec[0], "z": spec[1]}
    return design_from_data(data)


def _non_log_loop(model: _Model, g: _GraphSystem, bound: float) -> ClosedLoop:
    return ClosedLoop(model.n, model.d, [int(i) for i in g.tail], [int(j) for j in g.head], model.phi,
                      model.chain, _SaturatedOf("y", model.eps_y, bound), _SaturatedOf("z", model.eps_z, bound))


@pytest.mark.parametrize("spec", NON_LOG, ids=str)
@pytest.mark.parametrize(("dimension", "jacobian", "per_edge"), [CASES[0], CASES[1], CASES[3]])
def test_the_generic_paths_of_other_transformations_are_the_definition(
        dimension: int, jacobian: str, per_edge: bool, spec: tuple[Any, Any]) -> None:
    # the model's numpy right-hand side (never the compiled kernel: it hard-codes log), its
    # Jacobian, and the numpy batch's right-hand side
    model = _Model(_non_log_design(dimension, jacobian, per_edge, spec), compiled=True)
    assert not model.log_only
    graphs = list(model.graphs.values())
    for k, g in enumerate(graphs):
        ry, rz = _rhos(model, g)
        rhs_loop, jac_loop = _non_log_loop(model, g, SATURATION), _non_log_loop(model, g, SLOPE_SATURATION)
        for state in _states(model, g, ry, rz, 6, seed=400 + k):
            _close(model.rhs(g, T, state), np.array(rhs_loop.vector_field(FLOAT, list(state), ry, rz)), exact=False)
            _close(model.jacobian(g, T, state).toarray(), np.array(jac_loop.jacobian(FLOAT, list(state), ry, rz)),
                   exact=False)
    states = [s for g in graphs for s in _states(model, g, *_rhos(model, g), 4, seed=500)]
    batch = VectorLoop(model, len(states))
    rows = np.arange(len(states))
    times, stacked = np.full(len(states), T), np.array(states)
    with np.errstate(all="ignore"):
        _, rho = batch.scaled(times, stacked)
    for g in graphs:
        batch.switch(rows, g)
        with np.errstate(all="ignore"):
            got = batch.rhs(rows, times, stacked)
        loop = _non_log_loop(model, g, SATURATION)
        ry, rz = [float(r) for r in rho[0, 0, g.index, 0]], [float(r) for r in rho[0, 1, g.index, 0]]
        for state, row in zip(states, got, strict=True):
            _close(row, np.array(loop.vector_field(FLOAT, list(state), ry, rz)), exact=False)
