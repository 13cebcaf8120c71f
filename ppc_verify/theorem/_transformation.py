"""Whether a transformation ε is one the paper admits, and its best ζ1, ζ2 (docs/theory.md,
"The transformation ε").

The paper asks for ε: (−1, 1) → ℝ smooth, strictly increasing, ε(0) = 0, onto ℝ (limits ±∞
at ±1), with constants ζ1, ζ2 > 0 such that ``ŝ J ε ≥ ζ1 ε²`` and ``ŝ J ε ≥ ζ2 ŝ²``
(``J = dε/dŝ``; with the chain-rule Jacobian ``s J ε`` is exactly ``ŝ ε' ε``). The best
constants are

    ζ1 = inf_{ŝ ≠ 0} ŝ ε'(ŝ) / ε(ŝ),        ζ2 = inf_{ŝ ≠ 0} ε'(ŝ) ε(ŝ) / ŝ.

A named transformation (`ppc_verify.closed_loop.TRANSFORMATIONS`) carries its ζ derived by hand
(docs/theory.md). An expression transformation is decided here, rigorously:

1. ε(0) = 0 exactly (sympy on the parsed tree; an arb ball that excludes 0 refutes it);
2. ε'(0) > 0 (exactly or by an arb ball);
3. onto: sup ε = +∞ on (0, 1) and inf ε = −∞ on (−1, 0), by the bounds engine's `extremum`
   over ``t ≥ 0`` after the substitution ``ŝ = ±t/(1 + t)``;
4. ζ1 > 0 and ζ2 > 0: the engine's certified infima of the two quotients on both halves (the
   reported ζ is the smaller certified lower bound, so the inequalities hold with it).

(2) and (4) give strict monotonicity: ζ2 > 0 means ε' ε / ŝ > 0 for every ŝ ≠ 0, so ε' has no
zero away from 0, and ε'(0)² ≥ ζ2 > 0 at 0; ε' is continuous, so its sign is that of ε'(0).
A pole inside (−1, 1) makes ε'ε/ŝ = (ε²)'/(2ŝ) negative beside it, so (4) also excludes one.
``|s|`` (sympy's form of ``sqrt(s**2)``) is refused as not smooth. What cannot be proven is
refused with the engine's reason: a transformation is used only when it is shown admissible.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Literal

from .._budget import SYMBOLIC_BUDGET_SECONDS
from .._check_report import TransformationReport
from .._errors import InputError, Problem

if TYPE_CHECKING:
    import sympy

    from ..bounds import Extremum
    from ..closed_loop import Transformation
    from ..design import Design

__all__ = ["Inadmissible", "qualify", "transformation_reports"]

HAND_DERIVED = "hand-derived (docs/theory.md)"


@dataclass(frozen=True)
class Inadmissible:
    """Why a transformation does not qualify (the message of its refusal)."""

    reason: str


def transformation_reports(
    design: Design, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS
) -> dict[Literal["y", "z"], TransformationReport]:
    """The qualification of ``design``'s ε_y and ε_z; an `InputError` at ``transformation.y``
    / ``.z`` (exit 2) when one is not admissible or could not be shown to be."""
    out: dict[Literal["y", "z"], TransformationReport] = {}
    problems: list[Problem] = []
    which: Literal["y", "z"]
    for which in ("y", "z"):
        result = qualify(design.transformation.of(which), budget_seconds=budget_seconds)
        if isinstance(result, Inadmissible):
            problems.append(Problem(f"transformation.{which}", f"not an admissible transformation: {result.reason}"))
        else:
            out[which] = result
    if problems:
        raise InputError(problems)
    return out


def qualify(
    t: Transformation, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS
) -> TransformationReport | Inadmissible:
    """``t``'s ζ1, ζ2 (hand-derived for a named one, else proven here), or why it does not
    qualify."""
    known, method = t.zeta, HAND_DERIVED
    if known is None:  # an expression that is a named transformation, as written there
        from ..closed_loop import TRANSFORMATIONS

        eps = t.sympy_epsilon()
        same = next((n for n in TRANSFORMATIONS.values() if n.sympy_epsilon() == eps), None)
        if same is None:
            return _proven(t, eps, budget_seconds)
        known, method = same.zeta, f"{HAND_DERIVED}: the expression is {same.name!r}"
    assert known is not None
    (z1, v1), (z2, v2) = known
    return TransformationReport(name=t.name, epsilon=t.text, zeta1=z1, zeta1_value=v1, zeta2=z2,
                                zeta2_value=v2, method=method)


def _sign(value: sympy.Expr) -> int | None:
    """Rigorous sign of a constant: exact zero, else an arb ball that excludes 0 (None: undecided)."""
    from ..bounds import Undefined, UnsupportedExpression, sign_of_constant

    if value == 0:
        return 0
    try:
        return sign_of_constant(value)
    except (Undefined, UnsupportedExpression, ArithmeticError, ValueError):
        return None


def _prepared(e: sympy.Expr, s: sympy.Symbol) -> sympy.Expr:
    """A rational function in lowest terms (so removable singularities at 0 disappear)."""
    import sympy

    return sympy.cancel(sympy.together(e)) if e.is_rational_function(s) else e


def _half(e: sympy.Expr, s: sympy.Symbol, side: int) -> sympy.Expr:
    """``e`` on the half ``side·ŝ ∈ (0, 1)`` as a function of ``t ≥ 0`` (``ŝ = side·t/(1 + t)``)."""
    from ..bounds import T

    return _prepared(_prepared(e, s).subs(s, side * T / (1 + T)), T)


def _proven(t: Transformation, eps: sympy.Expr, budget: float) -> TransformationReport | Inadmissible:
    import sympy

    from ..bounds import extremum
    from ..expressions import S

    if eps.has(sympy.Abs):
        return Inadmissible("eps is not smooth (it contains |s|)")
    at0 = eps.subs(S, 0)
    sign0 = _sign(at0)
    if sign0 is None:
        return Inadmissible(f"could not prove eps(0) = 0 (eps(0) = {at0})")
    if sign0 != 0:
        return Inadmissible(f"eps(0) = {at0}, not 0")
    jac = sympy.diff(eps, S)
    j0 = jac.subs(S, 0)
    slope0 = _sign(j0)
    if slope0 is None:
        return Inadmissible(f"could not prove eps'(0) > 0 (eps'(0) = {j0})")
    if slope0 < 0:
        return Inadmissible(f"eps is not increasing: eps'(0) = {j0} < 0")
    if slope0 == 0:
        return Inadmissible("eps'(0) = 0, so s J eps >= zeta2 s^2 holds for no zeta2 > 0 (zeta2 <= eps'(0)^2)")
    share = budget / 2  # each of the six extrema (a rational ε takes well under a second each)
    for side, half in ((1, "(0, 1)"), (-1, "(-1, 0)")):
        limit = "+oo as s -> 1" if side > 0 else "-oo as s -> -1"
        sup = extremum(side * _half(eps, S, side), kind="sup", budget_seconds=share)
        if not sup.valid:
            return Inadmissible(f"could not prove eps -> {limit} ({sup.problem})")
        assert sup.upper is not None
        if sup.upper != float("inf"):
            bound = float(side * sup.upper)
            return Inadmissible(f"eps is not onto R: it stays {'below' if side > 0 else 'above'} {bound:.6g} on {half}")
    zetas: list[tuple[Fraction, str]] = []
    quotients = (("zeta1", S * jac / eps, "s J eps >= zeta1 eps^2"), ("zeta2", jac * eps / S, "s J eps >= zeta2 s^2"))
    for label, quotient, inequality in quotients:
        lows: list[Extremum] = [extremum(_half(quotient, S, side), kind="inf", budget_seconds=share)
                                for side in (1, -1)]
        for low in lows:
            if not low.valid:
                return Inadmissible(f"could not prove {inequality} for a {label} > 0 ({low.problem})")
            assert low.upper is not None and low.lower is not None
            if low.upper <= 0:
                return Inadmissible(f"{inequality} holds for no {label} > 0 (the infimum is {float(low.upper):.6g})")
            if low.lower <= 0:
                return Inadmissible(f"could not prove {inequality} for a {label} > 0 (the infimum is in "
                                    f"[{float(low.lower):.6g}, {float(low.upper):.6g}])")
        best = min(Fraction(low.lower) for low in lows if low.lower is not None)
        methods = "; ".join(sorted({low.method for low in lows}))
        zetas.append((best, methods))
    (z1, m1), (z2, m2) = zetas
    return TransformationReport(name=t.name, epsilon=t.text, zeta1=str(z1), zeta1_value=float(z1), zeta2=str(z2),
                                zeta2_value=float(z2), method=m1 if m1 == m2 else f"{m1}; {m2}")
