"""The expression trees the rigorous evaluators accept: the time symbol, conversions, errors.

Both evaluators (`ArbFunction` in ``_arb_eval``, `eval_ext` in ``_ext_interval``) share one node
set (what the expression parser produces, plus what ``sympy.diff`` makes of it): numbers, ``pi``,
``E``, the symbol ``t``, ``Add``, ``Mul``, ``Pow``, ``exp, log, sin, cos, tan, sinh, cosh, tanh,
atan``, ``Abs`` and ``Piecewise`` whose conditions are relations between ``t`` and constants
(split here into regions of ``[0, ∞)``). See docs/theory.md, "Computing ᾱ".
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy

from .._errors import PPCVerifyError
from ..expressions import TREE_NODES, T

__all__ = ["EVALUATOR_NODES", "T", "Undefined", "UnsupportedExpression", "as_expr", "piecewise_regions", "rational_of"]

EVALUATOR_NODES: tuple[type[sympy.Basic], ...] = (*TREE_NODES, sympy.Abs)
"""The node types both evaluators must handle: a parsed expression's (`TREE_NODES`) and Abs,
which derivatives and simplification bring in."""


def as_expr(value: object) -> sympy.Expr:
    """A sympy object as it is, or an exact number converted; never a string (untrusted text
    goes through ``parse_expression``, which never hands it to sympy's parser)."""
    if isinstance(value, sympy.Basic):
        return value
    if isinstance(value, bool) or not isinstance(value, int | Fraction | float):
        raise TypeError(f"expected a sympy expression or a number, not {type(value).__name__}")
    if isinstance(value, float):
        return sympy.Float(value)
    q = Fraction(value)
    return sympy.Rational(q.numerator, q.denominator)


class Undefined(ArithmeticError):
    """No finite enclosure exists or could be computed here (domain violation or overflow)."""


class UnsupportedExpression(PPCVerifyError, ValueError):
    """The expression contains a node the rigorous evaluators do not know."""


def rational_of(e: sympy.Expr) -> Fraction | None:
    """The exact value of a sympy Rational, None for anything else."""
    if isinstance(e, sympy.Rational):
        return Fraction(int(e.p), int(e.q))
    return None


# --------------------------------------------------------------------------- Piecewise regions


@dataclass(frozen=True)
class _Region:
    """Closure [a, b] of one connected part of a branch's region (b = None: +inf)."""

    a: sympy.Expr
    b: sympy.Expr | None


def piecewise_regions(
    pw: sympy.Piecewise, t: sympy.Symbol = T
) -> list[tuple[sympy.Expr, list[_Region]]]:
    """For each branch: where in [0, inf) it applies (first true condition wins)."""
    dom = sympy.Interval(0, sympy.oo)
    covered: sympy.Set = sympy.S.EmptySet
    out: list[tuple[sympy.Expr, list[_Region]]] = []
    for e, c in pw.args:
        if c is sympy.true:
            s: sympy.Set = dom
        elif c is sympy.false:
            continue
        else:
            if c.free_symbols - {t}:
                raise UnsupportedExpression(f"Piecewise condition {c} is not a condition on t")
            try:
                s = c.as_set()
            except Exception as exc:  # sympy raises several types here
                raise UnsupportedExpression(f"unsupported Piecewise condition {c}") from exc
        s = sympy.Complement(s.intersect(dom), covered)
        covered = sympy.Union(covered, s)
        comps = s.args if isinstance(s, sympy.Union) else (s,)
        regions: list[_Region] = []
        for comp in comps:
            if comp is sympy.S.EmptySet:
                continue
            if isinstance(comp, sympy.Interval):
                b = None if comp.end is sympy.oo else comp.end
                regions.append(_Region(comp.start, b))
            elif isinstance(comp, sympy.FiniteSet):
                regions.extend(_Region(p, p) for p in comp.args)
            else:
                raise UnsupportedExpression(f"unsupported Piecewise region {comp}")
        if regions:
            out.append((e, regions))
    return out

