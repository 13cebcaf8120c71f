"""The conditions C0–C5 of Theorem 1 (Hou & Cheng 2024), each defined once (docs/theory.md).

Every use derives from these definitions: ``check`` evaluates :data:`THEOREM_1`, synthesis
writes its posynomials (``synthesis/_posynomials``, ``synthesis/_program``), the explanations use
their left sides and variables, and the SARIF rules their text and help. A new condition, or a
second theorem's :class:`ConditionSet`, is one new definition.
"""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction

from .._numbers import finite_float, format_exact
from ..design import REQUIRED_GAINS as POSITIVE_GAINS
from ._conditions import Bound, Condition, ConditionReport, ConditionSet, term

__all__ = ["C0", "C1", "C2", "C3", "C4", "C5", "OPTIONAL_POSITIVE", "THEOREM_1"]

OPTIONAL_POSITIVE = ("a1", "a3")
"""Gains C0 asks to be positive when they are given."""


def _fmt(q: Fraction) -> str:
    return format_exact(q)


def _decide_c0(cond: Condition, g: Mapping[str, Fraction]) -> ConditionReport:
    names = list(POSITIVE_GAINS) + [n for n in OPTIONAL_POSITIVE if n in g]
    smallest = min(names, key=lambda n: g[n])
    bad = [n for n in names if g[n] <= 0]
    slack = g[smallest]
    return cond.report(
        not bad, _fmt(slack), finite_float(slack),
        message=None if not bad else "not positive: " + ", ".join(f"{n} = {_fmt(g[n])}" for n in bad),
        suggestion=None if not bad else "every gain must be > 0",
    )


def _alpha_value(alpha: Bound | None) -> Fraction:
    ub = None if alpha is None else alpha.upper_bound
    return ub if ub is not None else Fraction(0)


def _suggest_c1(g: Mapping[str, Fraction], alpha: Bound | None) -> str:
    d = g["h3"] - g["h2"]
    need_h1 = d * d / (4 * g["h4"]) if g["h4"] > 0 else None
    parts = []
    if need_h1 is not None:
        parts.append(f"increase h1 above (h3 - h2)^2/(4 h4) = {_fmt(need_h1)}")
    if g["h1"] > 0:
        parts.append(f"or h4 above (h3 - h2)^2/(4 h1) = {_fmt(d * d / (4 * g['h1']))}")
    parts.append("or reduce h3 - h2 below 2 sqrt(h1 h4)")
    return ", ".join(parts)


def _suggest_c2(g: Mapping[str, Fraction], alpha: Bound | None) -> str:
    d = g["h3"] - g["h2"]
    a = _alpha_value(alpha)
    need = 2 * g["h5"] * a
    text = f"increase h3 - h2 = {_fmt(d)} above 2 h5 alpha_y = {_fmt(need)} (e.g. h3 > {_fmt(g['h2'] + need)})"
    if a > 0:
        text += f", or reduce h5 below (h3 - h2)/(2 alpha_y) = {_fmt(d / (2 * a))} while keeping h5 > h4"
    return text


def _suggest_c3(g: Mapping[str, Fraction], alpha: Bound | None) -> str:
    a = _alpha_value(alpha)
    parts = []
    if g["h4"] > 0:
        parts.append(f"increase phi above h6 alpha_z / h4 = {_fmt(g['h6'] * a / g['h4'])}")
    if a > 0:
        parts.append(f"reduce h6 below h4 phi / alpha_z = {_fmt(g['h4'] * g['phi'] / a)}")
    if g["phi"] > 0:
        parts.append(f"increase h4 above h6 alpha_z / phi = {_fmt(g['h6'] * a / g['phi'])} (keeping h5 > h4)")
    return ", or ".join(parts) or "choose positive gains"


def _suggest_c4(g: Mapping[str, Fraction], alpha: Bound | None) -> str:
    """Fixes for C4, with ``d = |h3 − h2|``."""
    d = abs(g["h3"] - g["h2"])
    phi, h6, a2, a4 = g["phi"], g["h6"], g["a2"], g["a4"]
    parts = []
    if phi > 0 and d > 0 and phi > a4:
        parts.append(f"reduce a2 below 2 h6 (phi - a4)/(phi |h3 - h2|) = {_fmt(2 * h6 * (phi - a4) / (phi * d))}")
    if h6 > 0:
        bound = phi * (2 * h6 - a2 * d) / (2 * h6)
        if bound > 0:
            parts.append(f"reduce a4 below phi (2 h6 - a2 |h3 - h2|)/(2 h6) = {_fmt(bound)}")
    if phi > a4 and a2 * phi * d > 0:
        parts.append(f"increase h6 above a2 phi |h3 - h2|/(2 (phi - a4)) = {_fmt(a2 * phi * d / (2 * (phi - a4)))}")
    return ", or ".join(parts) or "make a2 and a4 small relative to h6 and phi"


def _suggest_c5(g: Mapping[str, Fraction], alpha: Bound | None) -> str:
    return f"increase h5 above h4 = {_fmt(g['h4'])} (or lower h4)"


C0 = Condition(
    "C0", "h1, h2, h3, h4, h5, h6, a2, a4, phi > 0 (and a1, a3 if given)",
    help="Every gain Theorem 1 uses must be strictly positive. Give the gain a positive value.",
    decide=_decide_c0,
)
C1 = Condition(
    "C1", "4 h1 h4 > (h3 - h2)^2",
    help="Increase h1 or h4, or bring h3 and h2 closer together.",
    positive=term(4, "h1", "h4"), negative=(term(1, ("abs_d", 2)),),
    left_side="(h3 - h2)^2/(4 h1 h4)", suggest=_suggest_c1,
)
C2 = Condition(
    "C2", "h3 - h2 - 2 h5 alpha_y > 0",
    help="Increase h3 - h2, reduce h5, or choose a slower performance function rho_y (smaller alpha_y).",
    positive=term(1, "d"), negative=(term(2, "alpha_y", "h5"),),
    left_side="2 alpha_y h5/(h3 - h2)", suggest=_suggest_c2,
)
C3 = Condition(
    "C3", "h4 phi - h6 alpha_z > 0",
    help="Increase h4 or phi, reduce h6, or choose a slower performance function rho_z (smaller alpha_z).",
    positive=term(1, "h4", "phi"), negative=(term(1, "alpha_z", "h6"),),
    left_side="alpha_z h6/(h4 phi)", suggest=_suggest_c3,
)
# the proof's Young step bounds -(phi/2)(h3 - h2)(...) by its absolute value: C4 takes |d|
# (docs/theory.md, 'C4 and the sign of h3 − h2')
C4 = Condition(
    "C4", "2 h6 phi - a2 phi |h3 - h2| - 2 h6 a4 > 0",
    help="Reduce a2 or a4, or increase h6 or phi (the report names the exact threshold).",
    positive=term(2, "h6", "phi"), negative=(term(1, "a2", "phi", "abs_d"), term(2, "h6", "a4")),
    left_side="a2 (h3 - h2)/(2 h6) + a4/phi", suggest=_suggest_c4,
)
C5 = Condition(
    "C5", "h5 > h4",
    help="Make h5 larger than h4.",
    positive=term(1, "h5"), negative=(term(1, "h4"),),
    left_side="h4/h5", suggest=_suggest_c5,
)

THEOREM_1 = ConditionSet("Theorem 1", (C0, C1, C2, C3, C4, C5))
"""The conditions of Theorem 1 in report order: what ``check`` decides."""
