"""The transformation ε of the normalized error and what the protocol takes from it.

Protocol (u1) applies ``J(ŝ) ε(ŝ)`` per edge, ``J = dε/dŝ``. For the paper's transformation
``ε(ŝ) = ln((1 + ŝ)/(1 − ŝ)) = 2 artanh ŝ`` with ``J(ŝ) = 2/(1 − ŝ²)``:

* force ``F(ŝ) = J(ŝ) ε(ŝ) = 4 artanh(ŝ) / ((1 − ŝ)(1 + ŝ))``,
* slope ``F'(ŝ) = 4 (1 + 2 ŝ artanh ŝ) / (1 − ŝ²)²``.

Each formula is written once (`ppc_verify.closed_loop._formulas`, plain functions of ``artanh ŝ``
and ``ŝ`` that numba compiles too), over an `Arithmetic`; the operation order is the one the
simulator's numpy path uses, so that floats agree bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ._arithmetic import Arithmetic
from ._formulas import log_force, log_force_slope


@dataclass(frozen=True)
class Transformation:
    """A transformation ε: (−1, 1) → ℝ by name; `LOG` is the paper's."""

    name: str

    def epsilon(self, a: Arithmetic, s: Any) -> Any:
        """``ε(ŝ) = 2 artanh ŝ``."""
        return 2 * a.atanh(s)

    def jacobian(self, a: Arithmetic, s: Any) -> Any:
        """``J(ŝ) = dε/dŝ = 2 / ((1 − ŝ)(1 + ŝ))``."""
        return 2 / ((1 - s) * (1 + s))

    def force(self, a: Arithmetic, s: Any) -> Any:
        """``J(ŝ) ε(ŝ) = 4 artanh(ŝ) / ((1 − ŝ)(1 + ŝ))``."""
        return log_force(a.atanh(s), s)

    def force_slope(self, a: Arithmetic, s: Any) -> Any:
        """``d/dŝ [J(ŝ) ε(ŝ)] = 4 (1 + 2 ŝ artanh ŝ) / ((1 − ŝ)(1 + ŝ))²`` (positive)."""
        return log_force_slope(a.atanh(s), s)


LOG = Transformation("log")
"""The paper's transformation ``ε(ŝ) = ln((1 + ŝ)/(1 − ŝ))``."""

TRANSFORMATIONS: dict[str, Transformation] = {LOG.name: LOG}
"""Every transformation by the name a design gives it."""
