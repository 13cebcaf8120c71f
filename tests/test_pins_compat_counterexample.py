"""Pins of F1's constructive counterexample (`ppc_verify.theorem.counterexample`, `construct`):
its report before simulation and the choice of δ, derived by hand from the rule in
docs/theory.md ('Funnel compatibility (beyond the paper)', *Verdict*: δ a power of ten with t_b
about a quarter of the first dwell segment and of the window)."""

from __future__ import annotations

import json
from fractions import Fraction
from typing import Any

import ppc_verify as pv
from ppc_verify.design import signal_of
from ppc_verify.theorem import compatibility, construct, counterexample

from .conftest import EXAMPLE

Q = Fraction


def paper(**changes: Any) -> pv.Design:
    data = json.loads(EXAMPLE.read_text())
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key].update(value)
        else:
            data[key] = value
    return pv.Design.model_validate(data)


def test_the_report_before_simulation() -> None:
    # the paper: m(0) = −2.35 on edge [1, 2] of G1; δ = 1/100 (test_counterexample.py derives
    # it), so x1 = (1 − δ)·5 = 4.95 and everything else 0; nothing simulated yet
    design = paper()
    signal = signal_of(design)
    found = counterexample(design, compatibility(design, signal=signal), signal)
    assert found is not None
    report, built = found
    assert report.status == "skipped" and report.edge == [1, 2] and built.edge == [1, 2]
    assert built.delta == Q(1, 100) and report.delta == "0.01"
    assert report.initial_state == {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    # the bound: −m <= 2.35 near 0, so the integral of −m reaches δ ρ_y(0) = 0.05 no earlier
    # than 0.05/2.35; it is reported as the float of the proven Fraction
    assert built.t_bound is not None and report.t_bound == float(built.t_bound)
    assert Q(5, 235) <= built.t_bound < Q(1, 10)


def test_no_counterexample_when_f1_holds() -> None:
    design = pv.load_design(EXAMPLE.with_name("hou-cheng-2024-compatible.json"))
    signal = signal_of(design)
    assert counterexample(design, compatibility(design, signal=signal), signal) is None


def test_delta_follows_the_window_for_a_margin_outside_the_closed_form() -> None:
    # ρ_y = 4.9/(1 + t)² + 0.1 with the paper's ρ_z: m(0) = 5 − 9.8 = −4.8 and m crosses 0
    # between 0.3 (m ≈ −0.5) and 0.4 (m ≈ +0.09), so with a dwell time and horizon of 1 the
    # window's end w rules: t_b ≈ w/4 in (0.075, 0.1), times |m(0)|/ρ_y(0) = 0.96 lies in
    # (0.072, 0.096): δ = 1/100 (a quarter of the segment alone would give 0.24: δ = 1/10)
    design = paper(performance={"y": {"expr": "4.9/(1 + t)**2 + 0.1"}},
                   switching={"dwell_time": 1}, simulation={"horizon": 1})
    signal = signal_of(design)
    comp = compatibility(design, signal=signal)
    assert comp.holds is False and comp.window and comp.window[0][1] is not None
    assert 0.3 < comp.window[0][1] < 0.4
    built = construct(design, comp, signal)
    assert built is not None and built.delta == Q(1, 100) and built.edge == [1, 2]
    assert built.horizon == 1



def test_delta_follows_the_window_in_closed_form() -> None:
    # the paper's funnels with a dwell time and horizon of 10: the window [0, 0.5351…] rules,
    # 0.535/4·(2.35/5) ≈ 0.063: δ = 1/100 (a quarter of the segment alone: 2.5·0.47 > 1, δ = 1/10)
    design = paper(switching={"dwell_time": 10}, simulation={"horizon": 10})
    signal = signal_of(design)
    built = construct(design, compatibility(design, signal=signal), signal)
    assert built is not None and built.delta == Q(1, 100) and built.horizon == 10


def exp_funnels(y: tuple[float, float, float], z: tuple[float, float, float], **changes: Any) -> pv.Design:
    def spec(p: tuple[float, float, float]) -> dict[str, Any]:
        return {"family": "exponential", "rho0": p[0], "rho_inf": p[1], "rate": p[2]}

    return paper(performance={"y": spec(y), "z": spec(z)}, **changes)


def built_for(design: pv.Design) -> Any:
    signal = signal_of(design)
    return construct(design, compatibility(design, signal=signal), signal)


def test_a_gap_below_1() -> None:
    # ρ_y = 4.9e^{−t} + 0.1, ρ_z = 4.3e^{−t} + 0.1: m = 0.1 − 0.6e^{−t}, m(0) = −1/2 (gap 1/2),
    # window [0, ln 6]; the dwell time 0.1 rules: t_b ≈ 0.025, times 0.5/5 = 0.0025: δ = 1/1000
    built = built_for(exp_funnels((5, 0.1, 1), (4.4, 0.1, 1)))
    assert built is not None and built.delta == Q(1, 1000) and built.edge == [1, 2]
    assert built.t_bound is not None and 0 < built.t_bound < Q(1, 10)


def test_a_position_funnel_starting_at_1() -> None:
    # ρ_y = 0.9e^{−t} + 0.1 (ρ_y(0) = 1), ρ_z = 0.3e^{−t} + 0.1: m = 0.1 − 0.6e^{−t} again;
    # 0.025·0.5/1 = 0.0125: δ = 1/100, the edge's first agent at 0.99
    built = built_for(exp_funnels((1, 0.1, 1), (0.4, 0.1, 1)))
    assert built is not None and built.delta == Q(1, 100)
    assert built.design.initial_state.x[0] == Q(99, 100)


def test_a_margin_exactly_zero_at_t0_has_no_counterexample() -> None:
    # ρ_y = 4.9e^{−t} + 0.1, ρ_z = 4.8e^{−t} + 0.1: m = 0.1 − 0.1e^{−t} >= 0, 0 only at t = 0:
    # F1 fails there, but nothing pushes the edge out (−ρ̇_y(0) = ρ_z(0))
    design = exp_funnels((5, 0.1, 1), (4.9, 0.1, 1))
    signal = signal_of(design)
    comp = compatibility(design, signal=signal)
    assert comp.holds is False and comp.window[0][0] == 0
    assert construct(design, comp, signal) is None


def test_an_irrational_rho_y0_starts_on_a_short_rational_below() -> None:
    # ρ_y = 4.9e^{−1.5t} + √2/10: ρ_y(0) = 4.9 + √2/10 = 5.0414213562…, m(0) = 5 − 7.35 < 0;
    # δ = 1/100 (0.025·2.35/5.04 ≈ 0.0117), and x1 = 0.99·5.0414213562… = 4.99100714…, rounded
    # down to 8 significant digits: 4.9910071
    design = paper(performance={"y": {"expr": "4.9*exp(-1.5*t) + sqrt(2)/10"}})
    built = built_for(design)
    assert built is not None and built.delta == Q(1, 100)
    assert built.design.initial_state.x[0] == Q(49910071, 10**7)


def test_a_compatible_pair_in_the_first_graph_is_passed_over() -> None:
    # edge 1-2 gets the compatible ρ_y (rate 1: m(0) = 5 − 4.9 > 0), so the first pair in order
    # of activation holds F1; the paper's pair on [3, 4] (also in G1) is the counterexample
    compatible_y = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1}
    data = json.loads(EXAMPLE.read_text())
    data["performance"]["edges"] = {"1-2": {"y": compatible_y}}
    built = built_for(pv.Design.model_validate(data))
    assert built is not None and built.edge == [3, 4]
    assert [Q(v) for v in built.design.initial_state.x] == [0, 0, Q(495, 100), 0, 0]
