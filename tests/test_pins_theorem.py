"""Pins of F1 and Assumption 3 at t = 0 (`ppc_verify.theorem`), each on a margin or a
state whose answer is derived by hand in the comment beside it.

White-box test: it calls the private exponential sums and piece windows of
`theorem._compatibility` and replaces its `_decide`.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

from ppc_verify.design import Design, edge_function_codes, signal_of
from ppc_verify.theorem import (
    _compatibility,
    active_edge_pairs,
    assumption3_at_zero,
    assumption3_initial,
    compatibility,
    decide_exponential,
)
from ppc_verify.theorem._compatibility import Decision, _ExpSum, _piece_window, merge_intervals

Q = Fraction
GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
EXP_Y = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}
EXP_Z = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}


def design(**fields: Any) -> Design:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": 2, "graphs": {"G": [[1, 2]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": EXP_Y, "z": EXP_Z}, "gains": GAINS,
    }
    data.update(fields)
    return Design.model_validate(data)


# --- F1 by the closed form --------------------------------------------------------------------


def test_a_margin_exactly_zero_at_t0() -> None:
    # m(t) = 1 − e^{−t}: m(0) = 0 exactly (the open condition m > 0 fails at t = 0 only), then > 0
    d = decide_exponential(_ExpSum(Q(1), ((Q(-1), Q(1)),)))
    assert d.holds is False and d.window == [(Q(0), Q(0))]
    assert d.worst_t == 0 and d.margin == "0" and d.margin_value == 0.0


def test_a_first_piece_non_positive_at_both_ends() -> None:
    # m(t) = 1 − 5e^{−t} + 3e^{−2t}: m(0) = −1; m' = e^{−2t}(5e^t − 6) = 0 at t* = ln(6/5), where
    # (u = e^{−t*} = 5/6) m = 1 − 25/6 + 25/12 = −13/12; then increasing to 1. Both ends of the
    # first piece [0, t*] are negative: all of it is in the window; the second piece crosses 0
    # at 1 − 5u + 3u² = 0, u = (5 − √13)/6, t = ln(6/(5 − √13)) ≈ 1.4592
    d = decide_exponential(_ExpSum(Q(1), ((Q(-5), Q(1)), (Q(3), Q(2)))))
    root = math.log(6 / (5 - math.sqrt(13)))
    assert d.holds is False and len(d.window) == 1
    (lo, hi), = d.window
    assert lo == 0 and hi is not None and abs(float(hi) - root) < 1e-12 and float(hi) >= root - 1e-15
    assert d.worst_t is not None and abs(float(d.worst_t) - math.log(6 / 5)) < 1e-12
    assert d.margin_value == pytest.approx(-13 / 12, rel=1e-12)


def test_an_infimum_reached_only_as_t_goes_to_infinity() -> None:
    # m(t) = 1 + e^{−t}: decreasing from 2 to its infimum 1, never reached
    d = decide_exponential(_ExpSum(Q(1), ((Q(1), Q(1)),)))
    assert d.holds is True and d.window == [] and d.worst_t is None and d.margin == "1"
    # m(t) = −1 + e^{−t}: 0 at t = 0, negative after, infimum −1 as t → ∞: the window is [0, ∞)
    d = decide_exponential(_ExpSum(Q(-1), ((Q(1), Q(1)),)))
    assert d.holds is False and d.window == [(Q(0), None)] and d.worst_t is None and d.margin == "-1"


def test_a_sign_change_from_negative_is_bracketed() -> None:
    # m(t) = 1 − 2e^{−t}: negative on [0, ln 2), positive after: window [0, ≥ ln 2]
    d = decide_exponential(_ExpSum(Q(1), ((Q(-2), Q(1)),)))
    (lo, hi), = d.window
    assert d.holds is False and lo == 0 and hi is not None
    assert Q(math.log(2)) - Q(1, 2**50) < hi and hi - Q(math.log(2)) < Q(1, 2**50)
    assert d.worst_t == 0 and d.margin == "-1"


def test_piece_windows_by_the_signs_of_the_ends() -> None:
    f = _ExpSum(Q(1), ((Q(-2), Q(1)),))
    assert _piece_window(f, Q(0), Q(1), 1, 1) == []
    assert _piece_window(f, Q(0), Q(1), -1, 0) == [(Q(0), Q(1))]
    assert _piece_window(f, Q(0), Q(1), 0, 1) == [(Q(0), Q(0))]
    assert _piece_window(f, Q(0), Q(1), 1, 0) == [(Q(1), Q(1))]
    assert _piece_window(f, Q(0), None, 1, 0) == []  # "0 at infinity" is no point of the window


def test_merge_intervals() -> None:
    assert merge_intervals([(Q(3), Q(4)), (Q(0), Q(1)), (Q(1), Q(2))]) == [(Q(0), Q(2)), (Q(3), Q(4))]
    assert merge_intervals([(Q(0), None), (Q(5), Q(6))]) == [(Q(0), None)]
    assert merge_intervals([(Q(0), Q(2)), (Q(1), None)]) == [(Q(0), None)]
    assert merge_intervals([(Q(0), Q(5)), (Q(1), Q(2))]) == [(Q(0), Q(5))]


# --- F1 over the edges ------------------------------------------------------------------------


def test_edges_in_both_orientations_in_different_graphs_are_one_edge() -> None:
    # [1, 2] in G and [2, 1] in H are the same undirected edge: listed once, as first written
    d = design(agents=3, graphs={"G": [[2, 1]], "H": [[1, 2], [3, 2]], "K": [[2, 3]]},
               switching={"sequence": ["G", "H", "K"], "dwell_time": 1, "repeat": True})
    groups = active_edge_pairs(d, signal_of(d))
    ((_, _, edges),) = groups.values()
    assert edges == [[2, 1], [3, 2]]


def _three_pairs() -> Design:
    other_y = {"family": "exponential", "rho0": 6, "rho_inf": 0.2, "rate": 1}
    other_z = {"family": "exponential", "rho0": 7, "rho_inf": 0.3, "rate": 1}
    return design(agents=3, graphs={"G": [[1, 2], [2, 3], [1, 3]]},
                  performance={"y": EXP_Y, "z": EXP_Z, "edges": {"2-3": {"y": other_y}, "1-3": {"z": other_z}}})


def _decisions(monkeypatch: pytest.MonkeyPatch, by_edge: dict[int, Decision]) -> None:
    """``_decide`` answers by the pair's rank of first activation (0, 1, 2)."""
    seen: list[tuple[str, str]] = []

    def decide(fy: Any, fz: Any, deadline: Any) -> Decision:
        seen.append((fy.key, fz.key))
        return by_edge[len(seen) - 1]

    monkeypatch.setattr(_compatibility, "_decide", decide)


def test_one_pair_failing_while_another_is_undecided_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    _decisions(monkeypatch, {
        0: Decision(holds=True, margin="1", margin_value=1.0),
        1: Decision(holds=None, reason="undecided here"),
        2: Decision(holds=False, window=[(Q(1), Q(2))], worst_t=Q(3, 2), margin="-2", margin_value=-2.0),
    })
    report = compatibility(_three_pairs())
    assert report.holds is False and report.reason is None  # False wins over None
    assert [e.holds for e in report.edges] == [True, None, False]
    assert [e.edges for e in report.edges] == [[[1, 2]], [[2, 3]], [[1, 3]]]
    (lo, hi), = report.window  # [1, 2] rounded outward by at least half an ulp
    assert lo == math.nextafter(1.0, 0.0) and hi == math.nextafter(2.0, 3.0)
    assert report.worst is not None and report.worst.margin == "-2" and report.worst.t == 1.5


def test_undecided_without_a_failure_is_undecided_with_the_reasons(monkeypatch: pytest.MonkeyPatch) -> None:
    _decisions(monkeypatch, {
        0: Decision(holds=None, reason="first"),
        1: Decision(holds=True, margin="1", margin_value=1.0),
        2: Decision(holds=None, reason="third"),
    })
    report = compatibility(_three_pairs())
    assert report.holds is None and report.window == []
    assert report.reason == "edges [[1, 2]]: first; edges [[1, 3]]: third"


def test_the_worst_margin_over_several_pairs(monkeypatch: pytest.MonkeyPatch) -> None:
    # the smallest margin value wins, whichever pair it is and whatever the others' order
    _decisions(monkeypatch, {
        0: Decision(holds=True, margin="3", margin_value=3.0, worst_t=Q(0)),
        1: Decision(holds=True, margin="1/2", margin_value=0.5, worst_t=None),
        2: Decision(holds=True, margin="2", margin_value=2.0, worst_t=Q(1)),
    })
    report = compatibility(_three_pairs())
    assert report.holds is True and report.reason is None and report.window == []
    assert report.worst is not None and report.worst.margin == "1/2" and report.worst.t is None


def test_the_windows_are_joined_only_from_failing_pairs(monkeypatch: pytest.MonkeyPatch) -> None:
    _decisions(monkeypatch, {
        0: Decision(holds=False, window=[(Q(0), Q(1))], margin="-1", margin_value=-1.0),
        1: Decision(holds=None, window=[(Q(5), Q(6))], reason="suspect"),
        2: Decision(holds=False, window=[(Q(1, 2), Q(3))], margin="-3", margin_value=-3.0),
    })
    report = compatibility(_three_pairs())
    assert report.holds is False and len(report.window) == 1
    lo, hi = report.window[0]
    assert lo == 0.0 and hi == math.nextafter(3.0, 4.0)  # [0, 3] rounded outward (0 stays 0)
    assert report.worst is not None and report.worst.margin == "-3"


def test_the_paper_pair_fails_at_t0() -> None:
    # m(t) = ρ_z + ρ̇_y = 0.1 + 4.9e^{−0.8t} − 7.35e^{−1.5t}: m(0) = −2.35
    report = compatibility(design())
    assert report.holds is False and report.worst is not None and report.worst.t == 0.0
    assert report.worst.margin == "-47/20" and report.window[0][0] <= 0.0


# --- Assumption 3 at t = 0 --------------------------------------------------------------------


def _decide_a3(d: Design, x: list[Fraction]) -> Any:
    edges = d.graph_edges("G")
    funcs, codes = edge_function_codes(d, "y", edges)
    values = np.array([[float(v)] for v in x])
    return assumption3_at_zero(edges, values, lambda a, k: x[a], False, funcs, codes)


def test_assumption3_floats_decide_far_from_the_boundary_and_exact_near_it() -> None:
    d = design(agents=3, graphs={"G": [[1, 2], [2, 3]]})
    # ρ_y(0) = 5: |x1 − x2| = 1 inside, |x2 − x3| = 10 outside, both by floats
    far = _decide_a3(d, [Q(0), Q(1), Q(11)])
    assert far.inside.tolist() == [[1], [0]] and far.exact_checks == 0 and far.rho_bad is None
    assert far.ratio.tolist() == [[pytest.approx(0.2)], [pytest.approx(2.0)]]
    # |x1 − x2| = 5 exactly: on the boundary of the open funnel (outside), decided exactly
    edge = _decide_a3(d, [Q(0), Q(5), Q(5)])
    assert edge.inside.tolist() == [[0], [1]] and edge.exact_checks == 1 and edge.ratio[0, 0] == 1.0
    # 5 − 10⁻²⁰ is 5.0 as a float, inside exactly
    near = _decide_a3(d, [Q(0), Q(5) - Q(1, 10**20), Q(5)])
    assert near.inside.tolist() == [[1], [1]] and near.exact_checks == 1


def test_assumption3_initial_names_the_first_failing_edge() -> None:
    d = design(agents=3, graphs={"G": [[1, 2], [3, 2]]},
               initial_state={"x": [0, 1, 6], "v": [0, 0, 0]})
    a3 = assumption3_initial(d)
    # |x3 − x2| = 5 = ρ_y(0): the edge [3, 2] (as written) is on the boundary, |ŷ| = 1
    assert a3.holds is False and a3.edge == [3, 2] and a3.which == "y"
    assert a3.reason == "|ŷ| = 1 ≥ 1 on edge [3, 2] of G at t = 0"
    ok = assumption3_initial(design(initial_state={"x": ["4.99999999999999999999", 0], "v": [0, 0]}))
    assert ok.holds is True and ok.max_abs_yhat == 1.0 and ok.max_abs_zhat == 0.0


def test_assumption3_initial_checks_z_after_y() -> None:
    # y inside (|x1 − x2| = 1), z on the boundary: |v1 − v2| = 5 = ρ_z(0)
    a3 = assumption3_initial(design(initial_state={"x": [0, 1], "v": [5, 0]}))
    assert a3.holds is False and a3.which == "z" and a3.edge == [1, 2]
    assert a3.max_abs_yhat == pytest.approx(0.2) and a3.max_abs_zhat == 1.0


def test_assumption3_initial_without_a_state() -> None:
    a3 = assumption3_initial(design())
    assert a3.holds is None and a3.edge is None and a3.reason is not None and "no initial_state" in a3.reason


@pytest.mark.parametrize(("edge", "agent"), [([2, 1], 2), ([1, 2], 1)])
def test_the_counterexample_moves_the_first_agent_of_the_edge_as_written(edge: list[int], agent: int) -> None:
    # F1 fails at t = 0 (m(0) = −2.35); the construction puts the edge's first agent (as written)
    # at (1 − δ) ρ_y(0) and every other value at 0, which starts inside both funnels
    from ppc_verify.theorem import construct

    d = design(graphs={"G": [edge]})
    signal = signal_of(d)
    built = construct(d, compatibility(d, signal=signal), signal)
    assert built is not None and built.edge == edge
    from ppc_verify.design import InitialState

    state = built.design.initial_state
    assert isinstance(state, InitialState) and isinstance(state.x, list) and isinstance(state.v, list)
    xs = [Fraction(v) for v in state.x]  # type: ignore[arg-type]
    assert [k + 1 for k, v in enumerate(xs) if v != 0] == [agent]
    assert xs[agent - 1] == (1 - built.delta) * 5 and 0 < built.delta < 1
    assert all(v == 0 for v in state.v)


@pytest.mark.parametrize(("z_rate", "proven"), [("2", True), ("201/100", False), ("199/100", True)])
def test_the_rate_proof_accepts_alpha_z_equal_to_g_y(z_rate: str, proven: bool) -> None:
    # ρ_y = e^{−t} + 1: g_y = 1, g_y (ρ_y0 − ρ_y∞) = 1 < ρ_z(0) = 4; ρ_z = 2e^{−λt} + 2 has
    # ᾱ_z = λ · 2/4 = λ/2 (its sup, at t = 0): λ = 2 gives ᾱ_z = 1 = g_y exactly — F1 is still
    # proven (ρ_z + ρ̇_y = 2 + 2e^{−2t} − e^{−t} > 0); λ = 2.01 gives ᾱ_z > g_y: no proof
    from ppc_verify.synthesis import sufficient_f1

    d = design(performance={"y": {"family": "exponential", "rho0": 2, "rho_inf": 1, "rate": 1},
                            "z": {"family": "exponential", "rho0": 4, "rho_inf": 2, "rate": z_rate}})
    edges = d.graph_edges("G")
    (fy,), _ = edge_function_codes(d, "y", edges)
    (fz,), _ = edge_function_codes(d, "z", edges)
    proof = sufficient_f1(fy, fz)
    assert (proof is not None) is proven
    if z_rate == "2":
        assert proof is not None and "alpha_z = 1 <= g_y = 1" in proof and "= 1 < 4" in proof
