"""Rigorous sup / inf over t ≥ 0 of an expression in t, and where it is ≤ 0.

The second use of the bounds engine (the first is ᾱ, in ``_entry_points``): funnel compatibility
needs ``inf_t (ρ_z(t) + ρ̇_y(t)) > 0`` decided rigorously (see docs/theory.md, "Funnel
compatibility" and "Computing ᾱ"). The same routes serve both:

* **exact** for (piecewise) rational functions: critical points are real roots isolated with
  python-flint, the limit at infinity from the degrees (``_flint_exact``);
* **branch-and-bound** with arb balls on ``[0, T]`` and a proven tail (sign arguments,
  ``_tail``) for everything else (``_pieces.ObjectiveAnalysis``: the engine with this function
  as objective).

An answer is an enclosure ``lower <= extremum <= upper`` with rational ends; when nothing can be
proven the result carries a ``problem`` and no number. Never raises for a hard expression.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Literal

from .._budget import SYMBOLIC_BUDGET_SECONDS, Deadline, time_limit
from .._errors import BudgetExceeded, InputError
from ._outcomes import Failure, Outcome

if TYPE_CHECKING:
    import sympy
    from flint import arb

__all__ = ["Extremum", "extremum", "f1_infimum", "nonpositive_set"]

Kind = Literal["sup", "inf"]


@dataclass(frozen=True)
class Extremum:
    """``sup`` or ``inf`` over t ≥ 0 of a function: certified ``lower <= value <= upper``.

    ``problem`` set: nothing was proven (``lower``/``upper`` are None). ``upper``/``lower`` may be
    ``±inf`` (as floats) when the function is unbounded in that direction.
    """

    kind: Kind
    lower: Fraction | float | None
    upper: Fraction | float | None
    method: str
    at: float | str | None = None
    problem: str | None = None
    _decide: Callable[[Fraction], int | None] | None = field(default=None, repr=False, compare=False)

    @property
    def valid(self) -> bool:
        return self.problem is None and self.lower is not None and self.upper is not None

    def compare(self, q: Fraction | int | str) -> int | None:
        """Rigorous sign of ``extremum − q`` (−1, 0, +1), None when undecided."""
        q = Fraction(q)
        if not self.valid:
            return None
        assert self.lower is not None and self.upper is not None
        if self.lower == self.upper:
            return (self.lower > q) - (self.lower < q)
        if self.lower > q:
            return 1
        if self.upper < q:
            return -1
        return None if self._decide is None else self._decide(q)

    def sign(self) -> int | None:
        """Rigorous sign of the extremum (for F1: +1 means inf > 0, compatible)."""
        return self.compare(0)


def _negated(e: Extremum) -> Extremum:
    """inf f = −sup(−f)."""
    def neg(x: Fraction | float | None) -> Fraction | float | None:
        return None if x is None else -x

    decide = e._decide
    return Extremum(
        "inf" if e.kind == "sup" else "sup", neg(e.upper), neg(e.lower), e.method, e.at,
        e.problem,
        None if decide is None else (lambda q: _neg(decide(-q))),
    )


def _neg(s: int | None) -> int | None:
    return None if s is None else -s


def extremum(
    expr: sympy.Expr | str, *, kind: Kind = "sup", budget_seconds: float = SYMBOLIC_BUDGET_SECONDS
) -> Extremum:
    """``sup`` (or ``inf``) over ``t >= 0`` of an expression.

    See docs/api.md, "pv.extremum: sup or inf of an expression over t ≥ 0".

    Parameters
    ----------
    expr
        A sympy expression in ``t``, or a string (parsed safely).
    kind
        ``"sup"`` or ``"inf"``.
    budget_seconds
        Time budget of the whole computation.

    Returns
    -------
    Extremum
        A certified enclosure ``lower <= value <= upper`` (``±inf`` when unbounded), or
        ``problem`` set; a hard expression is an outcome, not an exception.

    Raises
    ------
    ValueError
        ``kind`` is neither ``"sup"`` nor ``"inf"``.
    """
    if kind not in ("sup", "inf"):
        raise ValueError(f"kind must be 'sup' or 'inf', not {kind!r}")
    from ._pieces import prepare_expr

    if isinstance(expr, str):
        from ..expressions import parse_expression

        expr = parse_expression(expr)
    e = prepare_expr(expr)
    if kind == "inf":
        return _negated(extremum(-e, kind="sup", budget_seconds=budget_seconds))
    deadline = Deadline(budget_seconds)
    try:
        with time_limit(budget_seconds + 0.5, "extremum"):
            return _sup(e, deadline)
    except BudgetExceeded as exc:
        return _failed(f"could not be proven within the time budget of {budget_seconds:g} s ({exc})")
    except InputError:
        raise
    except (RecursionError, MemoryError, ArithmeticError, ValueError, TypeError, KeyError) as exc:
        return _failed(f"could not analyse the function ({type(exc).__name__}: {str(exc)[:200]})")


def f1_infimum(
    rho_y: sympy.Expr | str, rho_z: sympy.Expr | str, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS
) -> Extremum:
    """``inf_{t >= 0} (ρ_z(t) + ρ̇_y(t))`` (docs/theory.md, "Funnel compatibility (beyond
    the paper)").

    Parameters
    ----------
    rho_y, rho_z
        The two performance functions (sympy expressions in ``t`` or strings, parsed safely).
    budget_seconds
        Time budget of the whole computation.

    Returns
    -------
    Extremum
        Funnel compatibility holds when its ``sign()`` is +1.
    """
    import sympy

    from ..expressions import parse_expression
    from ._expression_nodes import T
    from ._pieces import prepare_expr

    y = prepare_expr(parse_expression(rho_y) if isinstance(rho_y, str) else rho_y)
    z = prepare_expr(parse_expression(rho_z) if isinstance(rho_z, str) else rho_z)
    return extremum(z + sympy.diff(y, T), kind="inf", budget_seconds=budget_seconds)


def _failed(problem: str, method: str = "not proven") -> Extremum:
    return Extremum("sup", None, None, method, problem=problem)


def _sup(e: sympy.Expr, deadline: Deadline) -> Extremum:
    from ._branch_and_bound import numeric
    from ._expression_nodes import UnsupportedExpression
    from ._pieces import ObjectiveAnalysis

    an = ObjectiveAnalysis(e, deadline)
    try:
        problem = an.prepare()
    except UnsupportedExpression as exc:
        return _failed(f"unsupported expression: {exc}")
    if problem is not None:
        return _failed(problem.render(rho="the function"))
    if an.points:
        return _failed("isolated Piecewise points are not supported here")
    exact = _rational_sup(an)
    if exact is not None:
        return exact
    try:
        an.detect_period()
        num = numeric(an)
    except UnsupportedExpression as exc:
        return _failed(f"unsupported expression: {exc}")
    if isinstance(num, Failure):
        if num.outcome is Outcome.unbounded_above:
            return Extremum("sup", float("inf"), float("inf"), "tail: unbounded above", "inf")
        return _failed(num.render(alpha="the function"))
    return Extremum("sup", num.lower, num.upper, num.how.render("f"), num.argmax)


def _rational_sup(an: Any) -> Extremum | None:
    from ._exact_routes import sympy_rational_pieces
    from ._flint_exact import Unbounded, Undecided, analyse_rational

    pieces = sympy_rational_pieces(an)
    if pieces is None:
        return None
    method = "exact (rational function: real roots of f' isolated with flint)"
    try:
        res = analyse_rational(pieces, objective=True)
    except Undecided:
        return None
    except Unbounded:
        return Extremum("sup", float("inf"), float("inf"), method + ": f -> +oo", "inf")
    if res.problem is not None:
        return _failed(res.problem, method)
    return Extremum("sup", res.lower, res.upper, method, res.argmax, _decide=res.compare)


def nonpositive_set(
    expr: sympy.Expr | str, *, upto: Fraction | int = 64, max_boxes: int = 4096
) -> list[tuple[Fraction, Fraction | None]]:
    """Intervals covering ``{t >= 0 : f(t) <= 0}`` (outward: a point outside them has f > 0).

    ``[0, upto]`` is bisected with arb balls; boxes where f is not proven > 0 are kept (merged);
    ``[upto, ∞)`` is included (end None) unless f > 0 there is proven by the tail arguments.

    Parameters
    ----------
    expr
        A sympy expression in ``t``, or a string (parsed safely).
    upto
        End of the bisected interval.
    max_boxes
        Bound on the number of boxes kept.

    Returns
    -------
    list of (Fraction, Fraction or None)
        Disjoint, sorted intervals; ``[(0, None)]`` when f cannot be prepared.
    """
    from ._flint_exact import fraction_to_arb
    from ._pieces import ObjectiveAnalysis, prepare_expr
    from ._tail import tail_sign

    if isinstance(expr, str):
        from ..expressions import parse_expression

        expr = parse_expression(expr)
    e = prepare_expr(expr)
    an = ObjectiveAnalysis(e, Deadline(SYMBOLIC_BUDGET_SECONDS))
    problem = an.prepare()
    if problem is not None:
        return [(Fraction(0), None)]
    upto_q = Fraction(upto)
    kept: list[tuple[Fraction, Fraction]] = []
    stack = [(Fraction(0), upto_q)]
    while stack:
        a, b = stack.pop()
        sign = _sign_on(an, a, b, fraction_to_arb)
        if sign == 1:
            continue
        if sign == -1 or len(kept) + len(stack) > max_boxes or b - a < Fraction(1, 2**20):
            kept.append((a, b))
            continue
        m = (a + b) / 2
        stack += [(m, b), (a, m)]
    tail_ok = tail_sign(an, "f", an.pieces[-1].rho, upto_q) == 1 and not _zero_at(an, upto_q)
    out: list[tuple[Fraction, Fraction | None]] = []
    for a, b in sorted(kept):
        if out and out[-1][1] == a:
            out[-1] = (out[-1][0], b)
        else:
            out.append((a, b))
    if not tail_ok:
        if out and out[-1][1] == upto_q:
            out[-1] = (out[-1][0], None)
        else:
            out.append((upto_q, None))
    return out


def _sign_on(an: Any, a: Fraction, b: Fraction, to_arb: Callable[[Fraction], arb]) -> int | None:
    """+1: f > 0 on [a, b]; -1: f <= 0 on all of it; None: undecided (rigorous)."""
    from ._arb_eval import interval_ball
    from ._expression_nodes import Undefined

    signs = set()
    for p in an.pieces:
        lo = p.lo
        hi = p.hi
        box_lo, box_hi = to_arb(a), to_arb(b)
        if hi is not None and box_lo > hi:
            continue
        if box_hi < lo:
            continue
        lo_b = box_lo if box_lo > lo else lo
        hi_b = box_hi if hi is None or box_hi < hi else hi
        try:
            v = p.f0(interval_ball(lo_b.lower(), hi_b.upper()))
        except Undefined:
            return None
        signs.add(1 if v > 0 else -1 if v <= 0 else None)
    return signs.pop() if len(signs) == 1 else None


def _zero_at(an: Any, t0: Fraction) -> bool:
    from ._expression_nodes import Undefined
    from ._flint_exact import fraction_to_arb

    try:
        return not an.pieces[-1].f0(fraction_to_arb(t0)) > 0
    except Undefined:
        return True
