"""A condition of a theorem as data, decided exactly (docs/theory.md); Theorem 1's are in :mod:`._theorem1`.

A :class:`Condition` is ``positive − Σ negative > 0`` with each side made of monomials
(:class:`Term`) in the gains, ``d = h3 − h2``, ``abs_d = |h3 − h2|`` and ᾱ (``alpha_y``,
``alpha_z``). From that one definition come the exact slack (Fractions), the posynomial
``P = Σ negative / positive < 1`` of synthesis (:meth:`Condition.posynomial`), the explanations'
left side and the SARIF rule. Gains are Fractions. ᾱ enters a condition linearly, so an
irrational ᾱ is decided by :meth:`AlphaBar.compare` against a rational threshold (a rigorous
sign), never by a float. The slack is exact whenever ᾱ is rational; otherwise it is reported from
ᾱ's exact form or its certified upper bound (a sound lower bound on the slack).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from enum import Enum
from fractions import Fraction
from typing import Protocol

from .._check_report import ConditionReport
from .._numbers import finite_float, format_exact

__all__ = [
    "ALPHA_SYMBOLS", "HOLDS", "Bound", "Condition", "ConditionReport", "ConditionSet", "Term", "condition_text",
    "evaluate_conditions", "term",
]

ALPHA_SYMBOLS = {"alpha_y": "y", "alpha_z": "z"}
"""The symbols of ᾱ a condition may use, and the performance function (``y``/``z``) each bounds."""
GP_VARIABLE = {"abs_d": "d"}
"""Symbols that are another variable of the geometric program (``|h3 − h2|`` is ``d`` there, d > 0)."""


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


@dataclass(frozen=True)
class Term:
    """``coef · Π symbol^exp`` (rational ``coef``, integer exponents, symbols in written order): a
    term of a condition, and (with ``coef > 0``, variables only) a monomial of synthesis' posynomials."""

    coef: Fraction
    exps: tuple[tuple[str, int], ...]

    def value(self, values: Mapping[str, Fraction]) -> Fraction:
        """The term at exact values of all its symbols."""
        out = self.coef
        for name, e in self.exps:
            out *= values[name] ** e
        return out

    def exponent(self, symbol: str) -> int:
        """The exponent of ``symbol`` (0 when absent)."""
        return dict(self.exps).get(symbol, 0)

    def without(self, symbol: str) -> Term:
        """The term with ``symbol`` left out."""
        return Term(self.coef, tuple((n, e) for n, e in self.exps if n != symbol))


def term(coef: int | Fraction, *factors: tuple[str, int] | str) -> Term:
    """``term(2, "h6", ("phi", -1))``: a :class:`Term` (a bare name is exponent 1)."""
    return Term(Fraction(coef), tuple((f, 1) if isinstance(f, str) else f for f in factors))


def gain_values(g: Mapping[str, Fraction]) -> dict[str, Fraction]:
    """The symbols of a condition at exact gains: the gains, ``d`` and ``abs_d``."""
    d = g["h3"] - g["h2"]
    return {**g, "d": d, "abs_d": abs(d)}


class Identically(Enum):
    """A condition that holds whatever the free variables (left out of the program)."""

    HOLDS = "holds"


HOLDS = Identically.HOLDS


@dataclass(frozen=True)
class Condition:
    """One condition of a theorem, defined once (docs/theory.md).

    ``positive − Σ negative > 0`` is the condition (``positive`` None: a condition with its own
    ``decide``, such as the positivity C0); ``suggest(gains, ᾱ)`` says how to repair it.
    """

    id: str
    text: str
    help: str
    """The fix in general words (the SARIF rule's help)."""
    positive: Term | None = None
    negative: tuple[Term, ...] = ()
    left_side: str | None = None
    """The posynomial ``Σ negative / positive`` as text (explanations of synthesis)."""
    suggest: Callable[[Mapping[str, Fraction], Bound | None], str] | None = None
    decide: Callable[[Condition, Mapping[str, Fraction]], ConditionReport] | None = None

    @property
    def terms(self) -> tuple[tuple[int, Term], ...]:
        """``(sign, term)`` of the slack, the positive side first."""
        first = () if self.positive is None else ((1, self.positive),)
        return (*first, *((-1, t) for t in self.negative))

    @property
    def alpha(self) -> str | None:
        """``y`` or ``z`` when the condition involves that ᾱ (linearly), else None."""
        names = {ALPHA_SYMBOLS[n] for _, t in self.terms for n, _ in t.exps if n in ALPHA_SYMBOLS}
        assert len(names) <= 1, f"{self.id}: at most one alpha per condition"
        return names.pop() if names else None

    @property
    def variables(self) -> tuple[str, ...]:
        """The variables of the geometric program the condition involves, in written order."""
        out: list[str] = []
        for _, t in self.terms:
            for n, _ in t.exps:
                v = GP_VARIABLE.get(n, n)
                if n not in ALPHA_SYMBOLS and v not in out:
                    out.append(v)
        return tuple(out)

    def report(self, holds: bool, slack: str | None, slack_value: float | None, exact: bool = True, *,
               message: str | None = None, suggestion: str | None = None) -> ConditionReport:
        return ConditionReport(id=self.id, text=self.text, slack=slack, slack_value=slack_value, holds=holds,
                               exact=exact, message=message, suggestion=suggestion)

    def linear(self, g: Mapping[str, Fraction]) -> tuple[Fraction, Fraction]:
        """``(constant, coefficient)`` with slack ``constant − coefficient·ᾱ`` at exact gains."""
        values = gain_values(g)
        alpha = next((n for n, w in ALPHA_SYMBOLS.items() if w == self.alpha), None)
        constant, coefficient = Fraction(0), Fraction(0)
        for sign, t in self.terms:
            if alpha is not None and any(n == alpha for n, _ in t.exps):
                assert t.exponent(alpha) == 1, f"{self.id}: alpha enters linearly (exponent 1)"
                coefficient -= sign * t.without(alpha).value(values)
            else:
                constant += sign * t.value(values)
        return constant, coefficient

    def evaluate(self, g: Mapping[str, Fraction], alphas: Mapping[str, Bound]) -> ConditionReport:
        """Decide the condition exactly at complete gains (``alphas``: ᾱ by ``y``/``z``)."""
        if self.decide is not None:
            return self.decide(self, g)
        constant, coefficient = self.linear(g)
        if self.alpha is None:
            holds = constant > 0
            return self.report(holds, _fmt(constant), finite_float(constant),
                               suggestion=None if holds or self.suggest is None else self.suggest(g, None))
        bar = alphas[self.alpha]
        return _alpha_condition(self, constant, coefficient, bar,
                                self.suggest(g, bar) if self.suggest is not None else "")

    def posynomial(self, values: Mapping[str, Fraction]) -> list[Term] | None | Identically:
        """``P = Σ negative / positive`` with ``P < 1`` equivalent to the condition, the symbols in
        ``values`` held constant (the others are positive variables).

        A term whose constants make it negative changes side, a zero one is dropped; None: no
        positive side is left (the condition cannot hold); :data:`HOLDS`: no negative side is left
        (it holds identically). The constants stay symbols: :func:`fold` gives exact monomials.
        """
        assert self.positive is not None
        pos: list[Term] = []
        neg: list[Term] = []
        for sign, t in self.terms:
            s = sign * (1 if t.coef > 0 else -1)
            for n, e in t.exps:
                if n in values:
                    v = values[n]
                    if v == 0:
                        s = 0
                        break
                    if v < 0 and e % 2:
                        s = -s
            if s:
                (pos if s > 0 else neg).append(Term(abs(t.coef), t.exps))
        if not pos:
            return None
        if not neg:
            return HOLDS
        assert len(pos) == 1, f"{self.id} is not a posynomial condition here"
        base = pos[0]
        out = []
        for t in neg:
            merged: dict[str, int] = {}
            for n, e in (*t.exps, *((n, -e) for n, e in base.exps)):
                merged[n] = merged.get(n, 0) + e
            out.append(Term(t.coef / base.coef, tuple((n, e) for n, e in merged.items() if e)))
        return out


def fold(t: Term, values: Mapping[str, Fraction]) -> tuple[Fraction, tuple[tuple[str, int], ...]]:
    """A posynomial term with its constants' magnitudes multiplied in: ``(coef, variable exps)``."""
    coef, kept = t.coef, []
    for n, e in t.exps:
        if n in values:
            coef *= abs(values[n]) ** e
        else:
            kept.append((GP_VARIABLE.get(n, n), e))
    return coef, tuple(kept)


@dataclass(frozen=True)
class ConditionSet:
    """The conditions of one theorem, in report order; ``check`` evaluates every one of them."""

    name: str
    conditions: tuple[Condition, ...] = field(default_factory=tuple)

    def __iter__(self) -> Iterator[Condition]:
        return iter(self.conditions)

    def __getitem__(self, cid: str) -> Condition:
        return next(c for c in self.conditions if c.id == cid)

    def __contains__(self, cid: object) -> bool:
        return any(c.id == cid for c in self.conditions)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(c.id for c in self.conditions)

    @property
    def posynomial(self) -> tuple[Condition, ...]:
        """The conditions synthesis writes as posynomials (all but those with their own ``decide``)."""
        return tuple(c for c in self.conditions if c.positive is not None)

    def with_condition(self, extra: Condition, name: str | None = None) -> ConditionSet:
        return ConditionSet(name or self.name, (*self.conditions, extra))

    def evaluate(self, gains: Mapping[str, Fraction], alphas: Mapping[str, Bound]) -> list[ConditionReport]:
        """Decide every condition for complete gains."""
        return [c.evaluate(gains, alphas) for c in self.conditions]


def condition_text() -> dict[str, str]:
    """Theorem 1's conditions by id → their text."""
    from ._theorem1 import THEOREM_1

    return {c.id: c.text for c in THEOREM_1}


def evaluate_conditions(gains: Mapping[str, Fraction], alpha_y: Bound, alpha_z: Bound) -> list[ConditionReport]:
    """Decide C0–C5 of Theorem 1 for complete gains (every required gain present)."""
    from ._theorem1 import THEOREM_1

    return THEOREM_1.evaluate(gains, {"y": alpha_y, "z": alpha_z})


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


def _alpha_condition(
    cond: Condition, constant: Fraction, coefficient: Fraction, alpha: Bound, suggestion: str
) -> ConditionReport:
    """``constant − coefficient·ᾱ > 0``, i.e. ᾱ < constant/coefficient."""
    if alpha.problem is not None or alpha.upper_bound is None:
        reason = alpha.problem or "no certified bound on alpha"
        return cond.report(False, None, None, False, message=f"cannot be evaluated: {reason}")
    if coefficient <= 0:
        # C0 fails already; decide the sign exactly anyway
        holds = constant > 0 if coefficient == 0 else None
        slack_text, value, exact = _alpha_term(alpha, coefficient, constant)
        if holds is None:
            below = alpha.compare(constant / coefficient)
            holds = None if below is None else below > 0
        return cond.report(bool(holds), slack_text, value, exact, suggestion=None if holds else suggestion)
    decided = _decide_alpha_below(alpha, constant / coefficient)
    slack_text, value, exact = _alpha_term(alpha, coefficient, constant)
    if decided is None:
        return cond.report(
            False, slack_text, value, exact,
            message="the sign of the slack could not be decided within the budget; treated as failing",
            suggestion=suggestion,
        )
    return cond.report(decided, slack_text, value, exact, suggestion=None if decided else suggestion)
