"""What α (or ρ) does on the tail ``[T, ∞)``: signs, enclosures, limits, and the tail proof.

A sign on the tail is proven from rewritings of the expression (``sign_forms``: factors that are
structurally positive stripped, dominant terms divided out, numerators over positive
denominators) by the leading-term argument of ``_tail_sign`` or by half-infinite interval
arithmetic (``_ext_interval``); sympy's limit at infinity is used only where a proven
monotonicity makes it the sup. `find_tail` picks T and proves one of: α decreasing there, α
increasing to a computed limit, or α below a certified value (see docs/theory.md,
"Computing ᾱ").
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import sympy
import sympy as sp
from flint import arb

from .._errors import BudgetExceeded
from .._numbers import format_exact
from ._arb_eval import const_arb
from ._expression_nodes import Undefined, UnsupportedExpression
from ._ext_interval import ExtInterval, eval_ext
from ._flint_exact import fraction_to_arb, working_precision
from ._outcomes import Failure, Outcome, failure
from ._pieces import PREC, Analysis, frac_of, num_text
from ._tail_sign import leading_term_sign

__all__ = ["Tail", "TailKind", "find_tail", "limit_at_infinity", "tail_range", "tail_sign"]


class TailKind(enum.Enum):
    """What was proven about α on the tail."""

    decreasing = "alpha' <= 0"
    increasing = "alpha' >= 0"
    dominated = "alpha below a certified value"


@dataclass
class Tail:
    """The proof for ``t >= t0`` (the bounded search covers the last piece up to t0)."""

    t0: Fraction
    kind: TailKind
    limit: sympy.Expr | None = None  # sup over t >= t0 equals this limit (increasing case)
    below: Fraction | float | None = None  # dominated: the objective is <= this there

    def how(self, name: str = "alpha") -> str:
        """The proof as the report's ``method`` says it, with the objective called ``name``."""
        start = f"tail t >= {format_exact(self.t0)} proven"
        if self.kind is TailKind.decreasing:
            return f"{start} ({name}' <= 0)"
        if self.kind is TailKind.increasing:
            return f"{start} ({name}' >= 0, limit at infinity computed symbolically)"
        return f"{start} ({name} <= {num_text(self.below)} there by interval evaluation)"


def positive_structure(an: Analysis, x: sympy.Expr) -> bool:
    """Structurally > 0 for t > 0 (deterministic rules, no assumption engine)."""
    if x.is_Number:
        return bool(x > 0)
    if x == an.t:
        return True
    if isinstance(x, sp.exp):
        return x.args[0].is_real is True
    if isinstance(x, sp.Pow):
        return positive_structure(an, x.args[0]) and x.args[1].is_real is True
    if isinstance(x, (sp.Mul, sp.Add)):
        return all(positive_structure(an, a) for a in x.args)
    if isinstance(x, sp.cosh):
        return True
    return x in (sp.pi, sp.E)


def sign_forms(an: Analysis, key: str, f: sympy.Expr, *, full: bool = True) -> list[sympy.Expr]:
    """Expressions g with f = g·p, p > 0 for t > 0: sign g = sign f on the tail.

    ``full=False``: only the cheap rewritings (expanded, over a common denominator).
    """
    if not full:
        key = "cheap:" + key
    if key in an.forms:
        return an.forms[key]
    forms = [f]

    def strip(g: sympy.Expr) -> sympy.Expr:
        if isinstance(g, sp.Mul):
            keep = [a for a in g.args if not positive_structure(an, a)]
            return sp.Mul(*keep)
        return g

    def dominant(g: sympy.Expr) -> None:
        if not isinstance(g, sp.Add) or len(g.args) > 12:
            return
        for term in g.args:
            mono = sp.Mul(
                *[
                    a
                    for a in sp.Mul.make_args(term)
                    if a.has(an.t) and positive_structure(an, a)
                ]
            )
            if mono != 1:
                forms.append(sp.expand(sp.powsimp(g / mono)))

    bases = [f]
    try:
        with an.sub_limit(0.3, "tail forms"):
            if f.has(sp.sinh, sp.cosh, sp.tanh):
                bases.append(f.rewrite(sp.exp))
            # cheap forms first (the numerator over a positive denominator is often an
            # exponential polynomial), the expensive dominant-term forms last
            expanded = []
            for base in bases:
                e = sp.expand(base)
                forms.append(e)
                expanded.append(e)
                num, den = sp.fraction(sp.together(e))
                if den != 1 and positive_structure(an, den):
                    n = sp.expand(num)
                    forms.append(n)
                    expanded.append(n)
                elif den != 1:
                    # sign f = sign num * sign den: decided per t0 in tail_sign
                    an.ratios.setdefault(key, []).append((sp.expand(num), den))
            for e in expanded if full else ():
                forms.append(strip(sp.factor_terms(e)))
            for e in expanded if full else ():
                dominant(e)
    except BudgetExceeded:
        an.check("tail forms")
        an.truncated = True
    unique: list[sympy.Expr] = []
    for g in forms:
        if g not in unique:
            unique.append(g)
    an.forms[key] = unique
    return unique


def tail_range(an: Analysis, key: str, f: sympy.Expr, t0: Fraction) -> tuple[Any, Any]:
    """(lower, upper) enclosure of f over [t0, inf): the tightest over rewritings of f."""
    lo: Any = -math.inf
    hi: Any = math.inf
    for g in value_forms(an, key, f):
        try:
            r: ExtInterval = eval_ext(g, t0)
        except (Undefined, UnsupportedExpression):
            continue
        lo, hi = max(lo, r.lo), min(hi, r.hi)
    return lo, hi


def value_forms(an: Analysis, key: str, f: sympy.Expr) -> list[sympy.Expr]:
    """Rewritings of f equal to f (for value enclosures)."""
    vkey = "value:" + key
    if vkey in an.forms:
        return an.forms[vkey]
    forms = [f]
    try:
        with an.sub_limit(0.2, "tail forms"):
            rewrites = [sp.expand(f), sp.cancel(f)]
            if f.is_rational_function(an.t):
                rewrites.append(sp.apart(f, an.t))
            if f.has(sp.sinh, sp.cosh, sp.tanh):
                rewrites.append(sp.cancel(sp.expand(f.rewrite(sp.exp))))
            for g in rewrites:
                if g not in forms:
                    forms.append(g)
    except BudgetExceeded:
        an.check("tail forms")
        an.truncated = True
    except Exception:  # sympy's rewriting may fail on odd input: keep what we have
        pass
    an.forms[vkey] = forms
    return forms


def tail_sign(an: Analysis, key: str, f: sympy.Expr, t0: Fraction, *, full: bool = True) -> int | None:
    """+1 if f >= 0 on [t0, inf), -1 if f <= 0 there, else None (rigorous)."""
    forms = sign_forms(an, key, f, full=full)
    for g in forms:
        s = leading_term_sign(g, an.t, t0, an.terms)
        if s is not None:
            return s
    for g in forms:
        s = interval_sign(an, g, t0)
        if s is not None:
            return s
    for num, den in an.ratios.get(key if full else "cheap:" + key, []):
        s = leading_term_sign(num, an.t, t0, an.terms)
        if s is not None:
            d = product_sign(an, den, t0)
            if d is not None:
                return s * d
    return None


def interval_sign(an: Analysis, g: sympy.Expr, t0: Fraction) -> int | None:
    """+1 / −1 when the interval enclosure of g over [t0, ∞) has one sign."""
    try:
        r = eval_ext(g, t0)
    except (Undefined, UnsupportedExpression):
        return None
    return -1 if r.hi <= 0 else 1 if r.lo >= 0 else None


def product_sign(an: Analysis, den: sympy.Expr, t0: Fraction) -> int | None:
    """Sign of a product on [t0, ∞) (where it is not 0) from the signs of its factors."""
    sign = 1
    for f in sp.Mul.make_args(den):
        base, power = (f.args[0], f.args[1]) if isinstance(f, sp.Pow) else (f, sp.S.One)
        if isinstance(power, sp.Integer) and int(power) % 2 == 0:
            continue
        if positive_structure(an, base):
            continue
        g = sp.expand(base)
        s = leading_term_sign(g, an.t, t0, an.terms) or interval_sign(an, g, t0)
        if s is None or not isinstance(power, sp.Integer):
            return None
        sign *= s
    return sign


def limit_at_infinity(an: Analysis, key: str, f: sympy.Expr) -> sympy.Expr | None:
    """lim_{t→∞} f by sympy (a real number, oo or -oo), or None."""
    if key in an.limits:
        return an.limits[key]
    result: sympy.Expr | None = None
    try:
        with an.sub_limit(0.25, f"limit of {key}"):
            L = sp.limit(f, an.t, sp.oo)
        if L in (sp.oo, -sp.oo):
            result = L
        elif L.is_number and L.is_real is True and L.is_finite is True:
            result = L
    except BudgetExceeded:
        an.check(f"limit of {key}")
        an.truncated = True
    except Exception:  # sympy's limit raises assorted errors on hard input
        result = None
    an.limits[key] = result
    return result


def find_tail(an: Analysis, sampled_lb: Callable[[Fraction], arb | None]) -> Tail | Failure:
    """Choose t0 and prove what α does on [t0, ∞); a failure when impossible."""
    last = an.pieces[-1]
    alpha = an.alpha_expr(last)
    numer = an.slope_numerator(last)
    limit: sympy.Expr | None = None
    for t0 in an.tail_thresholds():
        # the common case first, with cheap rewritings only: alpha decreasing on a tail
        an.check("tail proof")
        if tail_sign(an, "alpha'", numer, t0, full=False) == -1:
            return Tail(t0, TailKind.decreasing)
    for t0 in an.tail_thresholds():
        an.check("tail proof")
        s = tail_sign(an, "alpha'", numer, t0)
        if s == -1:
            return Tail(t0, TailKind.decreasing)
        if s == 1:
            limit = limit_at_infinity(an, "alpha", alpha)
            if limit == sp.oo:
                return failure(Outcome.unbounded_above)
            if limit is not None and limit != -sp.oo:
                with working_precision(PREC):
                    try:
                        at_t0 = last.alpha(fraction_to_arb(t0))
                        consistent = not (at_t0.lower() > const_arb(limit).upper())
                    except Undefined:
                        consistent = False
                if consistent:
                    return Tail(t0, TailKind.increasing, limit)
        _lo, hi = tail_range(an, "alpha", alpha, t0)
        key, witness, sign = an.nonpositive_witness(last)
        if hi > 0 and tail_sign(an, key, witness, t0) == sign:
            hi = Fraction(0)  # the objective <= 0 there (for alpha: rho' >= 0 and rho > 0, proven)
        if hi != math.inf:
            with working_precision(PREC):
                lb = sampled_lb(t0)
                if limit is None:
                    limit = limit_at_infinity(an, "alpha", alpha)
                candidates = []
                if lb is not None:
                    candidates.append(lb)
                if limit is not None and limit not in (sp.oo, -sp.oo):
                    candidates.append(const_arb(limit).lower())
                if any(hi <= frac_of(c) for c in candidates):
                    uses_limit = lb is None or hi > frac_of(lb)
                    return Tail(
                        t0, TailKind.dominated, limit if uses_limit else None, below=hi
                    )
    limit = limit_at_infinity(an, "alpha", alpha)
    if limit == sp.oo:
        return failure(Outcome.unbounded_above)
    return failure(Outcome.tail_unproven, t=an.tail_thresholds()[-1], note=an.budget_note())


