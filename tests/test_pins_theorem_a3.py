"""Pins of Assumption 3 at t = 0 (`ppc_verify.theorem.assumption3_initial`) for performance
functions outside the exponential family and for the signal passed as an argument; the answers
are derived by hand beside each."""

from __future__ import annotations

from typing import Any

import pytest

from ppc_verify.design import Design, signal_of
from ppc_verify.theorem import assumption3_initial

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
EXP = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}
# ρ(0) = 1/2 + √2/4 = 0.8535533…: irrational, below 1, known only by its enclosure
IRRATIONAL = {"expr": "1/2 + sqrt(2)/4*exp(-t)"}


def design(y: dict[str, Any], z: dict[str, Any], x: list[Any], v: list[Any], **fields: Any) -> Design:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": 2, "graphs": {"G": [[1, 2]]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": y, "z": z}, "gains": GAINS, "initial_state": {"x": x, "v": v},
    }
    data.update(fields)
    return Design.model_validate(data)


@pytest.mark.parametrize(("gap", "inside"), [("0.85", True), ("0.86", False)])
def test_an_irrational_rho_at_zero_below_one(gap: str, inside: bool) -> None:
    # |x1 − x2| = 0.85 < 0.85355… (inside), 0.86 > 0.85355… (outside: |ŷ| = 0.86/0.85355… ≈ 1.00755)
    a3 = assumption3_initial(design(IRRATIONAL, EXP, [0, gap], [0, 0]))
    assert a3.holds is inside
    ratio = float(gap) / (0.5 + 2**0.5 / 4)
    if inside:
        assert a3.edge is None and a3.max_abs_yhat == pytest.approx(ratio, rel=1e-12) and a3.max_abs_zhat == 0.0
    else:
        assert a3.edge == [1, 2] and a3.which == "y"
        assert a3.reason == f"|ŷ| = {ratio:.6g} ≥ 1 on edge [1, 2] of G at t = 0"


@pytest.mark.parametrize(("gap", "inside"), [("0.49", True), ("0.5", False)])
def test_an_exponential_z_funnel_below_one(gap: str, inside: bool) -> None:
    # ρ_z(0) = rho0 = 1/2 exactly: |v1 − v2| = 0.49 inside, 0.5 on the boundary (outside, |ẑ| = 1)
    z = {"family": "exponential", "rho0": "0.5", "rho_inf": "0.1", "rate": 1}
    a3 = assumption3_initial(design(EXP, z, [0, 1], [0, gap]))
    assert a3.holds is inside and a3.max_abs_yhat == pytest.approx(0.2)  # |x1 − x2|/ρ_y(0) = 1/5
    if inside:
        assert a3.max_abs_zhat == pytest.approx(0.98)
    else:
        assert a3.which == "z" and a3.edge == [1, 2] and a3.max_abs_zhat == 1.0
        assert a3.reason == "|ẑ| = 1 ≥ 1 on edge [1, 2] of G at t = 0"


def test_the_signal_passed_is_the_one_checked() -> None:
    # the design starts in G (edge [1, 2], |x1 − x2| = 6 > 5: outside); a signal that starts in H
    # (edge [1, 3], |x1 − x3| = 1: inside) is checked as given, and the design's own signal passed
    # explicitly answers as the default does
    graphs = {"G": [[1, 2]], "H": [[1, 3]]}
    d = design(EXP, EXP, [0, 6, 1], [0, 0, 0], agents=3, graphs=graphs,
               switching={"sequence": ["G", "H"], "dwell_time": 1, "repeat": True})
    other = design(EXP, EXP, [0, 6, 1], [0, 0, 0], agents=3, graphs=graphs,
                   switching={"sequence": ["H", "G"], "dwell_time": 1, "repeat": True})
    default = assumption3_initial(d)
    assert default.holds is False and default.edge == [1, 2]
    assert assumption3_initial(d, signal_of(d)) == default
    from_h = assumption3_initial(d, signal_of(other))
    assert from_h.holds is True and from_h.max_abs_yhat == pytest.approx(0.2)


def test_an_empty_first_graph_starts_inside_trivially() -> None:
    # no edge at t = 0: nothing to check, whatever the state (|x1 − x2| = 100 ≫ ρ_y(0) = 5)
    d = design(EXP, EXP, [0, 100], [0, 0], graphs={"G": [], "H": [[1, 2]]},
               switching={"sequence": ["G", "H"], "dwell_time": 1, "repeat": True})
    a3 = assumption3_initial(d)
    assert a3.holds is True and a3.edge is None and a3.max_abs_yhat == 0.0 and a3.max_abs_zhat == 0.0
