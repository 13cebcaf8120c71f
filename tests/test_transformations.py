"""Transformations ε other than the paper's logarithm: the registry, the design
key, the rigorous qualification with ζ1, ζ2 (hand-derived values), the closed loop in every
arithmetic, and the simulation against an independent integrator written from the paper."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, get_args

import numpy as np
import pytest
from flint import arb
from scipy.integrate import solve_ivp

from ppc_verify import InputError
from ppc_verify.closed_loop import (
    ARB,
    FLOAT,
    LOG,
    NUMPY,
    RATIONAL,
    TAN,
    TRANSFORMATIONS,
    ClosedLoop,
    ExpressionTransformation,
    Transformation,
    transformation_of,
)
from ppc_verify.design import Design, TransformationName, design_from_data, load_design
from ppc_verify.simulation import simulate, simulate_batch
from ppc_verify.theorem import Inadmissible, prove_zetas, qualify
from ppc_verify.verdict import check

ROOT = Path(__file__).resolve().parents[1]
COMPATIBLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
NON_LOG = ROOT / "examples" / "hou-cheng-2024-rational.json"


def with_transformation(spec: dict[str, Any], **fields: Any) -> Design:
    data = json.loads(COMPATIBLE.read_text())
    data["transformation"] = spec
    data.update(fields)
    return design_from_data(data)


# -- the registry and the design key ---------------------------------------------------------

def test_design_names_are_the_registry() -> None:
    assert get_args(TransformationName) == tuple(TRANSFORMATIONS)
    assert TRANSFORMATIONS["log"] is LOG


def test_the_key_defaults_to_log_and_refuses_with_paths() -> None:
    plain = design_from_data(json.loads(COMPATIBLE.read_text()))
    assert plain.transformation.of("y") is LOG and plain.transformation.of("z") is LOG
    d = with_transformation({"y": "rational", "z": {"expr": "tan(pi*s/2)"}})
    assert d.transformation.of("y") is RATIONAL
    assert d.transformation.of("z") == ExpressionTransformation("expr", "tan(pi*s/2)", "transformation.z.expr")
    for spec, path in (({"y": "cubic"}, "transformation.y"), ({"z": {"expr": "t/(1 - t**2)"}}, "transformation.z.expr"),
                       ({"z": {"expr": "Piecewise((s, s < 0), (2*s, True))"}}, "transformation.z.expr"),
                       ({"z": 3}, "transformation.z"), ({"w": "log"}, "transformation.w")):
        with pytest.raises(InputError) as info:
            with_transformation(spec)
        assert [p.path for p in info.value.problems] == [path], info.value.problems


# -- ζ by hand and the qualification ----------------------------------------------------------

# Hand derivations (docs/theory.md): ζ1 = inf ŝε'/ε, ζ2 = inf ε'ε/ŝ, both approached at ŝ → 0.
# log: ε = 2 artanh ŝ, ε' = 2/(1 − ŝ²): ŝε'/ε = ŝ/((1 − ŝ²) artanh ŝ) ≥ 1, ε'ε/ŝ = 4 artanh ŝ/(ŝ(1 − ŝ²)) ≥ 4.
# rational: ε' = (1 + ŝ²)/(1 − ŝ²)²: ŝε'/ε = (1 + ŝ²)/(1 − ŝ²) ≥ 1, ε'ε/ŝ = (1 + ŝ²)/(1 − ŝ²)³ ≥ 1.
# tan: x = πŝ/2: ŝε'/ε = 2x/sin 2x ≥ 1, ε'ε/ŝ = (π²/4) tan x/(x cos² x) ≥ π²/4.
HAND = {"log": (1.0, 4.0), "rational": (1.0, 1.0), "tan": (1.0, math.pi**2 / 4)}


@pytest.mark.parametrize("name", sorted(HAND))
def test_named_zeta_are_the_hand_derived_infima(name: str) -> None:
    t = TRANSFORMATIONS[name]
    report = qualify(t)
    assert not isinstance(report, Inadmissible)
    assert (report.zeta1_value, report.zeta2_value) == pytest.approx(HAND[name], rel=1e-15)
    # a second implementation: the quotients on a fine grid are >= ζ and approach it at 0
    s = np.concatenate([-np.geomspace(1e-6, 0.999, 2000), np.geomspace(1e-6, 0.999, 2000)])
    eps, jac = t.epsilon(NUMPY, s), t.jacobian(NUMPY, s)
    q1, q2 = s * jac / eps, jac * eps / s
    z1, z2 = HAND[name]
    assert (q1 >= z1 * (1 - 1e-12)).all() and (q2 >= z2 * (1 - 1e-12)).all()
    assert q1.min() == pytest.approx(z1, rel=1e-6) and q2.min() == pytest.approx(z2, rel=1e-6)


def test_the_engine_proves_the_rational_zeta_of_an_expression() -> None:
    # written differently from the registry's text, so the engine (not the registry) decides
    t = transformation_of({"expr": "-s/(s**2 - 1)"})
    report = qualify(t)
    assert not isinstance(report, Inadmissible)
    assert (report.zeta1, report.zeta2) == ("1", "1") and "exact" in report.method
    same = prove_zetas(RATIONAL, RATIONAL.sympy_epsilon(), 10.0)
    assert not isinstance(same, Inadmissible) and (same.zeta1, same.zeta2) == ("1", "1")


def test_an_asymmetric_expression_gets_the_smaller_zeta_of_the_two_halves() -> None:
    # ε = s(2 + s)/(2(1 − s²)): onto, ε'(0) = 1; both infima are attained on the negative half
    t = transformation_of({"expr": "s*(2 + s)/(2*(1 - s**2))"})
    report = qualify(t)
    assert not isinstance(report, Inadmissible)
    s = np.concatenate([-np.linspace(1e-4, 0.9999, 200001), np.linspace(1e-4, 0.9999, 200001)])
    eps, jac = t.epsilon(NUMPY, s), t.jacobian(NUMPY, s)
    q1, q2 = s * jac / eps, jac * eps / s
    assert q1[s > 0].min() > 1 and q2[s > 0].min() > 1  # the positive half alone would give ≥ 1
    # certified lower bounds, and tight: the grid's minima are within 1e-9 above them
    assert report.zeta1_value <= q1.min() <= report.zeta1_value + 1e-9
    assert report.zeta2_value <= q2.min() <= report.zeta2_value + 1e-9


def test_an_expression_equal_to_a_named_one_gets_its_zeta() -> None:
    report = qualify(transformation_of({"expr": "tan(pi*s/2)"}))
    assert not isinstance(report, Inadmissible) and report.zeta2 == "pi**2/4"


@pytest.mark.parametrize(("expr", "reason"), [
    ("s", "not onto R"),
    ("s/(1 + s**2)", "not onto R"),
    ("-s/(1 - s**2)", "not increasing"),
    ("s/(1 - s**2) + 1", "eps(0) = 1, not 0"),
    ("s**3/(1 - s**2)", "eps'(0) = 0"),
    ("sqrt(s**2)*s/(1 - s**2)", "not smooth"),
])
def test_inadmissible_transformations_are_refused_with_the_reason(expr: str, reason: str) -> None:
    result = qualify(transformation_of({"expr": expr}))
    assert isinstance(result, Inadmissible) and reason in result.reason, result
    with pytest.raises(InputError) as info:
        check(with_transformation({"z": {"expr": expr}}), simulate=False)
    (problem,) = info.value.problems
    assert problem.path == "transformation.z" and reason in problem.message


def test_check_reports_zeta_and_log_verdicts_are_unchanged() -> None:
    plain = check(load_design(COMPATIBLE), simulate=False)
    assert plain.transformation is not None
    assert plain.transformation["y"].zeta2 == "4" and plain.transformation["z"].name == "log"
    other = check(with_transformation({"y": "rational", "z": "tan"}), simulate=False)
    assert other.transformation is not None and other.transformation["z"].zeta2 == "pi**2/4"
    # the conditions do not involve ε: the same verdict and slacks
    assert other.verdict == plain.verdict and other.conditions == plain.conditions


# -- the closed loop in every arithmetic ------------------------------------------------------

FORMULAS = {  # ε and F = J ε written independently of the classes
    "rational": (lambda s: s / (1 - s * s), lambda s: s * (1 + s * s) / (1 - s * s) ** 3),
    "tan": (lambda s: math.tan(math.pi * s / 2),
            lambda s: math.pi / 2 * math.tan(math.pi * s / 2) / math.cos(math.pi * s / 2) ** 2),
    "log": (lambda s: math.log((1 + s) / (1 - s)), lambda s: 4 * math.atanh(s) / (1 - s * s)),
}


@pytest.mark.parametrize("t", [LOG, RATIONAL, TAN, transformation_of({"expr": "s/(1 - s**2)"}),
                               transformation_of({"expr": "tan(pi*s/2)"})], ids=lambda t: t.text)
def test_every_arithmetic_evaluates_the_same_transformation(t: Transformation) -> None:
    name = {"s/(1 - s**2)": "rational", "tan(pi*s/2)": "tan"}.get(t.text, t.name)
    eps, force = FORMULAS[name]
    for s in (-0.9, -0.3, 0.0, 0.45, 0.99):
        assert t.epsilon(FLOAT, s) == pytest.approx(eps(s), rel=1e-13, abs=1e-15)
        assert t.force(FLOAT, s) == pytest.approx(force(s), rel=1e-12, abs=1e-15)
        ball = t.force(ARB, arb(s))
        assert ball.contains(arb(t.force(FLOAT, s))) or abs(float(ball.mid()) - force(s)) <= 1e-12 * abs(force(s))
        assert float(t.force(NUMPY, np.array([s]))[0]) == pytest.approx(force(s), rel=1e-12, abs=1e-15)
        # the slope is the derivative of the force (central difference)
        h = 1e-6
        assert t.force_slope(FLOAT, s) == pytest.approx((force(s + h) - force(s - h)) / (2 * h), rel=1e-5)


def test_the_closed_loop_takes_epsilon_y_and_epsilon_z() -> None:
    loop = ClosedLoop(2, 1, [0], [1], 1.0, transformation=RATIONAL, transformation_z=TAN)
    out = loop.vector_field(FLOAT, [0.3, 0.0, 0.1, -0.2], [1.0], [1.0])
    f = FORMULAS["rational"][1](0.3) + FORMULAS["tan"][1](0.3)
    assert out == pytest.approx([0.1, -0.2, -f, f], rel=1e-13)
    balls = loop.vector_field(ARB, [arb("0.3"), arb(0), arb("0.1"), arb("-0.2")], [arb(1)], [arb(1)])
    assert balls[2].contains(arb(-f)) or abs(float(balls[2].mid()) + f) < 1e-13


# -- the simulation against an independent integrator ------------------------------------------

def paper_reference(x0: list[float], v0: list[float], horizon: float) -> tuple[np.ndarray, np.ndarray]:
    """The compatible example with ε_y = ŝ/(1 − ŝ²) and ε_z = tan(πŝ/2), integrated from the
    paper's equations (u1) with scipy's DOP853, one dwell interval at a time."""
    graphs = [[(0, 1), (2, 3)], [(1, 2), (3, 4)], [(0, 4), (1, 3)]]

    def force_y(s: float) -> float:  # J ε with J = dε/dŝ ("paper" Jacobian)
        return s * (1 + s * s) / (1 - s * s) ** 3

    def force_z(s: float) -> float:
        return math.pi / 2 * math.tan(math.pi * s / 2) * (1 + math.tan(math.pi * s / 2) ** 2)

    def rhs(t: float, w: np.ndarray, edges: list[tuple[int, int]]) -> np.ndarray:
        x, v = w[:5], w[5:]
        ry = 4.9 * math.exp(-t) + 0.1
        rz = 4.9 * math.exp(-0.8 * t) + 0.1
        u = np.zeros(5)
        for i, j in edges:
            f = force_y((x[i] - x[j]) / ry) + force_z((v[i] - v[j]) / rz)
            u[i] -= f
            u[j] += f
        return np.concatenate([v, u])

    w = np.array(x0 + v0, dtype=float)
    k, t = 0, 0.0
    while t < horizon - 1e-12:
        t1 = min(round(t + 0.1, 12), horizon)
        sol = solve_ivp(rhs, (t, t1), w, method="DOP853", rtol=1e-12, atol=1e-12, args=(graphs[k % 3],))
        assert sol.success
        w, t, k = sol.y[:, -1], t1, k + 1
    return w[:5], w[5:]


def test_a_non_log_simulation_matches_an_independent_integrator() -> None:
    design = load_design(NON_LOG)
    assert design.transformation.of("y") is RATIONAL and design.transformation.of("z") is TAN
    r = simulate(design, horizon=1, rtol=1e-11, atol=1e-12, keep_trajectories=True)
    assert r.status == "ok", r.message
    assert r.trajectories is not None
    x, v = paper_reference([-0.5, 1, 2.5, 1.5, 2], [1.5, -0.5, -2.5, -3, -2], 1.0)
    np.testing.assert_allclose(r.trajectories.x[-1, :, 0], x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(r.trajectories.v[-1, :, 0], v, rtol=0, atol=1e-7)
    # an implicit method uses the transformation's slopes in its Jacobian
    stiff = simulate(design, horizon=1, method="Radau", rtol=1e-10, atol=1e-12, keep_trajectories=True)
    assert stiff.trajectories is not None
    np.testing.assert_allclose(stiff.trajectories.x[-1, :, 0], x, rtol=0, atol=1e-6)


def test_the_batch_integrates_a_non_log_transformation_in_numpy() -> None:
    design = load_design(NON_LOG)
    states = [{"x": [-0.5, 1, 2.5, 1.5, 2], "v": [1.5, -0.5, -2.5, -3, -2]},
              {"x": [0.0, 0.5, 1.0, 1.5, 2.0], "v": [0.0, 0.0, 0.0, 0.0, 0.0]}]
    batch = simulate_batch(design, states, horizon=1)
    one = [simulate(design, initial_state=s, horizon=1) for s in states]
    for b, o in zip(batch, one, strict=True):
        assert b.status == o.status == "ok"
        assert b.max_abs_yhat == pytest.approx(o.max_abs_yhat, abs=1e-5)
        assert b.spread_x[0] == pytest.approx(o.spread_x[0], rel=1e-4)
    # and the transformation matters: the paper's ε gives another trajectory
    log = simulate(load_design(COMPATIBLE), horizon=1)
    assert abs(log.spread_x[0] - one[0].spread_x[0]) > 1e-3


def test_the_example_with_a_non_log_transformation_passes_check() -> None:
    report = check(load_design(NON_LOG))
    assert report.verdict == "pass", report.failures
    assert report.transformation is not None
    assert report.transformation["y"].name == "rational" and report.transformation["z"].zeta2 == "pi**2/4"


def test_the_counterexample_holds_whatever_the_transformation() -> None:
    # the paper's example fails F1 at t = 0; the breach bound does not involve ε, and the
    # demonstration simulates the design's own ε
    data = json.loads((ROOT / "examples" / "hou-cheng-2024.json").read_text())
    data["transformation"] = {"y": "rational", "z": "tan"}
    report = check(design_from_data(data))
    assert report.compatibility is not None and report.compatibility.counterexample is not None
    assert report.compatibility.counterexample.status == "funnel-breach"
    assert any(line.startswith("F1") for line in report.failures)
