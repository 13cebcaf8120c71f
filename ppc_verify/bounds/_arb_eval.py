"""Rigorous arb-ball evaluation of expression trees in ``t`` (`ArbFunction`), and constants.

`ArbFunction` compiles an expression (the node set of ``_expression_nodes``) into closures over
`flint.arb` balls: the value at a ball of ``t`` is a ball containing every value on it. Whenever
that cannot be guaranteed (log of a ball reaching 0, division by a ball containing 0, a real
power of a ball reaching below 0, tan across a pole, any non-finite intermediate) the evaluation
raises `Undefined` instead of returning a finite wrong ball. `Undefined` means "no information
here", not a proof that the function is undefined. `sign_of_constant` decides the sign of a
constant expression rigorously. See docs/theory.md, "Computing ᾱ".
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import sympy
from flint import arb, ctx, fmpq

from ..expressions import NodeDispatch
from ._expression_nodes import T, Undefined, UnsupportedExpression, as_expr, piecewise_regions, rational_of
from ._flint_exact import fraction_to_arb, working_precision

__all__ = [
    "ArbFunction",
    "arb_atan",
    "arb_log",
    "arb_real_power",
    "const_arb",
    "finite_ball",
    "interval_ball",
    "sign_of_constant",
]

ArbFn = Callable[[arb], arb]


def finite_ball(x: arb) -> arb:
    """x itself when finite; raises `Undefined` otherwise (never a finite wrong ball)."""
    if not x.is_finite():
        raise Undefined("non-finite intermediate value")
    return x


def _hull(a: arb, b: arb) -> arb:
    return a.union(b)


def interval_ball(lo: arb, hi: arb) -> arb:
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
        return finite_ball(interval_ball(low, _pow_point(ahi, n).upper()))
    return finite_ball(interval_ball(_pow_point(lo, n).lower(), _pow_point(hi, n).upper()))


def _arb_recip(x: arb) -> arb:
    if x.lower() <= 0 <= x.upper():
        raise Undefined("division by a quantity that may be zero")
    return finite_ball(1 / x)


def _arb_point_pow(p: arb, r: arb, q: Fraction | None) -> arb:
    """p**r for an exact point p > 0 (q: the exponent as a rational, when it is one)."""
    if q is not None and q.denominator == 2:
        s = p.sqrt()
        return s if q.numerator == 1 else _arb_ipow_ball(s, q.numerator)
    return finite_ball((r * p.log()).exp())


def _arb_ipow_ball(x: arb, n: int) -> arb:
    # x > 0 here: repeated multiplication of a positive ball is monotone and rigorous.
    if n < 0:
        return _arb_recip(_arb_ipow_ball(x, -n))
    return finite_ball(_pow_point(x, n))


def arb_real_power(x: arb, r: arb, q: Fraction | None, nonneg: bool = False) -> arb:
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
        return finite_ball(interval_ball(low, _arb_point_pow(hi, r, q).upper()))
    if r < 0:
        if lo == 0:
            raise Undefined("negative power of a quantity that may be zero")
        return finite_ball(
            interval_ball(_arb_point_pow(hi, r, q).lower(), _arb_point_pow(lo, r, q).upper())
        )
    raise Undefined("power with an exponent of uncertain sign")


def arb_log(x: arb) -> arb:
    """Ball of log on a ball certainly > 0 (else `Undefined`)."""
    if not x.lower() > 0:
        raise Undefined("log of a quantity that may be <= 0")
    return finite_ball(x.log())


def _arb_cosh(x: arb) -> arb:
    return finite_ball(x.cosh())


def arb_atan(x: arb) -> arb:
    """Ball of atan."""
    return finite_ball(x.atan())


_ARB_UNARY: dict[type, Callable[[arb], arb]] = {
    sympy.exp: lambda x: finite_ball(x.exp()),
    sympy.log: arb_log,
    sympy.sin: lambda x: finite_ball(x.sin()),
    sympy.cos: lambda x: finite_ball(x.cos()),
    sympy.tan: lambda x: finite_ball(x.tan()),
    sympy.sinh: lambda x: finite_ball(x.sinh()),
    sympy.cosh: _arb_cosh,
    sympy.tanh: lambda x: finite_ball(x.tanh()),
    sympy.atan: arb_atan,
    sympy.Abs: lambda x: finite_ball(abs(x)),
}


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
    return _ARB_NODES.handler(type(e))(e, t)


def _compile_symbol(e: sympy.Symbol, t: sympy.Symbol) -> ArbFn:
    if e == t:
        return lambda x: x
    raise UnsupportedExpression(f"unknown symbol {e}")


def _compile_atom(e: sympy.Expr, t: sympy.Symbol) -> ArbFn:
    v = _number_arb(e)
    return _const(v)


def _compile_add(e: sympy.Add, t: sympy.Symbol) -> ArbFn:
    parts = [_compile(a, t) for a in e.args]

    def add(x: arb) -> arb:
        s = parts[0](x)
        for p in parts[1:]:
            s = s + p(x)
        return finite_ball(s)

    return add


def _compile_mul(e: sympy.Mul, t: sympy.Symbol) -> ArbFn:
    parts = [_compile(a, t) for a in e.args]

    def mul(x: arb) -> arb:
        s = parts[0](x)
        for p in parts[1:]:
            s = s * p(x)
        return finite_ball(s)

    return mul


def _compile_lambertw(e: sympy.LambertW, t: sympy.Symbol) -> ArbFn:
    arg = _compile(e.args[0], t)
    branch = int(e.args[1]) if len(e.args) > 1 else 0
    if branch not in (0, -1):
        raise UnsupportedExpression(f"unsupported LambertW branch in {e}")
    return lambda x: finite_ball(arg(x).lambertw(branch=branch))


def _compile_unary(e: sympy.Expr, t: sympy.Symbol) -> ArbFn:
    if len(e.args) != 1:
        _compile_other(e, t)
    fn = _ARB_UNARY[type(e)]
    arg = _compile(e.args[0], t)
    return lambda x: fn(arg(x))


def _compile_other(e: sympy.Expr, t: sympy.Symbol) -> ArbFn:
    if e.is_Atom:  # an atom outside sympy.Atom (e.g. a boolean): refused as a constant
        return _compile_atom(e, t)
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
        q = rational_of(exp_e)
        r = _compile(exp_e, t)(arb(0))
        nonneg = bool(base_e.is_nonnegative)
        return lambda x: arb_real_power(base(x), r, q, nonneg)
    expo = _compile(exp_e, t)

    def gpow(x: arb) -> arb:
        b = base(x)
        return finite_ball((expo(x) * arb_log(b)).exp())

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
                v = fn(interval_ball(lo, hi))
                result = v if result is None else _hull(result, v)
        if result is None:
            raise Undefined("no Piecewise branch applies")
        return result

    return piecewise


_ARB_NODES: NodeDispatch[Callable[[sympy.Expr, sympy.Symbol], ArbFn]] = NodeDispatch(
    "ArbFunction", _compile_other
)
"""The node compilers of `ArbFunction`: the evaluator node set of ``_expression_nodes``
(`TREE_NODES`, Abs) and LambertW; every other node is `UnsupportedExpression`."""
_ARB_NODES.on(sympy.Symbol)(_compile_symbol)
_ARB_NODES.on(sympy.Atom)(_compile_atom)
_ARB_NODES.on(sympy.Add)(_compile_add)
_ARB_NODES.on(sympy.Mul)(_compile_mul)
_ARB_NODES.on(sympy.Pow)(_compile_pow)
_ARB_NODES.on(sympy.Piecewise)(_compile_piecewise)
_ARB_NODES.on(sympy.LambertW)(_compile_lambertw)
_ARB_NODES.on(*_ARB_UNARY)(_compile_unary)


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
