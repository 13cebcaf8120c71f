"""Exact numbers: the decimal a design file writes is the number it means.

JSON numbers are read from their text (``0.1`` is ``1/10``), strings ``"p/q"`` are rationals.
Sizes are bounded so that ``1e999999999`` or a 10⁵-digit literal is refused instead of built.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass
from fractions import Fraction

from ._limits import MAX_DECIMAL_EXPONENT, MAX_NUMBER_CHARS

_DECIMAL = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")
_RATIONAL = re.compile(r"\s*([+-]?\d+)\s*/\s*([+-]?\d+)\s*")


@dataclass(frozen=True)
class BadNumber:
    """A JSON number that could not be accepted; kept so the schema can report it by path."""

    text: str
    reason: str


def _check_size(text: str) -> str | None:
    if len(text) > MAX_NUMBER_CHARS:
        return f"number with {len(text)} characters is too long (limit {MAX_NUMBER_CHARS})"
    return None


def parse_decimal(text: str) -> Fraction:
    """The exact value of a decimal literal such as ``-1.5e-3``; ValueError if not one."""
    text = text.strip()
    problem = _check_size(text)
    if problem:
        raise ValueError(problem)
    match = _DECIMAL.fullmatch(text)
    if not match:
        raise ValueError(f"{text!r} is not a decimal number")
    mantissa = text[: match.start(3)] if match.group(3) else text
    exponent = int(match.group(3)[1:]) if match.group(3) else 0
    if abs(exponent) > MAX_DECIMAL_EXPONENT:
        raise ValueError(f"{text!r} is out of range (decimal exponent beyond ±{MAX_DECIMAL_EXPONENT})")
    return Fraction(mantissa) * (Fraction(10) ** exponent)


def parse_exact(value: object) -> Fraction:
    """Turn a design-file number into an exact Fraction.

    Accepts int, Fraction, a decimal string (``"0.1"``), a rational string (``"3/10"``), a
    Python float (read as the shortest decimal that prints it, so ``0.1`` is ``1/10``), or a
    numpy integer or float (the same rule at the float's own precision; see docs/api.md,
    "Numbers from Python and numpy").
    Raises ValueError with a message fit for a user.
    """
    if isinstance(value, BadNumber):
        raise ValueError(value.reason)
    if isinstance(value, bool):
        raise ValueError("expected a number, got a boolean")
    if isinstance(value, Fraction):
        return value
    if isinstance(value, int):
        if value.bit_length() > MAX_NUMBER_CHARS * 4:
            raise ValueError("integer is too large")
        return Fraction(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{value} is not a finite number")
        return parse_decimal(float.__repr__(value))  # np.float64 is a float; its repr is not
    if isinstance(value, numbers.Number) and hasattr(value, "dtype"):
        return _numpy_scalar(value)
    if isinstance(value, str):
        problem = _check_size(value.strip())
        if problem:
            raise ValueError(problem)
        match = _RATIONAL.fullmatch(value)
        if match:
            den = int(match.group(2))
            if den == 0:
                raise ValueError(f"{value!r}: division by zero")
            return Fraction(int(match.group(1)), den)
        if _DECIMAL.fullmatch(value.strip()):
            return parse_decimal(value)  # a decimal: its own error (an exponent out of range)
        raise ValueError(f"{value!r} is not a number (write a decimal like 0.1 or a rational like \"1/10\")")
    raise ValueError(f"expected a number, got {type(value).__name__}")


def _numpy_scalar(value: object) -> Fraction:
    """A numpy integer, or a numpy float read as the shortest decimal that round-trips at its own
    precision (``np.float32(0.1)`` is ``1/10``, like the Python float ``0.1``)."""
    import numpy as np

    if isinstance(value, np.bool_):
        raise ValueError("expected a number, got a boolean")
    if isinstance(value, np.integer):
        return parse_exact(int(value))
    if isinstance(value, np.floating):
        if not np.isfinite(value):
            raise ValueError(f"{value} is not a finite number")
        return parse_decimal(np.format_float_scientific(value, unique=True))
    raise ValueError(f"expected a real number, got {type(value).__name__}")


def json_float(text: str) -> Fraction | BadNumber:
    """``parse_float`` hook for :func:`json.loads`: exact, size-bounded."""
    try:
        return parse_decimal(text)
    except ValueError as exc:
        return BadNumber(text[:40], str(exc))


def json_int(text: str) -> int | BadNumber:
    """``parse_int`` hook for :func:`json.loads`: refuses integers with too many digits."""
    problem = _check_size(text)
    if problem:
        return BadNumber(text[:40], problem)
    return int(text)


def json_constant(text: str) -> BadNumber:
    """``parse_constant`` hook: ``NaN`` and ``Infinity`` are not numbers a design may use."""
    return BadNumber(text, f"{text} is not a finite number")


def format_exact(value: Fraction | int) -> str:
    """``"p/q"``, or ``"p"`` when integral: the exact spelling used in every report."""
    value = Fraction(value)
    if value.denominator == 1:
        return str(value.numerator)
    return f"{value.numerator}/{value.denominator}"


def _decimal_text(value: Fraction) -> str | None:
    """The finite decimal spelling of ``value`` (None if its expansion does not terminate)."""
    den, twos, fives = value.denominator, 0, 0
    while den % 2 == 0:
        den //= 2
        twos += 1
    while den % 5 == 0:
        den //= 5
        fives += 1
    if den != 1:
        return None
    places = max(twos, fives)
    scaled = abs(value.numerator) * (10**places // value.denominator)
    digits = str(scaled).rjust(places + 1, "0")
    text = digits[: len(digits) - places] + ("." + digits[len(digits) - places:] if places else "")
    return ("-" if value < 0 else "") + text


def exact_to_json(value: Fraction | int) -> int | float | str:
    """A JSON value that reads back as exactly ``value``: an integer, a short decimal written as
    a JSON number (its float prints as that same decimal), else the string ``"p/q"``."""
    value = Fraction(value)
    if value.denominator == 1 and abs(value.numerator) < 10**15:
        return value.numerator
    text = _decimal_text(value)
    if text is not None and len(text.lstrip("-").replace(".", "").lstrip("0")) <= 15:
        as_float = float(text)
        if repr(as_float) == text or Fraction(repr(as_float)) == value:
            return as_float
    return format_exact(value)


def finite_float(value: Fraction | int | float) -> float | None:
    """``float(value)``, or None when it overflows (reports never carry inf or NaN)."""
    try:
        result = float(value)
    except OverflowError:
        return None
    return result if math.isfinite(result) else None


def log_of(value: Fraction) -> float:
    """Natural logarithm of a positive Fraction of any size (no float overflow)."""
    if value <= 0:
        raise ValueError("log of a non-positive number")
    return math.log(value.numerator) - math.log(value.denominator)
