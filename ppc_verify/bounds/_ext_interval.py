"""Half-infinite interval arithmetic: enclosures of an expression over ``t`` in ``[lo, +inf)``.

`eval_ext` encloses an expression (the node set of ``_expression_nodes``) over ``t`` in
``[lo, +inf)`` (or any interval with infinite ends) with `ExtInterval`: exact rational endpoints
or ``±inf``, rounded outward; monotone functions are evaluated at the ends, with their limits at
``±inf``. This is what proves the tail ``t >= T`` of the bounds engine (see docs/theory.md,
"Computing ᾱ").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import sympy
from flint import arb, ctx

from ..expressions import NodeDispatch
from ._arb_eval import arb_atan, arb_log, arb_real_power, const_arb, finite_ball, interval_ball
from ._expression_nodes import T, Undefined, UnsupportedExpression, as_expr, piecewise_regions, rational_of
from ._flint_exact import arb_to_fraction, fraction_to_arb

__all__ = ["ExtInterval", "eval_ext"]

INF = math.inf

Endpoint = Fraction | float  # a float endpoint is always +inf or -inf


def _is_inf(x: Endpoint) -> bool:
    return isinstance(x, float) and math.isinf(x)


def _down(x: arb) -> Endpoint:
    """Lower endpoint of a ball: exact, or rounded down when extreme (see `_end`)."""
    return _end(finite_ball(x).lower(), up=False)


def _up(x: arb) -> Endpoint:
    return _end(finite_ball(x).upper(), up=True)


END_BITS = 4096  # endpoints beyond 2**±END_BITS are rounded outward to a short rational or ±inf


def _end(p: arb, *, up: bool) -> Endpoint:
    """The exact point p as an endpoint, rounded outward when its magnitude is extreme (an
    exact Fraction of e^{-10^6} would have a million-bit denominator)."""
    man, exp = p.mid().man_exp()
    m, e = int(man), int(exp)
    magnitude = e + m.bit_length()  # 2**(magnitude - 1) <= |p| < 2**magnitude
    if m == 0 or -END_BITS <= magnitude <= END_BITS:
        return Fraction(m * 2**e) if e >= 0 else Fraction(m, 2**-e)
    tiny = Fraction(1, 2**END_BITS)
    huge = Fraction(2**END_BITS)
    if magnitude < 0:
        if up:
            return tiny if m > 0 else Fraction(0)
        return Fraction(0) if m > 0 else -tiny
    if up:
        return INF if m > 0 else -huge
    return huge if m > 0 else -INF


def _to_arb(x: Endpoint) -> arb:
    assert isinstance(x, Fraction)
    return fraction_to_arb(x)


def _round_down(x: Endpoint) -> Endpoint:
    if isinstance(x, float) or x.denominator == 1 or _small(x):
        return x
    return _down(_to_arb(x))


def _round_up(x: Endpoint) -> Endpoint:
    if isinstance(x, float) or x.denominator == 1 or _small(x):
        return x
    return _up(_to_arb(x))


def _small(x: Fraction) -> bool:
    # Keep short rationals exact; round long ones outward to the working precision.
    return x.numerator.bit_length() + x.denominator.bit_length() <= 2 * ctx.prec


def _mul_end(a: Endpoint, b: Endpoint) -> Endpoint:
    # 0 * inf = 0: the closed-interval (set) convention. An infinite endpoint is a limit that is
    # never attained, and x*y is linear in each factor, so the hull of endpoint products with
    # this convention is the exact hull of {x*y}.
    if a == 0 or b == 0:
        return Fraction(0)
    if _is_inf(a) or _is_inf(b):
        return INF if (a > 0) == (b > 0) else -INF
    return a * b


@dataclass(frozen=True)
class ExtInterval:
    """A closed interval of the extended reals; endpoints exact `Fraction` or ``±inf``.

    Invariant: ``lo <= hi``, ``lo < +inf``, ``hi > -inf``. Every operation rounds outward.
    """

    lo: Endpoint
    hi: Endpoint

    def __post_init__(self) -> None:
        if not self.lo <= self.hi or self.lo == INF or self.hi == -INF:
            raise ValueError(f"bad ExtInterval [{self.lo}, {self.hi}]")

    @staticmethod
    def point(q: Fraction | int) -> ExtInterval:
        return ExtInterval(Fraction(q), Fraction(q))

    @staticmethod
    def from_arb(x: arb) -> ExtInterval:
        return ExtInterval(_down(x), _up(x))

    def contains_zero(self) -> bool:
        return self.lo <= 0 <= self.hi

    def is_bounded(self) -> bool:
        return not (_is_inf(self.lo) or _is_inf(self.hi))

    def to_arb(self) -> arb:
        """Ball containing the interval (only when bounded)."""
        if not self.is_bounded():
            raise Undefined("unbounded interval")
        return interval_ball(_to_arb(self.lo).lower(), _to_arb(self.hi).upper())

    def __neg__(self) -> ExtInterval:
        return ExtInterval(-self.hi, -self.lo)

    def __add__(self, other: ExtInterval) -> ExtInterval:
        lo = -INF if _is_inf(self.lo) or _is_inf(other.lo) else self.lo + other.lo
        hi = INF if _is_inf(self.hi) or _is_inf(other.hi) else self.hi + other.hi
        return ExtInterval(_round_down(lo), _round_up(hi))

    def __sub__(self, other: ExtInterval) -> ExtInterval:
        return self + (-other)

    def __mul__(self, other: ExtInterval) -> ExtInterval:
        prods = [_mul_end(a, b) for a in (self.lo, self.hi) for b in (other.lo, other.hi)]
        return ExtInterval(_round_down(min(prods)), _round_up(max(prods)))

    def reciprocal(self) -> ExtInterval:
        if self.contains_zero():
            raise Undefined("division by an interval containing 0")
        lo = Fraction(0) if _is_inf(self.hi) else 1 / self.hi
        hi = Fraction(0) if _is_inf(self.lo) else 1 / self.lo
        return ExtInterval(_round_down(lo), _round_up(hi))

    def __truediv__(self, other: ExtInterval) -> ExtInterval:
        return self * other.reciprocal()

    def hull(self, other: ExtInterval) -> ExtInterval:
        return ExtInterval(min(self.lo, other.lo), max(self.hi, other.hi))

    def ipow(self, n: int) -> ExtInterval:
        if n == 0:
            return ExtInterval.point(1)
        if n < 0:
            return self.ipow(-n).reciprocal()

        def p(x: Endpoint) -> Endpoint:
            if _is_inf(x):
                return INF if (x > 0 or n % 2 == 0) else -INF
            return x**n

        if n % 2 == 1:
            return ExtInterval(_round_down(p(self.lo)), _round_up(p(self.hi)))
        if self.contains_zero():
            return ExtInterval(Fraction(0), _round_up(max(p(self.lo), p(self.hi))))
        a, b = p(self.lo), p(self.hi)
        return ExtInterval(_round_down(min(a, b)), _round_up(max(a, b)))


def _monotone(
    x: ExtInterval,
    f: Callable[[arb], arb],
    at_minus_inf: Endpoint,
    at_plus_inf: Endpoint,
) -> ExtInterval:
    """Image of an increasing function; ``at_±inf`` are its limits (endpoints)."""
    lo = at_minus_inf if _is_inf(x.lo) else _down(f(_to_arb(x.lo)))
    hi = at_plus_inf if _is_inf(x.hi) else _up(f(_to_arb(x.hi)))
    return ExtInterval(lo, hi)


def _ext_log(x: ExtInterval) -> ExtInterval:
    if not x.lo > 0:
        raise Undefined("log of an interval reaching 0 or below")
    return _monotone(x, arb_log, -INF, INF)


def _ext_exp(x: ExtInterval) -> ExtInterval:
    return _monotone(x, lambda a: finite_ball(a.exp()), Fraction(0), INF)


def _ext_cpow(x: ExtInterval, r: arb, q: Fraction | None) -> ExtInterval:
    """x**r, r a constant that is not an integer (real only for x >= 0)."""
    if x.lo < 0:
        raise Undefined("real power of an interval reaching below 0")
    if r > 0:
        lo = Fraction(0) if x.lo == 0 else _down(_arb_point_pow_ball(_to_arb(x.lo), r, q))
        hi = INF if _is_inf(x.hi) else _up(_arb_point_pow_ball(_to_arb(x.hi), r, q))
        return ExtInterval(lo, hi)
    if r < 0:
        if x.lo == 0:
            raise Undefined("negative power of an interval reaching 0")
        lo = Fraction(0) if _is_inf(x.hi) else _down(_arb_point_pow_ball(_to_arb(x.hi), r, q))
        hi = _up(_arb_point_pow_ball(_to_arb(x.lo), r, q))
        return ExtInterval(lo, hi)
    raise Undefined("power with an exponent of uncertain sign")


def _arb_point_pow_ball(p: arb, r: arb, q: Fraction | None) -> arb:
    # p may be a (tiny) ball when the endpoint is not dyadic: use the ball formula.
    return arb_real_power(p, r, q)


def _ext_sincos(x: ExtInterval, f: Callable[[arb], arb]) -> ExtInterval:
    unit = ExtInterval(Fraction(-1), Fraction(1))
    if not x.is_bounded():
        return unit
    v = ExtInterval.from_arb(f(x.to_arb()))
    return ExtInterval(max(v.lo, unit.lo), min(v.hi, unit.hi))


def _ext_tan(x: ExtInterval) -> ExtInterval:
    if not x.is_bounded():
        raise Undefined("tan over an unbounded interval")
    return ExtInterval.from_arb(finite_ball(x.to_arb().tan()))


def _ext_cosh(x: ExtInterval) -> ExtInterval:
    def ch(e: Endpoint) -> Endpoint:
        return INF if _is_inf(e) else _up(_to_arb(e).cosh())

    if x.contains_zero():
        return ExtInterval(Fraction(1), max(ch(x.lo), ch(x.hi)))
    # cosh is even: on an interval of one sign it is the increasing image of |x|.
    return _monotone(x if x.lo > 0 else -x, lambda a: finite_ball(a.cosh()), INF, INF)


def _ext_abs(x: ExtInterval) -> ExtInterval:
    if x.lo >= 0:
        return x
    if x.hi <= 0:
        return -x
    return ExtInterval(Fraction(0), max(-x.lo, x.hi))


def _half_pi(up: bool) -> Fraction:
    h = arb.pi() / 2
    return arb_to_fraction(h.upper() if up else h.lower())


def _ext_atan(x: ExtInterval) -> ExtInterval:
    return _monotone(x, arb_atan, -_half_pi(True), _half_pi(True))


_EXT_UNARY: dict[type, Callable[[ExtInterval], ExtInterval]] = {
    sympy.exp: _ext_exp,
    sympy.log: _ext_log,
    sympy.sin: lambda x: _ext_sincos(x, lambda a: a.sin()),
    sympy.cos: lambda x: _ext_sincos(x, lambda a: a.cos()),
    sympy.tan: _ext_tan,
    sympy.sinh: lambda x: _monotone(x, lambda a: finite_ball(a.sinh()), -INF, INF),
    sympy.cosh: _ext_cosh,
    sympy.tanh: lambda x: _monotone(x, lambda a: finite_ball(a.tanh()), Fraction(-1), Fraction(1)),
    sympy.atan: _ext_atan,
    sympy.Abs: _ext_abs,
}


def eval_ext(
    expr: sympy.Expr,
    lo: Fraction | int,
    hi: Fraction | int | float = INF,
    t: sympy.Symbol = T,
) -> ExtInterval:
    """Enclosure of ``expr`` over ``t`` in ``[lo, hi]`` (``hi`` may be ``inf``).

    Raises `Undefined` when no finite-endpoint-safe enclosure can be given (e.g. division by an
    interval containing 0, log of an interval reaching 0) and `UnsupportedExpression` for an
    unknown node.
    """
    hi_e: Endpoint = hi if isinstance(hi, float) else Fraction(hi)
    if isinstance(hi_e, float) and hi_e != INF:
        hi_e = Fraction(hi_e)
    return _ext(as_expr(expr), ExtInterval(Fraction(lo), hi_e), t)


def _ext(e: sympy.Expr, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    if e.is_Atom or e.has(t):
        return _EXT_NODES.handler(type(e))(e, tr, t)
    return ExtInterval.from_arb(const_arb(e))


def _ext_rational(e: sympy.Rational, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    return ExtInterval.point(Fraction(int(e.p), int(e.q)))


def _ext_constant(e: sympy.Expr, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    """A node without t: the ball of `const_arb` (which refuses what it does not know)."""
    return ExtInterval.from_arb(const_arb(e))


def _ext_symbol(e: sympy.Symbol, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    return tr if e == t else _ext_constant(e, tr, t)


def _ext_add(e: sympy.Add, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    acc = _ext(e.args[0], tr, t)
    for a in e.args[1:]:
        acc = acc + _ext(a, tr, t)
    return acc


def _ext_mul(e: sympy.Mul, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    acc = _ext(e.args[0], tr, t)
    for a in e.args[1:]:
        acc = acc * _ext(a, tr, t)
    return acc


def _ext_pow(e: sympy.Pow, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    base_e, exp_e = e.args
    base = _ext(base_e, tr, t)
    if isinstance(exp_e, sympy.Integer):
        return base.ipow(int(exp_e))
    if not exp_e.has(t):
        return _ext_cpow(base, const_arb(exp_e), rational_of(exp_e))
    return _ext_exp(_ext(exp_e, tr, t) * _ext_log(base))


def _ext_unary(e: sympy.Expr, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    if len(e.args) != 1:
        _ext_unsupported(e, tr, t)
    return _EXT_UNARY[type(e)](_ext(e.args[0], tr, t))


def _ext_unsupported(e: sympy.Expr, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    if e.is_Atom:  # an atom outside sympy.Atom (e.g. a boolean): refused as a constant
        return _ext_constant(e, tr, t)
    raise UnsupportedExpression(f"unsupported function or node {type(e).__name__}: {e}")


def _ext_piecewise(e: sympy.Piecewise, tr: ExtInterval, t: sympy.Symbol) -> ExtInterval:
    result: ExtInterval | None = None
    for expr, regions in piecewise_regions(e, t):
        for reg in regions:
            a = _down(const_arb(reg.a))
            b: Endpoint = INF if reg.b is None else _up(const_arb(reg.b))
            if a > tr.hi or b < tr.lo:
                continue
            sub = ExtInterval(max(a, tr.lo), min(b, tr.hi))
            v = _ext(expr, sub, t)
            result = v if result is None else result.hull(v)
    if result is None:
        raise Undefined("no Piecewise branch applies")
    return result


_EXT_NODES: NodeDispatch[Callable[[sympy.Expr, ExtInterval, sympy.Symbol], ExtInterval]] = NodeDispatch(
    "eval_ext", _ext_unsupported
)
"""The node handlers of `eval_ext` (the evaluator node set of ``_expression_nodes``); a node
without t is a constant, enclosed by `const_arb`, whatever its type."""
_EXT_NODES.on(sympy.Rational)(_ext_rational)
_EXT_NODES.on(sympy.Symbol)(_ext_symbol)
_EXT_NODES.on(sympy.Atom)(_ext_constant)
_EXT_NODES.on(sympy.Add)(_ext_add)
_EXT_NODES.on(sympy.Mul)(_ext_mul)
_EXT_NODES.on(sympy.Pow)(_ext_pow)
_EXT_NODES.on(sympy.Piecewise)(_ext_piecewise)
_EXT_NODES.on(*_EXT_UNARY)(_ext_unary)
_EXT_NODES.decline((sympy.LambertW,), "no half-infinite enclosure of LambertW of t (a constant one is enclosed)")

