"""The transformation ε of the normalized error and what the protocol takes from it.

Protocol (u1) applies ``J(ŝ) ε(ŝ)`` per edge, ``J = dε/dŝ``. For the paper's transformation
``ε(ŝ) = ln((1 + ŝ)/(1 − ŝ)) = 2 artanh ŝ`` with ``J(ŝ) = 2/(1 − ŝ²)``:

* force ``F(ŝ) = J(ŝ) ε(ŝ) = 4 artanh(ŝ) / ((1 − ŝ)(1 + ŝ))``,
* slope ``F'(ŝ) = 4 (1 + 2 ŝ artanh ŝ) / (1 − ŝ²)²``.

Each formula is written once (`ppc_verify.closed_loop._formulas`, plain functions of ``artanh ŝ``
and ``ŝ`` that numba compiles too), over an `Arithmetic`; the operation order is the one the
simulator's numpy path uses, so that floats agree bit for bit.

Other transformations the literature uses are members of `TRANSFORMATIONS` too, one class each
(`RationalTransformation`: ``ŝ/(1 − ŝ²)``, `TanTransformation`: ``tan(πŝ/2)``), and a design may
write its own as an expression in ``s`` (`ExpressionTransformation`: parsed by the allow-listed
parser, differentiated by sympy on the parsed tree, evaluated in every arithmetic from that
tree). Whether a transformation is one the paper admits is decided in
``ppc_verify.theorem._transformation`` (docs/theory.md, "The transformation ε").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

from ._arithmetic import Arithmetic
from ._formulas import log_force, log_force_slope

if TYPE_CHECKING:
    import sympy


def _variable() -> sympy.Symbol:
    from ..expressions import S

    return S


@dataclass(frozen=True)
class Transformation:
    """A transformation ε: (−1, 1) → ℝ by name; `LOG` is the paper's.

    ``zeta`` holds the hand-derived best constants ``(ζ1, ζ2)`` of the paper's inequalities
    ``ŝ J ε ≥ ζ1 ε²`` and ``ŝ J ε ≥ ζ2 ŝ²`` (with the normalized Jacobian ``J = dε/dŝ``), each
    as its exact text and its float, None when they must be computed (an expression).
    """

    name: str

    @property
    def zeta(self) -> tuple[tuple[str, float], tuple[str, float]] | None:
        """``(ζ1, ζ2)``, each ``(exact text, float)``, derived in docs/theory.md; or None."""
        return (("1", 1.0), ("4", 4.0))

    @property
    def text(self) -> str:
        """ε as a formula in ``s`` in the expression language."""
        return "log((1 + s)/(1 - s))"

    def sympy_epsilon(self) -> sympy.Expr:
        """ε as a sympy expression in `ppc_verify.expressions._grammar.S`."""
        from ..expressions import parse_expression

        return parse_expression(self.text, variable="s")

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

    def to_json(self) -> str | dict[str, str]:
        """The design file's form (docs/design-format.md, "transformation")."""
        return self.name


LogTransformation = Transformation
"""The paper's transformation is the base class's behaviour (kept so, for the copies pinned to it)."""


@dataclass(frozen=True)
class RationalTransformation(Transformation):
    """``ε(ŝ) = ŝ/(1 − ŝ²)``, ``J = (1 + ŝ²)/(1 − ŝ²)²``."""

    @property
    def zeta(self) -> tuple[tuple[str, float], tuple[str, float]] | None:
        return (("1", 1.0), ("1", 1.0))

    @property
    def text(self) -> str:
        return "s/(1 - s**2)"

    def epsilon(self, a: Arithmetic, s: Any) -> Any:
        return s / ((1 - s) * (1 + s))

    def jacobian(self, a: Arithmetic, s: Any) -> Any:
        w = (1 - s) * (1 + s)
        return (1 + s * s) / (w * w)

    def force(self, a: Arithmetic, s: Any) -> Any:
        """``F = ŝ (1 + ŝ²)/(1 − ŝ²)³``."""
        w = (1 - s) * (1 + s)
        return s * (1 + s * s) / (w * w * w)

    def force_slope(self, a: Arithmetic, s: Any) -> Any:
        """``F' = (1 + 8ŝ² + 3ŝ⁴)/(1 − ŝ²)⁴`` (positive)."""
        w = (1 - s) * (1 + s)
        s2 = s * s
        return (1 + 8 * s2 + 3 * s2 * s2) / (w * w * w * w)


@dataclass(frozen=True)
class TanTransformation(Transformation):
    """``ε(ŝ) = tan(πŝ/2)``, ``J = (π/2)(1 + tan²(πŝ/2))``."""

    @property
    def zeta(self) -> tuple[tuple[str, float], tuple[str, float]] | None:
        return (("1", 1.0), ("pi**2/4", math.pi**2 / 4))

    @property
    def text(self) -> str:
        return "tan(pi*s/2)"

    def epsilon(self, a: Arithmetic, s: Any) -> Any:
        return a.tan(a.pi() * s / 2)

    def jacobian(self, a: Arithmetic, s: Any) -> Any:
        u = a.tan(a.pi() * s / 2)
        return a.pi() / 2 * (1 + u * u)

    def force(self, a: Arithmetic, s: Any) -> Any:
        """``F = (π/2) u (1 + u²)`` with ``u = tan(πŝ/2)``."""
        u = a.tan(a.pi() * s / 2)
        return a.pi() / 2 * u * (1 + u * u)

    def force_slope(self, a: Arithmetic, s: Any) -> Any:
        """``F' = (π/2)² (1 + u²)(1 + 3u²)`` (positive)."""
        u = a.tan(a.pi() * s / 2)
        u2 = u * u
        c = a.pi() / 2
        return c * c * (1 + u2) * (1 + 3 * u2)


_Compiled = tuple[Callable[[Any], Any], Callable[[Any], Any], Callable[[Any], Any], Callable[[Any], Any]]


@dataclass(frozen=True)
class ExpressionTransformation(Transformation):
    """ε written in a design as an expression in ``s`` (``{"expr": "s/(1 - s**2)"}``).

    The text goes through the allow-listed parser (never ``eval``); J, F = J ε and F' are sympy's
    derivatives of the parsed tree; each arithmetic evaluates them from that tree
    (`Arithmetic.function`).
    """

    expression: str = ""
    path: str = "transformation"

    @property
    def zeta(self) -> tuple[tuple[str, float], tuple[str, float]] | None:
        return None

    @property
    def text(self) -> str:
        return self.expression

    def sympy_epsilon(self) -> sympy.Expr:
        return self._trees[0]

    @cached_property
    def _trees(self) -> tuple[sympy.Expr, sympy.Expr, sympy.Expr, sympy.Expr]:
        """ε, J, F and F' as sympy expressions in ``s``."""
        import sympy

        from ..expressions import parse_expression

        eps = parse_expression(self.expression, path=self.path, variable="s")
        s = _variable()
        jac = sympy.diff(eps, s)
        force = jac * eps
        return eps, jac, force, sympy.diff(force, s)

    @cached_property
    def _compiled(self) -> dict[str, _Compiled]:
        return {}

    def _functions(self, a: Arithmetic) -> _Compiled:
        hit = self._compiled.get(a.name)
        if hit is None:
            s = _variable()
            eps, jac, force, slope = (a.function(e, s) for e in self._trees)
            hit = self._compiled[a.name] = (eps, jac, force, slope)
        return hit

    def epsilon(self, a: Arithmetic, s: Any) -> Any:
        return self._functions(a)[0](s)

    def jacobian(self, a: Arithmetic, s: Any) -> Any:
        return self._functions(a)[1](s)

    def force(self, a: Arithmetic, s: Any) -> Any:
        return self._functions(a)[2](s)

    def force_slope(self, a: Arithmetic, s: Any) -> Any:
        return self._functions(a)[3](s)

    def to_json(self) -> str | dict[str, str]:
        return {"expr": self.expression}


LOG = Transformation("log")
"""The paper's transformation ``ε(ŝ) = ln((1 + ŝ)/(1 − ŝ))``."""
RATIONAL = RationalTransformation("rational")
"""``ε(ŝ) = ŝ/(1 − ŝ²)``."""
TAN = TanTransformation("tan")
"""``ε(ŝ) = tan(πŝ/2)``."""

TRANSFORMATIONS: dict[str, Transformation] = {t.name: t for t in (LOG, RATIONAL, TAN)}
"""Every transformation by the name a design gives it."""


def transformation_of(spec: str | Mapping[str, str], path: str = "transformation") -> Transformation:
    """The transformation a design writes: a name of `TRANSFORMATIONS` or ``{"expr": text}``
    (parsed here; an `ExpressionError` with ``path`` when it is not an expression in ``s``)."""
    if isinstance(spec, str):
        return TRANSFORMATIONS[spec]
    t = ExpressionTransformation("expr", spec["expr"], f"{path}.expr")
    _ = t._trees  # parse now: an invalid expression is refused where the design is read
    return t
