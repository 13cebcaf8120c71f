"""Truncated Taylor series in time with arb-ball coefficients, as an `Arithmetic` of the closed loop.

`SERIES` evaluates `ppc_verify.closed_loop.ClosedLoop` on python-flint's `arb_series`: every
value is a power series in ``τ = t − t₀`` truncated at ``flint.ctx.cap`` terms, each coefficient
a ball that contains the exact coefficient for every point of the argument balls (python-flint's
series arithmetic rounds outward). ``artanh s = (ln(1 + s) − ln(1 − s))/2``. `series_length`
sets the truncation for a block. A transformation written as an expression is evaluated from
its tree (`SeriesFunction`, at the end of this module).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from fractions import Fraction
from typing import Any

from flint import arb_series, ctx

from ._bounds_adapter import fraction_to_arb

__all__ = ["EXACT", "SERIES", "SeriesFunction", "series_length"]

EXACT = 1 << 20
"""The series precision of an exact polynomial (python-flint tracks ``O(τ^prec)`` per series and
keeps the smallest of the operands': a constant built without it would truncate everything)."""


class _Series:
    name = "arb-series"

    def constant(self, value: Fraction | int) -> Any:
        return arb_series([fraction_to_arb(Fraction(value))], prec=EXACT)

    def atanh(self, x: Any) -> Any:
        return (arb_series.log(1 + x) - arb_series.log(1 - x)) / 2

    def tan(self, x: Any) -> Any:
        return arb_series.tan(x)

    def pi(self) -> Any:
        from flint import arb

        return arb_series([arb.pi()], prec=EXACT)

    def function(self, expr: Any, symbol: Any) -> Callable[[Any], Any]:
        # a transformation written as an expression: its tree over arb_series (`SeriesFunction`)
        return SeriesFunction(expr, symbol)


SERIES = _Series()
"""The closed loop's arithmetic over truncated arb power series in time."""


@contextlib.contextmanager
def series_length(terms: int) -> Iterator[None]:
    """Truncate every series operation of the block after ``terms`` coefficients."""
    old = ctx.cap
    ctx.cap = max(int(terms), 1)
    try:
        yield
    finally:
        ctx.cap = old


# --------------------------------------------------------------------------- expressions over series
# A transformation ε(s) written as an expression (and sympy's derivatives of its tree: J, F = J ε,
# F') evaluated over arb_series, node by node, like `ppc_verify.bounds`' `ArbFunction` over arb.
# Every function is python-flint's rigorous series function; where one is not defined on the
# argument's constant term (log or sqrt of a ball reaching ≤ 0, tan across a pole, 1/x with 0 in
# the ball) python-flint returns NaN coefficients, never a finite wrong one, and the prover's
# finiteness checks stop the step. A node without a rigorous series form is refused when the
# function is built (`UnsupportedExpression`): the prover then refuses the design.

SeriesFn = Callable[[Any], Any]


def _series_constant(value: Any) -> Any:
    return arb_series([value], prec=EXACT)


def _nan() -> Any:
    from flint import arb

    return arb("nan")


def _constant_ball(expr: Any, symbol: Any) -> Any:
    """The ball of a constant subtree (the bounds engine's arb evaluator; NaN where it is undefined)."""
    from flint import arb

    from ._bounds_adapter import ArbFunction, Undefined

    try:
        return ArbFunction(expr, symbol)(arb(0))
    except Undefined:
        return _nan()


def _sinh(x: Any) -> Any:
    return (arb_series.exp(x) - arb_series.exp(-x)) / 2


def _cosh(x: Any) -> Any:
    return (arb_series.exp(x) + arb_series.exp(-x)) / 2


def _tanh(x: Any) -> Any:
    e = arb_series.exp(2 * x)
    return (e - 1) * arb_series.inv(e + 1)


def _series_unary() -> dict[type, SeriesFn]:
    import sympy

    return {
        sympy.exp: arb_series.exp, sympy.log: arb_series.log, sympy.sin: arb_series.sin,
        sympy.cos: arb_series.cos, sympy.tan: arb_series.tan, sympy.atan: arb_series.atan,
        sympy.sinh: _sinh, sympy.cosh: _cosh, sympy.tanh: _tanh,
    }


def _power(base: SeriesFn, n: int) -> SeriesFn:
    if n == 0:
        return lambda x: _series_constant(1)
    if n > 0:
        return lambda x: base(x) ** n
    return lambda x: arb_series.inv(base(x)) ** (-n)


def _compile_series(expr: Any, symbol: Any) -> SeriesFn:
    """``expr`` (a sympy tree in ``symbol``) as a function of an arb_series."""
    import sympy

    from ._bounds_adapter import UnsupportedExpression

    if not expr.has(symbol):
        c = _constant_ball(expr, symbol)
        return lambda x: _series_constant(c)
    if expr == symbol:
        return lambda x: x
    if isinstance(expr, (sympy.Add, sympy.Mul)):
        parts = [_compile_series(a, symbol) for a in expr.args]
        add = isinstance(expr, sympy.Add)

        def combine(x: Any) -> Any:
            acc = parts[0](x)
            for p in parts[1:]:
                acc = acc + p(x) if add else acc * p(x)
            return acc

        return combine
    if isinstance(expr, sympy.Pow):
        base_e, exp_e = expr.args
        base = _compile_series(base_e, symbol)
        if isinstance(exp_e, sympy.Integer):
            return _power(base, int(exp_e))
        if isinstance(exp_e, sympy.Rational) and exp_e.q == 2:
            half = int(exp_e.p)
            root = arb_series.sqrt if half > 0 else arb_series.rsqrt
            return _power(lambda x: root(base(x)), abs(half))
        if not exp_e.has(symbol):
            r = _constant_ball(exp_e, symbol)
            return lambda x: base(x) ** r
        expo = _compile_series(exp_e, symbol)
        return lambda x: arb_series.exp(expo(x) * arb_series.log(base(x)))
    unary = _series_unary().get(type(expr))
    if unary is not None and len(expr.args) == 1:
        arg = _compile_series(expr.args[0], symbol)
        return lambda x: unary(arg(x))
    raise UnsupportedExpression(f"no rigorous Taylor-series evaluation of {type(expr).__name__} "
                                f"(in {expr}): the prover cannot integrate this transformation")


class SeriesFunction:
    """An expression in ``symbol`` (a sympy tree) as a function of arb_series values.

    Built from the tree (never from text); raises `UnsupportedExpression` when built if a node
    has no rigorous series form (Abs, Piecewise, ...). The value at a series ``x`` is a series
    whose coefficients enclose those of ``expr(x)`` for every point of ``x``'s coefficient balls,
    NaN where ``expr`` is not analytic at the constant term (see above). Constants are compiled at
    the working precision, again for each other precision."""

    def __init__(self, expr: Any, symbol: Any) -> None:
        self.expr = expr
        self.symbol = symbol
        self._cache: dict[int, SeriesFn] = {ctx.prec: _compile_series(expr, symbol)}

    def __call__(self, x: Any) -> Any:
        fn = self._cache.get(ctx.prec)
        if fn is None:
            fn = self._cache[ctx.prec] = _compile_series(self.expr, self.symbol)
        return fn(x)
