"""Pins of Assumption 3 at t = 0 through the theorem face (`assumption3_at_zero`,
`assumption3_initial`): the float allowance at its boundary (which entries the floats decide and
which go to the exact route, `exact_checks`), decimals whose rounding to floats would flip the
verdict, ρ(0) that is not a positive real number (zero, not finite, an enclosure around 0,
positive below the float range), an undecidable ρ(0), an irrational ρ(0) at the boundary, an
overflowing difference, the order of a bad ρ against an earlier failing edge, a failing second
coordinate and the texts of each outcome. The answers are derived by hand beside each (the
allowance in exact rational arithmetic)."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

from ppc_verify.design import Design, edge_function_codes
from ppc_verify.theorem import assumption3_at_zero, assumption3_initial

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
EXP = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5}
U = Fraction(1, 2**52)       # the allowance's relative unit (twice the unit roundoff)
TINY = Fraction(1, 2**1000)  # its absolute unit


def design(y: dict[str, Any], x: list[Any], v: list[Any] | None = None, z: dict[str, Any] | None = None,
           **fields: Any) -> Design:
    data: dict[str, Any] = {
        "schema_version": 1, "agents": len(x), "graphs": {"G": [[i, i + 1] for i in range(1, len(x))]},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": False},
        "performance": {"y": y, "z": z or EXP}, "gains": GAINS,
        "initial_state": {"x": x, "v": v if v is not None else [0] * len(x)},
    }
    data.update(fields)
    return Design.model_validate(data)


def decide(y: dict[str, Any], a: float, b: float = 0.0, rounded: bool = False) -> Any:
    """Assumption 3 on y of the one edge [1, 2] with x = (a, b), exactly the floats given."""
    d = design(y, [0, 0])
    edges = np.array([[1, 2]])
    funcs, codes = edge_function_codes(d, "y", edges)
    values = np.array([[a], [b]])
    return assumption3_at_zero(edges, values, lambda i, k: Fraction(values[i, k]), rounded, funcs, codes)


def ulps(x: float, k: int) -> float:
    for _ in range(abs(k)):
        x = math.nextafter(x, math.inf if k > 0 else -math.inf)
    return x


def exact_route(d: float, rho: float, spread: float) -> bool:
    """Whether |a − b| = ``d`` is left to the exact route: the floats decide it only when
    ``d ± err`` (err = 2u(d + spread) + 4·2⁻¹⁰⁰⁰, spread = |a| + |b| for rounded states, else d)
    clears ρ(0)'s float enclosure [lo, hi] widened by 2u, here in exact rational arithmetic."""
    lo, hi = Fraction(math.nextafter(rho, -math.inf)), Fraction(math.nextafter(rho, math.inf))
    err = 2 * U * (Fraction(d) + Fraction(spread)) + 4 * TINY
    inside = Fraction(d) + err < lo * (1 - 2 * U)
    outside = Fraction(d) - err >= hi * (1 + 2 * U)
    return not (inside or outside)


@pytest.mark.parametrize("k", [-12, -10, -8, -7, -4, 0, 4, 9, 10, 12])
def test_the_float_allowance_at_its_boundary(k: int) -> None:
    # ρ(0) = 5 exactly, |x1 − x2| = 5 ± k ulps, exact floats: 10 ulps below is decided by the
    # floats, 8 below to 8 above by the exact route, 9 above by the floats; the verdict is exact
    d = ulps(5.0, k)
    decision = decide(EXP, d)
    assert decision.exact_checks == int(exact_route(d, 5.0, d))
    assert decision.inside.tolist() == [[1 if k < 0 else 0]] and decision.rho_bad is None
    assert decision.ratio.tolist() == [[d / 5]]


@pytest.mark.parametrize(("tinies", "routed"), [(Fraction(9, 2), False), (3, True), (0, True), (-5, False)])
def test_the_absolute_allowance_of_tiny_values(tinies: Fraction, routed: bool) -> None:
    # ρ(0) = 10⁻³⁰⁰: the absolute allowance 4·2⁻¹⁰⁰⁰ ≈ 3.7·10⁻³⁰¹ dominates; |x1 − x2| = ρ − n·2⁻¹⁰⁰⁰
    rho = 1e-300
    d = float(Fraction(rho) - tinies * TINY)
    assert exact_route(d, rho, d) is routed
    decision = decide({"family": "exponential", "rho0": "1e-300", "rho_inf": "1e-301", "rate": 1}, d)
    assert decision.exact_checks == int(routed)
    assert decision.inside.tolist() == [[1 if tinies > 0 else 0]]


@pytest.mark.parametrize("rounded", [False, True])
def test_rounded_states_widen_the_allowance_by_the_operands(rounded: bool) -> None:
    # x1 = 1000005 − 2⁻³³, x2 = 10⁶: |x1 − x2| = 5 − 2⁻³³, 2⁻³³ ≈ 1.2·10⁻¹⁰ below ρ(0) = 5. Exact
    # floats: the allowance ≈ 4u·5 ≈ 4·10⁻¹⁵ leaves it to the floats; rounded decimals: ≈ 2u·2·10⁶
    # ≈ 9·10⁻¹⁰ covers it, the exact route decides
    a, b = 1000005 - 2.0**-33, 1e6
    d = a - b
    assert d == 5 - 2.0**-33
    assert exact_route(d, 5.0, abs(a) + abs(b) if rounded else d) is rounded
    decision = decide(EXP, a, b, rounded)
    assert decision.exact_checks == int(rounded) and decision.inside.tolist() == [[1]]


# x1, x2 written as decimals that round to floats 2⁻³³ on the other side of ρ(0) = 5: the exact
# difference decides (x1 → 2²⁰ + 2 on the grid 2⁻³², x2 → 1048573 ± 2⁻³³ on the grid 2⁻³³)
@pytest.mark.parametrize(("x1", "x2", "holds"), [
    # floats: 5 − 2⁻³³ (inside); exact: 5 + 10⁻¹⁰ − (2⁻³³ − 6.4·10⁻¹¹ …) = 5 + 3.6…·10⁻¹¹ (outside)
    ("1048578.0000000001", "1048573.000000000064", False),
    # floats: 5 + 2⁻³³ (outside); exact: 5 − 3.6…·10⁻¹¹ (inside)
    ("1048577.9999999999", "1048572.999999999936", True),
])
def test_decimals_rounded_across_the_boundary_are_decided_exactly(x1: str, x2: str, holds: bool) -> None:
    exact = Fraction(x1) - Fraction(x2)
    assert (exact < 5) is holds
    assert abs(float(x1) - float(x2) - 5) == 2.0**-33  # the floats alone would say the opposite
    a3 = assumption3_initial(design(EXP, [x1, x2]))
    assert a3.holds is holds
    if holds:
        assert a3.edge is None and a3.max_abs_yhat == pytest.approx(1.0, abs=1e-10)
    else:
        assert a3.edge == [1, 2] and a3.which == "y" and a3.reason == "|ŷ| = 1 ≥ 1 on edge [1, 2] of G at t = 0"
        assert a3.max_abs_zhat == 0.0  # the z funnel is not examined once y fails


def test_the_ratio_is_over_the_midpoint_of_the_enclosure() -> None:
    # |x1 − x2| = 2.5, ρ(0) = 5: |ŷ| = 1/2 exactly (the enclosure's midpoint is 5)
    decision = decide(EXP, 2.5)
    assert decision.ratio.tolist() == [[0.5]] and decision.exact_checks == 0
    a3 = assumption3_initial(design(EXP, [0, "2.5"], [0, "1.25"]))
    assert a3.holds is True and a3.max_abs_yhat == 0.5 and a3.max_abs_zhat == 0.25


_BAD_REASON = "rho_y(0) of edge [1, 2] is not a positive real number"


@pytest.mark.parametrize("y", [
    {"expr": "t"},                      # ρ(0) = 0 exactly
    {"expr": "1/t"},                    # not finite
    {"expr": "exp(-1000 - t)"},         # positive, but its float enclosure [−5·10⁻³²⁴, 5·10⁻³²⁴] has midpoint 0
    {"expr": "-sqrt(2) - t"},           # negative, known by its enclosure only
])
def test_a_rho_that_is_not_a_positive_real_number(y: dict[str, Any]) -> None:
    a3 = assumption3_initial(design(y, [0, 0]))
    assert a3.holds is False and a3.edge == [1, 2] and a3.which == "y" and a3.reason == _BAD_REASON
    assert a3.max_abs_yhat is None and a3.max_abs_zhat == 0.0


def test_a_rho_that_is_not_finite_leaves_the_entry_undecided() -> None:
    decision = decide({"expr": "1/t"}, 0.5)
    assert decision.inside.tolist() == [[-1]] and decision.rho_bad == 0 and decision.exact_checks == 1
    assert decision.ratio.tolist() == [[math.inf]]


def test_a_positive_rho_below_the_float_range() -> None:
    # ρ(0) = 10⁻⁴⁰⁰ exactly (its float is 0): x1 = x2 starts inside, decided exactly
    y = {"family": "exponential", "rho0": "1e-400", "rho_inf": "0", "rate": 1}
    a3 = assumption3_initial(design(y, [0, 0]))
    assert a3.holds is True and a3.max_abs_yhat == 0.0
    decision = decide(y, 0.0)
    assert decision.inside.tolist() == [[1]] and decision.exact_checks == 1 and decision.rho_bad is None


def test_a_positive_rho_whose_enclosure_starts_at_zero() -> None:
    # ρ(0) = e^{−745}: the float enclosure [0, 10⁻³²³] has a positive midpoint (positive), but no
    # positive lower bound to show a ratio with: inside (0 < ρ(0)), the ratio unknown (inf)
    decision = decide({"expr": "exp(-745 - t)"}, 0.0)
    assert decision.inside.tolist() == [[1]] and decision.exact_checks == 1 and decision.rho_bad is None
    assert decision.ratio.tolist() == [[math.inf]]


@pytest.mark.parametrize(("gap", "holds"), [(repr(0.5 + 2**0.5 / 4), True), (repr(ulps(0.5 + 2**0.5 / 4, 1)), False)])
def test_an_irrational_rho_at_the_boundary(gap: str, holds: bool) -> None:
    # ρ(0) = 1/2 + √2/4 = 0.85355339059327376220…; its nearest float 0.8535533905932737 (written
    # exactly) lies below it, the next float above: both within the allowance, decided exactly,
    # |ŷ| ≈ 1 shown from the enclosure's lower bound
    assert (Fraction(gap) < Fraction("0.85355339059327376220")) is holds
    a3 = assumption3_initial(design({"expr": "1/2 + sqrt(2)/4*exp(-t)"}, [0, gap]))
    assert a3.holds is holds
    assert a3.max_abs_yhat == pytest.approx(1.0, abs=1e-12)
    if not holds:
        assert a3.reason == "|ŷ| = 1 ≥ 1 on edge [1, 2] of G at t = 0"


def test_an_overflowing_ratio_is_a_huge_value() -> None:
    # x1 − x2 = 2·10³⁰⁸ overflows the floats (the exact route decides), |ŷ| = 2·10³⁰⁸/ρ(0) = 2·10³⁰⁹
    # is beyond the float range: outside, with no finite |ŷ| to show
    small = {"family": "exponential", "rho0": "0.1", "rho_inf": "0.01", "rate": 1}
    a3 = assumption3_initial(design(small, ["1e308", "-1e308"]))
    assert a3.holds is False and a3.edge == [1, 2]
    assert a3.reason == "|ŷ| = a huge value ≥ 1 on edge [1, 2] of G at t = 0"
    assert a3.max_abs_yhat is None


def test_no_ratio_is_shown_over_an_enclosure_that_starts_at_zero() -> None:
    # ρ(0) = e^{−745} ≈ 4.9·10⁻³²⁴, enclosure [0, 10⁻³²³]: |x1 − x2| = 10⁻²⁰ is outside by the
    # floats, but no ratio over a lower bound of 0 is a number to show
    a3 = assumption3_initial(design({"expr": "exp(-745 - t)"}, [0, "1e-20"]))
    assert a3.holds is False and a3.reason == "|ŷ| = a huge value ≥ 1 on edge [1, 2] of G at t = 0"
    assert a3.max_abs_yhat is None


def test_an_overflowing_difference_is_shown_from_the_exact_numbers() -> None:
    # x1 − x2 = 2·10³⁰⁸ overflows the floats; exactly, |ŷ| = 2·10³⁰⁸/5 = 4·10³⁰⁷
    a3 = assumption3_initial(design(EXP, ["1e308", "-1e308"]))
    assert a3.holds is False and a3.reason == "|ŷ| = 4e+307 ≥ 1 on edge [1, 2] of G at t = 0"
    assert a3.max_abs_yhat == pytest.approx(4e307)


def test_no_initial_state() -> None:
    d = design(EXP, [0, 0]).model_copy(update={"initial_state": None})
    a3 = assumption3_initial(d)
    assert a3.holds is None and a3.edge is None
    assert a3.reason == "no initial_state: validation samples random initial states inside the funnels"


def _three(bad_edge: str, x: list[Any]) -> Design:
    # ρ_y = 5 except on `bad_edge`, where ρ_y(0) = 0
    return design(EXP, x, performance={"y": EXP, "z": EXP, "edges": {bad_edge: {"y": {"expr": "t"}}}})


def test_a_bad_rho_after_an_earlier_failing_edge_is_not_the_one_reported() -> None:
    # edge [1, 2] fails (|ŷ| = 6/5), edge [2, 3] has ρ_y(0) = 0: the first failing edge is reported
    a3 = assumption3_initial(_three("2-3", [6, 0, 0]))
    assert a3.holds is False and a3.edge == [1, 2] and a3.reason == "|ŷ| = 1.2 ≥ 1 on edge [1, 2] of G at t = 0"
    # the bad ρ first: it is reported
    a3 = assumption3_initial(_three("1-2", [0, 0, 6]))
    assert a3.holds is False and a3.edge == [1, 2] and a3.reason == _BAD_REASON


def test_entries_after_a_bad_rho_are_still_decided_exactly() -> None:
    # edge [1, 2]: ρ_y(0) not finite (undecided); edge [2, 3]: |x2 − x3| = 5 = ρ_y(0), on the boundary
    d = design(EXP, [0, 0, 5], performance={"y": EXP, "z": EXP, "edges": {"1-2": {"y": {"expr": "1/t"}}}})
    edges = d.graph_edges("G")
    funcs, codes = edge_function_codes(d, "y", edges)
    values = np.array([[0.0], [0.0], [5.0]])
    decision = assumption3_at_zero(edges, values, lambda i, k: Fraction(values[i, k]), False, funcs, codes)
    assert decision.inside.tolist() == [[-1], [0]] and decision.exact_checks == 2 and decision.rho_bad == 0


def test_a_failing_second_coordinate() -> None:
    # dimension 2: only coordinate 2 of edge [1, 2] is outside (|ŷ| = 6/5)
    a3 = assumption3_initial(design(EXP, [[0, 0], [0, 6]], [[0, 0], [0, 0]], dimension=2))
    assert a3.holds is False and a3.edge == [1, 2] and a3.reason == "|ŷ| = 1.2 ≥ 1 on edge [1, 2] of G at t = 0"
