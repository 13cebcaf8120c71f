"""Exact numbers: decimals mean what they say, sizes are bounded."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ppc_verify.design import BadNumber, format_exact, parse_decimal, parse_exact, parse_json_text


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("0.1", Fraction(1, 10)),
        ("1e-17", Fraction(1, 10**17)),
        ("2.5e3", Fraction(2500)),
        ("-0.0", Fraction(0)),
        (".5", Fraction(1, 2)),
        ("6.2499999999999999975", Fraction(62499999999999999975, 10**19)),
    ],
)
def test_decimal_is_exact(text: str, value: Fraction) -> None:
    assert parse_decimal(text) == value


def test_rational_strings() -> None:
    assert parse_exact("3/10") == Fraction(3, 10)
    assert parse_exact(" -3 / 6 ") == Fraction(-1, 2)
    with pytest.raises(ValueError, match="division by zero"):
        parse_exact("1/0")


def test_python_float_reads_as_its_shortest_decimal() -> None:
    assert parse_exact(0.1) == Fraction(1, 10)
    with pytest.raises(ValueError):
        parse_exact(float("nan"))


@pytest.mark.parametrize("bad", [True, None, [1], "ten", "1e401", "1" * 200])
def test_refused(bad: object) -> None:
    with pytest.raises((ValueError, TypeError)):
        parse_exact(bad)


def test_json_numbers_are_exact_and_bounded() -> None:
    data = parse_json_text('{"a": 0.1, "b": 3, "c": NaN, "d": 1e999999999, "e": 1' + "0" * 500 + "}")
    assert data["a"] == Fraction(1, 10)
    assert data["b"] == 3 and isinstance(data["b"], int)
    assert isinstance(data["c"], BadNumber)
    assert isinstance(data["d"], BadNumber)
    assert isinstance(data["e"], BadNumber)


def test_format_exact() -> None:
    assert format_exact(Fraction(147, 100)) == "147/100"
    assert format_exact(Fraction(35)) == "35"
    assert format_exact(Fraction(-1, 2)) == "-1/2"


@given(st.fractions(max_denominator=10**12))
def test_format_round_trip(q: Fraction) -> None:
    assert parse_exact(format_exact(q)) == q


@given(st.decimals(allow_nan=False, allow_infinity=False, places=20))
def test_decimal_text_round_trip(d: object) -> None:
    assert parse_decimal(str(d)) == Fraction(str(d))
