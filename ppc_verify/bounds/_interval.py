"""Rigorous enclosures of expression trees in ``t``: arb balls and half-infinite intervals.

Two evaluators share one node set (what the expression parser produces, plus what
``sympy.diff`` makes of it): numbers, ``pi``, ``E``, the symbol ``t``, ``Add``, ``Mul``, ``Pow``,
``exp, log, sin, cos, tan, sinh, cosh, tanh, atan``, ``Abs`` and ``Piecewise`` whose conditions
are relations between ``t`` and constants.

* `ArbFunction` compiles an expression into closures over `flint.arb` balls: the value at a ball
  of ``t`` is a ball containing every value on it. Whenever that cannot be guaranteed (log of a
  ball reaching 0, division by a ball containing 0, a real power of a ball reaching below 0, tan
  across a pole, any non-finite intermediate) the evaluation raises `Undefined` instead of
  returning a finite wrong ball. `Undefined` means "no information here", not a proof that the
  function is undefined.
* `eval_ext` encloses an expression over ``t`` in ``[lo, +inf)`` (or any interval with infinite
  ends) with `ExtInterval`: exact rational endpoints or ``±inf``, rounded outward.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import sympy
from flint import arb, ctx, fmpq

from .._errors import PPCVerifyError
from ._balls import arb_to_fraction as arb_to_fraction
from ._balls import fraction_to_arb as fraction_to_arb
from ._balls import working_precision as working_precision

__all__ = [
    "T",
    "ArbFunction",
    "ExtInterval",
    "Undefined",
    "UnsupportedExpression",
    "arb_to_fraction",
    "const_arb",
    "eval_ext",
    "as_expr",
    "fraction_to_arb",
    "sign_of_constant",
    "working_precision",
]

T = sympy.Symbol("t", real=True, nonnegative=True)
INF = math.inf

Endpoint = Fraction | float  # a float endpoint is always +inf or -inf
ArbFn = Callable[[arb], arb]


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


# --------------------------------------------------------------------------- conversions
# working_precision, arb_to_fraction, fraction_to_arb live in ._balls (sympy-free)


def _finite(x: arb) -> arb:
    if not x.is_finite():
        raise Undefined("non-finite intermediate value")
    return x


def _hull(a: arb, b: arb) -> arb:
    return a.union(b)


def _box(lo: arb, hi: arb) -> arb:
    """Ball containing the real interval [lo, hi] (exact points)."""
    return lo if lo == hi else lo.union(hi)


def _pow_point(p: arb, n: int) -> arb:
    """Ball containing p**n for an exact point p and n >= 1 (binary powering, rigorous)."""
    result = arb(1)
    base = p
    while n:
        if n & 1:
            result = result * base
        n >>= 1
        if n:
            base = base * base
    return result


def _arb_ipow(x: arb, n: int) -> arb:
    if n == 0:
        return arb(1)
    if n < 0:
        return _arb_recip(_arb_ipow(x, -n))
    if n == 1:
        return x
    lo, hi = x.lower(), x.upper()
    if n % 2 == 0:
        alo, ahi = x.abs_lower(), x.abs_upper()
        low = arb(0) if alo == 0 else _pow_point(alo, n).lower()
        return _finite(_box(low, _pow_point(ahi, n).upper()))
    return _finite(_box(_pow_point(lo, n).lower(), _pow_point(hi, n).upper()))


def _arb_recip(x: arb) -> arb:
    if x.lower() <= 0 <= x.upper():
        raise Undefined("division by a quantity that may be zero")
    return _finite(1 / x)


def _arb_point_pow(p: arb, r: arb, q: Fraction | None) -> arb:
    """p**r for an exact point p > 0 (q: the exponent as a rational, when it is one)."""
    if q is not None and q.denominator == 2:
        s = p.sqrt()
        return s if q.numerator == 1 else _arb_ipow_ball(s, q.numerator)
    return _finite((r * p.log()).exp())


def _arb_ipow_ball(x: arb, n: int) -> arb:
    # x > 0 here: repeated multiplication of a positive ball is monotone and rigorous.
    if n < 0:
        return _arb_recip(_arb_ipow_ball(x, -n))
    return _finite(_pow_point(x, n))


def _arb_cpow(x: arb, r: arb, q: Fraction | None, nonneg: bool = False) -> arb:
    """x**r for a constant non-integer exponent r (q: r as a rational, when it is one).

    ``nonneg``: the base is known to be >= 0 on the whole domain (sympy's assumptions on ``t``),
    so a ball reaching below 0 only by rounding of its radius is clamped at 0.
    """
    lo, hi = x.lower(), x.upper()
    if lo < 0 and nonneg and not hi < 0:
        lo = arb(0)
    if lo < 0:
        raise Undefined("real power of a quantity that may be negative")
    if r > 0:
        low = arb(0) if lo == 0 else _arb_point_pow(lo, r, q).lower()
        return _finite(_box(low, _arb_point_pow(hi, r, q).upper()))
    if r < 0:
        if lo == 0:
            raise Undefined("negative power of a quantity that may be zero")
        return _finite(
            _box(_arb_point_pow(hi, r, q).lower(), _arb_point_pow(lo, r, q).upper())
        )
    raise Undefined("power with an exponent of uncertain sign")


def _arb_log(x: arb) -> arb:
    if not x.lower() > 0:
        raise Undefined("log of a quantity that may be <= 0")
    return _finite(x.log())


def _arb_cosh(x: arb) -> arb:
    return _finite(x.cosh())


def _arb_atan(x: arb) -> arb:
    return _finite(x.atan())


_ARB_UNARY: dict[type, Callable[[arb], arb]] = {
    sympy.exp: lambda x: _finite(x.exp()),
    sympy.log: _arb_log,
    sympy.sin: lambda x: _finite(x.sin()),
    sympy.cos: lambda x: _finite(x.cos()),
    sympy.tan: lambda x: _finite(x.tan()),
    sympy.sinh: lambda x: _finite(x.sinh()),
    sympy.cosh: _arb_cosh,
    sympy.tanh: lambda x: _finite(x.tanh()),
    sympy.atan: _arb_atan,
    sympy.Abs: lambda x: _finite(abs(x)),
}


def _rational_of(e: sympy.Expr) -> Fraction | None:
    if isinstance(e, sympy.Rational):
        return Fraction(int(e.p), int(e.q))
    return None


def _number_arb(e: sympy.Expr) -> arb:
    """Ball of a sympy atom that is a number."""
    if isinstance(e, sympy.Integer):
        return arb(int(e))
    if isinstance(e, sympy.Rational):
        return arb(fmpq(int(e.p), int(e.q)))
    if isinstance(e, sympy.Float):
        sign, man, exp, _bc = e._mpf_
        if not man and exp:  # inf / nan
            raise Undefined(f"non-finite number {e}")
        v = Fraction(int(man) * 2**exp) if exp >= 0 else Fraction(int(man), 2 ** (-exp))
        return fraction_to_arb(-v if sign else v)
    if e is sympy.pi:
        return arb.pi()
    if e is sympy.E:
        return arb.const_e()
    if e in (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise Undefined(f"non-finite number {e}")
    raise UnsupportedExpression(f"unsupported constant {e}")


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


# --------------------------------------------------------------------------- arb compilation


class ArbFunction:
    """An expression in ``t`` compiled to arb closures (one compilation per precision).

    ``f(x)`` returns a ball containing ``{expr(s) : s in x}`` or raises `Undefined`.
    Raises `UnsupportedExpression` at the first call when a node is not supported.
    """

    def __init__(self, expr: sympy.Expr, t: sympy.Symbol = T) -> None:
        self.expr = as_expr(expr)
        self.t = t
        self._cache: dict[int, ArbFn] = {}

    def __call__(self, x: arb) -> arb:
        prec = ctx.prec
        fn = self._cache.get(prec)
        if fn is None:
            fn = self._cache[prec] = _compile(self.expr, self.t)
        return fn(x)


def const_arb(expr: sympy.Expr) -> arb:
    """Ball of a constant expression at the current precision (raises `Undefined`)."""
    return _compile(as_expr(expr), T)(arb(0))


def _const(v: arb) -> ArbFn:
    return lambda _x: v


def _compile(e: sympy.Expr, t: sympy.Symbol) -> ArbFn:
    if not e.has(t):
        if e.is_Atom:
            return _const(_number_arb(e))
        return _const(_compile_node(e, t)(arb(0)))
    return _compile_node(e, t)


def _compile_node(e: sympy.Expr, t: sympy.Symbol) -> ArbFn:
    if e == t:
        return lambda x: x
    if e.is_Atom:
        if isinstance(e, sympy.Symbol):
            raise UnsupportedExpression(f"unknown symbol {e}")
        v = _number_arb(e)
        return _const(v)
    if isinstance(e, sympy.Add):
        parts = [_compile(a, t) for a in e.args]

        def add(x: arb) -> arb:
            s = parts[0](x)
            for p in parts[1:]:
                s = s + p(x)
            return _finite(s)

        return add
    if isinstance(e, sympy.Mul):
        parts = [_compile(a, t) for a in e.args]

        def mul(x: arb) -> arb:
            s = parts[0](x)
            for p in parts[1:]:
                s = s * p(x)
            return _finite(s)

        return mul
    if isinstance(e, sympy.Pow):
        return _compile_pow(e, t)
    if isinstance(e, sympy.Piecewise):
        return _compile_piecewise(e, t)
    if isinstance(e, sympy.LambertW):
        arg = _compile(e.args[0], t)
        branch = int(e.args[1]) if len(e.args) > 1 else 0
        if branch not in (0, -1):
            raise UnsupportedExpression(f"unsupported LambertW branch in {e}")
        return lambda x: _finite(arg(x).lambertw(branch=branch))
    fn = _ARB_UNARY.get(type(e))
    if fn is not None and len(e.args) == 1:
        arg = _compile(e.args[0], t)
        return lambda x: fn(arg(x))
    raise UnsupportedExpression(f"unsupported function or node {type(e).__name__}: {e}")


def _compile_pow(e: sympy.Pow, t: sympy.Symbol) -> ArbFn:
    base_e, exp_e = e.args
    base = _compile(base_e, t)
    if isinstance(exp_e, sympy.Integer):
        n = int(exp_e)
        if n == -1:
            return lambda x: _arb_recip(base(x))
        return lambda x: _arb_ipow(base(x), n)
    if not exp_e.has(t):
        q = _rational_of(exp_e)
        r = _compile(exp_e, t)(arb(0))
        nonneg = bool(base_e.is_nonnegative)
        return lambda x: _arb_cpow(base(x), r, q, nonneg)
    expo = _compile(exp_e, t)

    def gpow(x: arb) -> arb:
        b = base(x)
        return _finite((expo(x) * _arb_log(b)).exp())

    return gpow


def _compile_piecewise(e: sympy.Piecewise, t: sympy.Symbol) -> ArbFn:
    branches: list[tuple[ArbFn, list[tuple[arb, arb | None]]]] = []
    for expr, regions in piecewise_regions(e, t):
        bounds = []
        for reg in regions:
            a = _compile(reg.a, t)(arb(0)).lower()
            b = None if reg.b is None else _compile(reg.b, t)(arb(0)).upper()
            bounds.append((a, b))
        branches.append((_compile(expr, t), bounds))

    def piecewise(x: arb) -> arb:
        xl, xu = x.lower(), x.upper()
        result: arb | None = None
        for fn, bounds in branches:
            for a, b in bounds:
                if a > xu or (b is not None and b < xl):
                    continue
                lo = a if a > xl else xl
                hi = xu if b is None or b > xu else b
                v = fn(_box(lo, hi))
                result = v if result is None else _hull(result, v)
        if result is None:
            raise Undefined("no Piecewise branch applies")
        return result

    return piecewise


# --------------------------------------------------------------------------- ExtInterval


def _is_inf(x: Endpoint) -> bool:
    return isinstance(x, float) and math.isinf(x)


def _down(x: arb) -> Endpoint:
    """Lower endpoint of a ball: exact, or rounded down when extreme (see `_end`)."""
    return _end(_finite(x).lower(), up=False)


def _up(x: arb) -> Endpoint:
    return _end(_finite(x).upper(), up=True)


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
        return _box(_to_arb(self.lo).lower(), _to_arb(self.hi).upper())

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
    return _monotone(x, _arb_log, -INF, INF)


def _ext_exp(x: ExtInterval) -> ExtInterval:
    return _monotone(x, lambda a: _finite(a.exp()), Fraction(0), INF)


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
    return _arb_cpow(p, r, q)


def _ext_sincos(x: ExtInterval, f: Callable[[arb], arb]) -> ExtInterval:
    unit = ExtInterval(Fraction(-1), Fraction(1))
    if not x.is_bounded():
        return unit
    v = ExtInterval.from_arb(f(x.to_arb()))
    return ExtInterval(max(v.lo, unit.lo), min(v.hi, unit.hi))


def _ext_tan(x: ExtInterval) -> ExtInterval:
    if not x.is_bounded():
        raise Undefined("tan over an unbounded interval")
    return ExtInterval.from_arb(_finite(x.to_arb().tan()))


def _ext_cosh(x: ExtInterval) -> ExtInterval:
    def ch(e: Endpoint) -> Endpoint:
        return INF if _is_inf(e) else _up(_to_arb(e).cosh())

    if x.contains_zero():
        return ExtInterval(Fraction(1), max(ch(x.lo), ch(x.hi)))
    # cosh is even: on an interval of one sign it is the increasing image of |x|.
    return _monotone(x if x.lo > 0 else -x, lambda a: _finite(a.cosh()), INF, INF)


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
    return _monotone(x, _arb_atan, -_half_pi(True), _half_pi(True))


_EXT_UNARY: dict[type, Callable[[ExtInterval], ExtInterval]] = {
    sympy.exp: _ext_exp,
    sympy.log: _ext_log,
    sympy.sin: lambda x: _ext_sincos(x, lambda a: a.sin()),
    sympy.cos: lambda x: _ext_sincos(x, lambda a: a.cos()),
    sympy.tan: _ext_tan,
    sympy.sinh: lambda x: _monotone(x, lambda a: _finite(a.sinh()), -INF, INF),
    sympy.cosh: _ext_cosh,
    sympy.tanh: lambda x: _monotone(x, lambda a: _finite(a.tanh()), Fraction(-1), Fraction(1)),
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
    if isinstance(e, sympy.Rational):
        return ExtInterval.point(Fraction(int(e.p), int(e.q)))
    if not e.has(t):
        return ExtInterval.from_arb(const_arb(e))
    if e == t:
        return tr
    if isinstance(e, sympy.Add):
        acc = _ext(e.args[0], tr, t)
        for a in e.args[1:]:
            acc = acc + _ext(a, tr, t)
        return acc
    if isinstance(e, sympy.Mul):
        acc = _ext(e.args[0], tr, t)
        for a in e.args[1:]:
            acc = acc * _ext(a, tr, t)
        return acc
    if isinstance(e, sympy.Pow):
        base_e, exp_e = e.args
        base = _ext(base_e, tr, t)
        if isinstance(exp_e, sympy.Integer):
            return base.ipow(int(exp_e))
        if not exp_e.has(t):
            return _ext_cpow(base, const_arb(exp_e), _rational_of(exp_e))
        return _ext_exp(_ext(exp_e, tr, t) * _ext_log(base))
    if isinstance(e, sympy.Piecewise):
        return _ext_piecewise(e, tr, t)
    fn = _EXT_UNARY.get(type(e))
    if fn is not None and len(e.args) == 1:
        return fn(_ext(e.args[0], tr, t))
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


def sign_of_constant(
    expr: sympy.Expr, *, max_prec: int = 2048, exact_seconds: float | None = 2.0
) -> int | None:
    """Rigorous sign (-1, 0, +1) of a real constant expression; None when undecided.

    Balls at increasing precision decide a nonzero sign; a zero is accepted only when sympy
    proves the expression equal to 0 (``equals``/``simplify``) within ``exact_seconds``.
    """
    from .._budget import time_limit
    from .._errors import BudgetExceeded

    e = as_expr(expr)
    if e.free_symbols:
        raise ValueError(f"not a constant: {e}")
    if isinstance(e, sympy.Rational):
        return int(bool(e > 0)) - int(bool(e < 0))
    prec = 64
    while prec <= max_prec:
        with working_precision(prec):
            try:
                v = const_arb(e)
            except (Undefined, UnsupportedExpression):
                return None
            if v > 0:
                return 1
            if v < 0:
                return -1
            if v.is_zero():
                return 0
        prec *= 2
    try:
        with time_limit(exact_seconds, "exact zero test"):
            if e.equals(0) is True or sympy.simplify(e) == 0:
                return 0
    except BudgetExceeded:
        return None
    return None
