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

