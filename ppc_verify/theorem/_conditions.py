"""The conditions C0–C5 of Theorem 1, decided exactly (docs/theory.md).

Gains are Fractions. ᾱ enters only C2 and C3, and only through a comparison with a rational
threshold, so an irrational ᾱ is decided by :meth:`AlphaBar.compare` (a rigorous sign), never by a
float. The slack is exact whenever ᾱ is rational; otherwise it is reported from ᾱ's exact form
or its certified upper bound (a sound lower bound on the slack).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Protocol

from pydantic import BaseModel, ConfigDict, Field

from ..design._gain_names import REQUIRED_GAINS as POSITIVE_GAINS
from ..design._numbers import finite_float, format_exact

__all__ = ["CONDITION_TEXT", "ConditionReport", "evaluate_conditions", "Bound"]

CONDITION_TEXT = {
    "C0": "h1, h2, h3, h4, h5, h6, a2, a4, phi > 0 (and a1, a3 if given)",
    "C1": "4 h1 h4 > (h3 - h2)^2",
    "C2": "h3 - h2 - 2 h5 alpha_y > 0",
    "C3": "h4 phi - h6 alpha_z > 0",
    "C4": "2 h6 phi - a2 phi |h3 - h2| - 2 h6 a4 > 0",
    "C5": "h5 > h4",
}

OPTIONAL_POSITIVE = ("a1", "a3")


class Bound(Protocol):
    """What the conditions need of ᾱ (satisfied by :class:`ppc_verify.AlphaBar`)."""

    @property
    def upper_bound(self) -> Fraction | None: ...
    @property
    def problem(self) -> str | None: ...
    @property
    def sup(self) -> str | None: ...
    @property
    def rational(self) -> Fraction | None: ...

    def compare(self, q: Fraction) -> int | None: ...


class ConditionReport(BaseModel):
    # One condition, as decided here and as the check report carries it (docs/report-format.md):
    # ``holds`` is exact; ``slack`` is the exact left side minus the right side ("35", "37/125",
    # or an exact expression when ᾱ is irrational). No docstring: it would enter the schema.
    model_config = ConfigDict(extra="forbid")

    id: str
    text: str
    slack: str | None = Field(description="exact slack (left minus right side) as a string")
    slack_value: float | None = None
    holds: bool
    exact: bool = True
    message: str | None = None
    suggestion: str | None = None


def _condition(
    cid: str, holds: bool, slack: str | None, slack_value: float | None, exact: bool = True, *,
    message: str | None = None, suggestion: str | None = None,
) -> ConditionReport:
    return ConditionReport(
        id=cid, text=CONDITION_TEXT[cid], slack=slack, slack_value=slack_value, holds=holds,
        exact=exact, message=message, suggestion=suggestion,
    )


def _fmt(q: Fraction) -> str:
    return format_exact(q)


def _alpha_term(alpha: Bound, coefficient: Fraction, constant: Fraction) -> tuple[str, float | None, bool]:
    """Slack ``constant − coefficient·ᾱ`` as text: exact when ᾱ's sup is rational."""
    sup = alpha.sup
    q = alpha.rational
    if q is not None:
        slack = constant - coefficient * q
        return _fmt(slack), finite_float(slack), True
    ub = alpha.upper_bound
    assert ub is not None
    lower = constant - coefficient * ub
    if sup is not None:
        text = f"{_fmt(constant)} - {_fmt(coefficient)}*({sup})"
    else:
        text = f">= {_fmt(lower)}"
    return text, finite_float(lower), False


def _decide_alpha_below(alpha: Bound, threshold: Fraction) -> bool | None:
    """Exactly whether ᾱ < threshold (None when it cannot be decided)."""
    ub = alpha.upper_bound
    if ub is not None and ub < threshold:
        return True
    sign = alpha.compare(threshold)
    if sign is None:
        return None
    return sign < 0


def evaluate_conditions(
    gains: dict[str, Fraction], alpha_y: Bound, alpha_z: Bound
) -> list[ConditionReport]:
    """Decide C0–C5 for complete gains (every name in POSITIVE_GAINS present)."""
    g = gains
    results = [_c0(g)]
    d = g["h3"] - g["h2"]

    c1 = 4 * g["h1"] * g["h4"] - d * d
    results.append(
        _condition(
            "C1", c1 > 0, _fmt(c1), finite_float(c1),
            suggestion=None if c1 > 0 else _suggest_c1(g, d),
        )
    )
    results.append(_alpha_condition("C2", d, 2 * g["h5"], alpha_y, _suggest_c2(g, d, alpha_y)))
    results.append(
        _alpha_condition("C3", g["h4"] * g["phi"], g["h6"], alpha_z, _suggest_c3(g, alpha_z))
    )
    # the proof's Young step bounds -(phi/2)(h3 - h2)(...) by its absolute value: C4 takes |d|
    # (docs/theory.md, 'C4 and the sign of h3 − h2')
    c4 = 2 * g["h6"] * g["phi"] - g["a2"] * g["phi"] * abs(d) - 2 * g["h6"] * g["a4"]
    results.append(
        _condition(
            "C4", c4 > 0, _fmt(c4), finite_float(c4),
            suggestion=None if c4 > 0 else _suggest_c4(g, abs(d)),
        )
    )
    c5 = g["h5"] - g["h4"]
    results.append(
        _condition(
            "C5", c5 > 0, _fmt(c5), finite_float(c5),
            suggestion=None if c5 > 0 else f"increase h5 above h4 = {_fmt(g['h4'])} (or lower h4)",
        )
    )
    return results


def _c0(g: dict[str, Fraction]) -> ConditionReport:
    names = list(POSITIVE_GAINS) + [n for n in OPTIONAL_POSITIVE if n in g]
    smallest = min(names, key=lambda n: g[n])
    bad = [n for n in names if g[n] <= 0]
    slack = g[smallest]
    return _condition(
        "C0", not bad, _fmt(slack), finite_float(slack),
        message=None if not bad else "not positive: " + ", ".join(f"{n} = {_fmt(g[n])}" for n in bad),
        suggestion=None if not bad else "every gain must be > 0",
    )


def _alpha_condition(
    cid: str, constant: Fraction, coefficient: Fraction, alpha: Bound, suggestion: str
) -> ConditionReport:
    """``constant − coefficient·ᾱ > 0``, i.e. ᾱ < constant/coefficient."""
    if alpha.problem is not None or alpha.upper_bound is None:
        reason = alpha.problem or "no certified bound on alpha"
        return _condition(cid, False, None, None, False, message=f"cannot be evaluated: {reason}")
    if coefficient <= 0:
        # C0 fails already; decide the sign exactly anyway
        holds = constant > 0 if coefficient == 0 else None
        slack_text, value, exact = _alpha_term(alpha, coefficient, constant)
        if holds is None:
            below = alpha.compare(constant / coefficient)
            holds = None if below is None else below > 0
        return _condition(cid, bool(holds), slack_text, value, exact,
                               suggestion=None if holds else suggestion)
    decided = _decide_alpha_below(alpha, constant / coefficient)
    slack_text, value, exact = _alpha_term(alpha, coefficient, constant)
    if decided is None:
        return _condition(
            cid, False, slack_text, value, exact,
            message="the sign of the slack could not be decided within the budget; treated as failing",
            suggestion=suggestion,
        )
    return _condition(cid, decided, slack_text, value, exact,
                           suggestion=None if decided else suggestion)


def _alpha_value(alpha: Bound) -> Fraction:
    ub = alpha.upper_bound
    return ub if ub is not None else Fraction(0)


def _suggest_c1(g: dict[str, Fraction], d: Fraction) -> str:
    need_h1 = d * d / (4 * g["h4"]) if g["h4"] > 0 else None
    parts = []
    if need_h1 is not None:
        parts.append(f"increase h1 above (h3 - h2)^2/(4 h4) = {_fmt(need_h1)}")
    if g["h1"] > 0:
        parts.append(f"or h4 above (h3 - h2)^2/(4 h1) = {_fmt(d * d / (4 * g['h1']))}")
    parts.append("or reduce h3 - h2 below 2 sqrt(h1 h4)")
    return ", ".join(parts)


def _suggest_c2(g: dict[str, Fraction], d: Fraction, alpha: Bound) -> str:
    a = _alpha_value(alpha)
    need = 2 * g["h5"] * a
    text = f"increase h3 - h2 = {_fmt(d)} above 2 h5 alpha_y = {_fmt(need)} (e.g. h3 > {_fmt(g['h2'] + need)})"
    if a > 0:
        text += f", or reduce h5 below (h3 - h2)/(2 alpha_y) = {_fmt(d / (2 * a))} while keeping h5 > h4"
    return text


def _suggest_c3(g: dict[str, Fraction], alpha: Bound) -> str:
    a = _alpha_value(alpha)
    parts = []
    if g["h4"] > 0:
        parts.append(f"increase phi above h6 alpha_z / h4 = {_fmt(g['h6'] * a / g['h4'])}")
    if a > 0:
        parts.append(f"reduce h6 below h4 phi / alpha_z = {_fmt(g['h4'] * g['phi'] / a)}")
    if g["phi"] > 0:
        parts.append(f"increase h4 above h6 alpha_z / phi = {_fmt(g['h6'] * a / g['phi'])} (keeping h5 > h4)")
    return ", or ".join(parts) or "choose positive gains"


def _suggest_c4(g: dict[str, Fraction], d: Fraction) -> str:
    """Fixes for C4, where ``d`` is ``|h3 − h2|``."""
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
