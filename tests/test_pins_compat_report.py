"""Pins of F1's report over a design's edges (`ppc_verify.theorem.compatibility`,
`active_edge_pairs`, `exponential_sum`): routes, reasons, ties and edge bookkeeping, each answer
derived by hand (docs/theory.md, 'Funnel compatibility (beyond the paper)'; docs/report-format.md
fixes the method texts)."""

from __future__ import annotations

import json
from typing import Any

import ppc_verify as pv
from ppc_verify.design import signal_of
from ppc_verify.expressions import parse_expression
from ppc_verify.theorem import active_edge_pairs, compatibility, exponential_sum

from .conftest import COMPATIBLE, EXAMPLE

CLOSED = "closed form (exponential sum)"


def compatible(**performance: Any) -> pv.Design:
    data = json.loads(COMPATIBLE.read_text())
    data["performance"].update(performance)
    return pv.Design.model_validate(data)


def test_no_budget_leaves_every_pair_undecided_with_the_reason() -> None:
    # the paper has one pair on all six edges, listed in order of activation: G1's [1, 2], [3, 4],
    # then G2's [2, 3], …; the reason names the first three
    report = compatibility(pv.load_design(EXAMPLE), budget_seconds=0)
    assert report.holds is None and report.worst is None and report.window == []
    assert report.reason == "edges [[1, 2], [3, 4], [2, 3]]: time budget exhausted before F1 was decided"
    (edge,) = report.edges
    assert edge.holds is None and edge.count == 6 and edge.worst is None


def test_the_paper_edge_window_is_the_documented_one() -> None:
    # docs/theory.md: m < 0 on [0, 0.5351868685…) for the paper's pair
    report = compatibility(pv.load_design(EXAMPLE))
    ((lo, hi),) = report.edges[0].window
    assert lo == 0.0 and hi is not None and 0.5351868685 <= hi < 0.5351868686
    assert report.window == report.edges[0].window


def test_equal_smallest_margins_of_two_pairs() -> None:
    # the compatible example (m = 4.9e^{-0.8t} + 0.1 − 4.9e^{-t}, smallest m(0) = 1/10) with
    # edge 3-4's ρ_y written as the expression of the same function: two pairs, the same worst
    report = compatibility(compatible(edges={"3-4": {"y": {"expr": "4.9*exp(-t) + 0.1"}}}))
    assert report.holds is True and len(report.edges) == 2
    assert [e.method for e in report.edges] == [CLOSED, CLOSED]
    assert report.worst is not None and report.worst.margin == "1/10" and report.worst.t == 0.0


def test_an_expression_of_two_exponentials_goes_to_the_closed_form() -> None:
    # ρ_y = 2e^{−t} + e^{−2t}/2 + 1/10 (not an exponential family), ρ_z = 4.9e^{−t} + 0.1:
    # m = 1/10 + 2.9e^{−t} − e^{−2t} = 1/10 + u(2.9 − u) with u = e^{−t} in (0, 1]: > 1/10,
    # the infimum 1/10 as t -> ∞
    report = compatibility(compatible(y={"expr": "2*exp(-t) + exp(-2*t)/2 + 1/10"},
                                      z={"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1}))
    assert report.holds is True and [e.method for e in report.edges] == [CLOSED]
    assert report.worst is not None and report.worst.t is None and report.worst.margin == "1/10"


def test_a_signal_on_a_graph_without_edges() -> None:
    data = json.loads(COMPATIBLE.read_text())
    data["graphs"]["G4"] = []
    data["switching"]["sequence"] = ["G4"]
    report = compatibility(pv.Design.model_validate(data))
    assert report.holds is True and report.edges == [] and report.worst is None and report.window == []


def test_many_edges_in_both_orientations_are_listed_as_first_written() -> None:
    # a path on 60 agents written forward in G and backward in H (active after G): each
    # undirected edge once, as written in G, in G's order
    n = 60
    forward = [[i, i + 1] for i in range(1, n)]
    data = json.loads(COMPATIBLE.read_text())
    data["agents"] = n
    data["graphs"] = {"G": forward, "H": [[j, i] for i, j in reversed(forward)]}
    data["switching"] = {"sequence": ["G", "H"], "dwell_time": 0.1, "repeat": True}
    data.pop("initial_state", None)
    design = pv.Design.model_validate(data)
    ((_, _, edges),) = active_edge_pairs(design, signal_of(design)).values()
    assert edges == forward


def test_exponential_sum_refuses_other_shapes() -> None:
    # an irrational rate, an exponent not linear in t, a growing exponential
    for text in ("1 + exp(-sqrt(2)*t)", "1 + exp(-t**2)", "1 + exp(t/2)"):
        assert exponential_sum(parse_expression(text)) is None, text
