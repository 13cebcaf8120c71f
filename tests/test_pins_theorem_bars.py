"""Pins of `design_alpha_bars` (docs/theory.md, 'ᾱ: the rate bound'): the max over the distinct
performance functions of the edges the switching signal reaches, the signal passed as an argument,
the one time budget shared in turn, and the parser's problems re-anchored at the function's path.
Every expected ᾱ is the paper family's closed form g(ρ0 − ρ∞)/ρ0, worked out by hand beside it."""

from __future__ import annotations

import json
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from ppc_verify import InputError, Problem
from ppc_verify.bounds import AlphaBar
from ppc_verify.design import Design, design_from_data, signal_of
from ppc_verify.theorem import DESIGN_BUDGET_FACTOR, design_alpha_bars

Q = Fraction
PAPER = Path(__file__).resolve().parent.parent / "examples" / "hou-cheng-2024.json"
# ρ_y: ρ0 = 5, ρ∞ = 0.1, g = 1.5: ᾱ_y = 1.5 · 4.9 / 5 = 147/100; ρ_z: g = 0.8: ᾱ_z = 0.8 · 4.9 / 5 = 98/125
PAPER_Y, PAPER_Z = Q(147, 100), Q(98, 125)
# an override with ρ0 = 6, ρ∞ = 0.2, g = 2: ᾱ = 2 · 5.8 / 6 = 29/15 (above 147/100)
FAST = {"family": "exponential", "rho0": 6, "rho_inf": 0.2, "rate": 2}
# ρ0 = 4, ρ∞ = 1, g = 1: ᾱ = 3/4 (below both of the paper's)
SLOW = {"family": "exponential", "rho0": 4, "rho_inf": 1, "rate": 1}


def paper(**changes: Any) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(PAPER.read_text())
    data.update(changes)
    return data


def with_edges(edges: dict[str, Any], sequence: list[str] | None = None) -> Design:
    data = paper()
    data["performance"]["edges"] = edges
    if sequence is not None:
        data["switching"]["sequence"] = sequence
    return design_from_data(data)


def uppers(bars: dict[str, AlphaBar]) -> tuple[Fraction | None, Fraction | None]:
    return bars["y"].upper_bound, bars["z"].upper_bound


def spying(original: Any, seen: list[float]) -> Any:
    """``original`` (an ``alpha_bar`` method) recording the budget it is given."""
    def spy(self: Any, *, budget_seconds: float) -> AlphaBar:
        seen.append(budget_seconds)
        return original(self, budget_seconds=budget_seconds)  # type: ignore[no-any-return]

    return spy


def test_the_paper_example_has_the_closed_form_alpha_bars() -> None:
    bars = design_alpha_bars(design_from_data(paper()))
    assert set(bars) == {"y", "z"}
    assert uppers(bars) == (PAPER_Y, PAPER_Z)
    assert (bars["y"].sup, bars["z"].sup) == ("147/100", "98/125")


def test_an_edge_override_enters_as_the_max() -> None:
    # 1-2 is an edge of G1 (reached): ᾱ_y = max(147/100, 29/15) = 29/15; ρ_z is not overridden
    bars = design_alpha_bars(with_edges({"1-2": {"y": FAST}}))
    assert uppers(bars) == (Q(29, 15), PAPER_Z)
    # an override below the default does not lower ᾱ: max(147/100, 3/4) and max(98/125, 3/4)
    bars = design_alpha_bars(with_edges({"1-2": {"y": SLOW, "z": SLOW}}))
    assert uppers(bars) == (PAPER_Y, PAPER_Z)
    # two overrides of z on reached edges, one above: max(98/125, 3/4, 29/15) = 29/15
    bars = design_alpha_bars(with_edges({"1-2": {"z": SLOW}, "2-3": {"z": FAST}}))
    assert uppers(bars) == (PAPER_Y, Q(29, 15))


def test_a_graph_never_switched_to_does_not_enter() -> None:
    # 1-5 is an edge of G3 only; the signal G1, G2 never reaches G3
    unused = with_edges({"1-5": {"y": FAST, "z": FAST}}, sequence=["G1", "G2"])
    assert uppers(design_alpha_bars(unused)) == (PAPER_Y, PAPER_Z)
    # the signal passed as an argument is the one used: a signal that reaches G3 counts the edge
    reaching = with_edges({"1-5": {"y": FAST, "z": FAST}})
    assert uppers(design_alpha_bars(unused, signal=signal_of(reaching))) == (Q(29, 15), Q(29, 15))
    # and a signal that does not reach it leaves it out of a design whose own signal does
    assert uppers(design_alpha_bars(reaching, signal=signal_of(unused))) == (PAPER_Y, PAPER_Z)
    assert uppers(design_alpha_bars(reaching)) == (Q(29, 15), Q(29, 15))


def test_the_design_budget_is_shared_in_turn(monkeypatch: pytest.MonkeyPatch) -> None:
    # three distinct ρ_y and one ρ_z, the budget 2 s; a scripted clock: the design's budget ends at
    # 0 + DESIGN_BUDGET_FACTOR · 2 = 4 s; each function gets min(budget, max(left, 1/2))
    assert DESIGN_BUDGET_FACTOR == 2.0
    design = with_edges({"1-2": {"y": FAST}, "2-3": {"y": SLOW}})
    clock = iter([0.0, 0.0, 2.5, 3.75, 5.0])  # the start, then before each of the four functions
    monkeypatch.setattr(time, "monotonic", lambda: next(clock))
    seen: list[float] = []
    for kind in {type(design.performance.y), type(design.performance.z)}:  # an exponential, an expression
        monkeypatch.setattr(kind, "alpha_bar", spying(kind.alpha_bar, seen))
    bars = design_alpha_bars(design, budget_seconds=2.0)
    monkeypatch.undo()
    # 4 s left: the budget, 2; 1.5 s left: 1.5; 0.25 s left: the floor 1/2; spent: 1/2
    assert seen == [2.0, 1.5, 0.5, 0.5]
    assert uppers(bars) == (Q(29, 15), PAPER_Z)


def test_the_parsers_problems_are_re_anchored_at_the_function(monkeypatch: pytest.MonkeyPatch) -> None:
    design = design_from_data(paper())
    kind = type(design.performance.z)

    def refuse(self: Any, *, budget_seconds: float) -> AlphaBar:
        raise InputError([Problem("expr", "the expression may only depend on t (found x)"),
                          Problem("performance.edges.1-2.z.expr", "already anchored")])

    monkeypatch.setattr(kind, "alpha_bar", refuse)
    with pytest.raises(InputError) as info:
        design_alpha_bars(design)
    assert [(p.path, p.message) for p in info.value.problems] == [
        ("performance.z.expr", "the expression may only depend on t (found x)"),
        ("performance.edges.1-2.z.expr", "already anchored")]
    assert info.value.__cause__ is None and info.value.__suppress_context__
