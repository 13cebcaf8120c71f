"""The arithmetics the closed loop is evaluated in: the few operations its definition uses.

Values of an arithmetic support ``+ − * /`` with each other and with Python ints; an arithmetic
adds the transcendental functions and exact constants. `ARB` rounds outward (python-flint's arb
balls): a ball it returns contains the exact value for every point of its argument balls.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any, Protocol


class Arithmetic(Protocol):
    """What the closed loop's definition needs of a number system."""

    name: str

    def constant(self, value: Fraction | int) -> Any:
        """An exact rational (or an enclosure of it)."""

    def atanh(self, x: Any) -> Any:
        """``artanh x = ½ ln((1 + x)/(1 − x))``."""

    def tan(self, x: Any) -> Any:
        """``tan x``."""

    def pi(self) -> Any:
        """``π`` (or an enclosure of it)."""

    def function(self, expr: Any, symbol: Any) -> Callable[[Any], Any]:
        """A sympy expression in ``symbol`` as a function of this arithmetic's values (generated
        from the expression tree; never from text)."""


class _Float:
    name = "float"

    def constant(self, value: Fraction | int) -> float:
        return float(value)

    def atanh(self, x: Any) -> float:
        return math.atanh(x)

    def tan(self, x: Any) -> float:
        return math.tan(x)

    def pi(self) -> float:
        return math.pi

    def function(self, expr: Any, symbol: Any) -> Callable[[Any], Any]:
        import sympy

        return sympy.lambdify([symbol], expr, modules="math")  # type: ignore[no-any-return]


class _Numpy:
    name = "numpy"

    def constant(self, value: Fraction | int) -> float:
        return float(value)

    def atanh(self, x: Any) -> Any:
        import numpy as np

        return np.arctanh(x)

    def tan(self, x: Any) -> Any:
        import numpy as np

        return np.tan(x)

    def pi(self) -> float:
        return math.pi

    def function(self, expr: Any, symbol: Any) -> Callable[[Any], Any]:
        import sympy

        return sympy.lambdify([symbol], expr, modules="numpy")  # type: ignore[no-any-return]


class _Arb:
    name = "arb"

    def constant(self, value: Fraction | int) -> Any:
        from flint import arb

        value = Fraction(value)
        return arb(value.numerator) / value.denominator

    def atanh(self, x: Any) -> Any:
        return x.atanh()

    def tan(self, x: Any) -> Any:
        return x.tan()

    def pi(self) -> Any:
        from flint import arb

        return arb.pi()

    def function(self, expr: Any, symbol: Any) -> Callable[[Any], Any]:
        from ..bounds import ArbFunction

        return ArbFunction(expr, symbol)


FLOAT: Arithmetic = _Float()
NUMPY: Arithmetic = _Numpy()
ARB: Arithmetic = _Arb()
