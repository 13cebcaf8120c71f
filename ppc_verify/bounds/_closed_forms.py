"""Closed forms recognized from the text of an expression, before (and without) sympy.

A light pass over Python's syntax tree (never evaluated) reads an expression as an exact
*exponential polynomial* ``Σ c·t^k·e^{λt}`` with rational ``c, λ`` and small ``k``. When the
result is one of the closed-form families, ᾱ and ρ(0) follow in exact rational arithmetic, so
``"(5 - 0.1)*exp(-0.8*t) + 0.1"`` costs what ``{"family": "exponential", ...}`` costs (see
docs/theory.md, "Computing ᾱ").

The pass accepts a strict subset of what the full parser (`parse_expression`) accepts: decimal
numbers with short exponents, ``t``, ``exp``, ``+ - * /`` (division by a constant), unary signs,
small integer powers; anything else returns None and the caller takes the full parser, which
then gives the same verdict or the proper error. It never raises.
"""

from __future__ import annotations

import ast
import re
import warnings
from collections.abc import Callable
from fractions import Fraction
from typing import NoReturn

from ..expressions import NodeDispatch

__all__ = ["ExpPoly", "read_exp_poly", "read_rational", "recognized_exponential", "value_at_zero"]

# (k, λ) -> c for the term c * t**k * exp(λ t)
ExpPoly = dict[tuple[int, Fraction], Fraction]

MAX_LENGTH = 400  # characters: longer texts take the full parser
MAX_NODES = 80
MAX_DEGREE = 8  # of t in a term
MAX_TERMS = 16
MAX_DIGITS = 40  # of one literal
MAX_BITS = 256  # of every numerator and denominator met on the way
_NUMBER = re.compile(r"(\d+(\.\d*)?|\.\d+)([eE][+-]?\d{1,2})?")


class _NotClosed(Exception):
    """Internal: the text is outside the fast subset."""


def _clean(p: ExpPoly) -> ExpPoly:
    out = {key: c for key, c in p.items() if c != 0}
    if len(out) > MAX_TERMS or any(
        _bits(c) > MAX_BITS or _bits(lam) > MAX_BITS for (_, lam), c in out.items()
    ):
        raise _NotClosed  # far inside the full parser's magnitude limits
    return out


def _bits(q: Fraction) -> int:
    return max(q.numerator.bit_length(), q.denominator.bit_length())


def _add(a: ExpPoly, b: ExpPoly, sign: int = 1) -> ExpPoly:
    out = dict(a)
    for key, c in b.items():
        out[key] = out.get(key, Fraction(0)) + sign * c
    return _clean(out)


def _mul(a: ExpPoly, b: ExpPoly) -> ExpPoly:
    out: ExpPoly = {}
    for (k1, l1), c1 in a.items():
        for (k2, l2), c2 in b.items():
            key = (k1 + k2, l1 + l2)
            if key[0] > MAX_DEGREE:
                raise _NotClosed
            out[key] = out.get(key, Fraction(0)) + c1 * c2
    return _clean(out)


def _constant(p: ExpPoly) -> Fraction | None:
    if not p:
        return Fraction(0)
    if set(p) == {(0, Fraction(0))}:
        return p[(0, Fraction(0))]
    return None


class _Reader:
    def __init__(self, text: str) -> None:
        self.text = text

    def number(self, node: ast.Constant) -> ExpPoly:
        segment = ast.get_source_segment(self.text, node)
        if (
            segment is None
            or len(segment) > MAX_DIGITS
            or isinstance(node.value, bool)
            or not _NUMBER.fullmatch(segment)
        ):
            raise _NotClosed
        return _clean({(0, Fraction(0)): Fraction(segment)})

    def read(self, node: ast.expr) -> ExpPoly:
        result: ExpPoly = _READ.handler(type(node))(self, node)
        return result

    def constant(self, node: ast.Constant) -> ExpPoly:
        if isinstance(node.value, int | float):
            return self.number(node)
        raise _NotClosed

    def name(self, node: ast.Name) -> ExpPoly:
        if node.id == "t":
            return {(1, Fraction(0)): Fraction(1)}
        raise _NotClosed

    def unary(self, node: ast.UnaryOp) -> ExpPoly:
        if isinstance(node.op, ast.USub | ast.UAdd):
            v = self.read(node.operand)
            return v if isinstance(node.op, ast.UAdd) else _add({}, v, -1)
        raise _NotClosed

    def call(self, node: ast.Call) -> ExpPoly:
        if isinstance(node.func, ast.Name) and node.func.id == "exp" and len(node.args) == 1 and not node.keywords:
            arg = self.read(node.args[0])
            # exp(λ t) only: exp of a non-zero constant is irrational
            if set(arg) - {(1, Fraction(0))}:
                raise _NotClosed
            return {(0, arg.get((1, Fraction(0)), Fraction(0))): Fraction(1)}
        raise _NotClosed

    def binop(self, node: ast.BinOp) -> ExpPoly:
        left, right = self.read(node.left), self.read(node.right)
        if isinstance(node.op, ast.Add):
            return _add(left, right)
        if isinstance(node.op, ast.Sub):
            return _add(left, right, -1)
        if isinstance(node.op, ast.Mult):
            return _mul(left, right)
        if isinstance(node.op, ast.Div):
            c = _constant(right)
            if c is None or c == 0:
                raise _NotClosed
            return _clean({key: v / c for key, v in left.items()})
        if isinstance(node.op, ast.Pow):
            n = _constant(right)
            if n is None or n.denominator != 1 or not 0 <= n <= MAX_DEGREE:
                raise _NotClosed
            result: ExpPoly = {(0, Fraction(0)): Fraction(1)}
            for _ in range(int(n)):
                result = _mul(result, left)
            return result
        raise _NotClosed


def read_exp_poly(text: str) -> ExpPoly | None:
    """The expression as an exact exponential polynomial, or None outside the fast subset."""
    tree = _tree(text)
    try:
        return None if tree is None else _Reader(text.strip()).read(tree)
    except (_NotClosed, ValueError, RecursionError, MemoryError, ZeroDivisionError):
        return None


def _tree(text: str) -> ast.expr | None:
    """The syntax tree of a short, plain text (never evaluated), or None."""
    if not isinstance(text, str) or len(text) > MAX_LENGTH or not text.isascii():
        return None
    if any(ch in text for ch in "_#\\'\""):
        return None  # digit separators, comments, strings (other literals: see _NUMBER)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. SyntaxWarning "invalid decimal literal" on "0if"
            tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    return tree.body if sum(1 for _ in ast.walk(tree)) <= MAX_NODES else None


def recognized_exponential(text: str) -> tuple[Fraction, Fraction, Fraction] | None:
    """``(rho0, rho_inf, rate)`` when the text is ``a·e^{−g t} + ρ∞`` (exactly), else None.

    A constant ``c`` is returned as ``(c, c, 0)`` (ᾱ = 0 when ``c > 0``).
    """
    p = read_exp_poly(text)
    if p is None or any(k != 0 for k, _ in p):
        return None
    zero = Fraction(0)
    rho_inf = p.get((0, zero), zero)
    rates = [lam for _, lam in p if lam != 0]
    if len(rates) > 1:
        return None
    if not rates:
        return rho_inf, rho_inf, zero
    lam = rates[0]
    return p[(0, lam)] + rho_inf, rho_inf, -lam


def value_at_zero(text: str) -> Fraction | None:
    """ρ(0) exactly when the text is in the fast subset (an exponential polynomial: Σ of the t⁰
    coefficients; a rational function: the ratio of the constant terms), else None."""
    p = read_exp_poly(text)
    if p is not None:
        return sum((c for (k, _), c in p.items() if k == 0), Fraction(0))
    ratio = read_rational(text)
    if ratio is None:
        return None
    num, den = ratio
    if not den or den[0] == 0:
        return None  # a pole at t = 0: the full route reports it
    return (num[0] if num else Fraction(0)) / den[0]


# --------------------------------------------------------------------------- rational functions

Poly = list[Fraction]  # ascending coefficients, no trailing zeros ([] is 0)
RATIONAL_MAX_DEGREE = 128
RATIONAL_MAX_BITS = 2048


def _trim(p: Poly) -> Poly:
    while p and p[-1] == 0:
        p.pop()
    if len(p) > RATIONAL_MAX_DEGREE + 1 or any(_bits(c) > RATIONAL_MAX_BITS for c in p):
        raise _NotClosed
    return p


def _padd(a: Poly, b: Poly) -> Poly:
    n = max(len(a), len(b))
    zero = Fraction(0)
    return _trim([(a[i] if i < len(a) else zero) + (b[i] if i < len(b) else zero) for i in range(n)])


def _pmul(a: Poly, b: Poly) -> Poly:
    if not a or not b:
        return []
    if len(a) + len(b) - 1 > RATIONAL_MAX_DEGREE + 1:
        raise _NotClosed
    out = [Fraction(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return _trim(out)


Ratio = tuple[Poly, Poly]


def _checked(r: Ratio) -> Ratio:
    num, den = r
    if not den:
        raise _NotClosed  # division by the zero polynomial
    if len(num) <= 1 and len(den) == 1:
        value = (num[0] if num else Fraction(0)) / den[0]
        if _bits(value) > MAX_BITS:
            raise _NotClosed  # a constant the full parser may refuse as too large
    return r


class _RationalReader(_Reader):
    def ratio(self, node: ast.expr) -> Ratio:
        result: Ratio = _RATIO.handler(type(node))(self, node)
        return result

    def rconstant(self, node: ast.Constant) -> Ratio:
        if isinstance(node.value, int | float):
            c = self.number(node).get((0, Fraction(0)), Fraction(0))
            return _trim([c]), [Fraction(1)]
        raise _NotClosed

    def rname(self, node: ast.Name) -> Ratio:
        if node.id == "t":
            return [Fraction(0), Fraction(1)], [Fraction(1)]
        raise _NotClosed

    def runary(self, node: ast.UnaryOp) -> Ratio:
        if isinstance(node.op, ast.USub | ast.UAdd):
            n, d = self.ratio(node.operand)
            return (n if isinstance(node.op, ast.UAdd) else [-c for c in n]), d
        raise _NotClosed

    def rbinop_checked(self, node: ast.BinOp) -> Ratio:
        return _checked(self.rbinop(node))

    def rbinop(self, node: ast.BinOp) -> Ratio:
        (n1, d1), (n2, d2) = self.ratio(node.left), self.ratio(node.right)
        if isinstance(node.op, ast.Add | ast.Sub):
            sign = Fraction(1) if isinstance(node.op, ast.Add) else Fraction(-1)
            return _padd(_pmul(n1, d2), [sign * c for c in _pmul(n2, d1)]), _pmul(d1, d2)
        if isinstance(node.op, ast.Mult):
            return _pmul(n1, n2), _pmul(d1, d2)
        if isinstance(node.op, ast.Div):
            return _pmul(n1, d2), _pmul(d1, n2)
        if isinstance(node.op, ast.Pow):
            if len(n2) > 1 or len(d2) != 1:
                raise _NotClosed
            e = (n2[0] if n2 else Fraction(0)) / d2[0]
            if e.denominator != 1 or abs(e) > MAX_POWER:
                raise _NotClosed
            num, den = [Fraction(1)], [Fraction(1)]
            for _ in range(abs(int(e))):
                num, den = _pmul(num, n1), _pmul(den, d1)
            return (num, den) if e >= 0 else (den, num)
        raise _NotClosed


MAX_POWER = 64  # the full parser's max_int_power


def _not_closed(reader: _Reader, node: ast.expr) -> NoReturn:
    """The default of both readers: the node is outside the fast subset."""
    raise _NotClosed


_READ: NodeDispatch[Callable[..., ExpPoly]] = NodeDispatch("read_exp_poly", _not_closed)
_READ.on(ast.Constant)(_Reader.constant)
_READ.on(ast.Name)(_Reader.name)
_READ.on(ast.UnaryOp)(_Reader.unary)
_READ.on(ast.BinOp)(_Reader.binop)
_READ.on(ast.Call)(_Reader.call)
# The syntax node types are those of expressions/_grammar.SYNTAX_NODES (not imported: that module
# loads sympy, which this pass avoids); tests/test_walkers.py checks the tables against it.
_PIECEWISE_SYNTAX = (ast.Tuple, ast.Compare)
_READ.decline(_PIECEWISE_SYNTAX, "Piecewise is outside the fast subset: the full parser")

_RATIO: NodeDispatch[Callable[..., Ratio]] = NodeDispatch("read_rational", _not_closed)
_RATIO.on(ast.Constant)(_RationalReader.rconstant)
_RATIO.on(ast.Name)(_RationalReader.rname)
_RATIO.on(ast.UnaryOp)(_RationalReader.runary)
_RATIO.on(ast.BinOp)(_RationalReader.rbinop_checked)
_RATIO.decline(
    (ast.Call, *_PIECEWISE_SYNTAX), "a function of t is not a rational function: the full parser"
)


def read_rational(text: str) -> Ratio | None:
    """The expression as ``(numerator, denominator)`` polynomials in t (exact, ascending
    coefficients), or None outside the fast subset (see the module docstring)."""
    tree = _tree(text)
    try:
        return None if tree is None else _checked(_RationalReader(text.strip()).ratio(tree))
    except (_NotClosed, ValueError, RecursionError, MemoryError, ZeroDivisionError):
        return None
