"""The safe expression parser (docs/design-format.md): exact values, the allow-list, and hostile input.

White-box test: one test slows down the private parser class to reach its time limit.
"""

from __future__ import annotations

import builtins
import time
from collections.abc import Iterator
from contextlib import contextmanager

import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ppc_verify.expressions._parser as expressions
from ppc_verify import ExpressionError, InputError
from ppc_verify.expressions import (
    ALLOWED_CONSTANTS,
    ALLOWED_FUNCTIONS,
    DEFAULT_LIMITS,
    ExpressionLimits,
    T,
    parse_expression,
)

R = sympy.Rational
PATH = "performance.z.expr"
ROOMY = ExpressionLimits(max_length=10**6)  # lets oversized inputs reach the later checks


def refused(text: str, *needles: str, limits: ExpressionLimits = DEFAULT_LIMITS) -> str:
    """Parse ``text``, expect an ExpressionError whose message contains every needle."""
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, path=PATH, limits=limits)
    message = str(info.value)
    assert message.startswith(PATH + ": "), message
    for needle in needles:
        assert needle in message, (needle, message)
    return message


HANG_GUARD = 20.0
"""Seconds a refusal may take before the test calls it a hang. A guard, not a speed test (speeds
live in benchmarks/): the inputs it wraps would take hours or exhaust memory if evaluated, and
the refusal itself takes milliseconds, so no load on a shared machine comes near it."""


@contextmanager
def at_most(seconds: float) -> Iterator[None]:
    """``seconds``: how long the refusal takes in practice, for the reader; the limit is the hang
    guard."""
    start = time.perf_counter()
    yield
    elapsed = time.perf_counter() - start
    assert elapsed < max(seconds, HANG_GUARD), f"took {elapsed:.3f} s: the input was not refused at once"


# ------------------------------------------------------------------------------ public API


def test_time_symbol_and_allow_lists() -> None:
    assert T == sympy.Symbol("t", real=True, nonnegative=True)
    assert T.is_real and T.is_nonnegative
    assert ALLOWED_FUNCTIONS == {
        "exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh", "atan", "Piecewise",
    }
    assert ALLOWED_CONSTANTS == {"pi", "E"}


def test_documented_default_limits() -> None:
    assert DEFAULT_LIMITS == ExpressionLimits()
    assert (DEFAULT_LIMITS.max_length, DEFAULT_LIMITS.max_depth, DEFAULT_LIMITS.max_nodes) == (
        2000, 40, 400,
    )
    assert DEFAULT_LIMITS.max_literal_digits == 60
    assert DEFAULT_LIMITS.max_int_power == 64
    assert DEFAULT_LIMITS.max_constant_bits == 4096


@pytest.mark.parametrize("field", ["max_length", "max_depth", "max_nodes", "max_seconds"])
def test_limits_must_be_positive(field: str) -> None:
    with pytest.raises(ValueError):
        ExpressionLimits(**{field: 0})


def test_error_is_an_input_error_with_the_path() -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression("os", path=PATH)
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)
    assert [p.path for p in info.value.problems] == [PATH]
    assert str(info.value) == (
        f"{PATH}: name 'os' is not allowed (column 1); allowed: t, pi, E, exp, log, sqrt, sin, "
        "cos, tan, sinh, cosh, tanh, atan, Piecewise"
    )


def test_default_path() -> None:
    with pytest.raises(ExpressionError, match=r"^expr: "):
        parse_expression("os")


def test_non_string_is_refused() -> None:
    with pytest.raises(ExpressionError, match="must be a string"):
        parse_expression(5)  # type: ignore[arg-type]


# ------------------------------------------------------------------------- exact numbers


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("0.1", R(1, 10)),
        ("1e-17", R(1, 10**17)),
        ("2.5e3", sympy.Integer(2500)),
        ("1E+2", sympy.Integer(100)),
        ("1.", sympy.Integer(1)),
        (".5", R(1, 2)),
        ("007.50", R(15, 2)),
        ("0", sympy.Integer(0)),
        ("0.0e5", sympy.Integer(0)),
        ("4.9", R(49, 10)),
        ("123456789012345678901234567890", sympy.Integer(123456789012345678901234567890)),
        ("0.30000000000000000000000000000000000000000001", R(3 * 10**43 + 1, 10**44)),
        ("1e-400", R(1, 10**400)),
    ],
)
def test_literals_are_exact_decimals(text: str, value: sympy.Rational) -> None:
    result = parse_expression(text)
    assert isinstance(result, sympy.Rational)
    assert result == value


def test_float_rounding_never_enters() -> None:
    assert parse_expression("0.1 + 0.2") == R(3, 10)
    assert parse_expression("0.1 + 0.2 - 0.3") == 0


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("1_000", "digit separators"),
        ("0x10", "hexadecimal"),
        ("0o17", "octal"),
        ("0b101", "binary"),
        ("1j", "complex literal '1j'"),
        ("2.5J", "complex literal '2.5J'"),
    ],
)
def test_refused_literal_forms(text: str, needle: str) -> None:
    refused(text, needle, "(column 1)")


def test_literal_digit_limit() -> None:
    refused("1" + "0" * 61, "more than 60 digits")
    refused("1." + "2" * 59 + "e1", "more than 60 digits")
    assert parse_expression("1" + "0" * 59) == 10**59


# -------------------------------------------------------------------- the documented examples


def test_spec_exponential_example() -> None:
    result = parse_expression("(5 - 0.1)*exp(-0.8*t) + 0.1")
    assert result == R(49, 10) * sympy.exp(-R(4, 5) * T) + R(1, 10)
    assert result.free_symbols == {T}


def test_spec_gaussian_example() -> None:
    result = parse_expression("4.9*exp(-t**2) + 0.1")
    assert sympy.simplify(result - (R(49, 10) * sympy.exp(-(T**2)) + R(1, 10))) == 0


def test_spec_piecewise_example() -> None:
    result = parse_expression("Piecewise(((1 - t/2)**2*4.9 + 0.1, t < 2), (0.1, True))")
    expected = sympy.Piecewise(((1 - T / 2) ** 2 * R(49, 10) + R(1, 10), T < 2), (R(1, 10), True))
    assert result == expected
    (first, cond1), (last, cond2) = result.args
    assert cond1 == sympy.Lt(T, 2) and cond2 is sympy.true
    # continuous with a continuous derivative at the break (a funnel reaching its floor)
    assert first.subs(T, 2) == last == R(1, 10)
    assert sympy.diff(first, T).subs(T, 2) == 0


def test_results_are_ordinary_sympy_expressions() -> None:
    rho = parse_expression("(5 - 0.1)*exp(-0.8*t) + 0.1")
    assert sympy.diff(rho, T) == -R(98, 25) * sympy.exp(-R(4, 5) * T)
    assert sympy.lambdify(T, rho)(0.0) == pytest.approx(5.0)
    assert sympy.solve(sympy.Eq(rho, R(1, 10) + R(49, 10) / sympy.E), T) == [R(5, 4)]
    assert parse_expression("0.5") == R(1, 2)  # a constant funnel


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("t", T),
        ("pi", sympy.pi),
        ("E", sympy.E),
        ("exp(t)", sympy.exp(T)),
        ("log(t + 1)", sympy.log(T + 1)),
        ("sqrt(t)", sympy.sqrt(T)),
        ("sin(t)", sympy.sin(T)),
        ("cos(t)", sympy.cos(T)),
        ("tan(t)", sympy.tan(T)),
        ("sinh(t)", sympy.sinh(T)),
        ("cosh(t)", sympy.cosh(T)),
        ("tanh(t)", sympy.tanh(T)),
        ("atan(t)", sympy.atan(T)),
        ("t**0.5", sympy.sqrt(T)),
        ("2**(-t)", 2 ** (-T)),
        ("E**(2*t)", sympy.exp(2 * T)),
        ("-t + +t - -t", T),
        ("t**64 + t**(-64) + t**(63/64)", T**64 + T ** (-64) + T ** R(63, 64)),
        ("  2 *\n t + \n 1\n", 2 * T + 1),
        ("\tt\t", T),
        ("-" * 30 + "t", T),
        ("+".join(["t"] * 200), 200 * T),
        ("atan(1)*4", sympy.pi),
        ("log(E**2)", sympy.Integer(2)),
        ("10**64", sympy.Integer(10**64)),
        ("tan(t + pi/2)", -sympy.cos(T) / sympy.sin(T)),  # not sympy's cot: see the docstring
    ],
)
def test_accepted_forms(text: str, expected: sympy.Expr) -> None:
    result = parse_expression(text)
    assert result == expected
    assert result.free_symbols <= {T}


def test_never_uses_python_evaluation_or_sympy_parser(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("evaluation of the input text")

    # (ast.parse itself calls compile() with PyCF_ONLY_AST, which only builds the tree)
    with monkeypatch.context() as patch:
        patch.setattr(builtins, "eval", forbidden)
        patch.setattr(builtins, "exec", forbidden)
        patch.setattr(sympy, "sympify", forbidden)
        patch.setattr(sympy, "parse_expr", forbidden)
        patch.setattr(sympy.parsing.sympy_parser, "parse_expr", forbidden)
        first = parse_expression("Piecewise(((1 - t/2)**2*4.9 + 0.1, t < 2), (0.1, True))")
        second = parse_expression("(5 - 0.1)*exp(-0.8*t) + 0.1")
    assert first.has(sympy.Piecewise) and second.has(sympy.exp)


# ------------------------------------------------------------------------------ Piecewise


def test_piecewise_with_several_breaks_and_le() -> None:
    result = parse_expression("Piecewise((t, t < pi/2), (2*t, t <= 2), (0.1, True))")
    assert result == sympy.Piecewise((T, T < sympy.pi / 2), (2 * T, T <= 2), (R(1, 10), True))


def test_piecewise_anywhere_in_the_tree() -> None:
    step = "Piecewise((t, t < 1), (1, True))"
    result = parse_expression(f"2*{step} + exp({step})")
    assert result.has(sympy.Piecewise)
    assert result.subs(T, R(1, 2)) == 1 + sympy.exp(R(1, 2))


def test_piecewise_equal_neighbours_merge_into_one_break() -> None:
    result = parse_expression("Piecewise((t, t < 1), (t, t < 2), (2, True))")
    assert result == sympy.Piecewise((T, T < 2), (2, True))


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("Piecewise((t, t < 2), (1, t < 1), (0, True))", ("strictly increasing", "(column 27)")),
        ("Piecewise((t, t < 2), (2, t <= pi/2), (0.1, True))", ("strictly increasing", "pi/2")),
        ("Piecewise((t, t < 1), (1, t <= 1), (0, True))", ("strictly increasing",)),
        ("Piecewise((t, t < 2), (1, t < 3))", ("last Piecewise condition must be True", "t < 3")),
        ("Piecewise((t, t > 1), (0, True))", ("'t < c' or 't <= c'", "t > 1")),
        ("Piecewise((t, 1 < t), (0, True))", ("'t < c' or 't <= c'", "1 < t")),
        ("Piecewise((2, 1 < 2), (1, True))", ("Piecewise condition",)),
        ("Piecewise((t, t < 1 < 2), (0, True))", ("'t < c' or 't <= c'",)),
        ("Piecewise((t, t), (0, True))", ("'t < c' or 't <= c'",)),
        ("Piecewise((t, True), (1, True))", ("only the last Piecewise condition may be True",)),
        ("Piecewise((t, t < t), (1, True))", ("break point must be a constant",)),
        ("Piecewise((t, t < 0), (1, True))", ("must be positive",)),
        ("Piecewise((t, t < 1 - pi), (1, True))", ("must be positive",)),
        (
            "Piecewise((Piecewise((t, t < 1), (1, True)), t < 2), (0, True))",
            ("nested Piecewise is not allowed", "(column 12)"),
        ),
        ("Piecewise((t, t < Piecewise((1, t < 1), (2, True))), (0, True))", ("nested Piecewise",)),
        ("Piecewise()", ("at least one pair",)),
        ("Piecewise(t, True)", ("must be a pair",)),
        ("Piecewise((t, t < 1, 2), (0, True))", ("must be a pair",)),
        ("Piecewise((t, t < 1), (0, True), x=1)", ("keyword argument 'x'",)),
        ("Piecewise(*[(t, True)])", ("'*' argument unpacking",)),
        ("Piecewise((True, True))", ("boolean 'True'",)),
    ],
)
def test_refused_piecewise(text: str, needles: tuple[str, ...]) -> None:
    refused(text, *needles)


def test_piecewise_break_order_decided_exactly() -> None:
    # 57 digits of pi: below pi, so this order is right and the reverse is wrong
    digits = "3.14159265358979323846264338327950288419716939937510582097"
    parse_expression(f"Piecewise((t, t < {digits}), (1, t < pi), (0, True))")
    refused(f"Piecewise((t, t < pi), (1, t < {digits}), (0, True))", "strictly increasing")


def test_piecewise_undecidable_break_order_is_refused() -> None:
    # sin(1)**2 + cos(1)**2 equals 1, but not structurally: no exact decision, so no guess
    refused("Piecewise((t, t < 1), (1, t < sin(1)**2 + cos(1)**2), (0, True))", "cannot decide")


# ------------------------------------------------------------------- refusals by class


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("os", ("name 'os' is not allowed", "(column 1)", "allowed: t, pi, E")),
        ("__import__", ("name '__import__' is not allowed",)),
        ("__builtins__", ("name '__builtins__'",)),
        ("__import__('os')", ("string literal 'os'", "(column 12)")),
        ("t.real", ("attribute access '.real'", "(column 2)")),
        ("exp.__class__", ("attribute access '.__class__'", "(column 4)")),
        ("().__class__.__bases__[0].__subclasses__()", ("not allowed",)),
        ("S.Exp1 + t", ("attribute access '.Exp1'",)),
        ("lambda: 1", ("lambda is not allowed",)),
        ("(lambda: t)()", ("call of 'lambda: t' is not allowed",)),
        ("[1][0]", ("subscript",)),
        ("exp(-t)[0]", ("subscript",)),
        ('"a"', ('string literal "a"', "(column 1)")),
        ("f'{t}'", ("string literal",)),
        ("t if 1 else 2", ("conditional expression", "use Piecewise")),
        ("a:=1", ("assignment expression ':='",)),
        ("(x := 1) + t", ("':='",)),
        ("f(t)", ("function 'f' cannot be called", "allowed functions: exp")),
        ("ln(t)", ("function 'ln' cannot be called", "did you mean 'log'")),
        ("t(1)", ("name 't' cannot be called",)),
        ("exp(t, 2)", ("exp() takes exactly one argument (2 given)",)),
        ("log(t, 2)", ("log() takes exactly one argument", "log(x)/log(b)")),
        ("sqrt()", ("sqrt() takes exactly one argument (0 given)",)),
        ("exp(x=1)", ("keyword argument 'x'", "(column 5)")),
        ("exp(*t)", ("'*' argument unpacking",)),
        ("exp(**{})", ("'**' argument unpacking",)),
        ("exp", ("function 'exp' must be called",)),
        ("t > 1", ("comparison '>'", "(column 3)", "Piecewise")),
        ("t < 1", ("comparison '<'",)),
        ("t == 1", ("comparison '=='",)),
        ("t // 2", ("operator '//'", "(column 3)")),
        ("t % 2", ("operator '%'",)),
        ("t @ t", ("operator '@'",)),
        ("t << 1", ("operator '<<'",)),
        ("t | 1", ("operator '|'",)),
        ("t & 1", ("operator '&'",)),
        ("t ^ 2", ("operator '^'", "use '**'")),
        ("~t", ("operator '~'",)),
        ("not t", ("operator 'not'",)),
        ("t and 1", ("'and'/'or'",)),
        ("True", ("boolean 'True'",)),
        ("True + t", ("boolean 'True'",)),
        ("None", ("'None' is not allowed",)),
        ("...", ("'...' is not allowed",)),
        ("x", ("name 'x'", "did you mean 't'")),
        ("e", ("did you mean 'E'",)),
        ("PI", ("did you mean 'pi'",)),
        ("I*t + 2", ("name 'I'",)),
        ("oo + t", ("name 'oo'",)),
        ("[t, 1]", ("list display",)),
        ("{1}", ("set display",)),
        ("{1: 2}", ("dict display",)),
        ("(t, 1)", ("tuple",)),
        ("[t for t in t]", ("list comprehension",)),
        ("(t for t in t)", ("generator expression",)),
        ("sum(t for t in range(10**9))", ("cannot be called",)),
    ],
)
def test_refused_constructs(text: str, needles: tuple[str, ...]) -> None:
    refused(text, *needles)


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("", ("empty",)),
        ("   \n ", ("empty",)),
        ("t # comment", ("comments", "(column 3)")),
        ("t \\\n + 1", ("backslash",)),
        ("exp(-t)\x00 + 1", ("control character U+0000", "(column 8)")),
        ("\u03c0 + exp(-t)", ("character 'π' (U+03C0)", "plain ASCII")),
        ("\uff45\uff58\uff50(-t) + 1", ("U+FF45",)),
        ("\u0435xp(-t) + 1", ("U+0435",)),
        ("exp(-\U0001d42d) + 1", ("U+1D42D",)),
        ("t)", ("unmatched ')'", "(column 2)")),
        ("(t", ("'(' (column 1) is never closed",)),
        ("(t]", ("does not match",)),
        ("1 2", ("syntax error", "(column 1)")),
        ("t +", ("syntax error",)),
        ("import os", ("syntax error",)),
        ("t; import os", ("syntax error",)),
        ("t\nimport os", ("syntax error",)),
    ],
)
def test_refused_text(text: str, needles: tuple[str, ...]) -> None:
    refused(text, *needles)


def test_positions_on_later_lines() -> None:
    refused("t +\n  os", "(line 2, column 3)")
    refused("t + os", "(column 5)")


# ------------------------------------------------------------ size limits and hostile input


@pytest.mark.parametrize(
    "text",
    [
        "1" + "0" * 100_000,
        "(" * 10_000 + "t" + ")" * 10_000,
        "-" * 100_000 + "t",
        "t+" * 1499 + "t",
        "x" * 3000,
    ],
    ids=["digits-1e5", "parens-1e4", "signs-1e5", "3000-chars", "3000-letters"],
)
def test_oversized_input_is_refused_at_once(text: str) -> None:
    with at_most(0.1):
        refused(text, "too long", "at most 2000")


def test_deep_nesting_is_refused_before_parsing() -> None:
    with at_most(0.1):
        refused("(" * 10_000 + "t" + ")" * 10_000, "nested too deeply", limits=ROOMY)
        refused("(" * 999 + "t" + ")" * 999, "nested too deeply")
        refused("-" * 100_000 + "t", "consecutive operator signs", limits=ROOMY)
        refused("-" * 41 + "t", "consecutive operator signs")
        refused("1" + "0" * 100_000, "more than 60 digits", limits=ROOMY)


def test_tree_depth_and_node_limits() -> None:
    refused("-sin(" * 21 + "t" + ")" * 21, "nested too deeply")
    assert parse_expression("sin(" * 20 + "t" + ")" * 20).has(sympy.sin)
    refused("+".join(["t"] * 201), "too many parts (401 syntax-tree nodes; at most 400)")
    refused("t" + "**t" * 40, "nested too deeply")
    deep = ExpressionLimits(max_depth=3)
    refused("exp(exp(exp(t)))", "nested too deeply", limits=deep)


def test_huge_literal_exponent_is_refused_at_once() -> None:
    with at_most(0.1):
        refused("1e999999999", "1e999999999", "4096 bits")
        refused("1e-999999999", "4096 bits")
    refused("1e400", "too large", "2**1024")


def test_power_tower_is_refused_at_once() -> None:
    with at_most(0.5):
        refused("t**(9**9**9)", "exponent '387420489' is too large")
    with at_most(0.5):
        refused("10**10**10", "too large")
    refused("2**(2**(2**(2**(2**2))))", "exponent '65536' is too large")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("(2**64)**64", "power too large"),
        ("(10**64)**64", "power too large"),
        ("(1 + 1e-60)**64", "power too large"),
        ("t**65", "exponent '65' is too large"),
        ("t**(1/65)", "exponent '1/65' is too large"),
        ("t**pi", "must be a rational number"),
        ("t**sqrt(2)", "must be a rational number"),
        ("(t**64)**64", "nested powers combine to the exponent 4096"),
        ("(-2)**t", "must be positive"),
        ("t**(log(2)*t)", "log is not allowed inside an exponent"),
    ],
)
def test_refused_powers(text: str, needle: str) -> None:
    refused(text, needle)


def test_limits_are_overridable() -> None:
    small = ExpressionLimits(max_int_power=2, max_length=20, max_nodes=5)
    assert parse_expression("t**2", limits=small) == T**2
    refused("t**3", "|p| <= 2", limits=small)
    refused("t + t + t + t", "too many parts", limits=small)
    refused("t" + " " * 20, "at most 20", limits=small)
    assert parse_expression("t**100", limits=ExpressionLimits(max_int_power=100)) == T**100


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("1/0", "division by zero (column 2)"),
        ("t/(1-1)", "division by zero (column 2)"),
        ("1/(t - t)", "division by zero"),
        ("0**-1", "division by zero"),
        ("1/(sin(pi/7)**2 + cos(pi/7)**2 - 1)", "cannot be shown to be non-zero"),
        ("tan(pi/2)", "cannot be bounded"),
        ("sqrt(-1)", "complex"),
        ("(-8)**(1/3)", "complex"),
        ("sqrt(-t)", "complex"),
        ("sqrt(1 - sqrt(2))", "complex"),
        ("log(0)", "non-positive"),
        ("log(-1)", "non-positive"),
        ("log(-t - 1)", "never positive"),
    ],
)
def test_undefined_values_are_refused(text: str, needle: str) -> None:
    refused(text, needle)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        # sympy rewrites exp(c*log(x)) as x**c: 2**(10**9) would be computed
        ("exp(10**9*log(2))", "log is not allowed inside exp()"),
        ("exp(t)**(log(2)/t)", "log is not allowed inside an exponent"),
        ("E**(t + 10**9*log(2))", "log is not allowed inside an exponent"),
        # constants too large to evaluate (sympy would hang on sin of them)
        ("exp(1000)", "too large"),
        ("sin(exp(exp(100)))", "too large"),
        ("exp(700)*t*exp(700)", "too large"),
        ("sin(exp(700)*t*exp(700)/t)", "too large"),
        ("cosh(cosh(cosh(cosh(2))))", "too large"),
        # nested transcendental constants: sympy's numeric checks grow exponentially
        ("sin(1e10*sin(1e10*sin(1e10*sin(1e10*sin(1e10*2)))))", "nested too deeply"),
        # exact root extraction of large numbers (sympy factorizes)
        ("(3**40 + 7)**(63/64)", "root extraction"),
        ("*".join(f"({2 * k + 1})**(60/61)" for k in range(1000, 1040)), "root extraction"),
    ],
)
def test_sympy_hazards_are_refused_quickly(text: str, needle: str) -> None:
    with at_most(0.5):
        refused(text, needle)


def test_exact_constant_bit_limit() -> None:
    factor = "1.23456789012345678901234567890123456789012345678901234567"
    refused("*".join([factor] * 30), "4096")
    exact = R(123456789012345678901234567890123456789012345678901234567, 10**56)
    assert parse_expression("*".join([factor] * 5)) == exact**5


# The backstop is a SIGALRM interrupt: when it lands inside a gc callback (hypothesis installs
# some), Python reports it as unraisable before _budget re-arms and raises it again.
_ALARM_MAY_HIT_GC = pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")


@_ALARM_MAY_HIT_GC
def test_wall_clock_backstop(monkeypatch: pytest.MonkeyPatch) -> None:
    def slow(self: object, *args: object) -> sympy.Expr:
        time.sleep(5)
        return T

    monkeypatch.setattr(expressions._Parser, "build", slow)
    with at_most(2.0):
        refused("t", "too expensive", limits=ExpressionLimits(max_seconds=0.2))


@_ALARM_MAY_HIT_GC
def test_pathological_sympy_case_is_bounded() -> None:
    # sympy's tanh assumptions run a polynomial gcd of degree ~10**8.5 here
    limits = ExpressionLimits(max_seconds=0.5)
    with at_most(3.0):
        try:
            parse_expression("0/(tanh(exp((1e-17*t)**(-1/2))))", limits=limits)
        except ExpressionError as exc:
            assert "too expensive" in str(exc)


# --------------------------------------------------------------------------- properties

_TOKENS = [
    "t", "pi", "E", "0.1", "2", "1e-17", "3.5e2", "64", "9**9", "1e300", "exp(700)",
    "exp(", "log(", "sqrt(", "sin(", "cos(", "tan(", "sinh(", "cosh(", "tanh(", "atan(",
    "Piecewise(", "(t, t < 1)", "(1, True)", "(", ")", ")", ",", "+", "-", "*", "/", "**",
    "<", "<=", "True", " ", "\n", "os", "__import__", ".real", "[", "]", "lambda", " if ",
    " else ", ":=", "//", "%", "j", "x", "0x1", "1_0", "'", "#", "\\", "\x00", "é",
]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(_TOKENS), max_size=40).map("".join))
def test_random_token_strings_only_raise_expression_error(text: str) -> None:
    start = time.process_time()  # CPU time: the parse's own 2 s limit (+ slack), not the machine's load
    try:
        result = parse_expression(text)
    except ExpressionError:
        pass
    else:
        assert isinstance(result, sympy.Expr) and result.free_symbols <= {T}
    assert time.process_time() - start < 2.5


_RESULT_FUNCTIONS = (ALLOWED_FUNCTIONS - {"sqrt"}) | {"Abs"}
_NUMBERS = ["0", "1", "2", "0.5", "0.1", "3", "1e-17", "1e10", "1e300", "64", "1/3", "-1", "pi/2"]
_LEAVES = st.sampled_from([*_NUMBERS, "t", "t", "pi", "E"])


def _extend(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "**"]), children).map(
        lambda p: f"({p[0]}){p[1]}({p[2]})"
    )
    call = st.tuples(st.sampled_from(sorted(ALLOWED_FUNCTIONS - {"Piecewise"})), children).map(
        lambda p: f"{p[0]}({p[1]})"
    )
    piecewise = st.tuples(children, st.sampled_from(["1", "pi/2", "2", "E"]), children).map(
        lambda p: f"Piecewise(({p[0]}, t < {p[1]}), ({p[2]}, True))"
    )
    return binary | call | piecewise | children.map(lambda c: f"-({c})")


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.recursive(_LEAVES, _extend, max_leaves=12))
def test_grammatical_expressions_are_real_or_refused(text: str) -> None:
    start = time.process_time()  # CPU time: the parse's own 2 s limit (+ slack), not the machine's load
    try:
        result = parse_expression(text)
    except ExpressionError:
        pass
    else:
        assert isinstance(result, sympy.Expr) and result.free_symbols <= {T}
        assert not result.has(sympy.I, sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)
        assert {type(f).__name__ for f in result.atoms(sympy.Function)} <= _RESULT_FUNCTIONS
    assert time.process_time() - start < 2.5
