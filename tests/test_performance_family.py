"""The performance-function families (docs/architecture.md, "Where a change goes"): each family
answers what the package asks of it; the answers agree with hand-derived values and with a
second implementation (mpmath at 50 digits)."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy

from ppc_verify import ExpressionError
from ppc_verify.design import (
    FAMILY_TAGS,
    ExponentialPerformance,
    ExpressionPerformance,
    PerformanceFamily,
    PerformanceFunction,
    PerformanceSpec,
)
from ppc_verify.expressions import T

F = Fraction
PAPER = ExponentialPerformance(family="exponential", rho0=F(5), rho_inf=F(1, 10), rate=F(4, 5))
PAPER_TEXT = ExpressionPerformance(expr="(5 - 0.1)*exp(-0.8*t) + 0.1")
WAVY = ExpressionPerformance(expr="2 + sin(t)/(1 + t)")
TIMES = np.array([0.0, 0.25, 1.0, 3.5, 10.0])


def paper_rho(t: object) -> object:
    """ρ(t) = 4.9 e^{−0.8 t} + 0.1 at 50 digits."""
    with mpmath.workdps(50):
        return mpmath.mpf("4.9") * mpmath.exp(-mpmath.mpf("0.8") * t) + mpmath.mpf("0.1")


def test_exponential_family_by_hand() -> None:
    R = sympy.Rational
    assert PAPER.sympy_expr("p") == R(49, 10) * sympy.exp(-R(4, 5) * T) + R(1, 10)
    assert PAPER.rational_at_zero() == 5
    assert PAPER.parameters() == PAPER.closed_form() == (F(5), F(1, 10), F(4, 5))
    # α(t) = g (1 − ρ∞/ρ(t)) is largest at t = 0: 0.8 · 4.9 / 5
    bar = PAPER.alpha_bar()
    assert bar.upper_bound == bar.lower_bound == F(98, 125)


def test_expression_family_reads_the_exponential_form_but_has_no_parameters() -> None:
    assert PAPER_TEXT.closed_form() == (F(5), F(1, 10), F(4, 5))
    assert PAPER_TEXT.parameters() is None
    assert PAPER_TEXT.rational_at_zero() == 5
    assert PAPER_TEXT.alpha_bar().upper_bound == PAPER.alpha_bar().upper_bound == F(98, 125)
    assert WAVY.closed_form() is None and WAVY.parameters() is None
    # ρ(0) = 2 is exact only through sympy: outside the fast subset the family says None
    assert WAVY.rational_at_zero() is None
    assert ExpressionPerformance(expr="3*exp(-t) + 1/4").rational_at_zero() == F(13, 4)


@pytest.mark.parametrize("spec", [PAPER, PAPER_TEXT])
def test_numpy_function_is_vectorized_and_matches_50_digits(spec: PerformanceFamily) -> None:
    values = spec.numpy_function("performance.y")(TIMES)
    assert values.shape == TIMES.shape
    for t, value in zip(TIMES, values, strict=True):
        assert value == pytest.approx(float(paper_rho(mpmath.mpf(float(t)))), rel=1e-14)


def test_numpy_function_of_an_expression_matches_50_digits() -> None:
    values = WAVY.numpy_function("performance.z")(TIMES)
    with mpmath.workdps(50):
        expected = [2 + mpmath.sin(t) / (1 + t) for t in (mpmath.mpf(float(x)) for x in TIMES)]
    assert values == pytest.approx([float(v) for v in expected], rel=1e-14)


def test_expression_errors_name_the_functions_path() -> None:
    bad = ExpressionPerformance(expr="exp(t) + os")
    with pytest.raises(ExpressionError) as info:
        PerformanceFunction(bad, "performance.edges.1-2.z").sympy_expr()
    assert info.value.problems[0].path == "performance.edges.1-2.z.expr"


def test_performance_function_delegates_to_its_family() -> None:
    func = PerformanceFunction(PAPER_TEXT, "performance.y")
    assert func.exact_rational_at_zero() == PAPER_TEXT.rational_at_zero()
    assert func.sympy_expr() == PAPER_TEXT.sympy_expr("performance.y")
    assert func.key == PAPER_TEXT.expr


def test_every_family_is_a_member_of_the_union() -> None:
    families = set(PerformanceFamily.__subclasses__())
    assert {cls.tag for cls in families} == FAMILY_TAGS
    # a model instance picks its own member of the union
    spec = PerformanceSpec(y=PAPER, z=WAVY)
    assert spec.y is PAPER and spec.z is WAVY
