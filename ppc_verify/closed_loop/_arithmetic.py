"""The arithmetics the closed loop is evaluated in: the few operations its definition uses.

Values of an arithmetic support ``+ − * /`` with each other and with Python ints; an arithmetic
adds the transcendental functions and exact constants. `ARB` rounds outward (python-flint's arb
balls): a ball it returns contains the exact value for every point of its argument balls.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any, Protocol


class Arithmetic(Protocol):
    """What the closed loop's definition needs of a number system."""

    name: str

    def constant(self, value: Fraction | int) -> Any:
        """An exact rational (or an enclosure of it)."""

    def atanh(self, x: Any) -> Any:
        """``artanh x = ½ ln((1 + x)/(1 − x))``."""


class _Float:
    name = "float"

    def constant(self, value: Fraction | int) -> float:
        return float(value)

    def atanh(self, x: Any) -> float:
        return math.atanh(x)


class _Numpy:
    name = "numpy"

    def constant(self, value: Fraction | int) -> float:
        return float(value)

    def atanh(self, x: Any) -> Any:
        import numpy as np

        return np.arctanh(x)


class _Arb:
    name = "arb"

    def constant(self, value: Fraction | int) -> Any:
        from flint import arb

        value = Fraction(value)
        return arb(value.numerator) / value.denominator

    def atanh(self, x: Any) -> Any:
        return x.atanh()


FLOAT: Arithmetic = _Float()
NUMPY: Arithmetic = _Numpy()
ARB: Arithmetic = _Arb()
