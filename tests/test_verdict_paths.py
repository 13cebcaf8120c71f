"""Verdict paths of ``check`` that a plausible bug would change: each design here has a
hand-derived answer that a mutant of the verdict code gets wrong (see benchmarks/mutation.py).
The claim's three outcomes are checked on the AlphaReport of `ppc_verify.verdict.alpha_report`.
"""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from typing import Any

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ppc_verify import InputError
from ppc_verify.design import Design, design_from_data
from ppc_verify.verdict import alpha_report, check, failures_of

from .conftest import COMPATIBLE, EXAMPLE

BASE: dict[str, Any] = json.loads(EXAMPLE.read_text())
COMPATIBLE_BASE: dict[str, Any] = json.loads(COMPATIBLE.read_text())
"""The paper's design with ρ_y rate 1 (ᾱ_y = 49/50): it passes F1, so a verdict of pass is possible."""
F = Fraction


def design(base: dict[str, Any] | None = None, **changes: Any) -> Design:
    data = copy.deepcopy(BASE if base is None else base)
    data.update(changes)
    return design_from_data({k: v for k, v in data.items() if v is not None})


def fast_y(rate: int) -> dict[str, Any]:
    """The paper's ρ_y with another rate: ᾱ_y = rate · 4.9/5."""
    return {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": rate}}


def test_a_later_edge_override_that_dominates_decides_c2() -> None:
    # 1-2 (G1) gets rate 1 (ᾱ 0.98), 2-4 (G3, the last edge written) rate 3 (ᾱ 2.94): the max
    # over edges is 147/50, and C2: 5 − 2·1.6·2.94 = −551/125 < 0 (the default alone gives 147/100)
    perf = {**BASE["performance"], "edges": {"1-2": fast_y(1), "2-4": fast_y(3)}}
    report = check(design(performance=perf, alpha_bar=None), simulate=False)
    assert report.alpha_bar is not None
    assert report.alpha_bar["y"].sup == "147/50" and report.alpha_bar["y"].functions == 3
    c2 = {c.id: c for c in report.conditions}["C2"]
    assert not c2.holds and c2.slack == "-551/125"
    assert report.verdict == "fail"


def test_an_unused_graph_enters_neither_alpha_nor_a2() -> None:
    # G4 is declared but never switched to; its edge 1-3 has a fast funnel (ᾱ = 50·4.9/5 = 49)
    graphs = {**COMPATIBLE_BASE["graphs"], "G4": [[1, 3]]}
    perf = {**COMPATIBLE_BASE["performance"], "edges": {"1-3": fast_y(50)}}
    report = check(design(COMPATIBLE_BASE, graphs=graphs, performance=perf), simulate=False)
    assert report.alpha_bar is not None and report.assumptions is not None
    assert report.alpha_bar["y"].sup == "49/50" and report.alpha_bar["y"].functions == 1
    # C2: h3 - h2 - 2·h5·ᾱ_y = 6 - 1 - 2·(8/5)(49/50) = 233/125
    assert {c.id: c for c in report.conditions}["C2"].slack == "233/125"
    assert report.assumptions.A2.unused_graphs == ["G4"]
    assert report.verdict == "pass", report.failures


def test_a2_over_the_signal_not_over_every_declared_graph() -> None:
    # G1 ∪ G2 leaves agents 4, 5 apart; G3 (declared, never active) would connect them
    report = check(
        design(graphs={"G1": [[1, 2], [3, 4]], "G2": [[2, 3]], "G3": [[4, 5]]},
               switching={"sequence": ["G1", "G2"], "dwell_time": 0.1, "repeat": True}),
        simulate=False,
    )
    assert report.assumptions is not None
    a2 = report.assumptions.A2
    assert not a2.holds and a2.reason == "the union of the graphs of one period (G1, G2) is not connected"
    assert a2.unused_graphs == ["G3"]
    assert report.verdict == "fail"


def test_c4_with_negative_h3_minus_h2_fails_through_check() -> None:
    # ρ_y = e^t: ᾱ_y = −1, so C2 holds with h3 − h2 = −2; C4 with |h3 − h2| fails (slack −197.3)
    perf = {**BASE["performance"], "y": {"family": "exponential", "rho0": 1, "rho_inf": 0, "rate": -1}}
    gains = {**BASE["gains"], "h2": 6, "h3": 4, "a2": 100}
    # a generous budget: F1 (ρ_y grows, by interval branch-and-bound) must not turn undecided under load
    report = check(design(performance=perf, gains=gains, alpha_bar=None, initial_state=None), simulate=False,
                   budget_seconds=600)
    assert report.alpha_bar is not None and report.alpha_bar["y"].sup == "-1"
    by_id = {c.id: c for c in report.conditions}
    assert by_id["C2"].holds and by_id["C2"].slack == "6/5"
    assert not by_id["C4"].holds and by_id["C4"].slack == "-1973/10"
    assert [line.split(" ")[0] for line in failures_of(report)] == ["C4"]


def _atan_sup() -> Fraction:
    """sup α of ρ = 3 − atan t, i.e. max of 1/((1 + t²)(3 − atan t)), at 50 digits (mpmath)."""
    with mpmath.workdps(60):
        alpha = lambda t: 1 / ((1 + t**2) * (3 - mpmath.atan(t)))  # noqa: E731
        t_star = mpmath.findroot(lambda t: mpmath.diff(alpha, t), 0.2)
        return Fraction(mpmath.nstr(alpha(t_star), 50))


def test_an_undecidable_claim_fails_and_says_why() -> None:
    sup = _atan_sup()
    claim = sup + F(1, 10**28)  # true, but 1e-28 is far inside what the enclosure resolves
    perf = {**BASE["performance"], "y": {"expr": "3 - atan(t)"}}
    report = check(design(performance=perf, alpha_bar={"y": str(claim), "z": 0.8}), simulate=False)
    assert report.alpha_bar is not None
    bar = report.alpha_bar["y"]
    assert bar.claim_ok is False and bar.claim_undecided is True
    [line] = [f for f in report.failures if f.startswith("alpha_bar.y")]
    assert "could not be compared" in line and "--budget" in line and "below" not in line
    assert f"certified upper bound {bar.upper_bound}" in line
    # the advice is right: a claim at the certified upper bound is decided (and true)
    from ppc_verify.bounds import alpha_bar

    exact = alpha_bar("3 - atan(t)")
    assert exact.upper_bound is not None and exact.upper_bound >= sup
    assert alpha_report(exact, exact.upper_bound, 1).claim_ok is True
    below = alpha_report(exact, sup - F(1, 10**6), 1)
    assert below.claim_ok is False and below.claim_undecided is False


def test_a_claim_1e_17_below_1_47_is_below_the_supremum() -> None:
    # a float cannot tell them apart: float(1.46999999999999999) == 1.47
    assert float("1.46999999999999999") == 1.47
    report = check(design(alpha_bar={"y": "1.46999999999999999", "z": 0.8}), simulate=False)
    assert report.alpha_bar is not None and report.alpha_bar["y"].claim_ok is False
    assert "alpha_bar.y: claimed 146999999999999999/100000000000000000 is below the supremum 147/100" in report.failures
    report = check(design(alpha_bar={"y": "1.47", "z": 0.8}), simulate=False)
    assert report.alpha_bar is not None and report.alpha_bar["y"].claim_ok is True


@pytest.mark.parametrize(("v1", "holds"), [(3.99, True), (4, False)])
def test_assumption3_on_zhat_at_t0_without_simulation(v1: float, holds: bool) -> None:
    # edge [1, 2] of G1: z = v1 − (−1) against ρ_z(0) = 4.9 + 0.1 = 5 exactly (an expression)
    state = {"x": BASE["initial_state"]["x"], "v": [v1, -1, -2.5, -3, -2]}
    report = check(design(COMPATIBLE_BASE, initial_state=state), simulate=False)
    assert report.assumptions is not None
    a3 = report.assumptions.A3_initial
    assert a3.holds is holds
    if not holds:
        assert a3.which == "z" and a3.edge == [1, 2]
        assert report.verdict == "fail" and any(f.startswith("A3 fails") for f in report.failures)
    else:
        assert report.verdict == "pass"


def test_a_graph_named_newline_keeps_each_problem_whole() -> None:
    data = copy.deepcopy(BASE)
    data["graphs"] = {"\n": [[1, 9]], "G2": [[2, 3]], "a\nb": [[1, 1]]}
    data["switching"] = {"sequence": ["\n", "G2", "x\n"], "dwell_time": 0.1}
    with pytest.raises(InputError) as info:
        design_from_data(data)
    problems = [(p.path, p.message) for p in info.value.problems]
    assert problems == [
        ('graphs["\\n"][0]', "node 9 is outside 1..5"),
        ('graphs["a\\nb"][0]', "self-loop [1, 1] is not allowed"),
        ("switching.sequence[2]", "unknown graph 'x\\n' (known: '\\n', G2, 'a\\nb')"),
    ]


def test_a_claim_on_an_unusable_rho_fails() -> None:
    # ρ_y → 0 (rho_inf = 0 with decay): not a performance function, so no claim can be confirmed
    perf = {**BASE["performance"], "y": {"family": "exponential", "rho0": 5, "rho_inf": 0, "rate": 1}}
    report = check(design(performance=perf), simulate=False)
    assert report.alpha_bar is not None and report.alpha_bar["y"].claim_ok is False
    assert any(f.startswith("alpha_bar.y: claimed 3/2 cannot be confirmed") for f in report.failures)


@given(st.text(min_size=1, max_size=20))
@settings(max_examples=60, deadline=None)
def test_any_graph_name_gives_one_line_problems(name: str) -> None:
    data = copy.deepcopy(BASE)
    data["graphs"] = {name: [[1, 9]], "G2": [[2, 3]]}
    data["switching"] = {"sequence": [name, "G2", name + "?"], "dwell_time": 0.1}
    with pytest.raises(InputError) as info:
        design_from_data(data)
    problems = info.value.problems
    assert [p.message.split(" ")[0] for p in problems] == ["node", "unknown"]
    assert all(p.path and p.message and "\n" not in str(p) for p in problems)


def test_schema_errors_quote_odd_keys_in_their_paths() -> None:
    data = copy.deepcopy(BASE)
    data["graphs"] = {"a.b": [[1, "x"]], "\n": [[1, 2]]}
    data["switching"] = {"sequence": ["a.b", "\n"], "dwell_time": 0.1}
    data["\tkey"] = 1
    with pytest.raises(InputError) as info:
        design_from_data(data)
    paths = sorted(p.path for p in info.value.problems)
    assert paths == ['["\\tkey"]', 'graphs["a.b"][0][1]']
