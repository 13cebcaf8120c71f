"""F1, funnel compatibility (beyond the paper): hand-derived windows and worst points checked
against mpmath at 50 digits, the closed form against the branch-and-bound, undecided cases."""

from __future__ import annotations

import json
from fractions import Fraction
from typing import Any

import mpmath as mp
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

import ppc_verify as pv
from ppc_verify.bounds import Deadline
from ppc_verify.design import signal_of
from ppc_verify.expressions import T
from ppc_verify.theorem import compatibility, decide_by_intervals, decide_exponential, exponential_sum

from .conftest import COMPATIBLE, EXAMPLE

mp.mp.dps = 50
PAPER: dict[str, Any] = json.loads(EXAMPLE.read_text())


def mpq(q: Fraction) -> Any:
    return mp.mpf(q.numerator) / q.denominator


def design_with(y: dict[str, Any], z: dict[str, Any] | None = None) -> pv.Design:
    data = json.loads(COMPATIBLE.read_text())
    data["performance"]["y"] = y
    if z is not None:
        data["performance"]["z"] = z
    return pv.Design.model_validate(data)


def paper_margin(t: Any) -> Any:
    """ρ_z + ρ̇_y of the paper by hand: 4.9 e^{−0.8t} + 0.1 − 1.5·4.9 e^{−1.5t}."""
    return mp.mpf("4.9") * mp.exp(-mp.mpf("0.8") * t) + mp.mpf("0.1") - mp.mpf("7.35") * mp.exp(-mp.mpf("1.5") * t)


def test_paper_window_end_and_worst_point() -> None:
    result = compatibility(pv.load_design(EXAMPLE))
    assert result.holds is False
    root = mp.findroot(paper_margin, mp.mpf("0.5"))
    assert len(result.window) == 1
    start, end = result.window[0]
    assert start == 0.0
    assert end is not None and mp.mpf(end) >= root and mp.mpf(end) - root < mp.mpf("1e-12")
    # m increases on [0, t*] (m'(0) = 7.1 > 0, one critical point, a maximum): the worst point is t = 0
    assert result.worst is not None and result.worst.t == 0.0 and result.worst.margin == "-47/20"
    assert "not part of the paper" in result.condition
    assert [e.method for e in result.edges] == ["closed form (exponential sum)"]
    assert sorted(map(tuple, result.edges[0].edges)) == [(1, 2), (1, 5), (2, 3), (2, 4), (3, 4), (4, 5)]
    assert result.edges[0].count == 6


def test_compatible_variant_holds_with_exact_worst_margin() -> None:
    result = compatibility(pv.load_design(COMPATIBLE))
    # m = 4.9 e^{-0.8t} + 0.1 - 4.9 e^{-t}: m(0) = 1/10, m increasing at 0, a maximum, then -> 1/10
    assert result.holds is True and result.window == []
    assert result.worst is not None and result.worst.margin == "1/10"


def late_margin(t: Any) -> Any:
    """ρ_y = 9.8 e^{−t/2} + 0.1 against the paper's ρ_z: 4.9 e^{−0.8t} + 0.1 − 4.9 e^{−t/2}."""
    return mp.mpf("4.9") * (mp.exp(-mp.mpf("0.8") * t) - mp.exp(-t / 2)) + mp.mpf("0.1")


def test_window_later_than_zero_matches_mpmath() -> None:
    design = design_with({"family": "exponential", "rho0": 9.9, "rho_inf": 0.1, "rate": 0.5})
    result = compatibility(design)
    assert result.holds is False
    (start, end), = result.window
    r1 = mp.findroot(late_margin, mp.mpf("0.07"))
    r2 = mp.findroot(late_margin, mp.mpf("7.5"))
    assert end is not None
    assert mp.mpf(start) <= r1 and r1 - mp.mpf(start) < mp.mpf("1e-12")
    assert mp.mpf(end) >= r2 and mp.mpf(end) - r2 < mp.mpf("1e-11")
    # worst point by hand: m'(t) = 0 <=> e^{0.3 t} = 0.8 / 0.5, t* = ln(1.6) / 0.3
    t_star = mp.log(mp.mpf("1.6")) / mp.mpf("0.3")
    assert result.worst is not None and result.worst.t is not None
    assert abs(mp.mpf(result.worst.t) - t_star) < mp.mpf("1e-12")
    lo, hi = (mp.mpf(s) for s in result.worst.margin.strip("[]").split(","))
    assert lo <= late_margin(t_star) <= hi and hi - lo < mp.mpf("1e-14")


def test_tangent_zero_is_a_failure_in_closed_form_and_undecided_by_intervals() -> None:
    # m = 1 - 4 e^{-t} + 4 e^{-2t} = (1 - 2 e^{-t})^2: zero exactly at t = ln 2, positive elsewhere
    m = 1 - 4 * sympy.exp(-T) + 4 * sympy.exp(-2 * T)
    closed = exponential_sum(m)
    assert closed is not None
    decision = decide_exponential(closed)
    assert decision.holds is False
    (a, b), = decision.window
    assert b is not None and mpq(a) <= mp.log(2) <= mpq(b) and b - a < Fraction(1, 10**15)
    general = decide_by_intervals(m, Deadline(5.0))
    assert general.holds is None and general.reason and "could not be shown positive" in general.reason
    assert any(mpq(lo) <= mp.log(2) <= (mpq(hi) if hi is not None else mp.inf) for lo, hi in general.window)


def test_piecewise_margin_by_branch_and_bound() -> None:
    y = {"expr": "Piecewise((2 - 0.5*t**2, t < 1), (0.1 + 1.4*exp(-5*(t - 1)/7), True))"}
    # a generous budget: the route (the bounds engine's infimum, given half of it) must not
    # depend on the machine's load; it takes about a second unloaded
    result = compatibility(design_with(y), budget_seconds=600)
    assert result.holds is True
    assert result.edges[0].method.startswith("bounds engine: interval branch-and-bound")

    def m(t: Any) -> Any:  # the t >= 1 branch, where the minimum lies
        return mp.mpf("4.9") * mp.exp(-mp.mpf("0.8") * t) + mp.mpf("0.1") - mp.exp(-5 * (t - 1) / 7)

    t_min = mp.findroot(lambda t: mp.diff(m, t), mp.mpf(11))
    lo, hi = (mp.mpf(s) for s in result.worst.margin.strip("[]").split(","))  # type: ignore[union-attr]
    assert lo <= m(t_min) <= hi and hi - lo < mp.mpf("1e-9")


def test_unsupported_node_is_undecided_not_guessed() -> None:
    m = sympy.exp(-T) + sympy.Function("f")(T)
    decision = decide_by_intervals(m, Deadline(1.0))
    assert decision.holds is None and decision.reason


@settings(max_examples=25, deadline=None)
@given(
    c0=st.fractions(Fraction(1, 100), 2, max_denominator=100),
    a=st.fractions(Fraction(1, 10), 10, max_denominator=20),
    c=st.fractions(Fraction(1, 10), 3, max_denominator=10),
    d=st.fractions(Fraction(1, 10), 10, max_denominator=20),
    g=st.fractions(Fraction(1, 10), 3, max_denominator=10),
)
def test_closed_form_agrees_with_branch_and_bound(c0: Fraction, a: Fraction, c: Fraction, d: Fraction,
                                                  g: Fraction) -> None:
    """Law: the two deciders agree (m = c0 + a e^{-ct} - d e^{-gt}, the shape of ρ_z + ρ̇_y)."""
    def q(x: Fraction) -> sympy.Expr:
        return sympy.Rational(x.numerator, x.denominator)

    m = q(c0) + q(a) * sympy.exp(-q(c) * T) - q(d) * sympy.exp(-q(g) * T)
    closed = exponential_sum(m)
    assert closed is not None
    exact = decide_exponential(closed)
    general = decide_by_intervals(m, Deadline(20.0))
    assert exact.holds is not None
    assert general.holds in (exact.holds, None)
    if general.holds is None:
        return  # only where m comes within the boxes' width of 0
    if exact.holds is False:
        # both are outer enclosures of the same set: their hulls overlap and nearly coincide
        (ea, eb), (ga, gb) = (exact.window[0][0], exact.window[-1][1]), (general.window[0][0], general.window[-1][1])
        assert abs(ea - ga) < Fraction(1, 10**6)
        assert (eb is None) == (gb is None)
        if eb is not None and gb is not None:
            assert abs(eb - gb) < Fraction(1, 10**6) * max(1, eb)


def test_only_edges_the_signal_reaches_count() -> None:
    data = json.loads(COMPATIBLE.read_text())
    data["graphs"]["G9"] = [[1, 3]]
    data["performance"]["edges"] = {"1-3": {"y": PAPER["performance"]["y"]}}
    design = pv.Design.model_validate(data)
    assert compatibility(design).holds is True  # G9 is never active
    data["switching"]["sequence"] = ["G1", "G2", "G3", "G9"]
    design = pv.Design.model_validate(data)
    result = compatibility(design, signal=signal_of(design))
    assert result.holds is False
    failing = [e for e in result.edges if e.holds is False]
    assert [e.edges for e in failing] == [[[1, 3]]] and failing[0].y == "performance.edges.1-3.y"
