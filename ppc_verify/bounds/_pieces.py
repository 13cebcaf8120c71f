"""The shared state of the rigorous sup engine: one expression ρ(t) split into pieces.

`Analysis` holds what every route of the engine reads and writes (see docs/theory.md,
"Computing ᾱ"): the pieces of ρ with their derivatives compiled to arb balls, the isolated
Piecewise points, a verified period, the caches of the tail arguments, the deadline. The routes
are functions over it: ``_validity`` (is ρ a usable performance function), ``_tail`` (what α does
on ``[T, ∞)``), ``_branch_and_bound`` (the interval maximization on ``[0, T]``) and ``_symbolic``
(sympy's exact candidate and its proof); ``_route_order`` runs them in order.

The objective is α = −ρ'/ρ; a subclass may maximize another function of the pieces by overriding
``piece_class``, `Analysis.alpha_expr`, `Analysis.slope_numerator` and
`Analysis.nonpositive_witness` (see ``_extremum``).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any, ClassVar

import sympy
from flint import arb

from .._budget import Deadline, time_limit
from .._errors import BudgetExceeded, InputError
from ._arb_eval import ArbFunction, const_arb
from ._expression_nodes import T, Undefined, UnsupportedExpression, as_expr, piecewise_regions
from ._flint_exact import arb_to_fraction, working_precision
from ._outcomes import Failure, Outcome, failure

if TYPE_CHECKING:
    from ._tail import Tail

__all__ = ["PREC", "Analysis", "ObjectiveAnalysis", "ObjectivePiece", "Piece", "prepare_expr"]

PREC = 96  # working precision (bits) of the balls
TAIL_DOUBLINGS = 12  # tail thresholds c, c + 1, c + 2, ..., c + 2**12


def num_text(x: Any) -> str:
    """A number as it appears in a message: 6 significant digits, else its text."""
    try:
        return f"{float(x):.6g}"
    except (TypeError, ValueError, OverflowError):
        return str(x)


def frac_of(x: arb) -> Fraction:
    """The exact lower end of a ball (the ball itself when it is a point)."""
    return arb_to_fraction(x if x.is_exact() else x.lower())


def float_or(c: Any) -> float | str:
    """A point as a float for ``argmax``, its text when it has no float value."""
    try:
        return float(c)
    except (TypeError, ValueError):
        return str(c)


@dataclass
class Piece:
    """ρ on [a, b] (b None: +inf) as one expression, with its first two derivatives."""

    rho: sympy.Expr
    a: sympy.Expr
    b: sympy.Expr | None
    d1: sympy.Expr = None
    d2: sympy.Expr = None
    f0: ArbFunction = None  # type: ignore[assignment]
    f1: ArbFunction = None  # type: ignore[assignment]
    f2: ArbFunction = None  # type: ignore[assignment]
    lo: arb = None  # type: ignore[assignment]  # exact point <= a
    hi: arb | None = None  # exact point >= b
    lo_in: arb = None  # type: ignore[assignment]  # exact point >= a (= lo when a is dyadic)
    hi_in: arb | None = None  # exact point <= b

    def inside(self, x: arb) -> bool:
        """Whether the exact point x is certainly in [a, b] (a valid witness of α)."""
        return bool(x >= self.lo_in) and (self.hi_in is None or bool(x <= self.hi_in))

    def alpha(self, x: arb) -> arb:
        """Enclosure of the objective α on the ball x."""
        r0 = self.f0(x)
        if not r0 > 0:
            raise Undefined("rho may be <= 0 here")
        return -self.f1(x) / r0

    def alpha_and_slope(self, x: arb) -> tuple[arb, arb]:
        """Enclosures of α and α' = (ρ'/ρ)² − ρ''/ρ on the ball x."""
        r0 = self.f0(x)
        if not r0 > 0:
            raise Undefined("rho may be <= 0 here")
        q = self.f1(x) / r0
        return -q, q * q - self.f2(x) / r0


class Analysis:
    """Everything about one expression ρ(t); the steps raise `BudgetExceeded` when out of time."""

    piece_class: ClassVar[type[Piece]] = Piece
    proves_interior_max: ClassVar[bool] = True  # the concavity test is written for α''

    def __init__(self, expr: sympy.Expr, deadline: Deadline) -> None:
        self.sp = sympy
        self.t = T
        self.deadline = deadline
        self.expr = expr
        self.pieces: list[Piece] = []
        self.points: list[tuple[sympy.Expr, sympy.Expr]] = []  # isolated Piecewise points
        self.periodic: sympy.Expr | None = None
        self.forms: dict[str, list[sympy.Expr]] = {}  # rewritings, by key (see _tail)
        self.limits: dict[str, sympy.Expr | None] = {}
        self.terms: dict[Any, Any] = {}  # exponential-polynomial terms of the sign forms
        self.ratios: dict[str, list[tuple[sympy.Expr, sympy.Expr]]] = {}  # (numerator, denominator)
        self.lb_hint: arb | None = None
        self.truncated = False  # some sympy step was cut short by its share of the budget
        self.regions: list[tuple[int, arb, arb]] | None = None  # of the last numeric run
        self.tail: Tail | None = None

    # -- the objective (overridden by ``_extremum``) -------------------------------------------

    def alpha_expr(self, p: Piece) -> sympy.Expr:
        """The objective on piece p as an expression: α = −ρ'/ρ."""
        return -p.d1 / p.rho

    def slope_numerator(self, p: Piece) -> sympy.Expr:
        """N = ρ'² − ρρ'': α' = N/ρ², same sign where ρ > 0."""
        return p.d1**2 - p.rho * p.d2

    def nonpositive_witness(self, p: Piece) -> tuple[str, sympy.Expr, int]:
        """``(key, g, sign)``: ``g`` of this sign on a tail proves the objective ``<= 0`` there.

        For α = −ρ'/ρ (with ρ > 0 proven): ``ρ' >= 0``. A subclass with another objective must
        override it (an argument about α is no proof about its own objective).
        """
        return "rho'", p.d1, 1

    # -- small utilities ----------------------------------------------------------------

    def sub_limit(self, fraction: float, what: str) -> Any:
        """A `time_limit` for one sympy call: a fraction of what is left."""
        return time_limit(max(0.05, self.deadline.remaining() * fraction), what)

    def check(self, what: str) -> None:
        """Raise `BudgetExceeded` when the deadline has passed."""
        self.deadline.check(what)

    def subs_exact(self, e: sympy.Expr, c: sympy.Expr) -> sympy.Expr:
        """e at t = c, exactly."""
        return e.subs(self.t, c)

    def budget_note(self) -> str:
        """The note a failure carries when some sympy step ran out of its share of time."""
        if not self.truncated:
            return ""
        return "; some symbolic steps ran out of their share of the time budget (try a larger one)"

    def tail_thresholds(self) -> list[Fraction]:
        """The candidate starts T of the tail: the last piece's start, then doublings."""
        c = arb_to_fraction(self.pieces[-1].lo)
        c = max(c, Fraction(0))
        return [c] + [c + 2**j for j in range(TAIL_DOUBLINGS + 1)]

    # -- preparation --------------------------------------------------------------------

    def prepare(self) -> Failure | None:
        """Split into pieces, differentiate, compile. Returns a problem or None."""
        sp = self.sp
        e = self.expr
        if e.has(sp.Abs, sp.sign, sp.Heaviside, sp.floor, sp.ceiling, sp.Min, sp.Max):
            return failure(Outcome.non_smooth)
        if e.has(sp.Piecewise):
            e = sp.piecewise_fold(e)
        if isinstance(e, sp.Piecewise):
            try:
                regions = piecewise_regions(e, self.t)
            except UnsupportedExpression as exc:
                return failure(Outcome.unsupported_piecewise, error=exc)
            items = [(ex, r.a, r.b) for ex, rs in regions for r in rs]
        else:
            items = [(e, sp.Integer(0), None)]
        for ex, _a, _b in items:
            if ex.has(sp.Piecewise):
                return failure(Outcome.nested_piecewise)
        problem = self._split(items)
        if problem is not None:
            return problem
        with self.sub_limit(0.3, "differentiation"):
            for p in self.pieces:
                p.d1 = sp.diff(p.rho, self.t)
                p.d2 = sp.diff(p.d1, self.t)
        with working_precision(PREC):
            for p in self.pieces:
                p.f0, p.f1, p.f2 = ArbFunction(p.rho), ArbFunction(p.d1), ArbFunction(p.d2)
                self.set_bounds(p)
        return None

    def _split(self, items: list[tuple[Any, Any, Any]]) -> Failure | None:
        """Order the regions into pieces and isolated points; a problem when they leave a gap."""

        def start_key(item: tuple[Any, Any, Any]) -> tuple[float, int]:
            # Regions are disjoint: ordering by start (float only to sort, ties: points first).
            return (float(item[1]), 0 if item[2] is not None and item[2] == item[1] else 1)

        items.sort(key=start_key)
        pos: sympy.Expr | None = self.sp.Integer(0)
        for ex, a, b in items:
            if pos is None:
                return failure(Outcome.overlapping_regions)
            if a != pos:
                return failure(Outcome.undefined_between, start=pos, end=a)
            if b is not None and b == a:
                self.points.append((ex, a))
                continue
            self.pieces.append(self.piece_class(ex, a, b))
            pos = b
        if pos is not None:
            return failure(Outcome.undefined_beyond, start=pos)
        return None

    def set_bounds(self, p: Piece) -> None:
        """The exact arb points around the ends of piece p (outside and inside)."""
        a = const_arb(p.a)
        p.lo, p.lo_in = (a, a) if a.is_exact() else (a.lower(), a.upper())
        if p.b is None:
            p.hi = p.hi_in = None
        else:
            b = const_arb(p.b)
            p.hi, p.hi_in = (b, b) if b.is_exact() else (b.upper(), b.lower())

    def detect_period(self) -> None:
        """Single-piece trigonometric ρ: sup over one period suffices (period verified)."""
        sp = self.sp
        if len(self.pieces) != 1:
            return
        rho = self.pieces[0].rho
        if not rho.has(sp.sin, sp.cos, sp.tan):
            return
        # sympy's answer is only a candidate: rho(t + P) - rho(t) == 0 is checked below
        try:
            with self.sub_limit(0.25, "periodicity"):
                period = sp.periodicity(rho, self.t)
                if period is None or not (period.is_number and period.is_positive):
                    return
                if sp.simplify(rho.subs(self.t, self.t + period) - rho) != 0:
                    return
        except BudgetExceeded:
            self.check("periodicity")
            return
        except Exception:  # periodicity raises on some inputs
            return
        p = self.pieces[0]
        p.b = period
        with working_precision(PREC):
            self.set_bounds(p)
        self.periodic = period


# ------------------------------------------------------- another objective: f itself, not −ρ'/ρ
# Used by ``_extremum`` (funnel compatibility): the pieces hold f in ``rho`` and f' in ``d1``;
# the branch-and-bound and the tail proofs run unchanged on it.


class ObjectivePiece(Piece):
    """A piece whose objective is the expression itself (``rho`` holds f, ``d1`` f')."""

    def alpha(self, x: arb) -> arb:
        """Enclosure of f on the ball x."""
        return self.f0(x)

    def alpha_and_slope(self, x: arb) -> tuple[arb, arb]:
        """Enclosures of f and f' on the ball x."""
        return self.f0(x), self.f1(x)


class ObjectiveAnalysis(Analysis):
    """Branch-and-bound and tail proofs with f itself as the objective."""

    piece_class = ObjectivePiece
    proves_interior_max = False  # its test is written for alpha'' (the enclosure stays the proof)

    def alpha_expr(self, p: Piece) -> sympy.Expr:
        """The objective is f itself."""
        return p.rho

    def slope_numerator(self, p: Piece) -> sympy.Expr:
        """f' (its sign is the slope's)."""
        return p.d1

    def nonpositive_witness(self, p: Piece) -> tuple[str, sympy.Expr, int]:
        """``f <= 0`` itself (``f' >= 0`` says f increases, not that it is bounded)."""
        return "f", p.rho, -1


def prepare_expr(expr: Any) -> sympy.Expr:
    """The expression as sympy (never parsing a string), Floats to the decimals they print as,
    the time symbol unified."""
    e = as_expr(expr)
    floats = e.atoms(sympy.Float)
    if floats:
        e = e.xreplace({f: sympy.Rational(str(f)) for f in floats})
    others = e.free_symbols - {T}
    rename = {s: T for s in others if s.name == "t"}
    if rename:
        e = e.xreplace(rename)
        others = e.free_symbols - {T}
    if others:
        names = ", ".join(sorted(str(s) for s in others))
        raise InputError(f"the expression may only depend on t (found {names})", "expr")
    return e
