"""ᾱ = sup_{t ≥ 0} α(t), α(t) = −ρ'(t)/ρ(t): exact where possible, rigorously enclosed otherwise.

Routes, one contract (`AlphaBar`, in ``_alpha_bar``), tried in this order (see docs/theory.md,
"Computing ᾱ"):

* **closed form** — the exponential family, also read from an expression's text, exact rational
  arithmetic, no sympy (``_alpha_bar``, ``_closed_forms``);
* **exact rational** — (piecewise) rational ρ: real roots isolated with python-flint, no tail
  (``_alpha_exact``, ``_rational_alpha``);
* **numeric** — branch-and-bound with arb balls on ``[0, T]`` (natural interval extension
  intersected with the mean-value form, monotone boxes evaluated at their maximizing end) plus a
  proof for the tail ``t ≥ T`` by sign arguments (``_tail_sign``) and half-infinite interval
  arithmetic;
* **symbolic** — sympy's critical points and limit, for an exact form of the value; accepted only
  when the numeric route proves it (an unproven candidate is never returned as a bound).

Validity of ρ (defined, C¹ at Piecewise breaks, ``ρ > 0``, ``inf ρ > 0``) is always proven
rigorously, whatever the route; a failure is an outcome (``problem``), never a guess.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Literal

from .._budget import Deadline, time_limit
from .._errors import BudgetExceeded, InputError
from ._alpha_bar import CLOSED_FORM as CLOSED_FORM
from ._alpha_bar import CLOSED_FORM_TEXT as CLOSED_FORM_TEXT
from ._alpha_bar import REL_TOL as REL_TOL
from ._alpha_bar import AlphaBar as AlphaBar
from ._alpha_bar import _invalid, _rational_bar, _short_above, _short_below
from ._alpha_bar import alpha_bar_exponential as alpha_bar_exponential
from ._alpha_bar import combine_max as combine_max
from ._alpha_bar import format_fraction as format_fraction

if TYPE_CHECKING:
    import sympy
    from flint import arb

    from ._arb_eval import ArbFunction

__all__ = [
    "AlphaBar",
    "alpha_bar",
    "alpha_bar_exponential",
    "alpha_bar_expression",
    "combine_max",
]

Route = Literal["auto", "symbolic", "numeric"]

ABS_TOL = 1e-13  # ... or <= ABS_TOL near 0
PREC = 96  # working precision (bits) of the balls
SYMBOLIC_SHARE = 1.0  # seconds for sympy once the numeric route has an enclosure
PERIODIC_SYMBOLIC_SHARE = 3.0  # ... for a periodic rho (sympy is the only exact route there)
TAIL_DOUBLINGS = 12  # tail thresholds c, c + 1, c + 2, ..., c + 2**12


def _num(x: Any) -> str:
    try:
        return f"{float(x):.6g}"
    except (TypeError, ValueError, OverflowError):
        return str(x)


class _Unsupported(Exception):
    """Internal: this route cannot handle the expression (the message says why)."""


@dataclass
class _Piece:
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
        from ._expression_nodes import Undefined

        r0 = self.f0(x)
        if not r0 > 0:
            raise Undefined("rho may be <= 0 here")
        return -self.f1(x) / r0

    def alpha_and_slope(self, x: arb) -> tuple[arb, arb]:
        """Enclosures of α and α' = (ρ'/ρ)² − ρ''/ρ on the ball x."""
        from ._expression_nodes import Undefined

        r0 = self.f0(x)
        if not r0 > 0:
            raise Undefined("rho may be <= 0 here")
        q = self.f1(x) / r0
        return -q, q * q - self.f2(x) / r0


@dataclass(order=True)
class _Box:
    key: Fraction | float  # minus the exact upper bound (-inf: no bound yet), so the heap is exact
    seq: int
    lo: arb = field(compare=False)
    hi: arb = field(compare=False)
    upper: arb | None = field(compare=False)  # None: no information yet
    leaf: arb | None = field(compare=False, default=None)  # monotone: max at this point
    piece: int = field(compare=False, default=0)


@dataclass
class _Tail:
    t0: Fraction  # the bounded search covers the last piece up to t0
    how: str
    limit: sympy.Expr | None = None  # sup over t >= t0 equals this limit (increasing case)
    kind: str = "dominated"  # "decreasing" (alpha' <= 0), "increasing" (alpha' >= 0), "dominated"


@dataclass
class _Numeric:
    upper: Fraction
    lower: Fraction
    argmax: float | str | None
    exact: sympy.Expr | None
    method: str


# --------------------------------------------------------------------------- expression analysis


class _Analysis:
    """Everything about one expression ρ(t); the steps raise `BudgetExceeded` when out of time.

    The objective is α = −ρ'/ρ; a subclass may maximize another function of the pieces by
    overriding ``piece_class``, `alpha_expr`, `slope_numerator` (see ``_extremum``).
    """

    piece_class: type[_Piece] = _Piece

    def __init__(self, expr: sympy.Expr, deadline: Deadline) -> None:
        import sympy

        from ._expression_nodes import T

        self.sp = sympy
        self.t = T
        self.deadline = deadline
        self.expr = expr
        self.pieces: list[_Piece] = []
        self.points: list[tuple[sympy.Expr, sympy.Expr]] = []  # isolated Piecewise points
        self.periodic: sympy.Expr | None = None
        self._forms: dict[str, list[sympy.Expr]] = {}
        self._limits: dict[str, sympy.Expr | None] = {}
        self._terms: dict[Any, Any] = {}  # exponential-polynomial terms of the sign forms
        self._ratios: dict[str, list[tuple[sympy.Expr, sympy.Expr]]] = {}  # (numerator, denominator)
        self.lb_hint: arb | None = None
        self.truncated = False  # some sympy step was cut short by its share of the budget
        self.regions: list[tuple[int, arb, arb]] | None = None  # of the last numeric run
        self.tail: _Tail | None = None

    # -- small utilities ----------------------------------------------------------------

    def sub_limit(self, fraction: float, what: str) -> Any:
        """A `time_limit` for one sympy call: a fraction of what is left."""
        return time_limit(max(0.05, self.deadline.remaining() * fraction), what)

    def check(self, what: str) -> None:
        self.deadline.check(what)

    def subs_exact(self, e: sympy.Expr, c: sympy.Expr) -> sympy.Expr:
        return e.subs(self.t, c)

    # -- preparation --------------------------------------------------------------------

    def prepare(self) -> str | None:
        """Split into pieces, differentiate, compile. Returns a problem or None."""
        sp = self.sp
        from ._arb_eval import ArbFunction
        from ._balls import working_precision
        from ._expression_nodes import UnsupportedExpression, piecewise_regions

        e = self.expr
        if e.has(sp.Abs, sp.sign, sp.Heaviside, sp.floor, sp.ceiling, sp.Min, sp.Max):
            return (
                "rho contains a non-smooth function (Abs, sign, min/max, ...; sqrt(x**2) becomes "
                "Abs(x)): cannot prove that rho is C^1; write the pieces with Piecewise"
            )
        if e.has(sp.Piecewise):
            e = sp.piecewise_fold(e)
        if isinstance(e, sp.Piecewise):
            try:
                regions = piecewise_regions(e, self.t)
            except UnsupportedExpression as exc:
                return f"unsupported Piecewise: {exc}"
            items = [(ex, r.a, r.b) for ex, rs in regions for r in rs]
        else:
            items = [(e, sp.Integer(0), None)]
        for ex, _a, _b in items:
            if ex.has(sp.Piecewise):
                return "nested Piecewise that could not be flattened"

        def start_key(item: tuple[Any, Any, Any]) -> tuple[float, int]:
            # Regions are disjoint: ordering by start (float only to sort, ties: points first).
            return (float(item[1]), 0 if item[2] is not None and item[2] == item[1] else 1)

        items.sort(key=start_key)
        pos: sympy.Expr | None = sp.Integer(0)
        for ex, a, b in items:
            if pos is None:
                return "rho has overlapping Piecewise regions"
            if a != pos:
                return f"rho is not defined for t in [{pos}, {a}) (no Piecewise branch applies)"
            if b is not None and b == a:
                self.points.append((ex, a))
                continue
            self.pieces.append(self.piece_class(ex, a, b))
            pos = b
        if pos is not None:
            return f"rho is not defined for t >= {pos} (no Piecewise branch applies)"
        with self.sub_limit(0.3, "differentiation"):
            for p in self.pieces:
                p.d1 = sp.diff(p.rho, self.t)
                p.d2 = sp.diff(p.d1, self.t)
        with working_precision(PREC):
            for p in self.pieces:
                p.f0, p.f1, p.f2 = ArbFunction(p.rho), ArbFunction(p.d1), ArbFunction(p.d2)
                self.set_bounds(p)
        return None

    def set_bounds(self, p: _Piece) -> None:
        from ._arb_eval import const_arb

        a = const_arb(p.a)
        p.lo, p.lo_in = (a, a) if a.is_exact() else (a.lower(), a.upper())
        if p.b is None:
            p.hi = p.hi_in = None
        else:
            b = const_arb(p.b)
            p.hi, p.hi_in = (b, b) if b.is_exact() else (b.upper(), b.lower())

    # -- C^1 at the breaks ------------------------------------------------------------------

    def check_c1(self) -> str | None:
        from ._arb_eval import sign_of_constant

        def jump(left: sympy.Expr, right: sympy.Expr, c: sympy.Expr) -> int | None:
            lv, rv = self.subs_exact(left, c), self.subs_exact(right, c)
            if lv.has(self.sp.zoo, self.sp.nan, self.sp.oo, -self.sp.oo) or rv.has(
                self.sp.zoo, self.sp.nan, self.sp.oo, -self.sp.oo
            ):
                return None
            return sign_of_constant(lv - rv, exact_seconds=min(2.0, self.deadline.remaining()))

        for left, right in itertools.pairwise(self.pieces):
            c = right.a
            self.check(f"C^1 check at t = {c}")
            s = jump(left.rho, right.rho, c)
            if s is None:
                return f"could not prove rho is C^1 at t = {c} (continuity of rho undecided)"
            if s != 0:
                return (
                    f"rho is not continuous at t = {c} (rho jumps from "
                    f"{_num(left.rho.subs(self.t, c))} to {_num(right.rho.subs(self.t, c))})"
                )
            s = jump(left.d1, right.d1, c)
            if s is None:
                return f"could not prove rho is C^1 at t = {c} (continuity of rho' undecided)"
            if s != 0:
                return (
                    f"rho is not C^1 at t = {c} (rho' jumps from "
                    f"{_num(left.d1.subs(self.t, c))} to {_num(right.d1.subs(self.t, c))})"
                )
        for ex, c in self.points:
            for p in self.pieces:
                if p.a == c or (p.b is not None and p.b == c):
                    s = jump(ex, p.rho, c)
                    if s != 0:
                        return f"could not prove rho is continuous at t = {c} (isolated branch)"
        return None

    # -- validity: rho > 0 and inf rho > 0 ----------------------------------------------

    def point_problem(self, p: _Piece, x: arb) -> str | None:
        """A definite problem at the exact point x (value <= 0 or undefined), else None."""
        from ._balls import arb_to_fraction
        from ._expression_nodes import Undefined

        tx = arb_to_fraction(x)
        try:
            v = p.f0(x)
        except Undefined:
            exact = self.subs_exact(p.rho, self.sp.Rational(tx.numerator, tx.denominator))
            return f"rho is not defined (or not finite and real) at t = {_num(tx)}: rho = {exact}"
        if v <= 0:
            return f"rho(t) <= 0 at t = {_num(tx)} (rho = {_num(v.mid())})"
        return None

    def find_nonpositive(self, p: _Piece, upto: Fraction, n: int = 2048) -> str | None:
        """Search sample points of [start of p, upto] for a point where ρ <= 0 (certainly)."""
        from ._balls import arb_to_fraction, fraction_to_arb

        a = arb_to_fraction(p.lo_in)
        for i in range(1, n + 1):
            if i % 64 == 0:
                self.check("searching rho <= 0")
            x = fraction_to_arb(a + (upto - a) * Fraction(i, n) ** 2).mid()
            problem = self.point_problem(p, x) if p.inside(x) else None
            if problem:
                return problem
        return None

    def prove_positive(self, p: _Piece, lo: arb, hi: arb) -> str | None:
        """Prove ρ > 0 on [lo, hi] by bisection; a problem string otherwise."""
        from ._arb_eval import _box
        from ._expression_nodes import Undefined

        for x in (lo, hi):
            problem = self.point_problem(p, x)
            if problem:
                return problem
        stack = [(lo, hi, 0)]
        while stack:
            self.check("proving rho > 0")
            a, b, depth = stack.pop()
            box = _box(a, b)
            m = ((a + b) / 2).mid()
            try:
                if p.f0(box) > 0:
                    continue
                # mean-value form: rho(m) + rho'(box)(box - m)
                if (p.f0(m) + p.f1(box) * (box - m)) > 0:
                    continue
            except Undefined:
                pass
            problem = self.point_problem(p, m)
            if problem:
                return problem
            if depth > 60 or not (a < m < b):
                return f"could not prove rho(t) > 0 near t = {_num(m)}"
            stack.append((m, b, depth + 1))
            stack.append((a, m, depth + 1))
        return None

    def positive_structure(self, x: sympy.Expr) -> bool:
        """Structurally > 0 for t > 0 (deterministic rules, no assumption engine)."""
        sp = self.sp
        if x.is_Number:
            return bool(x > 0)
        if x == self.t:
            return True
        if isinstance(x, sp.exp):
            return x.args[0].is_real is True
        if isinstance(x, sp.Pow):
            return self.positive_structure(x.args[0]) and x.args[1].is_real is True
        if isinstance(x, (sp.Mul, sp.Add)):
            return all(self.positive_structure(a) for a in x.args)
        if isinstance(x, sp.cosh):
            return True
        return x in (sp.pi, sp.E)

    def sign_forms(self, key: str, f: sympy.Expr, *, full: bool = True) -> list[sympy.Expr]:
        """Expressions g with f = g·p, p > 0 for t > 0: sign g = sign f on the tail.

        ``full=False``: only the cheap rewritings (expanded, over a common denominator).
        """
        if not full:
            key = "cheap:" + key
        if key in self._forms:
            return self._forms[key]
        sp = self.sp
        forms = [f]

        def strip(g: sympy.Expr) -> sympy.Expr:
            if isinstance(g, sp.Mul):
                keep = [a for a in g.args if not self.positive_structure(a)]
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
                        if a.has(self.t) and self.positive_structure(a)
                    ]
                )
                if mono != 1:
                    forms.append(sp.expand(sp.powsimp(g / mono)))

        bases = [f]
        try:
            with self.sub_limit(0.3, "tail forms"):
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
                    if den != 1 and self.positive_structure(den):
                        n = sp.expand(num)
                        forms.append(n)
                        expanded.append(n)
                    elif den != 1:
                        # sign f = sign num * sign den: decided per t0 in tail_sign
                        self._ratios.setdefault(key, []).append((sp.expand(num), den))
                for e in expanded if full else ():
                    forms.append(strip(sp.factor_terms(e)))
                for e in expanded if full else ():
                    dominant(e)
        except BudgetExceeded:
            self.check("tail forms")
            self.truncated = True
        unique: list[sympy.Expr] = []
        for g in forms:
            if g not in unique:
                unique.append(g)
        self._forms[key] = unique
        return unique

    def tail_range(self, key: str, f: sympy.Expr, t0: Fraction) -> tuple[Any, Any]:
        """(lower, upper) enclosure of f over [t0, inf): the tightest over rewritings of f."""
        from ._expression_nodes import Undefined, UnsupportedExpression
        from ._ext_interval import ExtInterval, eval_ext

        lo: Any = -math.inf
        hi: Any = math.inf
        for g in self.value_forms(key, f):
            try:
                r: ExtInterval = eval_ext(g, t0)
            except (Undefined, UnsupportedExpression):
                continue
            lo, hi = max(lo, r.lo), min(hi, r.hi)
        return lo, hi

    def value_forms(self, key: str, f: sympy.Expr) -> list[sympy.Expr]:
        """Rewritings of f equal to f (for value enclosures)."""
        vkey = "value:" + key
        if vkey in self._forms:
            return self._forms[vkey]
        sp = self.sp
        forms = [f]
        try:
            with self.sub_limit(0.2, "tail forms"):
                rewrites = [sp.expand(f), sp.cancel(f)]
                if f.is_rational_function(self.t):
                    rewrites.append(sp.apart(f, self.t))
                if f.has(sp.sinh, sp.cosh, sp.tanh):
                    rewrites.append(sp.cancel(sp.expand(f.rewrite(sp.exp))))
                for g in rewrites:
                    if g not in forms:
                        forms.append(g)
        except BudgetExceeded:
            self.check("tail forms")
            self.truncated = True
        except Exception:  # sympy's rewriting may fail on odd input: keep what we have
            pass
        self._forms[vkey] = forms
        return forms

    def tail_sign(self, key: str, f: sympy.Expr, t0: Fraction, *, full: bool = True) -> int | None:
        """+1 if f >= 0 on [t0, inf), -1 if f <= 0 there, else None (rigorous)."""

        from ._tail_sign import leading_term_sign

        forms = self.sign_forms(key, f, full=full)
        for g in forms:
            s = leading_term_sign(g, self.t, t0, self._terms)
            if s is not None:
                return s
        for g in forms:
            s = self.interval_sign(g, t0)
            if s is not None:
                return s
        for num, den in self._ratios.get(key if full else "cheap:" + key, []):
            s = leading_term_sign(num, self.t, t0, self._terms)
            if s is not None:
                d = self.product_sign(den, t0)
                if d is not None:
                    return s * d
        return None

    def interval_sign(self, g: sympy.Expr, t0: Fraction) -> int | None:
        """+1 / −1 when the interval enclosure of g over [t0, ∞) has one sign."""
        from ._expression_nodes import Undefined, UnsupportedExpression
        from ._ext_interval import eval_ext

        try:
            r = eval_ext(g, t0)
        except (Undefined, UnsupportedExpression):
            return None
        return -1 if r.hi <= 0 else 1 if r.lo >= 0 else None

    def product_sign(self, den: sympy.Expr, t0: Fraction) -> int | None:
        """Sign of a product on [t0, ∞) (where it is not 0) from the signs of its factors."""
        from ._tail_sign import leading_term_sign

        sp = self.sp
        sign = 1
        for f in sp.Mul.make_args(den):
            base, power = (f.args[0], f.args[1]) if isinstance(f, sp.Pow) else (f, sp.S.One)
            if isinstance(power, sp.Integer) and int(power) % 2 == 0:
                continue
            if self.positive_structure(base):
                continue
            g = sp.expand(base)
            s = leading_term_sign(g, self.t, t0, self._terms) or self.interval_sign(g, t0)
            if s is None or not isinstance(power, sp.Integer):
                return None
            sign *= s
        return sign

    def limit(self, key: str, f: sympy.Expr) -> sympy.Expr | None:
        """lim_{t→∞} f by sympy (a real number, oo or -oo), or None."""
        if key in self._limits:
            return self._limits[key]
        sp = self.sp
        result: sympy.Expr | None = None
        try:
            with self.sub_limit(0.25, f"limit of {key}"):
                L = sp.limit(f, self.t, sp.oo)
            if L in (sp.oo, -sp.oo):
                result = L
            elif L.is_number and L.is_real is True and L.is_finite is True:
                result = L
        except BudgetExceeded:
            self.check(f"limit of {key}")
            self.truncated = True
        except Exception:  # sympy's limit raises assorted errors on hard input
            result = None
        self._limits[key] = result
        return result

    def tail_thresholds(self) -> list[Fraction]:
        from ._balls import arb_to_fraction

        c = arb_to_fraction(self.pieces[-1].lo)
        c = max(c, Fraction(0))
        return [c] + [c + 2**j for j in range(TAIL_DOUBLINGS + 1)]

    def check_validity(self) -> str | None:
        """ρ defined, > 0 everywhere, inf ρ > 0. Returns a problem or None."""
        from ._arb_eval import sign_of_constant
        from ._balls import fraction_to_arb, working_precision

        sp = self.sp
        rho0 = self.subs_exact(self.pieces[0].rho, sp.Integer(0))
        if rho0.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I) or rho0.is_real is False:
            return f"rho is not defined (or not finite and real) at t = 0: rho(0) = {rho0}"
        d0 = self.subs_exact(self.pieces[0].d1, sp.Integer(0))
        if d0.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I) or d0.is_real is False:
            return f"rho is not C^1 at t = 0: rho'(0) = {d0} (not finite and real)"
        with working_precision(PREC):
            first = self.pieces[0]
            problem = self.point_problem(first, first.lo)
            if problem:
                return problem
            bounded = self.pieces if self.periodic is not None else self.pieces[:-1]
            for p in bounded:
                hi = p.hi if p.hi is not None else fraction_to_arb(Fraction(0))
                problem = self.prove_positive(p, p.lo, hi)
                if problem:
                    return problem
            if self.periodic is not None:
                return None
            last = self.pieces[-1]
            rho_limit: sympy.Expr | None = None
            floor = self.positive_floor(last)
            for full, t0 in [(f, t) for f in (False, True) for t in self.tail_thresholds()]:
                self.check("proving inf rho > 0")
                lo, _hi = self.tail_range("rho", last.rho, t0)
                ok = lo > 0
                if not ok and floor is not None and not full:
                    # rho - c >= 0 on [t0, oo) for a c > 0 (sign argument, no limit needed)
                    ok = self.tail_sign("rho - c", last.rho - floor, t0, full=False) == 1
                if not ok:
                    s = self.tail_sign("rho'", last.d1, t0, full=full)
                    if s == 1:
                        ok = True  # increasing on the tail: inf there is rho(t0)
                    elif s == -1:
                        rho_limit = self.limit("rho", last.rho)
                        if rho_limit is not None and rho_limit != -sp.oo:
                            sgn = 1 if rho_limit == sp.oo else sign_of_constant(rho_limit)
                            if sgn == 1:
                                ok = True
                            elif sgn == 0:
                                return "inf rho = 0 (rho -> 0 as t -> infinity)"
                            elif sgn == -1:
                                return f"rho(t) <= 0 for large t (rho -> {rho_limit})"
                if ok:
                    return self.prove_positive(last, last.lo, fraction_to_arb(t0))
            rho_limit = self.limit("rho", last.rho)
            if rho_limit == -sp.oo:
                return "rho(t) <= 0 for large t (rho -> -oo as t -> infinity)"
            if rho_limit is not None and rho_limit != sp.oo:
                sgn = sign_of_constant(rho_limit)
                if sgn == 0:
                    return "inf rho = 0 (rho -> 0 as t -> infinity)"
                if sgn == -1:
                    return f"rho(t) <= 0 for large t (rho -> {rho_limit})"
            t_last = self.tail_thresholds()[-1]
            witness = self.find_nonpositive(last, t_last)
            if witness:
                return witness
            return f"could not prove inf rho > 0 on t >= {t_last}" + self.budget_note()

    def positive_floor(self, p: _Piece) -> sympy.Expr | None:
        """A short rational c > 0 below rho far out (half of rho at the last tail threshold)."""
        from ._balls import fraction_to_arb
        from ._expression_nodes import Undefined

        try:
            v = p.f0(fraction_to_arb(self.tail_thresholds()[-1]))
        except Undefined:
            return None
        if not v > 0:
            return None
        c = _short_below(_frac_of(v.lower()) / 2)
        return self.sp.Rational(c.numerator, c.denominator) if c > 0 else None

    # -- periodicity ----------------------------------------------------------------------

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
        from ._balls import working_precision

        p = self.pieces[0]
        p.b = period
        with working_precision(PREC):
            self.set_bounds(p)
        self.periodic = period

    # -- numeric route ----------------------------------------------------------------------

    def alpha_expr(self, p: _Piece) -> sympy.Expr:
        return -p.d1 / p.rho

    def slope_numerator(self, p: _Piece) -> sympy.Expr:
        """N = ρ'² − ρρ'': α' = N/ρ², same sign where ρ > 0."""
        return p.d1**2 - p.rho * p.d2

    def find_tail(self, sampled_lb: Callable[[Fraction], arb | None]) -> _Tail | str:
        """Choose t0 and prove what α does on [t0, ∞); a problem string when impossible."""
        from ._arb_eval import const_arb
        from ._balls import fraction_to_arb, working_precision
        from ._expression_nodes import Undefined

        sp = self.sp
        last = self.pieces[-1]
        alpha = self.alpha_expr(last)
        numer = self.slope_numerator(last)
        limit: sympy.Expr | None = None
        for t0 in self.tail_thresholds():
            # the common case first, with cheap rewritings only: alpha decreasing on a tail
            self.check("tail proof")
            if self.tail_sign("alpha'", numer, t0, full=False) == -1:
                return _Tail(
                    t0, f"tail t >= {format_fraction(t0)} proven (alpha' <= 0)", kind="decreasing"
                )
        for t0 in self.tail_thresholds():
            self.check("tail proof")
            s = self.tail_sign("alpha'", numer, t0)
            if s == -1:
                return _Tail(
                    t0, f"tail t >= {format_fraction(t0)} proven (alpha' <= 0)", kind="decreasing"
                )
            if s == 1:
                limit = self.limit("alpha", alpha)
                if limit == sp.oo:
                    return "alpha(t) is unbounded above (alpha -> oo as t -> infinity)"
                if limit is not None and limit != -sp.oo:
                    with working_precision(PREC):
                        try:
                            at_t0 = last.alpha(fraction_to_arb(t0))
                            consistent = not (at_t0.lower() > const_arb(limit).upper())
                        except Undefined:
                            consistent = False
                    if consistent:
                        return _Tail(
                            t0,
                            f"tail t >= {format_fraction(t0)} proven (alpha' >= 0, "
                            "limit at infinity computed symbolically)",
                            limit,
                            kind="increasing",
                        )
            _lo, hi = self.tail_range("alpha", alpha, t0)
            if hi > 0 and self.tail_sign("rho'", last.d1, t0) == 1:
                hi = Fraction(0)  # rho' >= 0 there and rho > 0 (proven): alpha <= 0
            if hi != math.inf:
                with working_precision(PREC):
                    lb = sampled_lb(t0)
                    if limit is None:
                        limit = self.limit("alpha", alpha)
                    candidates = []
                    if lb is not None:
                        candidates.append(lb)
                    if limit is not None and limit not in (sp.oo, -sp.oo):
                        candidates.append(const_arb(limit).lower())
                    if any(hi <= _frac_of(c) for c in candidates):
                        uses_limit = lb is None or hi > _frac_of(lb)
                        return _Tail(
                            t0,
                            f"tail t >= {format_fraction(t0)} proven (alpha <= {_num(hi)} there "
                            "by interval evaluation)",
                            limit if uses_limit else None,
                        )
        limit = self.limit("alpha", alpha)
        if limit == sp.oo:
            return "alpha(t) is unbounded above (alpha -> oo as t -> infinity)"
        t_last = self.tail_thresholds()[-1]
        return f"could not prove a bound on alpha(t) for t >= T (tried T up to {t_last})" + (
            self.budget_note()
        )

    def budget_note(self) -> str:
        if not self.truncated:
            return ""
        return "; some symbolic steps ran out of their share of the time budget (try a larger one)"

    def sample_lb(self, upto: Fraction, n: int = 64) -> arb | None:
        """max of certified lower values α(t_i) at sample points of [0, upto] (or None)."""
        from ._balls import arb_to_fraction, fraction_to_arb
        from ._expression_nodes import Undefined

        best: arb | None = self.lb_hint
        for p in self.pieces:
            a = arb_to_fraction(p.lo)
            b = upto if p.hi is None else min(arb_to_fraction(p.hi), upto)
            if b < a:
                continue
            for i in range(n + 1):
                x = fraction_to_arb(a + (b - a) * Fraction(i, n)).mid()
                if not p.inside(x):
                    continue
                try:
                    v = p.alpha(x).lower()
                except Undefined:
                    continue
                if best is None or v > best:
                    best = v
        return best

    def bound_box(
        self, k: int, lo: arb, hi: arb, witness: Callable[[arb, arb, int], None]
    ) -> tuple[arb | None, arb | None]:
        """(upper bound of α on [lo, hi] or None, the maximizing end when α is monotone there).

        Upper bound: natural extension ∩ mean-value form; a box where α' has one sign is
        bounded by α at its right end. Point values seen on the way go to ``witness``.
        """
        from ._arb_eval import _box
        from ._expression_nodes import Undefined

        p = self.pieces[k]
        box = _box(lo, hi)
        if lo == hi:
            try:
                v = p.alpha(lo)
            except Undefined:
                raise _Unsupported(f"alpha could not be evaluated at t = {_num(lo)}") from None
            witness(v, lo, k)
            return v.upper(), lo
        d: arb | None
        try:
            a, d = p.alpha_and_slope(box)
        except Undefined:
            try:
                a = p.alpha(box)
                d = None
            except Undefined:
                return None, None
        end = lo if d is not None and d <= 0 else hi if d is not None and d >= 0 else None
        if end is not None:
            v_end: arb | None
            try:
                v_end = p.alpha(end)
            except Undefined:
                v_end = None
            if v_end is not None:
                witness(v_end, end, k)
                return v_end.upper(), end
        m = ((lo + hi) / 2).mid()
        up = a.upper()
        try:
            am = p.alpha(m)
            witness(am, m, k)
            if d is not None:
                mvf = (am + d * (box - m)).upper()
                if mvf < up:
                    up = mvf
        except Undefined:
            pass
        return up, None

    def all_below(self, regions: list[tuple[int, arb, arb]], target: arb) -> bool:
        """Prove α <= target on every region (bisection; False when it cannot)."""
        from flint import arb as Arb

        exceeded = False

        def witness(v: arb, x: arb, k: int) -> None:
            nonlocal exceeded
            if self.pieces[k].inside(x) and v.lower() > target:
                exceeded = True

        stack = list(regions)
        boxes = 0
        while stack:
            self.check("proving the symbolic maximum")
            k, lo, hi = stack.pop()
            up, _leaf = self.bound_box(k, lo, hi, witness)
            if exceeded:
                return False
            if up is not None and up <= target:
                continue
            boxes += 1
            m = ((lo + hi) / 2).mid()
            if boxes > 20000 or not (lo < m < hi) or (hi - lo) < Arb(2) ** -70 * (1 + abs(lo)):
                return False
            stack.append((k, m, hi))
            stack.append((k, lo, m))
        return True

    def prove_interior_max(self, k: int, c: sympy.Expr, value: sympy.Expr) -> bool:
        """Prove sup α = α(c) = value, c an interior critical point of piece k.

        α'(c) = 0 exactly (sympy identity), α'' < 0 on a box B around c (so α <= α(c) on B by
        concavity), α <= value on the rest of the bounded search (target branch-and-bound) and
        on the tail (from the numeric route's tail proof).
        """
        from ._arb_eval import ArbFunction, _box, const_arb, sign_of_constant
        from ._balls import working_precision
        from ._expression_nodes import Undefined, UnsupportedExpression

        sp = self.sp
        if self.regions is None:
            return False
        p = self.pieces[k]
        zero = sign_of_constant(
            self.slope_numerator(p).subs(self.t, c),
            exact_seconds=min(2.0, self.deadline.remaining()),
        )
        if zero != 0:
            return False
        try:
            with self.sub_limit(0.1, "third derivative"):
                f3 = ArbFunction(sp.diff(p.d2, self.t))
        except BudgetExceeded:
            self.check("third derivative")
            return False
        with working_precision(PREC):
            try:
                s_ball = const_arb(value)
                cb = const_arb(c)
            except (Undefined, UnsupportedExpression):
                return False
            target = s_ball.lower()
            if self.tail is not None and self.tail.limit is not None:
                lim = const_arb(self.tail.limit)
                if not lim.upper() <= target and sign_of_constant(self.tail.limit - value) != 0:
                    return False
            region = next(((lo, hi) for kk, lo, hi in self.regions if kk == k), None)
            if region is None:
                return False
            lo, hi = region
            delta = abs(cb.mid()) / 256 + const_arb(sp.Rational(1, 256))
            found = None
            for _ in range(30):
                blo, bhi = (cb - delta).lower(), (cb + delta).upper()
                blo = lo if blo < lo else blo
                bhi = hi if bhi > hi else bhi
                if not (blo <= cb.lower() and cb.upper() <= bhi):
                    return False  # c is not inside the bounded search
                try:
                    box = _box(blo, bhi)
                    r0 = p.f0(box)
                    if r0 > 0:
                        r1, r2, r3 = p.f1(box) / r0, p.f2(box) / r0, f3(box) / r0
                        second = -(r3 - 3 * r1 * r2 + 2 * r1 * r1 * r1)
                        if second < 0:
                            found = (blo, bhi)
                            break
                except Undefined:
                    pass
                delta = delta / 4
            if found is None:
                return False
            blo, bhi = found
            rest: list[tuple[int, arb, arb]] = []
            for kk, rlo, rhi in self.regions:
                if kk == k:
                    if rlo < blo:
                        rest.append((kk, rlo, blo))
                    if bhi < rhi:
                        rest.append((kk, bhi, rhi))
                else:
                    rest.append((kk, rlo, rhi))
            return self.all_below(rest, target)

    def maximize(
        self, regions: list[tuple[int, arb, arb]], rel_tol: float, lb0: arb | None
    ) -> tuple[arb, arb, arb, list[_Box]]:
        """Branch-and-bound: (upper, lower, argmax point, remaining boxes) of α over regions."""
        from flint import arb as Arb

        from ._balls import arb_to_fraction
        from ._expression_nodes import Undefined

        seq = itertools.count()
        lb: arb | None = lb0
        lb_t: arb | None = None
        heap: list[_Box] = []

        def witness(v: arb, x: arb, k: int) -> None:
            nonlocal lb, lb_t
            if not self.pieces[k].inside(x):
                return
            low = v.lower()
            if lb is None or low > lb:
                lb, lb_t = low, x

        def evaluate(k: int, lo: arb, hi: arb) -> _Box:
            up, leaf = self.bound_box(k, lo, hi, witness)
            key: Fraction | float = -math.inf if up is None else -arb_to_fraction(up.upper())
            return _Box(key, next(seq), lo, hi, up, leaf, k)

        for k, lo, hi in regions:
            for x in (lo, hi):
                try:
                    witness(self.pieces[k].alpha(x), x, k)
                except Undefined:
                    pass
            heapq.heappush(heap, evaluate(k, lo, hi))
        while heap:
            self.check("branch-and-bound on alpha")
            top = heap[0]
            if top.upper is not None and lb is not None:
                # exact comparison: the heap's top has the largest upper bound of all boxes
                lb_q = arb_to_fraction(lb.lower())
                tol = Fraction(max(rel_tol * abs(float(lb_q)), ABS_TOL * (rel_tol / REL_TOL)))
                if -top.key <= lb_q + tol or top.leaf is not None:
                    break
            box = heapq.heappop(heap)
            m = ((box.lo + box.hi) / 2).mid()
            if not (box.lo < m < box.hi) or (box.hi - box.lo) < Arb(2) ** -70 * (
                1 + abs(box.lo)
            ):
                raise _Unsupported(
                    f"alpha could not be enclosed near t = {_num(m)} (is rho C^1 there, with "
                    "rho' and rho'' finite?)"
                )
            heapq.heappush(heap, evaluate(box.piece, box.lo, m))
            heapq.heappush(heap, evaluate(box.piece, m, box.hi))
        if lb is None:
            raise _Unsupported("alpha could not be evaluated at any point")
        upper = heap[0].upper if heap else lb
        assert upper is not None
        return upper, lb, lb_t if lb_t is not None else Arb(0), heap

    def numeric(self, rel_tol: float = REL_TOL, prec: int = PREC) -> _Numeric | str:
        """The rigorous numeric route (a problem string when something cannot be proven)."""
        from ._arb_eval import const_arb
        from ._balls import arb_to_fraction, fraction_to_arb, working_precision

        tail: _Tail | None = None
        with working_precision(prec):
            if self.periodic is None:
                found = self.find_tail(self.sample_lb)
                if isinstance(found, str):
                    return found
                tail = found
            regions: list[tuple[int, arb, arb]] = []
            for k, p in enumerate(self.pieces):
                if p.hi is not None:
                    regions.append((k, p.lo, p.hi))
                else:
                    assert tail is not None
                    t0 = fraction_to_arb(tail.t0)
                    t0 = t0 if t0.is_exact() else t0.upper()
                    regions.append((k, p.lo, t0 if t0 > p.lo else p.lo))
            self.regions, self.tail = regions, tail
            try:
                upper, lower, at, boxes = self.maximize(regions, rel_tol, self.lb_hint)
            except _Unsupported as exc:
                return str(exc)
            exact: sympy.Expr | None = None
            argmax: float | str | None = float(at.mid())
            if tail is not None and tail.limit is not None:
                lball = const_arb(tail.limit)
                if lball.lower() > upper:
                    exact, argmax = tail.limit, "inf"
                    upper, lower = lball.upper(), lball.lower()
                elif lball.upper() > upper:
                    upper = lball.upper()
                    lower = lower if lower > lball.lower() else lball.lower()
            if exact is None and boxes:
                exact_at = self.exact_at_leaf(boxes)
                if exact_at is not None:
                    exact, argmax = exact_at
            span = [arb_to_fraction(p.lo) for p in self.pieces]
            end = (
                self.pieces[-1].b
                if self.periodic is not None
                else (tail.t0 if tail is not None else None)
            )
            method = (
                f"interval branch-and-bound on [{format_fraction(span[0])}, {end}]"
                + (f" ({len(self.pieces)} pieces)" if len(self.pieces) > 1 else "")
            )
            if self.periodic is not None:
                method += f", rho periodic with period {self.periodic} (checked symbolically)"
            elif tail is not None:
                method += ", " + tail.how
                start = format_fraction(span[0])
                if len(self.pieces) == 1 and tail.t0 == span[0] and tail.kind == "decreasing":
                    method = (
                        f"alpha' <= 0 on t >= {start} (interval proof): sup = alpha({start})"
                    )
                elif len(self.pieces) == 1 and tail.t0 == span[0] and tail.kind == "increasing":
                    method = (
                        f"alpha' >= 0 on t >= {start} (interval proof): sup = limit at infinity "
                        "(computed symbolically)"
                    )
            try:
                up_f = arb_to_fraction(upper)
                lo_f = arb_to_fraction(lower)
            except ValueError:
                return "could not enclose alpha (non-finite bound)"
            if up_f < lo_f:
                # a certified value of alpha above the "upper bound": never report it
                return "internal inconsistency: the branch-and-bound bound is below a value of alpha"
            return _Numeric(up_f, lo_f, argmax, exact, method)

    def exact_at_leaf(self, boxes: list[_Box]) -> tuple[sympy.Expr, float] | None:
        """If the maximum is a monotone box's end at an exact point of its piece: α there."""
        from ._balls import arb_to_fraction

        sp = self.sp
        top = min(boxes)
        if top.leaf is None or top.upper is None:
            return None
        p = self.pieces[top.piece]
        value = p.alpha(top.leaf)
        others = [b for b in boxes if b is not top]
        if any(b.upper is None or b.upper > value.lower() for b in others):
            return None
        q = arb_to_fraction(top.leaf)
        point = sp.Rational(q.numerator, q.denominator)
        if point < p.a or (p.b is not None and point > p.b):
            return None
        return self.alpha_expr(p).subs(self.t, point), float(q)

    # -- symbolic route -----------------------------------------------------------------

    def symbolic(self) -> tuple[sympy.Expr, float | str, str, tuple[int, Any] | None] | str:
        """(exact sup, argmax, method) from critical points, ends and the limit; or a reason."""
        sp = self.sp
        from ._arb_eval import const_arb
        from ._balls import working_precision
        from ._expression_nodes import Undefined, UnsupportedExpression

        candidates: list[tuple[sympy.Expr, float | str, tuple[int, Any] | None]] = []
        for k, p in enumerate(self.pieces):
            self.check("symbolic route")
            alpha = self.alpha_expr(p)
            numer = sp.expand(self.slope_numerator(p))
            if numer.has(sp.sin, sp.cos, sp.tan) and self.periodic is None:
                # sympy's solveset is unreliable on trigonometric equations over [0, oo)
                return "trigonometric critical-point equation on an unbounded domain"
            candidates.append((alpha.subs(self.t, p.a), _float_or(p.a), None))
            end = p.b
            if numer == 0:
                crit: list[sympy.Expr] = []
            else:
                domain = sp.Interval(p.a, sp.oo if end is None else end)
                try:
                    with self.sub_limit(0.3, "solveset"):
                        sol = sp.solveset(numer, self.t, domain)
                except BudgetExceeded:
                    self.check("solveset")
                    return "solveset timed out"
                except Exception as exc:  # solveset raises NotImplementedError and others
                    return f"solveset failed ({type(exc).__name__})"
                if sol is sp.S.EmptySet:
                    crit = []
                elif isinstance(sol, sp.FiniteSet):
                    crit = list(sol.args)
                else:
                    return f"critical points not found explicitly ({type(sol).__name__})"
                if len(crit) > 50 or not all(c.is_number and c.is_real is True for c in crit):
                    return "critical points are not explicit real numbers"
            for c in crit:
                candidates.append((alpha.subs(self.t, c), _float_or(c), (k, c)))
            if end is not None:
                candidates.append((alpha.subs(self.t, end), _float_or(end), None))
            elif self.periodic is None:
                L = self.limit("alpha", alpha)
                if L is None:
                    return "no limit of alpha at infinity"
                if L == sp.oo:
                    return "alpha(t) is unbounded above (alpha -> oo as t -> infinity)"
                if L != -sp.oo:
                    candidates.append((L, "inf", None))
        best = self.largest(candidates)
        if isinstance(best, str):
            return best
        value, where, interior = best
        simple = value
        if not value.is_Rational:
            try:
                with self.sub_limit(0.2, "simplify"):
                    simple = sp.simplify(value)
                with working_precision(64):
                    const_arb(simple)  # keep the simplified form only if it can be enclosed
            except BudgetExceeded:
                self.check("simplify")
                simple = value
            except (Undefined, UnsupportedExpression):
                simple = value
        if self.periodic is not None:
            method = f"symbolic: critical points over one period {self.periodic}"
        elif where == "inf":
            method = "symbolic: critical points + limit at infinity (sup approached as t -> oo)"
        else:
            method = "symbolic: critical points + limit at infinity"
        return simple, where, method, interior

    def largest(
        self, candidates: list[tuple[sympy.Expr, float | str, tuple[int, Any] | None]]
    ) -> tuple[sympy.Expr, float | str, tuple[int, Any] | None] | str:
        """The candidate with the largest value, decided rigorously (exact ties via sympy)."""
        from ._arb_eval import const_arb, sign_of_constant
        from ._balls import working_precision
        from ._expression_nodes import Undefined, UnsupportedExpression

        alive = list(range(len(candidates)))
        prec = 64
        while True:
            self.check("comparing candidates")
            with working_precision(prec):
                try:
                    balls = {i: const_arb(candidates[i][0]) for i in alive}
                except (Undefined, UnsupportedExpression) as exc:
                    return f"could not evaluate a candidate value ({exc})"
                best = balls[alive[0]].lower()
                for i in alive[1:]:
                    if balls[i].lower() > best:
                        best = balls[i].lower()
                alive = [i for i in alive if not balls[i].upper() < best]
            if len(alive) == 1:
                break
            if prec >= 1024:
                first = alive[0]
                for i in alive[1:]:
                    diff = candidates[i][0] - candidates[first][0]
                    same = sign_of_constant(diff, exact_seconds=min(2.0, self.deadline.remaining()))
                    if same != 0:
                        return "could not decide which candidate is the largest"
                # all equal: prefer a point where the value is attained
                finite = [i for i in alive if candidates[i][1] != "inf"]
                alive = [finite[0] if finite else first]
                break
            prec *= 4
        return candidates[alive[0]]

    def arb_bounds(self, e: sympy.Expr) -> tuple[Fraction, Fraction, float]:
        """(lower, upper, float) of an exact constant (rigorous, tight to ~1e-25)."""
        from ._arb_eval import const_arb
        from ._balls import arb_to_fraction, working_precision

        with working_precision(128):
            v = const_arb(e)
            return arb_to_fraction(v.lower()), arb_to_fraction(v.upper()), float(v.mid())


def _frac_of(x: arb) -> Fraction:
    from ._balls import arb_to_fraction

    return arb_to_fraction(x if x.is_exact() else x.lower())


def _float_or(c: Any) -> float | str:
    try:
        return float(c)
    except (TypeError, ValueError):
        return str(c)


def _sup_string(e: sympy.Expr) -> str:
    import sympy

    if isinstance(e, sympy.Rational):
        return format_fraction(Fraction(int(e.p), int(e.q)))
    return str(e)


def _prepare_expr(expr: Any) -> sympy.Expr:
    """The expression as sympy (never parsing a string), Floats to the decimals they print as,
    the time symbol unified."""
    import sympy

    from ._expression_nodes import T, as_expr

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


def alpha_bar_expression(
    expr: sympy.Expr | str, *, budget_seconds: float = 10.0, route: Route = "auto"
) -> AlphaBar:
    """ᾱ of an arbitrary expression ρ(t) (a sympy expression in the shared symbol ``t``).

    ``route``: ``"auto"`` (exact routes first, then branch-and-bound, sympy for an exact form),
    ``"symbolic"`` (sympy's candidate, proven by the branch-and-bound; fails rather than fall back
    to an enclosure) or ``"numeric"`` (branch-and-bound only). A candidate that is not proven is
    never returned as a bound.
    Never raises for a hard or invalid ρ: the outcome is in ``problem``.
    """
    if route not in ("auto", "symbolic", "numeric"):
        raise ValueError(f"route must be 'auto', 'symbolic' or 'numeric', not {route!r}")
    if isinstance(expr, str) and route == "auto":
        from ._alpha_exact import _read_rational, rational_from_text, recognized

        fast = recognized(expr)
        if fast is not None:
            return fast
        ratio = _read_rational(expr)
        bar = None if ratio is None else rational_from_text(ratio)
        if bar is not None:
            return bar
    if isinstance(expr, str):
        from ..expressions._parser import parse_expression

        expr = parse_expression(expr)
    e = _prepare_expr(expr)
    deadline = Deadline(budget_seconds)
    try:
        with time_limit(budget_seconds + 0.5, "alpha_bar"):
            return _run(e, deadline, route, budget_seconds)
    except BudgetExceeded as exc:
        return _invalid(
            f"could not be proven within the time budget of {budget_seconds:g} s ({exc})",
            "time budget exhausted",
        )
    except InputError:
        raise
    except (RecursionError, MemoryError, ArithmeticError, ValueError, TypeError, KeyError) as exc:
        # sympy (or flint) failing on odd input: an outcome on the safe side, not a traceback
        return _invalid(
            f"could not analyse rho ({type(exc).__name__}: {str(exc)[:200]})", "internal error"
        )


def _run(e: sympy.Expr, deadline: Deadline, route: Route, budget: float) -> AlphaBar:
    an = _Analysis(e, deadline)
    early = _validated(an, e, route)
    if early is not None:
        return early

    def refine(tol: float) -> tuple[Fraction, Fraction] | None:
        an.deadline = Deadline(max(1.0, budget / 2))
        try:
            with time_limit(max(1.0, budget / 2) + 0.5, "refining alpha_bar"):
                r = an.numeric(tol, prec=PREC + int(-math.log2(tol)))
        except BudgetExceeded:
            return None
        return None if isinstance(r, str) else (r.lower, r.upper)

    # 1. the rigorous numeric route (it is exact already when the max is at a piece end); with
    # route "symbolic" it still runs, as the proof of sympy's candidate (never as the answer)
    num = _numeric_step(an, deadline, route, budget)
    if isinstance(num, str) and num.startswith("alpha(t) is unbounded"):
        return _invalid(num, "interval branch-and-bound")
    if route == "numeric" or (
        route == "auto" and not isinstance(num, str) and num.exact is not None
    ):
        if isinstance(num, str):
            return _invalid(num, "interval branch-and-bound")
        return _from_numeric(an, num, refine)
    return _with_symbolic(an, num, deadline, route, budget, refine)


def _validated(an: _Analysis, e: sympy.Expr, route: Route) -> AlphaBar | None:
    """The result when preparation, an exact route or the validity of ρ decides it, else None."""
    from ._expression_nodes import UnsupportedExpression

    try:
        problem = an.prepare()
    except UnsupportedExpression as exc:
        return _invalid(f"unsupported expression: {exc}", "validity check")
    if problem:
        return _invalid(problem, "validity check")
    if route == "auto" and not an.points:
        from ._alpha_exact import rational_pieces, sympy_rational_pieces

        pieces_q = sympy_rational_pieces(an)
        exact_bar = None if pieces_q is None else rational_pieces(pieces_q)
        if exact_bar is not None:
            return exact_bar
    if not e.has(an.t):
        from ._arb_eval import sign_of_constant

        s = sign_of_constant(e)
        if s == 1:
            return _rational_bar(Fraction(0), "constant rho: alpha = 0", 0.0, exact=an.sp.S.Zero)
        if s is None:
            return _invalid("could not decide the sign of the constant rho", "validity check")
        return _invalid(f"rho(t) <= 0 at t = 0 (rho = {e})", "validity check")
    try:
        problem = an.check_c1()
        if problem:
            return _invalid(problem, "validity check (C^1 at the Piecewise breaks)")
        an.detect_period()
        problem = an.check_validity()
        if problem:
            return _invalid(problem, "validity check (rho > 0, inf rho > 0)")
    except UnsupportedExpression as exc:
        return _invalid(f"unsupported expression: {exc}", "validity check")
    return None


def _numeric_step(an: _Analysis, deadline: Deadline, route: Route, budget: float) -> _Numeric | str:
    """The branch-and-bound with its share of the budget (a reason string when it fails)."""
    an.deadline = deadline.sub(0.6 * budget) if route != "numeric" else deadline
    try:
        return an.numeric()
    except BudgetExceeded:
        if deadline.expired():
            raise
        return f"ran out of its share ({0.6 * budget:g} s) of the time budget"
    finally:
        an.deadline = deadline


def _with_symbolic(
    an: _Analysis,
    num: _Numeric | str,
    deadline: Deadline,
    route: Route,
    budget: float,
    refine: Callable[[float], tuple[Fraction, Fraction] | None],
) -> AlphaBar:
    """sympy's exact candidate, accepted only as proven by the numeric enclosure ``num``."""
    from ._expression_nodes import UnsupportedExpression

    # when the numeric route has proven a tight enclosure already, sympy only gets a short share
    if isinstance(num, _Numeric) and route == "auto":
        share = SYMBOLIC_SHARE if an.periodic is None else PERIODIC_SYMBOLIC_SHARE
        an.deadline = deadline.sub(min(share, 0.3 * budget))
    try:
        sym = an.symbolic()
    except UnsupportedExpression as exc:
        sym = f"unsupported ({exc})"
    except BudgetExceeded:
        if deadline.expired() or not isinstance(num, _Numeric):
            raise
        sym = "ran out of its share of the time budget"
    finally:
        an.deadline = deadline
    if isinstance(sym, str):
        if sym.startswith("alpha(t) is unbounded"):
            return _invalid(sym, "symbolic: limit at infinity")
        if route == "symbolic":
            return _invalid(f"symbolic route failed: {sym}", "symbolic")
        if isinstance(num, _Numeric):
            return _from_numeric(an, num, refine, note=f"symbolic route: {sym}")
        return _invalid(num, "interval branch-and-bound")
    exact, where, method, interior = sym
    lo, hi, val = an.arb_bounds(exact)
    rational = Fraction(int(exact.p), int(exact.q)) if exact.is_Rational else None
    upper = rational if rational is not None else _short_above(hi)
    lower = rational if rational is not None else _short_below(lo)
    tail_proven = True
    if isinstance(num, _Numeric):
        if hi < num.lower:
            # a certified value of alpha beats the "exact" sup: sympy missed a critical point
            return _from_numeric(an, num, refine, note="symbolic result rejected by the check")
        if lo > num.upper:
            return _invalid("internal inconsistency of the symbolic and numeric routes", method)
        proven = False
        if interior is not None:
            try:
                proven = an.prove_interior_max(interior[0], interior[1], exact)
            except BudgetExceeded:
                if deadline.expired():
                    raise
        if proven:
            method += (
                "; proven: alpha'(t*) = 0 exactly, alpha'' < 0 around t*, alpha < sup elsewhere "
                f"by {num.method}"
            )
        else:
            # the exact value is sympy's; the certified upper bound is the numeric enclosure's
            if num.upper > upper:
                upper = _short_above(num.upper)
            method += "; not proven exact (upper_bound from " + num.method + ")"
    else:
        # sympy's candidate is not a proof (its critical points and limit are not certified):
        # an unproven bound never decides a condition
        return _invalid(
            f"could not prove alpha_bar: the symbolic candidate {_num(val)} was not confirmed "
            f"by the rigorous route ({num})",
            method + "; not proven",
        )
    return AlphaBar(
        _sup_string(exact), val, upper, lower, method, tail_proven, where, exact=exact,
        _refine=refine,
    )


def _from_numeric(
    an: _Analysis,
    num: _Numeric,
    refine: Callable[[float], tuple[Fraction, Fraction] | None],
    note: str | None = None,
) -> AlphaBar:
    method = num.method + (f" ({note})" if note else "")
    if num.exact is not None:
        exact = num.exact
        try:
            with time_limit(min(SYMBOLIC_SHARE / 2, an.deadline.remaining() * 0.2), "simplify"):
                exact = an.sp.simplify(exact)
        except BudgetExceeded:
            an.check("simplify")
        lo, hi, val = an.arb_bounds(exact)
        if exact.is_Rational:
            q = Fraction(int(exact.p), int(exact.q))
            return AlphaBar(_sup_string(exact), val, q, q, method, True, num.argmax, exact=exact)
        return AlphaBar(
            _sup_string(exact), val, _short_above(hi), _short_below(lo), method, True,
            num.argmax, exact=exact,
        )
    upper = _short_above(num.upper)
    lower = _short_below(num.lower)
    value = float((num.upper + num.lower) / 2)
    return AlphaBar(None, value, upper, lower, method, True, num.argmax, _refine=refine)


# --------------------------------------------------------------------------- entry points


def alpha_bar(spec: Any, *, budget_seconds: float = 10.0) -> AlphaBar:
    """ᾱ of a performance specification.

    ``spec``: an expression string (parsed safely), a sympy expression, or an object/mapping
    with ``family == "exponential"`` and ``rho0, rho_inf, rate`` (closed form, no sympy), or
    with ``expr`` (a string).
    """
    get: Callable[[str], Any]
    if isinstance(spec, Mapping):
        get = spec.get
    else:

        def get(name: str) -> Any:
            return getattr(spec, name, None)

    if isinstance(spec, str):
        return alpha_bar_expression(spec, budget_seconds=budget_seconds)
    if get("family") == "exponential":
        return alpha_bar_exponential(get("rho0"), get("rho_inf"), get("rate"))
    text = get("expr")
    if isinstance(text, str):
        return alpha_bar_expression(text, budget_seconds=budget_seconds)
    import sympy

    if isinstance(spec, sympy.Basic):
        return alpha_bar_expression(spec, budget_seconds=budget_seconds)
    raise TypeError(f"cannot compute alpha_bar of {type(spec).__name__}: {spec!r}")
