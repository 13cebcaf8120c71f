"""Safe parsing of performance functions ``ρ(t)`` (docs/design-format.md, "performance").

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

The stages, one module each: ``_grammar`` (the allow-list, the time symbol, tokens in
messages), ``_limits`` (:class:`ExpressionLimits`), ``_source`` (positions and the
character-level pre-check), ``_walker`` (syntax tree to sympy, the tree limits),
``_piecewise``, ``_construction`` (arithmetic, powers, functions under the limits) and
``_enclosures`` (every constant provably real and bounded). This module runs them in order.
"""

from __future__ import annotations

import ast
import math
import warnings

import sympy

from ppc_verify._budget import time_limit
from ppc_verify._errors import BudgetExceeded, ExpressionError

from .._limits import DEFAULT_LIMITS, ExpressionLimits
from ._enclosures import short
from ._grammar import ALLOWED_CONSTANTS, ALLOWED_FUNCTIONS, TIME_NAME, VARIABLES, T
from ._source import ExpressionSource
from ._walker import TreeWalker

__all__ = [
    "ALLOWED_CONSTANTS",
    "ALLOWED_FUNCTIONS",
    "DEFAULT_LIMITS",
    "TIME_NAME",
    "T",
    "ExpressionLimits",
    "parse_expression",
]


class _Parser(TreeWalker):
    """One parse: the pre-check, :func:`ast.parse`, the tree limits and the timed walk."""

    def __init__(self, text: str, path: str, limits: ExpressionLimits, variable: str = TIME_NAME) -> None:
        super().__init__(ExpressionSource(text, path, limits), limits, variable)

    def parse(self) -> sympy.Expr:
        self.source.precheck()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tree = ast.parse(self.source.wrapped, mode="eval")
        except SyntaxError as exc:
            where = self.source.where(exc.lineno or 1, (exc.offset or 1) - 1)
            self.source.fail(f"syntax error: {exc.msg}{where}")
        except (RecursionError, MemoryError, ValueError, OverflowError) as exc:
            self.source.fail(f"expression could not be parsed ({type(exc).__name__}); "
                             "it is too large or too deeply nested")
        # Count first, so an oversized tree is refused before any sympy work.
        total = sum(isinstance(node, ast.expr) for node in ast.walk(tree.body))
        if total > self.limits.max_nodes:
            self.source.fail(f"expression has too many parts ({total} syntax-tree nodes; "
                             f"at most {self.limits.max_nodes})")
        seconds = self.limits.max_seconds
        try:
            with time_limit(None if math.isinf(seconds) else seconds, "building an expression"):
                result = self.build(tree.body, 1, False)
        except ExpressionError:
            raise
        except BudgetExceeded:
            self.source.fail(f"expression is too expensive to build (more than {seconds:g} s); "
                             "simplify it")
        except RecursionError:
            self.source.fail("expression is nested too deeply to process")
        except Exception as exc:  # sympy/mpmath may raise anything on hostile input
            self.source.fail(f"expression could not be built ({type(exc).__name__}: {short(exc, 80)})")
        if not isinstance(result, sympy.Expr):
            self.source.fail(f"expression is not a number-valued function of {self.variable}")
        if not result.free_symbols <= {self.symbol}:
            self.source.fail(f"expression contains symbols other than {self.variable}: {short(result)}")
        return result


def parse_expression(
    text: str, *, path: str = "expr", limits: ExpressionLimits = DEFAULT_LIMITS, variable: str = TIME_NAME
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
    variable:
        The one variable's name: ``"t"`` (the default; the result is in :data:`T`) or ``"s"``
        (a transformation ε(s); the result is in ``_grammar.S``, and ``Piecewise`` is refused).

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
    if variable not in VARIABLES:
        raise ValueError(f"variable must be one of {sorted(VARIABLES)}, not {variable!r}")
    return _Parser(text, path, limits, variable).parse()
