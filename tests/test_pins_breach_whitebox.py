"""White-box pins of the breach checks of one step (`ppc_verify.simulation._step_checks`) and of the
event helpers (`ppc_verify.simulation._events`). White-box because these functions are not on the
simulation face and their decisions (the parabola vertex of `step_peak`, the fused scan's
re-check on the dense output, the interpolant `_probe` chooses, the worst entry `_locate` names,
the texts of a breach and of a stall) are invisible or only reached by very large designs through
`simulate`; the expected answers are derived by hand (parabolas through three points, hand-built
states) or by an independent fine-grid maximum. `event_root` is taken from the face."""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

from ppc_verify.simulation import Model, SimulationStatus, event_root, simulate
from ppc_verify.simulation._events import (
    _assumption3,
    _locate,
    breach_message,
    segment_limit,
    stall_message,
)
from ppc_verify.simulation._step_checks import _probe, _scan_step, _worst, step_peak
from tests.test_pins_breach import _design  # three agents, path G = [1, 2], [2, 3], ρ = 4.9 e^{−1.5t} + 0.1


def _rho(t: float) -> float:
    return 4.9 * math.exp(-1.5 * t) + 0.1


def _model() -> tuple[Any, Any]:
    model = Model(_design(), compiled=False)
    return model, model.graphs["G"]


def _state(yhat12: float, t: float) -> np.ndarray:
    """The state (x, v) with ŷ_12 = ``yhat12`` at ``t`` and every other edge value 0."""
    return np.array([yhat12 * _rho(t), 0.0, 0.0, 0.0, 0.0, 0.0])


# -- step_peak -------------------------------------------------------------------------------


@pytest.mark.parametrize(("start", "middle", "end", "limit", "expected"), [
    # p(τ) = 1 − (τ − 1/4)²: samples 15/16, 15/16, 7/16, vertex 1 at τ = 1/4
    (0.9375, 0.9375, 0.4375, 2.0, 1.0),
    (0.9375, 0.9375, 0.4375, 0.96875, 0.96875),     # the vertex raise stops at the limit
    (-0.9375, -0.9375, -0.4375, 2.0, 1.0),          # −p: the magnitude
    # p(τ) = −1/2 − τ/2 + τ² … shifted: −7/16 − τ/2 + τ² has c = 1, vertex −1/2 at τ = 1/4
    (-0.4375, -0.4375, 0.0625, 2.0, 0.5),
    # p(τ) = 1 − τ²: vertex at τ = 0 (the step's start, not inside): the samples' maximum,
    # not capped by the limit
    (1.0, 0.75, 0.0, 0.5, 1.0),
    # p(τ) = 1 − (τ − 1)²: vertex at τ = 1 (the end, not inside)
    (0.0, 0.75, 1.0, 0.5, 1.0),
    # p(τ) = 3 − (τ − 3/2)²: vertex 3 at τ = 3/2, outside the step: the end's 2.75
    (0.75, 2.0, 2.75, 10.0, 2.75),
    # a straight line (c = 0): the larger end
    (0.25, 0.5, 0.75, 10.0, 0.75),
])
def test_step_peak_is_the_vertex_of_the_parabola_inside_the_step(
    start: float, middle: float, end: float, limit: float, expected: float
) -> None:
    out = step_peak(np.array([start]), np.array([middle]), np.array([end]), limit)
    assert out.tolist() == [expected]


def test_step_peak_agrees_with_a_fine_grid_maximum_of_the_interpolating_parabola() -> None:
    rng = np.random.default_rng(7)
    start, middle, end = (rng.uniform(-1, 1, 200) for _ in range(3))
    out = step_peak(start, middle, end, 10.0)
    tau = np.linspace(0.0, 1.0, 20001)
    for s0, sm, s1, got in zip(start, middle, end, out, strict=True):
        # Lagrange form through (0, s0), (1/2, sm), (1, s1): an independent implementation
        p = s0 * (2 * tau - 1) * (tau - 1) - 4 * sm * tau * (tau - 1) + s1 * tau * (2 * tau - 1)
        assert got == pytest.approx(float(np.abs(p).max()), abs=1e-8)
    # elementwise limits: each entry capped by its own limit
    capped = step_peak(start, middle, end, np.full(200, 0.5))
    assert (capped <= np.maximum(np.maximum(np.abs(start), np.abs(middle)), np.abs(end)).clip(0.5)).all()


# -- _worst, _locate ---------------------------------------------------------------------------


def test_worst_of_a_state_and_of_an_edgeless_graph() -> None:
    empty = np.zeros((0, 1))
    assert _worst(np.array([[0.25], [-0.5]]), np.array([[0.375], [0.0]])) == 0.5
    assert _worst(np.array([[0.25]]), np.array([[-0.75]])) == 0.75
    assert _worst(empty, empty) == 0.0
    assert _worst(empty, np.array([[0.5]])) == 0.5 and _worst(np.array([[0.5]]), empty) == 0.5


def test_locate_names_the_worst_entry_of_yhat_or_zhat() -> None:
    model, g = _model()
    y_worst = _locate(model, g, np.array([[0.125], [0.9999995]]), np.array([[0.5], [0.25]]))
    assert y_worst == {"edge": [2, 3], "which": "y", "graph": "G", "coordinate": 0, "value": 0.9999995}
    z_worst = _locate(model, g, np.array([[0.125], [0.25]]), np.array([[0.5], [-0.75]]))
    assert z_worst == {"edge": [2, 3], "which": "z", "graph": "G", "coordinate": 0, "value": -0.75}
    tie = _locate(model, g, np.array([[-0.5], [0.25]]), np.array([[0.25], [0.5]]))
    assert tie["which"] == "y" and tie["edge"] == [1, 2] and tie["value"] == -0.5  # a tie names ŷ


# -- _probe, _scan_step -------------------------------------------------------------------------


class _Cubic:
    """A stepper with the cheap probe (as DOP853 has)."""

    def probe(self) -> str:
        return "cubic"


def test_probe_is_the_cheap_interpolant_unless_recorded_or_absent() -> None:
    dense = object()
    assert _probe(_Cubic(), dense, False) == "cubic"  # type: ignore[arg-type]
    assert _probe(_Cubic(), dense, True) is dense  # type: ignore[arg-type]
    assert _probe(object(), dense, False) is dense  # type: ignore[arg-type]


def _interpolant(values: dict[float, float]) -> Callable[[float], np.ndarray]:
    return lambda t: _state(values[t], t)


def _scan(probe_values: dict[float, float], dense_values: dict[float, float] | None, end: float,
          limit: float) -> tuple[tuple[float | None, float], np.ndarray]:
    model, g = _model()
    dense = _interpolant(dense_values) if dense_values is not None else None
    probe = _interpolant(probe_values)
    max_y, max_z = np.zeros(2), np.zeros(2)
    found = _scan_step(model, g, (probe, dense if dense is not None else probe), [0.25, 0.5], 0.0, 1.0,
                       _state(end, 1.0), limit, (max_y, max_z))
    return found, max_y


def test_scan_step_inside_raises_the_maxima_from_the_checkpoints_and_the_end_state() -> None:
    # the probe's value at t = 1 is not used: the step's end state is
    (t_hit, t_lo), max_y = _scan({0.25: 0.25, 0.5: 0.7, 1.0: 0.95}, None, 0.3, 0.9)
    assert t_hit is None and t_lo == 1.0
    assert max_y.tolist() == [pytest.approx(0.7), 0.0]
    (t_hit, t_lo), max_y = _scan({0.25: 0.25, 0.5: 0.5, 1.0: 0.0}, None, 0.75, 0.9)
    assert t_hit is None and t_lo == 1.0 and max_y.tolist() == [pytest.approx(0.75), 0.0]


def test_scan_step_returns_the_first_instant_past_the_limit_and_the_last_one_before() -> None:
    assert _scan({0.25: 0.95, 0.5: 0.1}, None, 0.1, 0.9)[0] == (0.25, 0.0)
    assert _scan({0.25: 0.5, 0.5: 0.95}, None, 0.1, 0.9)[0] == (0.5, 0.25)
    assert _scan({0.25: 0.5, 0.5: 0.6}, None, 0.95, 0.9)[0] == (1.0, 0.5)
    # exactly at the limit counts as reached: the limit is the float ŷ of the end state
    model, g = _model()
    at = float(np.abs(model.normalized(g, 1.0, _state(0.9, 1.0))[0]).max())
    assert _scan({0.25: 0.5, 0.5: 0.6}, None, 0.9, at)[0] == (1.0, 0.5)


def test_scan_step_lets_the_dense_output_decide_what_the_probe_flags() -> None:
    # the probe flags t = 1/2, the dense output there is inside: no breach
    found, max_y = _scan({0.25: 0.5, 0.5: 0.95}, {0.25: 0.4, 0.5: 0.6}, 0.3, 0.9)
    assert found == (None, 1.0) and max_y.tolist() == [pytest.approx(0.6), 0.0]
    # a probe exactly at the limit is flagged too (and re-decided)
    model, g = _model()
    at = float(np.abs(model.normalized(g, 0.5, _state(0.8, 0.5))[0]).max())
    assert _scan({0.25: 0.5, 0.5: 0.8}, {0.25: 0.5, 0.5: 0.6}, 0.3, at)[0] == (None, 1.0)
    # the dense output agrees: the breach stands
    assert _scan({0.25: 0.5, 0.5: 0.95}, {0.25: 0.4, 0.5: 0.92}, 0.3, 0.9)[0] == (0.5, 0.25)
    # what the probe does not flag is not re-decided, and the end state is never re-decided
    assert _scan({0.25: 0.5, 0.5: 0.6}, {0.25: 0.95, 0.5: 0.95, 1.0: 0.1}, 0.3, 0.9)[0] == (None, 1.0)
    assert _scan({0.25: 0.5, 0.5: 0.6}, {0.25: 0.5, 0.5: 0.6, 1.0: 0.1}, 0.95, 0.9)[0] == (1.0, 0.5)


# -- event_root (the face's `_root`) ------------------------------------------------------------


class _OnlyZ:
    """A stand-in model whose one edge value ẑ is the dense output's one number (no ŷ)."""

    def normalized(self, g: object, t: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((0, 1)), np.asarray(s, dtype=float).reshape(1, 1)


class _OnlyY:
    def normalized(self, g: object, t: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(s, dtype=float).reshape(1, 1), np.zeros((0, 1))


def _root(dense: Callable[[float], np.ndarray], t_lo: float, t_hi: float, limit: float,
          s_hi: np.ndarray | None = None, model: Any = None) -> tuple[float, np.ndarray]:
    return event_root(model or _OnlyY(), None, dense, t_lo, t_hi, limit, s_hi)  # type: ignore[arg-type]


def test_root_on_zhat() -> None:
    t_ev, s_ev = _root(lambda t: np.array([t]), 0.0, 1.0, 0.375, model=_OnlyZ())
    assert t_ev == 0.375 and s_ev.tolist() == [0.375]


def test_root_at_the_lower_end_on_the_boundary_itself() -> None:
    # h(t_lo) = 0: t_lo is the instant (not the step's end, even with a flagging state there)
    t_ev, s_ev = _root(lambda t: np.array([0.875 - 0.125 * t]), 0.0, 1.0, 0.875, np.array([2.0]))
    assert t_ev == 0.0 and s_ev.tolist() == [0.875]


def test_root_at_the_upper_end_on_the_boundary_takes_the_dense_state() -> None:
    # the dense output reaches the limit exactly at t_hi: it agrees there, so its state is returned
    t_ev, s_ev = _root(lambda t: np.array([0.875 * t]), 0.0, 1.0, 0.875, np.array([2.0]))
    assert t_ev == 1.0 and s_ev.tolist() == [0.875]


def test_root_takes_the_dense_state_at_the_end_when_no_flagging_state_is_given() -> None:
    t_ev, s_ev = _root(lambda t: np.array([0.5 * t]), 0.0, 2.0, 1.5)
    assert t_ev == 2.0 and s_ev.tolist() == [1.0]


@pytest.mark.parametrize("jump", [0.3, 1 / 3, 0.7, 0.123456789])
def test_root_finds_the_first_float_of_a_jump_past_the_limit(jump: float) -> None:
    # ŷ jumps from 0 to 1 at `jump`, limit 0.1: the first float where |ŷ| ≥ limit is `jump` itself
    t_ev, s_ev = _root(lambda t: np.array([1.0 if t >= jump else 0.0]), 0.0, 1.0, 0.1)
    assert t_ev == jump and s_ev.tolist() == [1.0]


@pytest.mark.parametrize("jump", [0.3, 0.5])
def test_root_counts_a_state_that_is_not_finite_as_past_the_limit(jump: float) -> None:
    t_ev, s_ev = _root(lambda t: np.array([math.nan if t >= jump else 0.0]), 0.0, 1.0, 0.9)
    assert t_ev == jump and math.isnan(float(s_ev[0]))


@pytest.mark.parametrize("offset", [0.0, 3.0, 1e6])
@pytest.mark.parametrize("limit", [0.1, 0.35, 0.6, 0.85])
def test_root_is_within_its_tolerance_of_a_smooth_crossing(offset: float, limit: float) -> None:
    # ŷ(t) = 1 − e^{−3(t − offset)} crosses `limit` at t* = offset − ln(1 − limit)/3
    exact = Fraction(offset) + Fraction(-math.log1p(-limit) / 3)
    t_ev, s_ev = _root(lambda t: np.array([-math.expm1(-3 * (t - offset))]), offset, offset + 1.0, limit)
    assert float(s_ev[0]) >= limit
    eps = np.finfo(float).eps
    assert abs(Fraction(t_ev) - exact) <= 4 * eps * max(1.0, offset + 1.0) + 4 * eps * float(exact) + 2 * np.spacing(
        float(exact))


# -- _assumption3 at a switching instant ----------------------------------------------------------


@pytest.mark.parametrize(("x1", "x2", "clipped"), [(1e308, -1e308, 1e300), (-1e308, 1e308, -1e300)])
def test_assumption3_with_an_overflowing_edge_reports_a_clipped_value(x1: float, x2: float, clipped: float) -> None:
    # x1 − x2 overflows to ±inf: outside, and the value reported is clipped to ±1e300
    model, g = _model()
    state = np.array([x1, x2, 0.0, 0.0, 0.0, 0.0])
    found = _assumption3(model, g, Fraction(1, 2), state, None)
    assert found is not None
    assert found["value"] == clipped and found["edge"] == [1, 2] and found["which"] == "y"
    assert found["t_event"] == 0.5 and found["t_event_exact"] == Fraction(1, 2)
    assert found["message"] == (
        "Assumption 3 fails at the switching instant t = 1/2: edge [1, 2] of graph 'G' switches in "
        "with |ŷ| = 1e+300 ≥ 1 (1 more edge values outside); the protocol is undefined there "
        "(ε = ln((1+ŝ)/(1−ŝ)) needs |ŝ| < 1). Widen ρ_y at that instant, or change the initial "
        "state or the switching so that the edge enters inside its funnel"
    )


def test_assumption3_inside_at_a_switching_instant() -> None:
    model, g = _model()
    assert _assumption3(model, g, Fraction(1, 2), _state(0.5, 0.5), None) is None


# -- the texts -------------------------------------------------------------------------------


def test_segment_limit_is_the_margin_or_halfway_to_one() -> None:
    assert segment_limit(0.999999, 0.5) == 0.999999
    assert segment_limit(0.999999, 0.9999999) == pytest.approx(0.99999995, abs=1e-15)   # (1 + w)/2
    assert segment_limit(0.75, 0.875) == 0.9375
    assert segment_limit(0.5, 0.75) == 0.875


@pytest.mark.parametrize(("which", "dimension", "coordinate", "tail"), [
    ("y", 1, 0, ""), ("z", 1, 0, ""), ("y", 2, 0, ", coordinate 1"), ("z", 3, 2, ", coordinate 3"),
])
def test_breach_message(which: str, dimension: int, coordinate: int, tail: str) -> None:
    symbol = {"y": "ŷ", "z": "ẑ"}[which]
    where = {"which": which, "edge": [2, 3], "coordinate": coordinate}
    assert breach_message("G", 0.125, 0.999999, where, dimension) == (
        f"|{symbol}| reached the funnel boundary (|{symbol}| ≥ 0.999999) on edge [2, 3] of graph 'G' at "
        f"t = 0.125{tail}: the closed loop leaves the {which} funnel inside a dwell segment, so "
        "Theorem 1's conclusion fails for this initial state (check ᾱ, the conditions and the gains)"
    )


@pytest.mark.parametrize(("which", "symbol"), [("y", "ŷ"), ("z", "ẑ")])
def test_stall_message(which: str, symbol: str) -> None:
    where = {"which": which, "edge": [1, 2]}
    assert stall_message("H", 0.25, 0.9995, where, "step size too small") == (
        f"the integrator stalled at t = 0.25 with |{symbol}| = 0.9995 on edge [1, 2] of graph 'H' "
        "(step size too small): the closed loop is being driven out of the funnel (J → ∞ at its boundary)"
    )


def test_an_entry_on_the_boundary_is_decided_with_its_own_funnel() -> None:
    # x1 − x2 = 5 = ρ_y(0) exactly: on the y boundary (outside), although |x1 − x2| < ρ_z(0) = 10
    wide = {"family": "exponential", "rho0": 10, "rho_inf": 0.1, "rate": 1.5}
    design = _design(performance={"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
                                  "z": wide},
                     initial_state={"x": [5, 0, 0], "v": [0, 0, 0]})  # the design's own state: exact
    result = simulate(design)
    assert result.status is SimulationStatus.ASSUMPTION3_VIOLATED
    assert result.which == "y" and result.edge == [1, 2] and result.value == 1.0
