"""Safe parsing of performance functions ``ρ(t)`` (docs/design-format.md, "Expressions").

Design files arrive in pull requests, so an expression string is hostile input. It is never
evaluated as Python and never handed to ``sympify``/``parse_expr``: the text is size-checked,
parsed with :func:`ast.parse` (syntax tree only), and the tree is walked against an allow-list.
Every sympy node is built by this module, after bounds checks that keep sympy from ever
starting a computation that could hang (huge integer powers, integer root extraction on large
numbers, transcendental constants too large to evaluate).

Accepted grammar::

    expr  := number | t | pi | E | expr (+ - * / **) expr | (+ -) expr | ( expr )
           | f(expr)                     f in exp log sqrt sin cos tan sinh cosh tanh atan
           | Piecewise((expr, t < c), ..., (expr, True))      (also t <= c)

Decisions (documented for users of design files):

- Numbers are exact decimals: ``0.1`` is ``Rational(1, 10)``, ``2.5e3`` is ``2500``.
  Digit separators (``1_000``), hexadecimal/octal/binary and complex (``1j``) literals are refused.
- ``log`` is the natural logarithm (one argument). ``log`` may not occur inside the argument of
  ``exp`` or inside an exponent: sympy rewrites ``exp(c*log(x))`` as ``x**c``, which would let a
  tiny string demand a gigantic integer power.
- A constant exponent must be a rational ``p/q`` with ``|p|, q <= max_int_power``; nested powers
  may not combine into a larger exponent (``(t**64)**64`` is refused). Non-constant exponents are
  allowed (``2**(-t)``); their constant base must be provably positive. Integer powers of
  constants are refused before sympy computes them when the result would exceed
  ``max_constant_bits``; fractional powers share a budget (``max_root_work``), because sympy
  factorizes the base to extract exact roots.
- Every constant subexpression must be provably real and bounded: a rigorous interval enclosure
  (mpmath interval arithmetic, 256 bits) must lie within ``±2**max_magnitude_bits``. This also
  refuses ``log`` of a constant not provably positive, fractional powers of constants not
  provably non-negative, and division by a constant not provably non-zero (``1/0``,
  ``1/(1 - 1)``, ``1/(sin(pi/7)**2 + cos(pi/7)**2 - 1)``).
- ``Piecewise`` takes positional pairs ``(expr, t < c)`` or ``(expr, t <= c)`` with a constant
  ``c``; the last condition must be ``True`` and only the last. Break points must be positive
  and strictly increasing (decided exactly; undecidable comparisons are refused). A
  ``Piecewise`` may appear anywhere in the tree, but not inside another ``Piecewise`` (nor in a
  condition). Neighbouring branches with equal expressions are merged into one.
- Nesting depth counts levels of the tree, but a chain of ``+``/``-`` (or of ``*``/``/``)
  operators counts as one level, so long sums are limited by ``max_nodes`` only.
- Constants may nest at most ``max_constant_nesting`` function applications
  (``sin(2*sin(2*sin(2*sin(2))))`` is the most): sympy evaluates constants numerically while
  building, at a cost exponential in that nesting.
- Whitespace and newlines may appear anywhere between tokens; comments, backslashes, strings
  and non-ASCII characters are refused.
- As a last line of defence, building the sympy expression runs under a wall-clock limit
  (``max_seconds``, main thread only): an input that still makes sympy slow is refused.

The returned expression is an ordinary sympy expression in :data:`T` (``diff``, ``lambdify``
and ``solve`` work on it) built only from numbers, ``pi``, ``E``, ``t``, ``Add``, ``Mul``,
``Pow``, the functions above (sympy's ``cot`` from ``tan(t + pi/2)`` is rewritten as
``cos/sin``), ``Piecewise`` and, should sympy produce it, ``Abs``. Non-constant exponents and
arguments are kept symbolic, so exact substitution of large values for ``t``
(``(2**(1000*t)).subs(t, 10**6)``) can still be costly: evaluate numerically, or with the
rigorous evaluators of ``bounds._arb_eval`` and ``bounds._ext_interval``, instead.
"""

from __future__ import annotations

import ast
import math
import re
import warnings
from bisect import bisect_right
from dataclasses import dataclass
from typing import Any, NoReturn

import sympy
from mpmath.ctx_iv import MPIntervalContext
from mpmath.ctx_mp import MPContext

from ppc_verify._budget import time_limit
from ppc_verify._errors import BudgetExceeded, ExpressionError
from ppc_verify.design._jsonload import MAX_EXPRESSION_LENGTH

__all__ = [
    "ALLOWED_CONSTANTS",
    "ALLOWED_FUNCTIONS",
    "DEFAULT_LIMITS",
    "TIME_NAME",
    "T",
    "ExpressionLimits",
    "parse_expression",
]

T: sympy.Symbol = sympy.Symbol("t", real=True, nonnegative=True)
"""The time symbol; every parsed expression is a function of this symbol only."""

TIME_NAME = "t"
"""The name of the time variable in expression strings."""

ALLOWED_FUNCTIONS: frozenset[str] = frozenset(
    {"exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh", "atan", "Piecewise"}
)
ALLOWED_CONSTANTS: frozenset[str] = frozenset({"pi", "E"})

_FUNCTION_ORDER = ("exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh", "atan")
_ALLOWED_LIST = ", ".join((TIME_NAME, "pi", "E", *_FUNCTION_ORDER, "Piecewise"))

_SYMPY_FUNCTIONS: dict[str, Any] = {
    "exp": sympy.exp,
    "log": sympy.log,
    "sin": sympy.sin,
    "cos": sympy.cos,
    "tan": sympy.tan,
    "sinh": sympy.sinh,
    "cosh": sympy.cosh,
    "tanh": sympy.tanh,
    "atan": sympy.atan,
}

_SUGGESTIONS = {
    "e": "E",
    "ln": "log",
    "arctan": "atan",
    "x": "t",
    "s": "t",
    "time": "t",
}


@dataclass(frozen=True)
class ExpressionLimits:
    """Size limits applied while parsing an expression; every field can be overridden.

    Attributes
    ----------
    max_length:
        Characters in the expression string.
    max_depth:
        Nesting depth of the syntax tree (also bracket nesting and runs of operator signs).
    max_nodes:
        Nodes of the syntax tree.
    max_literal_digits:
        Digits in one numeric literal, exponent digits included.
    max_int_power:
        ``|p|`` and ``q`` of a constant exponent ``p/q``.
    max_constant_bits:
        Bit size of the numerator and denominator of every exact rational produced.
    max_magnitude_bits:
        Every constant subexpression must provably lie within ``±2**max_magnitude_bits``.
    max_root_work:
        Budget for sympy's exact root extraction: the sum, over fractional powers, of the bit
        sizes of the numbers in the base times ``max(|p|, q)``.
    max_constant_nesting:
        Nested function applications inside one constant subexpression (``sin(2*sin(3))`` is
        2). Sympy evaluates constants numerically while building them, at a cost that grows
        exponentially with this nesting.
    max_seconds:
        Wall-clock backstop for building the sympy expression (main thread only, see
        :func:`ppc_verify._budget.time_limit`): sympy's automatic simplification can still
        meet a pathological case the rules above do not foresee; it is refused, not waited for.
    """

    max_length: int = MAX_EXPRESSION_LENGTH
    max_depth: int = 40
    max_nodes: int = 400
    max_literal_digits: int = 60
    max_int_power: int = 64
    max_constant_bits: int = 4096
    max_magnitude_bits: int = 1024
    max_root_work: int = 1024
    max_constant_nesting: int = 4
    max_seconds: float = 2.0

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if name == "max_seconds":
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                    raise ValueError("ExpressionLimits.max_seconds must be a positive number")
            elif not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"ExpressionLimits.{name} must be a positive integer")


DEFAULT_LIMITS = ExpressionLimits()

# Interval arithmetic in private contexts (never touch mpmath's global precision).
_IV = MPIntervalContext()
_IV.prec = 256
_MP = MPContext()
_MP.prec = 320
_TANH_CLAMP = 400

_ADDITIVE = (ast.Add, ast.Sub)
_MULTIPLICATIVE = (ast.Mult, ast.Div)
_OPERATOR_TOKENS: dict[type[ast.AST], str] = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Pow: "**",
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.BitAnd: "&",
    ast.Lt: "<",
    ast.LtE: "<=",
    ast.Gt: ">",
    ast.GtE: ">=",
    ast.Eq: "==",
    ast.NotEq: "!=",
    ast.Is: "is",
    ast.IsNot: "is not",
    ast.In: "in",
    ast.NotIn: "not in",
    ast.Invert: "~",
    ast.Not: "not",
}
_CONSTRUCT_NAMES: dict[type[ast.AST], str] = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscript '[...]'",
    ast.Lambda: "lambda",
    ast.IfExp: "conditional expression '... if ... else ...'",
    ast.NamedExpr: "assignment expression ':='",
    ast.List: "list display '[...]'",
    ast.Tuple: "tuple outside a Piecewise argument list",
    ast.Set: "set display '{...}'",
    ast.Dict: "dict display '{...}'",
    ast.ListComp: "list comprehension",
    ast.SetComp: "set comprehension",
    ast.DictComp: "dict comprehension",
    ast.GeneratorExp: "generator expression",
    ast.JoinedStr: "f-string",
    ast.FormattedValue: "f-string",
    ast.Starred: "'*' unpacking",
    ast.Await: "'await'",
    ast.Yield: "'yield'",
    ast.YieldFrom: "'yield from'",
    ast.Slice: "slice",
    ast.BoolOp: "boolean operator ('and'/'or')",
}

_LITERAL = re.compile(r"(\d*)(?:\.(\d*))?(?:e([+-]?)(\d+))?")
_LOG2_10 = math.log2(10)
_MISSING = object()


class _Refusal(Exception):
    """Raised below the node level; turned into an ExpressionError with a position."""


def _short(expr: object, limit: int = 60) -> str:
    """A printable, truncated form of a sympy expression for messages."""
    try:
        text = str(expr)
    except (ValueError, RecursionError):  # e.g. an integer with too many digits for str()
        return "<expression>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _suggest(ident: str) -> str:
    """`` (did you mean 'log'?)`` for a near miss of an allowed name, else empty."""
    allowed = (TIME_NAME, *sorted(ALLOWED_CONSTANTS), *sorted(ALLOWED_FUNCTIONS))
    lowered = ident.lower()
    close = _SUGGESTIONS.get(ident) or next((a for a in allowed if a.lower() == lowered), None)
    return f" (did you mean '{close}'?)" if close is not None and close != ident else ""


def _rational_bits(value: sympy.Rational) -> int:
    return max(abs(int(value.p)).bit_length(), int(value.q).bit_length())


class _Parser:
    """One parse: the text, its positions, and the bookkeeping of the limits."""

    def __init__(self, text: str, path: str, limits: ExpressionLimits) -> None:
        self.text = text.replace("\r\n", "\n").replace("\r", "\n")
        self.path = path
        self.limits = limits
        self.multiline = "\n" in self.text
        # Wrapping in brackets lets newlines appear anywhere; the bracket pre-check guarantees
        # the user's text is balanced, so the wrapper cannot join two fragments.
        self.wrapped = "(" + self.text + "\n)"
        self.line_starts = [0] + [i + 1 for i, ch in enumerate(self.wrapped) if ch == "\n"]
        self.user_lines = self.text.count("\n") + 1
        self.nodes = 0
        self.root_work = 0
        self.enclosures: dict[sympy.Basic, Any] = {}
        self.nesting: dict[sympy.Basic, int] = {}
        self.bound = _IV.mpf(2) ** limits.max_magnitude_bits
        self.exp_limit = limits.max_magnitude_bits * math.log(2) + 1

    # ----------------------------------------------------------------------------- positions

    def fail(self, message: str) -> NoReturn:
        raise ExpressionError(message, path=self.path)

    def where(self, line: int, col: int) -> str:
        """`` (column C)`` in the user's coordinates (1-based) from wrapped coordinates."""
        if line > self.user_lines:
            return " (at the end)"
        if line == 1:
            col -= 1
        col = max(col, 0) + 1
        return f" (line {line}, column {col})" if self.multiline else f" (column {col})"

    def at(self, node: ast.AST) -> str:
        line = getattr(node, "lineno", None)
        col = getattr(node, "col_offset", None)
        if line is None or col is None:
            return ""
        return self.where(line, col)

    def offset(self, line: int, col: int) -> int:
        return self.line_starts[line - 1] + col

    def at_offset(self, offset: int) -> str:
        line = bisect_right(self.line_starts, offset)
        return self.where(line, offset - self.line_starts[line - 1])

    def at_token(self, after: ast.expr, before: ast.expr | None, token: str,
                 node: ast.expr) -> str:
        """Position of ``token`` between the end of ``after`` and the start of ``before``."""
        stop = before if before is not None else node
        if after.end_lineno is None or after.end_col_offset is None:
            return self.at(node)
        start = self.offset(after.end_lineno, after.end_col_offset)
        if before is not None:
            end = self.offset(before.lineno, before.col_offset)
        elif stop.end_lineno is not None and stop.end_col_offset is not None:
            end = self.offset(stop.end_lineno, stop.end_col_offset)
        else:
            return self.at(node)
        found = self.wrapped.find(token, start, end)
        return self.at_offset(found) if found >= 0 else self.at(node)

    def source(self, node: ast.AST, limit: int = 40) -> str:
        text = ast.get_source_segment(self.wrapped, node) or type(node).__name__
        text = " ".join(text.split())
        return text if len(text) <= limit else text[: limit - 3] + "..."

    # ------------------------------------------------------------------------------ pre-check

    def precheck(self) -> None:
        """Character-level checks that keep ast.parse cheap and its input balanced."""
        lim = self.limits
        text = self.text
        if not text.strip():
            self.fail("expression is empty")
        line, col = 1, 0
        stack: list[tuple[str, int, int]] = []
        digits = signs = 0

        def here() -> str:
            return f" (line {line}, column {col})" if self.multiline else f" (column {col})"

        for index, ch in enumerate(text):
            if ch == "\n":
                line, col, digits = line + 1, 0, 0
                continue
            col += 1
            code = ord(ch)
            if code > 126:
                self.fail(f"character {ch!r} (U+{code:04X}) is not allowed{here()}; "
                          "expressions are plain ASCII")
            if (code < 32 and ch != "\t") or code == 127:
                self.fail(f"control character U+{code:04X} is not allowed{here()}")
            if ch in "'\"":
                end = text.find(ch, index + 1)
                literal = text[index : end + 1] if 0 <= end - index < 40 else ch
                self.fail(f"string literal {literal} is not allowed{here()}")
            if ch == "#":
                self.fail(f"comments ('#') are not allowed{here()}")
            if ch == "\\":
                self.fail(f"backslash is not allowed{here()}")
            if ch in "([{":
                stack.append((ch, line, col))
                if len(stack) > lim.max_depth:
                    self.fail(f"brackets are nested too deeply{here()}: "
                              f"at most {lim.max_depth} levels")
            elif ch in ")]}":
                if not stack:
                    self.fail(f"unmatched {ch!r}{here()}")
                opener = stack.pop()[0]
                if "([{".index(opener) != ")]}".index(ch):
                    self.fail(f"{ch!r}{here()} does not match {opener!r}")
            if ch.isdigit():
                digits += 1
                if digits > lim.max_literal_digits:
                    self.fail(f"numeric literal has more than {lim.max_literal_digits} "
                              f"digits{here()}")
            else:
                digits = 0
            if ch in "+-*/~":
                signs += 1
                if signs > lim.max_depth:
                    self.fail(f"more than {lim.max_depth} consecutive operator signs{here()}")
            elif ch not in " \t":
                signs = 0
        if stack:
            opener, line, col = stack[-1]
            self.fail(f"{opener!r}{here()} is never closed")

    # ---------------------------------------------------------------------------------- parse

    def parse(self) -> sympy.Expr:
        self.precheck()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tree = ast.parse(self.wrapped, mode="eval")
        except SyntaxError as exc:
            where = self.where(exc.lineno or 1, (exc.offset or 1) - 1)
            self.fail(f"syntax error: {exc.msg}{where}")
        except (RecursionError, MemoryError, ValueError, OverflowError) as exc:
            self.fail(f"expression could not be parsed ({type(exc).__name__}); "
                      "it is too large or too deeply nested")
        # Count first, so an oversized tree is refused before any sympy work.
        total = sum(isinstance(node, ast.expr) for node in ast.walk(tree.body))
        if total > self.limits.max_nodes:
            self.fail(f"expression has too many parts ({total} syntax-tree nodes; "
                      f"at most {self.limits.max_nodes})")
        seconds = self.limits.max_seconds
        try:
            with time_limit(None if math.isinf(seconds) else seconds, "building an expression"):
                result = self.build(tree.body, 1, False)
        except ExpressionError:
            raise
        except BudgetExceeded:
            self.fail(f"expression is too expensive to build (more than {seconds:g} s); "
                      "simplify it")
        except RecursionError:
            self.fail("expression is nested too deeply to process")
        except Exception as exc:  # sympy/mpmath may raise anything on hostile input
            self.fail(f"expression could not be built ({type(exc).__name__}: {_short(exc, 80)})")
        if not isinstance(result, sympy.Expr):
            self.fail("expression is not a number-valued function of t")
        if not result.free_symbols <= {T}:
            self.fail(f"expression contains symbols other than t: {_short(result)}")
        return result

    # ---------------------------------------------------------------------------------- walk

    def count(self, node: ast.AST, depth: int) -> None:
        self.nodes += 1
        if self.nodes > self.limits.max_nodes:
            self.fail(f"expression has too many parts{self.at(node)}: "
                      f"at most {self.limits.max_nodes} syntax-tree nodes")
        if depth > self.limits.max_depth:
            self.fail(f"expression is nested too deeply{self.at(node)}: "
                      f"at most {self.limits.max_depth} levels")

    def build(self, node: ast.expr, depth: int, in_piecewise: bool) -> sympy.Expr:
        self.count(node, depth)
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.BinOp):
            return self.binop(node, depth, in_piecewise)
        if isinstance(node, ast.UnaryOp):
            return self.unary(node, depth, in_piecewise)
        if isinstance(node, ast.Call):
            return self.call(node, depth, in_piecewise)
        self.refuse_construct(node)

    def refuse_construct(self, node: ast.AST) -> NoReturn:
        if isinstance(node, ast.Attribute):
            where = self.at_token(node.value, None, ".", node)
            self.fail(f"attribute access '.{node.attr}' is not allowed{where}")
        if isinstance(node, ast.Compare):
            token = _OPERATOR_TOKENS.get(type(node.ops[0]), "?")
            where = self.at_token(node.left, node.comparators[0], token.split()[0], node)
            self.fail(f"comparison '{token}' is not allowed{where}; comparisons may only "
                      "appear as Piecewise conditions 't < c' or 't <= c'")
        what = _CONSTRUCT_NAMES.get(type(node), f"Python syntax '{type(node).__name__}'")
        hint = "; use Piecewise((expr, t < c), (expr, True))" if isinstance(node, ast.IfExp) else ""
        self.fail(f"{what} is not allowed{self.at(node)}{hint}")

    def constant(self, node: ast.Constant) -> sympy.Expr:
        value = node.value
        if isinstance(value, bool):
            self.fail(f"boolean '{value}' is not allowed{self.at(node)}; "
                      "True may only be the last Piecewise condition")
        if isinstance(value, complex):
            self.fail(f"complex literal '{self.source(node)}' is not allowed{self.at(node)}")
        if isinstance(value, (str, bytes)):
            self.fail(f"string literal is not allowed{self.at(node)}")
        if not isinstance(value, (int, float)):
            self.fail(f"'{self.source(node)}' is not allowed{self.at(node)}")
        return self.literal(self.source(node, limit=10**6), node)

    def literal(self, src: str, node: ast.AST) -> sympy.Expr:
        """The exact value of a decimal literal, from its source text (never the float)."""
        lim = self.limits
        where = self.at(node)
        shown = src if len(src) <= 30 else src[:27] + "..."
        if "_" in src:
            self.fail(f"digit separators are not allowed in numbers: '{shown}'{where}")
        low = src.lower()
        if low.startswith(("0x", "0o", "0b")):
            self.fail(f"hexadecimal, octal and binary literals are not allowed: '{shown}'{where}; "
                      "write decimal numbers")
        match = _LITERAL.fullmatch(low)
        if match is None:
            self.fail(f"malformed number '{shown}'{where}")
        whole, frac, sign, exp_digits = match.group(1), match.group(2) or "", *match.group(3, 4)
        exp_digits = exp_digits or ""
        if len(whole) + len(frac) + len(exp_digits) > lim.max_literal_digits:
            self.fail(f"numeric literal '{shown}' has more than {lim.max_literal_digits} "
                      f"digits{where}")
        mantissa = int(whole + frac or "0")
        if mantissa == 0:
            return sympy.Integer(0)
        exponent = (-1 if sign == "-" else 1) * int(exp_digits or "0") - len(frac)
        while mantissa % 10 == 0:
            mantissa //= 10
            exponent += 1
        size = abs(exponent) * _LOG2_10 + (mantissa.bit_length() if exponent >= 0 else 0)
        if size > lim.max_constant_bits:
            self.fail(f"numeric literal '{shown}' is too large or too precise{where}: "
                      f"its exact value needs more than {lim.max_constant_bits} bits")
        if exponent >= 0:
            value = sympy.Integer(mantissa * 10**exponent)
        else:
            value = sympy.Rational(mantissa, 10**-exponent)
        return self.checked(value, node)

    def name(self, node: ast.Name) -> sympy.Expr:
        ident = node.id
        if ident == TIME_NAME:
            return T
        if ident == "pi":
            return sympy.pi
        if ident == "E":
            return sympy.E
        if ident in ALLOWED_FUNCTIONS:
            self.fail(f"function '{ident}' must be called{self.at(node)}, e.g. {ident}(t)")
        self.fail(f"name '{ident}' is not allowed{self.at(node)}{_suggest(ident)}; "
                  f"allowed: {_ALLOWED_LIST}")

    def binop(self, node: ast.BinOp, depth: int, in_piecewise: bool) -> sympy.Expr:
        op = type(node.op)
        if op is ast.Pow:
            base = self.build(node.left, depth + 1, in_piecewise)
            exponent = self.build(node.right, depth + 1, in_piecewise)
            where = self.at_token(node.left, node.right, "**", node)
            return self.power(base, exponent, node, where)
        if issubclass(op, _ADDITIVE) or issubclass(op, _MULTIPLICATIVE):
            group = _ADDITIVE if issubclass(op, _ADDITIVE) else _MULTIPLICATIVE
            # A left-leaning chain a - b + c ... is one level: walk its spine iteratively.
            spine = [node]
            current: ast.expr = node.left
            while isinstance(current, ast.BinOp) and isinstance(current.op, group):
                self.count(current, depth)
                spine.append(current)
                current = current.left
            acc = self.build(current, depth + 1, in_piecewise)
            for link in reversed(spine):
                rhs = self.build(link.right, depth + 1, in_piecewise)
                token = _OPERATOR_TOKENS[type(link.op)]
                where = self.at_token(link.left, link.right, token, link)
                acc = self.arith(type(link.op), acc, rhs, link, where)
            return acc
        token = _OPERATOR_TOKENS.get(op, op.__name__)
        hint = " (use '**' for powers)" if op is ast.BitXor else ""
        where = self.at_token(node.left, node.right, token, node)
        self.fail(f"operator '{token}' is not allowed{where}{hint}; "
                  "allowed operators: + - * / **")

    def unary(self, node: ast.UnaryOp, depth: int, in_piecewise: bool) -> sympy.Expr:
        if isinstance(node.op, ast.UAdd):
            return self.build(node.operand, depth + 1, in_piecewise)
        if isinstance(node.op, ast.USub):
            value = self.build(node.operand, depth + 1, in_piecewise)
            return self.checked(-value, node)
        token = _OPERATOR_TOKENS.get(type(node.op), type(node.op).__name__)
        self.fail(f"operator '{token}' is not allowed{self.at(node)}; "
                  "allowed operators: + - * / **")

    def call(self, node: ast.Call, depth: int, in_piecewise: bool) -> sympy.Expr:
        func = node.func
        if not isinstance(func, ast.Name):
            if isinstance(func, ast.Attribute):
                self.refuse_construct(func)
            self.fail(f"call of '{self.source(func)}' is not allowed{self.at(node)}; "
                      f"allowed functions: {', '.join(_FUNCTION_ORDER)}, Piecewise")
        self.count(func, depth + 1)
        fname = func.id
        if fname not in ALLOWED_FUNCTIONS:
            kind = "name" if fname in (TIME_NAME, "pi", "E") else "function"
            self.fail(f"{kind} '{fname}' cannot be called{self.at(node)}{_suggest(fname)}; "
                      f"allowed functions: {', '.join(_FUNCTION_ORDER)}, Piecewise")
        for keyword in node.keywords:
            if keyword.arg is None:
                self.fail(f"'**' argument unpacking is not allowed{self.at(keyword)}")
            self.fail(f"keyword argument '{keyword.arg}' is not allowed{self.at(keyword)}; "
                      f"{fname}() takes positional arguments only")
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                self.fail(f"'*' argument unpacking is not allowed{self.at(arg)}")
        if fname == "Piecewise":
            if in_piecewise:
                self.fail(f"nested Piecewise is not allowed{self.at(node)}")
            return self.piecewise(node, depth)
        if len(node.args) != 1:
            hint = "; for a base-b logarithm write log(x)/log(b)" if fname == "log" else ""
            self.fail(f"{fname}() takes exactly one argument ({len(node.args)} given)"
                      f"{self.at(node)}{hint}")
        arg = self.build(node.args[0], depth + 1, in_piecewise)
        where = self.at(node)
        if fname == "sqrt":
            return self.power(arg, sympy.Rational(1, 2), node, where)
        return self.function(fname, arg, node, where)

    # ------------------------------------------------------------------------- construction

    def refuse(self, message: str, where: str) -> NoReturn:
        self.fail(f"{message}{where}")

    def checked(self, expr: sympy.Expr, node: ast.AST, where: str | None = None) -> sympy.Expr:
        """Verify a freshly built sympy expression (bounded, real, exact sizes) and return it."""
        try:
            self.scan(expr)
        except _Refusal as exc:
            self.refuse(str(exc), self.at(node) if where is None else where)
        return expr

    def arith(
        self, op: type[ast.operator], a: sympy.Expr, b: sympy.Expr, node: ast.AST, where: str
    ) -> sympy.Expr:
        if op is ast.Add:
            return self.checked(a + b, node, where)
        if op is ast.Sub:
            return self.checked(a - b, node, where)
        if op is ast.Mult:
            return self.checked(a * b, node, where)
        if b == 0:
            self.refuse("division by zero", where)
        if not b.free_symbols:
            enc = self.scan(b)
            if not (enc.a > 0 or enc.b < 0):
                self.refuse(f"division by '{_short(b)}', which cannot be shown to be non-zero",
                            where)
        self.charge_roots(b, 1, 1, where)
        return self.checked(a / b, node, where)

    def charge_roots(self, base: sympy.Expr, p: int, q: int, where: str) -> None:
        """Account for sympy's exact root extraction, whose cost grows with the numbers."""
        inner = [
            int(pw.exp.q)
            for pw in base.atoms(sympy.Pow)
            if pw.exp.is_Rational and not pw.exp.is_Integer
        ]
        denominator = max([q, *inner])
        if denominator == 1:
            return
        size = sum(_rational_bits(r) for r in base.atoms(sympy.Rational))
        self.root_work += size * max(abs(p), denominator)
        if self.root_work > self.limits.max_root_work:
            self.refuse(
                "too much exact root extraction: fractional powers of large numbers "
                f"(budget {self.limits.max_root_work}: sum of bits x exponent denominator)",
                where,
            )

    def power(
        self, base: sympy.Expr, exponent: sympy.Expr, node: ast.AST, where: str
    ) -> sympy.Expr:
        lim = self.limits
        if exponent.has(sympy.log):
            self.refuse("log is not allowed inside an exponent", where)
        if exponent.free_symbols:
            if not base.free_symbols:
                enc = self.scan(base)
                if not enc.a > 0:
                    self.refuse(f"the base '{_short(base)}' of a power with a non-constant "
                                "exponent must be positive", where)
            return self.checked(base**exponent, node, where)
        if not exponent.is_Rational:
            self.refuse(f"a constant exponent must be a rational number p/q, got "
                        f"'{_short(exponent)}'", where)
        p, q = int(exponent.p), int(exponent.q)
        if abs(p) > lim.max_int_power or q > lim.max_int_power:
            self.refuse(f"exponent '{_short(exponent)}' is too large: a constant exponent p/q "
                        f"needs |p| <= {lim.max_int_power} and q <= {lim.max_int_power}", where)
        if base == 0 and p < 0:
            self.refuse("division by zero (0 raised to a negative power)", where)
        largest = max((_rational_bits(r) for r in base.atoms(sympy.Rational)), default=0)
        estimate = largest * abs(p) / q
        if estimate > lim.max_constant_bits:
            self.refuse(f"power too large: '{_short(base)}' ** {exponent} would need about "
                        f"{math.ceil(estimate)} bits (at most {lim.max_constant_bits})", where)
        self.charge_roots(base, p, q, where)
        if not base.free_symbols:
            try:
                self.bounded(self.interval_power(self.scan(base), p, q, base), None)
            except _Refusal as exc:
                self.refuse(str(exc), where)
        result = self.checked(base**exponent, node, where)
        factors = result.args if result.is_Mul else (result,)
        for factor in factors:
            if factor.is_Pow and factor.exp.is_Rational:
                fp, fq = int(factor.exp.p), int(factor.exp.q)
                if abs(fp) > lim.max_int_power or fq > lim.max_int_power:
                    self.refuse(f"nested powers combine to the exponent {factor.exp}: at most "
                                f"{lim.max_int_power} in numerator and denominator", where)
        return result

    def function(self, fname: str, arg: sympy.Expr, node: ast.AST, where: str) -> sympy.Expr:
        if fname == "exp" and arg.has(sympy.log):
            self.refuse("log is not allowed inside exp()", where)
        if fname == "log" and arg.free_symbols and arg.is_extended_nonpositive:
            self.refuse(f"log of '{_short(arg)}', which is never positive", where)
        if not arg.free_symbols:
            if self.nesting_of(arg) >= self.limits.max_constant_nesting:
                self.refuse(f"constant functions are nested too deeply in '{fname}({_short(arg)})'"
                            f": at most {self.limits.max_constant_nesting} levels", where)
            try:
                self.bounded(self.interval_function(fname, self.scan(arg), arg), None)
            except _Refusal as exc:
                self.refuse(str(exc), where)
        result = _SYMPY_FUNCTIONS[fname](arg)
        if result.has(sympy.cot, sympy.sec, sympy.csc):
            # sympy turns tan(t + pi/2) into -cot(t): keep to the documented node set
            result = result.replace(sympy.cot, lambda x: sympy.cos(x) / sympy.sin(x))
            result = result.replace(sympy.sec, lambda x: 1 / sympy.cos(x))
            result = result.replace(sympy.csc, lambda x: 1 / sympy.sin(x))
        return self.checked(result, node, where)

    def piecewise(self, node: ast.Call, depth: int) -> sympy.Expr:
        if not node.args:
            self.fail(f"Piecewise() needs at least one pair (expression, condition){self.at(node)}")
        pairs: list[tuple[sympy.Expr, Any]] = []
        previous: sympy.Expr | None = None
        last = len(node.args) - 1
        for index, arg in enumerate(node.args):
            number = index + 1
            if not (isinstance(arg, ast.Tuple) and len(arg.elts) == 2):
                self.fail(f"Piecewise argument {number} must be a pair (expression, condition)"
                          f"{self.at(arg)}")
            self.count(arg, depth + 1)
            expr_node, cond_node = arg.elts
            value = self.build(expr_node, depth + 2, True)
            is_true = isinstance(cond_node, ast.Constant) and cond_node.value is True
            if index == last:
                if not is_true:
                    self.fail(f"the last Piecewise condition must be True, got "
                              f"'{self.source(cond_node)}'{self.at(cond_node)}")
                self.count(cond_node, depth + 2)
                pairs.append((value, sympy.true))
                break
            if is_true:
                self.fail(f"only the last Piecewise condition may be True{self.at(cond_node)}")
            brk, strict = self.condition(cond_node, depth + 2)
            where = self.at(cond_node)
            self.require_positive(brk, previous, where)
            previous = brk
            pairs.append((value, sympy.Lt(T, brk) if strict else sympy.Le(T, brk)))
        # Equal neighbouring branches are one branch: merge them here, or sympy would join
        # their conditions with Or instead of keeping one break point per branch.
        merged: list[tuple[sympy.Expr, Any]] = []
        for value, cond in pairs:
            if merged and merged[-1][0] == value:
                merged[-1] = (value, cond)
            else:
                merged.append((value, cond))
        return self.checked(sympy.Piecewise(*merged), node)

    def condition(self, node: ast.expr, depth: int) -> tuple[sympy.Expr, bool]:
        self.count(node, depth)
        shape = (
            isinstance(node, ast.Compare)
            and len(node.ops) == 1
            and isinstance(node.ops[0], (ast.Lt, ast.LtE))
            and isinstance(node.left, ast.Name)
            and node.left.id == TIME_NAME
        )
        if not shape:
            self.fail(f"a Piecewise condition must be 't < c' or 't <= c' with a constant c, "
                      f"got '{self.source(node)}'{self.at(node)}")
        assert isinstance(node, ast.Compare)
        self.count(node.left, depth + 1)
        brk = self.build(node.comparators[0], depth + 1, True)
        if brk.free_symbols:
            self.fail(f"a Piecewise break point must be a constant, got '{_short(brk)}'"
                      f"{self.at(node.comparators[0])}")
        return brk, isinstance(node.ops[0], ast.Lt)

    def require_positive(self, brk: sympy.Expr, previous: sympy.Expr | None, where: str) -> None:
        """Break points are > 0 and strictly increasing, decided exactly (or refused)."""
        if previous is None:
            gap = brk
            claim = f"the break point {_short(brk)} is positive"
            problem = f"Piecewise break points must be positive, got {_short(brk)}"
        else:
            gap = brk - previous
            claim = f"the break point {_short(brk)} is greater than {_short(previous)}"
            problem = (f"Piecewise break points must be strictly increasing: {_short(brk)} "
                       f"does not come after {_short(previous)}")
        verdict = self.is_positive(gap)
        if verdict is None:
            self.refuse(f"cannot decide exactly whether {claim}", where)
        if not verdict:
            self.refuse(problem, where)

    def is_positive(self, value: sympy.Expr) -> bool | None:
        if value == 0:
            return False
        try:
            enc = self.scan(value)
        except _Refusal:
            return None
        if enc.a > 0:
            return True
        if enc.b <= 0:
            return False
        # The interval is too wide to decide: ask sympy (safe, every constant is bounded).
        decided = value.is_positive
        return None if decided is None else bool(decided)

    # ---------------------------------------------------------------- verification (sympy)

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
            raise _Refusal(f"the constant '{_short(expr)}' cannot be bounded "
                           f"({type(exc).__name__})") from exc
        self.enclosures[expr] = result
        return result

    def _scan(self, e: sympy.Basic) -> Any:
        S = sympy.S
        if e is T:
            return None
        if e is S.ComplexInfinity:
            raise _Refusal("division by zero")
        if e is S.NaN:
            raise _Refusal("undefined value (nan)")
        if e is S.Infinity or e is S.NegativeInfinity:
            raise _Refusal("infinite value")
        if e is S.ImaginaryUnit:
            raise _Refusal("complex value (e.g. sqrt or log of a negative number)")
        if isinstance(e, sympy.Symbol):
            raise _Refusal(f"unexpected symbol '{e}'")
        if isinstance(e, sympy.Rational):
            bits = _rational_bits(e)
            if bits > self.limits.max_constant_bits:
                raise _Refusal(f"an exact constant needs {bits} bits "
                               f"(at most {self.limits.max_constant_bits})")
            return self.bounded(_IV.mpf(int(e.p)) / int(e.q), e)
        if e is S.Pi:
            return _IV.pi
        if e is S.Exp1:
            return _IV.e
        if isinstance(e, sympy.logic.boolalg.BooleanAtom):
            return None
        if isinstance(e, (sympy.core.relational.Relational, sympy.Piecewise,
                          sympy.functions.elementary.piecewise.ExprCondPair)):
            for arg in e.args:
                self.scan(arg)
            return None
        if e.is_Add or e.is_Mul:
            parts = [self.scan(arg) for arg in e.args]
            if any(part is None for part in parts):
                return None
            acc = parts[0]
            for part in parts[1:]:
                acc = acc + part if e.is_Add else acc * part
            return self.bounded(acc, e)
        if e.is_Pow:
            base, exponent = e.args
            if base.is_Number and base.is_negative and exponent.is_Rational \
                    and not exponent.is_Integer:
                raise _Refusal(f"complex value: '{_short(e)}' is a fractional power of a "
                               "negative number")
            eb, ex = self.scan(base), self.scan(exponent)
            if ex is None:
                if eb is not None and not eb.a > 0:
                    raise _Refusal(f"the base '{_short(base)}' of a power with a non-constant "
                                   "exponent must be positive")
                return None
            if eb is None:
                return None
            if exponent.is_Rational:
                return self.bounded(self.interval_power(eb, int(exponent.p),
                                                        int(exponent.q), base), e)
            if not eb.a > 0:
                raise _Refusal(f"the base of '{_short(e)}' must be positive")
            logged = self.bounded(_IV.log(eb) * ex, e)
            if logged.b > self.exp_limit:
                raise _Refusal(f"the constant '{_short(e)}' is too large")
            return self.bounded(_IV.exp(logged), e)
        if isinstance(e, sympy.Function) and len(e.args) == 1:
            name = type(e).__name__
            inner = self.scan(e.args[0])
            if name not in _INTERVAL_FUNCTIONS:
                raise _Refusal(f"unsupported subexpression '{_short(e)}'")
            if inner is None:
                return None
            return self.bounded(self.interval_function(name, inner, e.args[0]), e)
        raise _Refusal(f"unsupported subexpression '{_short(e)}'")

    def bounded(self, enc: Any, expr: sympy.Basic | None) -> Any:
        """Refuse enclosures that are unbounded or exceed the magnitude limit."""
        if not (enc.a >= -self.bound and enc.b <= self.bound):
            what = f"the constant '{_short(expr)}'" if expr is not None else "a constant"
            if enc.a == -_IV.inf or enc.b == _IV.inf:
                raise _Refusal(f"{what} cannot be bounded (division by a value that may be "
                               "zero, or a pole)")
            raise _Refusal(f"{what} is too large: its magnitude may exceed "
                           f"2**{self.limits.max_magnitude_bits}")
        return enc

    def interval_power(self, eb: Any, p: int, q: int, base: sympy.Basic) -> Any:
        if q == 1:
            if p < 0 and not (eb.a > 0 or eb.b < 0):
                raise _Refusal(f"'{_short(base)}' cannot be shown to be non-zero but is raised "
                               "to a negative power")
            magnitude = max(abs(eb.a), abs(eb.b))
            if magnitude > 1 and p > 0:
                bits = float(_IV.log(magnitude).b) / math.log(2)
                if bits * p > self.limits.max_magnitude_bits + 1:
                    raise _Refusal(f"the power '{_short(base)}'**{p} is too large")
            return eb**p
        if eb.b < 0:
            raise _Refusal(f"complex value: fractional power of the negative constant "
                           f"'{_short(base)}'")
        if eb.a < 0:
            raise _Refusal(f"cannot show that '{_short(base)}', raised to a fractional power, "
                           "is not negative")
        if p < 0 and not eb.a > 0:
            raise _Refusal(f"'{_short(base)}' cannot be shown to be non-zero but is raised "
                           "to a negative power")
        return eb ** (_IV.mpf(p) / q)

    def interval_function(self, name: str, x: Any, arg: sympy.Basic) -> Any:
        if name == "exp":
            if x.b > self.exp_limit:
                raise _Refusal(f"exp({_short(arg)}) is too large")
            return _IV.exp(x)
        if name == "log":
            if x.b <= 0:
                raise _Refusal(f"log of the non-positive constant '{_short(arg)}'")
            if not x.a > 0:
                raise _Refusal(f"cannot show that the argument '{_short(arg)}' of log is "
                               "positive")
            return _IV.log(x)
        if name in ("sinh", "cosh"):
            if max(abs(x.a), abs(x.b)) > self.exp_limit:
                raise _Refusal(f"{name}({_short(arg)}) is too large")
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
                raise _Refusal(f"{name}({_short(arg)}) cannot be bounded (near a pole)")
            return num / den
        raise _Refusal(f"unsupported function '{name}'")


_INTERVAL_FUNCTIONS = frozenset(
    {"exp", "log", "sin", "cos", "tan", "cot", "sec", "csc", "sinh", "cosh", "tanh", "atan",
     "Abs"}
)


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


def parse_expression(
    text: str, *, path: str = "expr", limits: ExpressionLimits = DEFAULT_LIMITS
) -> sympy.Expr:
    """Parse an untrusted performance-function string into a sympy expression in :data:`T`.

    Parameters
    ----------
    text:
        The expression, e.g. ``"(5 - 0.1)*exp(-0.8*t) + 0.1"``.
    path:
        JSON path of the expression in the design file, used as the error's path.
    limits:
        Size limits (see :class:`ExpressionLimits`).

    Raises
    ------
    ExpressionError
        The text is not an allowed expression or exceeds a limit; the message names the
        offending token and its column.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be a string, got {type(text).__name__}",
                              path=path)
    if len(text) > limits.max_length:
        raise ExpressionError(
            f"expression is too long ({len(text)} characters; at most {limits.max_length})",
            path=path,
        )
    return _Parser(text, path, limits).parse()
