"""The bounds engine with another objective: sup of an expression f(t) itself, not of −ρ'/ρ.

Used by ``_extremum`` (funnel compatibility, see docs/theory.md, "Computing ᾱ"): the pieces hold
f in ``rho`` and f' in ``d1``; the branch-and-bound and the tail proofs run unchanged on it.
"""

from __future__ import annotations

import sympy
from flint import arb

from ._analysis import Analysis, Piece

__all__ = ["ObjectiveAnalysis", "ObjectivePiece"]


class ObjectivePiece(Piece):
    """A piece whose objective is the expression itself (``rho`` holds f, ``d1`` f')."""

    def alpha(self, x: arb) -> arb:
        """Enclosure of f on the ball x."""
        return self.f0(x)

    def alpha_and_slope(self, x: arb) -> tuple[arb, arb]:
        """Enclosures of f and f' on the ball x."""
        return self.f0(x), self.f1(x)


class ObjectiveAnalysis(Analysis):
    """Branch-and-bound and tail proofs with f itself as the objective."""

    piece_class = ObjectivePiece
    proves_interior_max = False  # its test is written for alpha'' (the enclosure stays the proof)

    def alpha_expr(self, p: Piece) -> sympy.Expr:
        """The objective is f itself."""
        return p.rho

    def slope_numerator(self, p: Piece) -> sympy.Expr:
        """f' (its sign is the slope's)."""
        return p.d1
