"""Pins of exact numbers (`ppc_verify._numbers`): negative decimal exponents,
the size limits at their boundary, rationals, numpy scalars and the exact spellings.

White-box test: it calls the private helpers `_decimal_text` and `_numpy_scalar` of
`ppc_verify._numbers`.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest

from ppc_verify._numbers import (
    MAX_DECIMAL_EXPONENT,
    MAX_NUMBER_CHARS,
    BadNumber,
    _decimal_text,
    _numpy_scalar,
    exact_to_json,
    finite_float,
    format_exact,
    json_constant,
    json_float,
    json_int,
    log_of,
    parse_decimal,
    parse_exact,
)


@pytest.mark.parametrize(("text", "value"), [
    ("1e-3", Fraction(1, 1000)), ("-1.5e-3", Fraction(-3, 2000)), ("2.5E-1", Fraction(1, 4)),
    ("+7e-0", Fraction(7)), ("12e+2", Fraction(1200)), (".5e-1", Fraction(1, 20)), ("5.", Fraction(5)),
    ("-0.000", Fraction(0)), ("  3.25  ", Fraction(13, 4)), ("1e-400", Fraction(1, 10**400)),
    ("-1e400", Fraction(-(10**400))),
])
def test_decimal_literals_are_their_exact_value(text: str, value: Fraction) -> None:
    assert parse_decimal(text) == value


@pytest.mark.parametrize("text", ["1e401", "1e-401", "-2.5e-401"])
def test_a_decimal_exponent_beyond_400_is_refused(text: str) -> None:
    with pytest.raises(ValueError, match=r"out of range \(decimal exponent beyond ±400\)"):
        parse_decimal(text)
    assert MAX_DECIMAL_EXPONENT == 400


@pytest.mark.parametrize("text", ["", "e5", "1e", "1.2.3", "0x10", "1/2", "--1", "1e5.5", "inf"])
def test_not_a_decimal(text: str) -> None:
    with pytest.raises(ValueError, match="is not a decimal number"):
        parse_decimal(text)


def test_the_length_limit_is_inclusive() -> None:
    assert MAX_NUMBER_CHARS == 100
    assert parse_decimal("1" * 100) == int("1" * 100)
    with pytest.raises(ValueError, match=r"^number with 101 characters is too long \(limit 100\)$"):
        parse_decimal("1" * 101)
    with pytest.raises(ValueError, match="101 characters"):
        parse_exact(" " + "1" * 101 + " ")  # measured after stripping
    assert parse_exact(" " + "1" * 100 + " ") == int("1" * 100)
    assert json_int("9" * 100) == int("9" * 100)
    too_long = json_int("9" * 101)
    assert isinstance(too_long, BadNumber) and too_long.text == "9" * 40 and "101 characters" in too_long.reason


def test_integers_by_bit_length() -> None:
    assert parse_exact(2**399) == 2**399  # 400 bits: the limit
    with pytest.raises(ValueError, match="^integer is too large$"):
        parse_exact(2**400)
    assert parse_exact(-(2**399)) == -(2**399)


@pytest.mark.parametrize(("value", "exact"), [
    ("3/10", Fraction(3, 10)), (" -3 / 9 ", Fraction(-1, 3)), ("4/-8", Fraction(-1, 2)), ("0.1", Fraction(1, 10)),
    ("-2.5e-2", Fraction(-1, 40)), (0.1, Fraction(1, 10)), (1e-7, Fraction(1, 10**7)), (-3, Fraction(-3)),
    (Fraction(2, 7), Fraction(2, 7)), (np.float64(0.1), Fraction(1, 10)), (np.float32(0.1), Fraction(1, 10)),
    (np.int64(-5), Fraction(-5)), (np.float32(-2.5e-3), Fraction(-1, 400)),
])
def test_parse_exact(value: object, exact: Fraction) -> None:
    assert parse_exact(value) == exact


@pytest.mark.parametrize(("value", "message"), [
    (True, "expected a number, got a boolean"), (np.bool_(False), "expected a number, got bool"),
    (math.inf, "inf is not a finite number"), (math.nan, "nan is not a finite number"),
    (np.float32("inf"), "inf is not a finite number"), ("1/0", "'1/0': division by zero"),
    ("abc", "'abc' is not a number (write a decimal like 0.1 or a rational like \"1/10\")"),
    ("1e-401", "'1e-401' is out of range (decimal exponent beyond ±400)"),
    (" 2.5E+999 ", "'2.5E+999' is out of range (decimal exponent beyond ±400)"),
    (None, "expected a number, got NoneType"), ([1], "expected a number, got list"),
    (np.complex128(1), "expected a real number, got complex128"),
    (BadNumber("1e999", "why not"), "why not"),
])
def test_parse_exact_refusals(value: object, message: str) -> None:
    with pytest.raises(ValueError) as info:
        parse_exact(value)
    assert str(info.value) == message


def test_json_hooks() -> None:
    data = json.loads('{"a": 0.1, "b": 1e-401, "c": NaN, "d": 12}', parse_float=json_float,
                      parse_int=json_int, parse_constant=json_constant)
    assert data["a"] == Fraction(1, 10) and data["d"] == 12 and type(data["d"]) is int
    assert isinstance(data["b"], BadNumber) and data["b"].text == "1e-401" and "out of range" in data["b"].reason
    assert data["c"] == BadNumber("NaN", "NaN is not a finite number")
    assert json_float("x" * 50) == BadNumber("x" * 40, "'" + "x" * 50 + "' is not a decimal number")


@pytest.mark.parametrize(("value", "text"), [
    (Fraction(3), "3"), (Fraction(-3, 4), "-3/4"), (7, "7"), (Fraction(0), "0"), (Fraction(10, 4), "5/2"),
])
def test_format_exact(value: Fraction | int, text: str) -> None:
    assert format_exact(value) == text


@pytest.mark.parametrize(("value", "text"), [
    (Fraction(1, 8), "0.125"), (Fraction(-1, 8), "-0.125"), (Fraction(5), "5"), (Fraction(1, 3), None),
    (Fraction(1, 20), "0.05"), (Fraction(1234, 100), "12.34"), (Fraction(-1, 1000), "-0.001"),
    (Fraction(3, 2), "1.5"), (Fraction(1, 6), None), (Fraction(0), "0"), (Fraction(-5, 2), "-2.5"),
])
def test_decimal_text(value: Fraction, text: str | None) -> None:
    assert _decimal_text(value) == text


@pytest.mark.parametrize(("value", "out"), [
    (Fraction(5), 5), (Fraction(-(10**15) + 1), -(10**15) + 1), (Fraction(10**15), "1000000000000000"),
    (Fraction(1, 10), 0.1), (Fraction(-3, 2000), -0.0015), (Fraction(1, 3), "1/3"),
    (Fraction(123456789012345, 10**15), 0.123456789012345),  # 15 significant digits: a number
    (Fraction(1234567890123456, 10**16), "19290123283179/156250000000000"),  # 16: the string (2⁶ cancels)
    (Fraction(10**16), "10000000000000000"),
    (Fraction(1, 10**7), 1e-07),  # its repr is not its decimal text "0.0000001": still a number
    (Fraction(-25, 10**9), -2.5e-08),
])
def test_exact_to_json_reads_back_exactly(value: Fraction, out: object) -> None:
    got = exact_to_json(value)
    assert got == out and type(got) is type(out)
    back = Fraction(repr(got)) if isinstance(got, float) else Fraction(got)
    assert back == value


def test_finite_float() -> None:
    assert finite_float(Fraction(1, 4)) == 0.25
    assert finite_float(Fraction(10**400)) is None
    assert finite_float(math.inf) is None and finite_float(math.nan) is None
    assert finite_float(-(10**308)) == -1e308


def test_log_of_huge_and_tiny() -> None:
    assert log_of(Fraction(10**400, 1)) == pytest.approx(400 * math.log(10), rel=1e-15)
    assert log_of(Fraction(1, 10**400)) == pytest.approx(-400 * math.log(10), rel=1e-15)
    assert log_of(Fraction(1)) == 0.0
    for bad in (Fraction(0), Fraction(-1)):
        with pytest.raises(ValueError, match="^log of a non-positive number$"):
            log_of(bad)


def test_decimal_text_of_huge_denominators() -> None:
    # 2⁻¹¹⁰⁰ and 5⁻⁵⁰⁰ have terminating expansions with 1100 and 500 places (no float on the way)
    tiny = _decimal_text(Fraction(1, 2**1100))
    assert tiny is not None and tiny.startswith("0." + "0" * 330) and Fraction(tiny) == Fraction(1, 2**1100)
    fifth = _decimal_text(Fraction(3, 5**500))
    assert fifth is not None and Fraction(fifth) == Fraction(3, 5**500) and len(fifth) == 502
    assert _decimal_text(Fraction(1, 3 * 2**1100)) is None


def test_a_numpy_boolean_is_refused_by_the_numpy_reader() -> None:
    with pytest.raises(ValueError) as info:
        _numpy_scalar(np.bool_(True))
    assert str(info.value) == "expected a number, got a boolean"
