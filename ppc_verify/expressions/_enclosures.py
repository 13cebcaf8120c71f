"""Rigorous enclosures of constant subexpressions: every constant is provably real and bounded.

Each sympy node the walker builds is scanned here (docs/design-format.md, "performance"): an
mpmath interval enclosure at 256 bits must lie within ``±2**max_magnitude_bits``, which also
refuses division by a constant not provably non-zero and ``log`` or fractional powers of
constants not provably positive. A refusal is a :class:`Refusal`, which the caller turns into an
:class:`~ppc_verify._errors.ExpressionError` with the position of the offending token.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import sympy
from mpmath.ctx_iv import MPIntervalContext
from mpmath.ctx_mp import MPContext

from .._limits import ExpressionLimits
from ._dispatch import NodeDispatch
from ._grammar import VARIABLES

__all__ = ["ConstantBounds", "Refusal", "rational_bits", "short"]

_VARIABLES = frozenset(VARIABLES.values())

# Interval arithmetic in private contexts (never touch mpmath's global precision).
_IV = MPIntervalContext()
_IV.prec = 256
_MP = MPContext()
_MP.prec = 320
_TANH_CLAMP = 400
_MISSING = object()


class Refusal(Exception):
    """Raised below the node level; turned into an ExpressionError with a position."""


def short(expr: object, limit: int = 60) -> str:
    """A printable, truncated form of a sympy expression for messages."""
    try:
        text = str(expr)
    except (ValueError, RecursionError):  # e.g. an integer with too many digits for str()
        return "<expression>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def rational_bits(value: sympy.Rational) -> int:
    """Bit size of the larger of the numerator and denominator."""
    return max(abs(int(value.p)).bit_length(), int(value.q).bit_length())


class ConstantBounds:
    """The enclosures of one parse (memoized by node) and the magnitude limits they obey."""

    def __init__(self, limits: ExpressionLimits) -> None:
        self.limits = limits
        self.enclosures: dict[sympy.Basic, Any] = {}
        self.nesting: dict[sympy.Basic, int] = {}
        self.bound = _IV.mpf(2) ** limits.max_magnitude_bits
        self.exp_limit = limits.max_magnitude_bits * math.log(2) + 1

    def is_positive(self, value: sympy.Expr) -> bool | None:
        """Whether the constant ``value`` is > 0, decided exactly (None: undecided)."""
        if value == 0:
            return False
        try:
            enc = self.scan(value)
        except Refusal:
            return None
        if enc.a > 0:
            return True
        if enc.b <= 0:
            return False
        # The interval is too wide to decide: ask sympy (safe, every constant is bounded).
        decided = value.is_positive
        return None if decided is None else bool(decided)


    def nesting_of(self, expr: sympy.Basic) -> int:
        """How deeply function applications nest inside ``expr``."""
        hit = self.nesting.get(expr)
        if hit is None:
            inner = max((self.nesting_of(arg) for arg in expr.args), default=0)
            hit = inner + 1 if isinstance(expr, sympy.Function) else inner
            self.nesting[expr] = hit
        return hit

    def scan(self, expr: sympy.Basic) -> Any:
        """Enclosure of a constant expression (None if it depends on t); checks every node."""
        hit = self.enclosures.get(expr, _MISSING)
        if hit is not _MISSING:
            return hit
        try:
            result = self._scan(expr)
        except (ArithmeticError, ValueError) as exc:  # mpmath on an odd interval
            raise Refusal(f"the constant '{short(expr)}' cannot be bounded "
                          f"({type(exc).__name__})") from exc
        self.enclosures[expr] = result
        return result

    def _scan(self, e: sympy.Basic) -> Any:
        return _SCAN.handler(type(e))(self, e)

    def _refuse_special(self, e: sympy.Basic) -> Any:
        raise Refusal(_SPECIAL[type(e)])

    def _symbol(self, e: sympy.Symbol) -> Any:
        if e in _VARIABLES:  # equal, not identical: sympy may rebuild the symbol after a cache clear
            return None
        raise Refusal(f"unexpected symbol '{e}'")

    def _rational(self, e: sympy.Rational) -> Any:
        bits = rational_bits(e)
        if bits > self.limits.max_constant_bits:
            raise Refusal(f"an exact constant needs {bits} bits "
                          f"(at most {self.limits.max_constant_bits})")
        return self.bounded(_IV.mpf(int(e.p)) / int(e.q), e)

    def _pi(self, e: sympy.Basic) -> Any:
        return _IV.pi

    def _e(self, e: sympy.Basic) -> Any:
        return _IV.e

    def _boolean(self, e: sympy.Basic) -> Any:
        return None

    def _condition(self, e: sympy.Basic) -> Any:
        for arg in e.args:
            self.scan(arg)
        return None

    def _add_mul(self, e: sympy.Basic) -> Any:
        parts = [self.scan(arg) for arg in e.args]
        if any(part is None for part in parts):
            return None
        acc = parts[0]
        for part in parts[1:]:
            acc = acc + part if e.is_Add else acc * part
        return self.bounded(acc, e)

    def _pow(self, e: sympy.Basic) -> Any:
        base, exponent = e.args
        if base.is_Number and base.is_negative and exponent.is_Rational \
                and not exponent.is_Integer:
            raise Refusal(f"complex value: '{short(e)}' is a fractional power of a "
                          "negative number")
        eb, ex = self.scan(base), self.scan(exponent)
        if ex is None:
            if eb is not None and not eb.a > 0:
                raise Refusal(f"the base '{short(base)}' of a power with a non-constant "
                              "exponent must be positive")
            return None
        if eb is None:
            return None
        if exponent.is_Rational:
            return self.bounded(self.interval_power(eb, int(exponent.p),
                                                    int(exponent.q), base), e)
        if not eb.a > 0:
            raise Refusal(f"the base of '{short(e)}' must be positive")
        logged = self.bounded(_IV.log(eb) * ex, e)
        if logged.b > self.exp_limit:
            raise Refusal(f"the constant '{short(e)}' is too large")
        return self.bounded(_IV.exp(logged), e)

    def _function(self, e: sympy.Basic) -> Any:
        if len(e.args) != 1:
            self._unsupported(e)
        name = type(e).__name__
        inner = self.scan(e.args[0])
        if name not in _INTERVAL_FUNCTIONS:
            raise Refusal(f"unsupported subexpression '{short(e)}'")
        if inner is None:
            return None
        return self.bounded(self.interval_function(name, inner, e.args[0]), e)

    def _unsupported(self, e: sympy.Basic) -> Any:
        raise Refusal(f"unsupported subexpression '{short(e)}'")

    def bounded(self, enc: Any, expr: sympy.Basic | None) -> Any:
        """Refuse enclosures that are unbounded or exceed the magnitude limit."""
        if not (enc.a >= -self.bound and enc.b <= self.bound):
            what = f"the constant '{short(expr)}'" if expr is not None else "a constant"
            if enc.a == -_IV.inf or enc.b == _IV.inf:
                raise Refusal(f"{what} cannot be bounded (division by a value that may be "
                              "zero, or a pole)")
            raise Refusal(f"{what} is too large: its magnitude may exceed "
                          f"2**{self.limits.max_magnitude_bits}")
        return enc

    def interval_power(self, eb: Any, p: int, q: int, base: sympy.Basic) -> Any:
        if q == 1:
            if p < 0 and not (eb.a > 0 or eb.b < 0):
                raise Refusal(f"'{short(base)}' cannot be shown to be non-zero but is raised "
                              "to a negative power")
            magnitude = max(abs(eb.a), abs(eb.b))
            if magnitude > 1 and p > 0:
                bits = float(_IV.log(magnitude).b) / math.log(2)
                if bits * p > self.limits.max_magnitude_bits + 1:
                    raise Refusal(f"the power '{short(base)}'**{p} is too large")
            return eb**p
        if eb.b < 0:
            raise Refusal(f"complex value: fractional power of the negative constant "
                          f"'{short(base)}'")
        if eb.a < 0:
            raise Refusal(f"cannot show that '{short(base)}', raised to a fractional power, "
                          "is not negative")
        if p < 0 and not eb.a > 0:
            raise Refusal(f"'{short(base)}' cannot be shown to be non-zero but is raised "
                          "to a negative power")
        return eb ** (_IV.mpf(p) / q)

    def interval_function(self, name: str, x: Any, arg: sympy.Basic) -> Any:
        if name == "exp":
            if x.b > self.exp_limit:
                raise Refusal(f"exp({short(arg)}) is too large")
            return _IV.exp(x)
        if name == "log":
            if x.b <= 0:
                raise Refusal(f"log of the non-positive constant '{short(arg)}'")
            if not x.a > 0:
                raise Refusal(f"cannot show that the argument '{short(arg)}' of log is "
                              "positive")
            return _IV.log(x)
        if name in ("sinh", "cosh"):
            if max(abs(x.a), abs(x.b)) > self.exp_limit:
                raise Refusal(f"{name}({short(arg)}) is too large")
            up, down = _IV.exp(x), _IV.exp(-x)
            return (up - down) / 2 if name == "sinh" else (up + down) / 2
        if name == "tanh":
            return _interval_tanh(x)
        if name == "atan":
            return _interval_atan(x)
        if name == "Abs":
            return abs(x)
        if name in ("sin", "cos", "tan", "cot", "sec", "csc"):
            sin, cos = _IV.sin(x), _IV.cos(x)
            table = {"sin": sin, "cos": cos}
            if name in table:
                return table[name]
            num, den = {"tan": (sin, cos), "cot": (cos, sin), "sec": (1, cos),
                        "csc": (1, sin)}[name]
            if not (den.a > 0 or den.b < 0):
                raise Refusal(f"{name}({short(arg)}) cannot be bounded (near a pole)")
            return num / den
        raise Refusal(f"unsupported function '{name}'")


_INTERVAL_FUNCTIONS = frozenset(
    {"exp", "log", "sin", "cos", "tan", "cot", "sec", "csc", "sinh", "cosh", "tanh", "atan",
     "Abs"}
)


_SPECIAL: dict[type, str] = {
    type(sympy.S.ComplexInfinity): "division by zero",
    type(sympy.S.NaN): "undefined value (nan)",
    type(sympy.S.Infinity): "infinite value",
    type(sympy.S.NegativeInfinity): "infinite value",
    type(sympy.S.ImaginaryUnit): "complex value (e.g. sqrt or log of a negative number)",
}

_SCAN: NodeDispatch[Callable[..., Any]] = NodeDispatch("ConstantBounds", ConstantBounds._unsupported)
"""The node handlers of `ConstantBounds.scan`: `TREE_NODES`, `CONDITION_NODES` and the special
values sympy may produce (each refused with its own message)."""
_SCAN.on(*_SPECIAL)(ConstantBounds._refuse_special)
_SCAN.on(sympy.Symbol)(ConstantBounds._symbol)
_SCAN.on(sympy.Rational)(ConstantBounds._rational)
_SCAN.on(type(sympy.pi))(ConstantBounds._pi)
_SCAN.on(type(sympy.E))(ConstantBounds._e)
_SCAN.on(sympy.logic.boolalg.BooleanAtom)(ConstantBounds._boolean)
_SCAN.on(sympy.core.relational.Relational, sympy.Piecewise,
         sympy.functions.elementary.piecewise.ExprCondPair)(ConstantBounds._condition)
_SCAN.on(sympy.Add, sympy.Mul)(ConstantBounds._add_mul)
_SCAN.on(sympy.Pow)(ConstantBounds._pow)
_SCAN.on(sympy.Function)(ConstantBounds._function)


def _tanh_point(v: Any) -> Any:
    return 1 - 2 / (_IV.exp(2 * v) + 1)


def _interval_tanh(x: Any) -> Any:
    """tanh is increasing: enclose it from its (clamped) endpoints."""
    lo = _IV.mpf(-1) if x.a < -_TANH_CLAMP else _tanh_point(_IV.mpf(min(x.a, _TANH_CLAMP))).a
    hi = _IV.mpf(1) if x.b > _TANH_CLAMP else _tanh_point(_IV.mpf(max(x.b, -_TANH_CLAMP))).b
    return _IV.mpf([lo, hi])


def _interval_atan(x: Any) -> Any:
    """atan is increasing: evaluate the endpoints at higher precision and widen outward."""
    if x.a == -_IV.inf or x.b == _IV.inf:
        return _IV.mpf([-2, 2])
    ends = []
    for raw, direction in ((x._mpi_[0], -1), (x._mpi_[1], 1)):
        value = _MP.atan(_MP.make_mpf(raw))
        slack = abs(value) * _MP.mpf(2) ** -250 + _MP.mpf(2) ** -1000
        ends.append(value + direction * slack)
    return _IV.mpf(ends)

