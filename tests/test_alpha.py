"""ᾱ = sup α(t): closed form, symbolic and numeric routes against hand-derived answers.

White-box test: one test forces a route through `bounds._route_order`.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from fractions import Fraction
from types import SimpleNamespace

import mpmath
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from ppc_verify import BudgetExceeded
from ppc_verify.bounds import (
    AlphaBar,
    Deadline,
    alpha_bar,
    alpha_bar_exponential,
    alpha_bar_expression,
    combine_max,
    time_limit,
)

t = sympy.Symbol("t", real=True, nonnegative=True)
R = sympy.Rational
F = Fraction


def parse(text: str) -> sympy.Expr:
    """The package parser when present; otherwise sympify with decimals read exactly."""
    try:
        from ppc_verify.expressions import parse_expression
    except ImportError:
        return sympy.sympify(text, locals={"t": t}, rational=True)
    return parse_expression(text)


def frac_mp(q: Fraction) -> mpmath.mpf:
    return mpmath.mpf(q.numerator) / q.denominator


def assert_tight(bar: AlphaBar, true_sup: mpmath.mpf) -> None:
    """upper_bound >= sup, within 1e-9 relative; lower_bound <= sup; value within 1e-9."""
    assert bar.problem is None and bar.upper_bound is not None and bar.lower_bound is not None
    with mpmath.workdps(50):
        ub, lb = frac_mp(bar.upper_bound), frac_mp(bar.lower_bound)
        assert ub >= true_sup
        assert lb <= true_sup
        scale = abs(true_sup) if true_sup != 0 else mpmath.mpf(1)
        tol = mpmath.mpf("1e-9") if true_sup != 0 else mpmath.mpf("1e-12")
        assert (ub - true_sup) / scale <= tol
        assert bar.value is not None and abs(bar.value - true_sup) / scale <= tol


# --------------------------------------------------------------------------- closed form


@pytest.mark.parametrize(
    ("rate", "sup"), [(F(3, 2), F(147, 100)), (F(4, 5), F(98, 125))]
)
def test_spec_reference_closed_form(rate: Fraction, sup: Fraction) -> None:
    bar = alpha_bar_exponential(F(5), F(1, 10), rate)
    assert bar.sup == str(sup) and bar.upper_bound == sup == bar.lower_bound
    assert bar.argmax == 0.0 and bar.tail_proven and bar.problem is None
    assert bar.to_json() == {
        "sup": str(sup), "value": float(sup), "upper_bound": str(sup), "method": bar.method,
        "argmax": 0.0, "tail_proven": True, "problem": None,
    }
    assert bar.compare(F(3, 2)) == (-1 if sup < F(3, 2) else 0) and bar.compare(sup) == 0


def test_closed_form_is_sympy_free() -> None:
    # its speed (microseconds) is measured by benchmarks/bench_funnels.py, not here
    code = (
        "import sys\n"
        "from fractions import Fraction as F\n"
        "from ppc_verify.bounds import alpha_bar_exponential\n"
        "bar = alpha_bar_exponential(F(5), F(1, 10), F(3, 2))\n"
        "assert 'sympy' not in sys.modules, 'closed form imported sympy'\n"
        "print(bar.sup)\n"
    )
    assert _run_python(code).strip() == "147/100"


def _run_python(code: str) -> str:
    """stdout of a fresh interpreter running code (to see which modules it imports)."""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="."
    )
    return out.stdout


@pytest.mark.parametrize(
    ("rho0", "rho_inf", "rate", "sup", "argmax"),
    [
        # rho0 < rho_inf, g > 0: alpha < 0 increases to 0, sup 0 not attained
        (F(1, 10), F(5), F(3, 2), F(0), "inf"),
        # rho constant
        (F(2), F(2), F(3), F(0), 0.0),
        (F(2), F(1), F(0), F(0), 0.0),
        # g < 0, rho0 > rho_inf > 0: rho grows, alpha = g(1 - rho_inf/rho) < 0 decreasing
        (F(2), F(1), F(-1), F(-1, 2), 0.0),
        # g < 0, rho_inf = 0: alpha == g
        (F(2), F(0), F(-1), F(-1), 0.0),
        # g < 0, rho_inf < 0 < rho0: rho increases from rho0, alpha increases to g
        (F(1), F(-1), F(-2), F(-2), "inf"),
    ],
)
def test_closed_form_cases(
    rho0: Fraction, rho_inf: Fraction, rate: Fraction, sup: Fraction, argmax: float | str
) -> None:
    bar = alpha_bar_exponential(rho0, rho_inf, rate)
    assert bar.problem is None
    assert bar.upper_bound == sup == bar.lower_bound and bar.sup == str(sup)
    assert bar.argmax == argmax


@pytest.mark.parametrize(
    ("rho0", "rho_inf", "rate", "fragment"),
    [
        (F(0), F(1), F(1), "rho(0)"),
        (F(-1), F(1), F(1), "rho(0)"),
        (F(5), F(0), F(1), "inf rho = 0"),
        (F(5), F(-1), F(1), "rho(t) <= 0 at t = 1.79176"),  # ln(6)/1
        (F(1), F(2), F(-1), "rho(t) <= 0 at t = 0.693147"),  # ln 2
    ],
)
def test_closed_form_invalid(
    rho0: Fraction, rho_inf: Fraction, rate: Fraction, fragment: str
) -> None:
    bar = alpha_bar_exponential(rho0, rho_inf, rate)
    assert bar.problem is not None and fragment in bar.problem
    assert bar.sup is None and bar.upper_bound is None and not bar.valid
    assert bar.compare(F(100)) is None


def test_alpha_bar_dispatch() -> None:
    spec = SimpleNamespace(family="exponential", rho0=F(5), rho_inf=F(1, 10), rate=F(3, 2))
    assert alpha_bar(spec).upper_bound == F(147, 100)
    mapping = {"family": "exponential", "rho0": 5, "rho_inf": "1/10", "rate": 0.8}
    assert alpha_bar(mapping).upper_bound == F(98, 125)
    assert alpha_bar(R(1, 2) + 0 * t).sup == "0"
    with pytest.raises(TypeError):
        alpha_bar(42)


# --------------------------------------------------------------------------- expressions


def test_expression_form_of_the_reference_is_exact() -> None:
    bar = alpha_bar_expression(parse("(5 - 0.1)*exp(-1.5*t) + 0.1"))
    assert bar.sup == "147/100" and bar.upper_bound == F(147, 100) == bar.lower_bound
    assert bar.argmax == 0.0 and bar.tail_proven
    bar = alpha_bar_expression(parse("(5 - 0.1)*exp(-0.8*t) + 0.1"))
    assert bar.sup == "98/125" and bar.upper_bound == F(98, 125)


def _gauss_true_sup() -> tuple[mpmath.mpf, mpmath.mpf]:
    """sup of alpha = 9.8 t e^{-t^2}/(4.9 e^{-t^2} + 0.1), independently, at 50 digits."""
    with mpmath.workdps(50):
        a = mpmath.mpf(49) / 10
        b = mpmath.mpf(1) / 10

        def alpha(x: mpmath.mpf) -> mpmath.mpf:
            e = mpmath.exp(-(x**2))
            return 2 * a * x * e / (a * e + b)

        star = mpmath.findroot(lambda x: mpmath.diff(alpha, x), mpmath.mpf("1.58"))
        return star, alpha(star)


def test_gaussian_funnel_numeric_route() -> None:
    star, true_sup = _gauss_true_sup()
    bar = alpha_bar_expression(R(49, 10) * sympy.exp(-(t**2)) + R(1, 10))
    assert_tight(bar, true_sup)
    assert bar.sup is None and bar.tail_proven and "branch-and-bound" in bar.method
    assert abs(float(bar.argmax) - float(star)) < 1e-3  # type: ignore[arg-type]
    # rigorous comparisons, including ones inside the enclosure (refined on demand)
    with mpmath.workdps(50):
        near = F(str(mpmath.nstr(true_sup, 30)))
    assert bar.compare(near + F(1, 10**13)) == -1
    assert bar.compare(near - F(1, 10**13)) == 1
    assert bar.compare(F(5, 2)) == 1 and bar.compare(F(3)) == -1


def test_constant_funnel() -> None:
    bar = alpha_bar_expression(parse("0.5"))
    assert bar.sup == "0" and bar.upper_bound == 0 and bar.argmax == 0.0


def test_rational_funnel() -> None:
    # alpha = 1/((t+1)(1 + 0.1(t+1))) decreases: sup alpha(0) = 1/1.1 = 10/11
    bar = alpha_bar_expression(1 / (t + 1) + R(1, 10))
    assert bar.sup == "10/11" and bar.upper_bound == F(10, 11) and bar.argmax == 0.0


def test_sum_of_two_exponentials() -> None:
    # rho = 3e^{-t} + 2e^{-2t} + 1/2: alpha' numerator -3/2 e^{-t} - 4e^{-2t} - 6e^{-3t} < 0,
    # so sup = alpha(0) = (3 + 4)/(3 + 2 + 1/2) = 14/11
    bar = alpha_bar_expression(3 * sympy.exp(-t) + 2 * sympy.exp(-2 * t) + R(1, 2))
    assert bar.sup == "14/11" and bar.upper_bound == F(14, 11)


def test_sum_of_exponentials_with_interior_max() -> None:
    # rho = 3e^{-t} - 2e^{-3t} + 1/2 (rho(0) = 3/2 > 0, rho' (0) = 3 > 0): alpha < 0 first,
    # then positive; its max solves 3/2 e^{-t} = 9e^{-3t} + 24e^{-4t}, i.e. with x = e^{t}:
    # x^3 - 6x - 16 = 0.
    with mpmath.workdps(50):
        x = mpmath.findroot(lambda x: x**3 - 6 * x - 16, 3)
        s = mpmath.log(x)
        rho = 3 * mpmath.exp(-s) - 2 * mpmath.exp(-3 * s) + mpmath.mpf(1) / 2
        d1 = -3 * mpmath.exp(-s) + 6 * mpmath.exp(-3 * s)
        true_sup = -d1 / rho
    bar = alpha_bar_expression(3 * sympy.exp(-t) - 2 * sympy.exp(-3 * t) + R(1, 2))
    assert_tight(bar, true_sup)


def test_increasing_funnel_sup_zero_at_infinity() -> None:
    bar = alpha_bar_expression(2 - sympy.exp(-t))
    assert bar.sup == "0" and bar.upper_bound == 0 and bar.argmax == "inf"
    assert bar.compare(F(0)) == 0 and bar.compare(F(-1, 10**20)) == 1


def test_piecewise_c1_funnel() -> None:
    # rho = 4.9 (1 - t/2)^2 + 0.1 on [0, 2), 0.1 after; u = 1 - t/2:
    # alpha = 4.9u/(4.9u^2 + 0.1), max at 4.9u^2 = 0.1, u = 1/7, t = 12/7: alpha = 7/2
    rho = sympy.Piecewise((R(49, 10) * (1 - t / 2) ** 2 + R(1, 10), t < 2), (R(1, 10), True))
    bar = alpha_bar_expression(rho)
    assert bar.sup == "7/2" and bar.upper_bound == F(7, 2) == bar.lower_bound
    assert bar.argmax == pytest.approx(12 / 7)
    numeric = alpha_bar_expression(rho, route="numeric")
    assert_tight(numeric, mpmath.mpf(7) / 2)


def test_piecewise_not_c1() -> None:
    rho = sympy.Piecewise((R(49, 10) * (1 - t / 2) + R(1, 10), t < 2), (R(1, 10), True))
    bar = alpha_bar_expression(rho)
    assert bar.problem is not None and "t = 2" in bar.problem and "C^1" in bar.problem
    assert bar.upper_bound is None and bar.sup is None
    jump = sympy.Piecewise((2 + 0 * t, t < 1), (1 + 0 * t, True))
    bar = alpha_bar_expression(jump)
    assert bar.problem is not None and "not continuous at t = 1" in bar.problem


@pytest.mark.parametrize(
    ("expr", "fragment"),
    [
        (sympy.exp(-t), "inf rho = 0"),
        (1 / (t + 1), "inf rho = 0"),
        (sympy.sin(t), "rho(t) <= 0"),
        (sympy.cos(t), "rho(t) <= 0"),
        (1 - t, "rho(t) <= 0"),
        (sympy.log(t), "t = 0"),
        (sympy.log(t + R(1, 2)), "rho(t) <= 0"),
        (-1 + 0 * t, "rho(t) <= 0"),
        (sympy.sqrt((t - 1) ** 2) + 1, "C^1"),
        (sympy.Piecewise((1 + 0 * t, t < 1)), "not defined for t >= 1"),
    ],
)
def test_invalid_funnels(expr: sympy.Expr, fragment: str) -> None:
    bar = alpha_bar_expression(expr)
    assert bar.problem is not None and fragment in bar.problem, bar.problem
    assert bar.sup is None and bar.upper_bound is None and bar.value is None


def test_unbounded_or_unprovable_alpha_is_never_a_number() -> None:
    # alpha = -2t cos(t^2)/(2 + sin(t^2)) reaches ~t at t^2 = (2k+1)pi: unbounded above
    bar = alpha_bar_expression(2 + sympy.sin(t**2))
    assert bar.problem is not None and bar.upper_bound is None and bar.sup is None
    assert "alpha(t) for t >= T" in bar.problem
    bar = alpha_bar_expression(2 + sympy.sin(t**2), route="numeric")
    assert bar.problem is not None and bar.upper_bound is None


def test_periodic_funnel_symbolic_over_one_period(monkeypatch: pytest.MonkeyPatch) -> None:
    # rho = 2 + sin t: alpha = -cos t/(2 + sin t), alpha' = 0 at sin t = -1/2,
    # max at t = 7pi/6: (sqrt(3)/2)/(3/2) = sqrt(3)/3
    # the answer, not the speed: sympy's share (3 s of the budget) must not decide it under load
    from ppc_verify.bounds import _route_order

    monkeypatch.setattr(_route_order, "PERIODIC_SYMBOLIC_SHARE", 60.0)
    bar = alpha_bar_expression(2 + sympy.sin(t), budget_seconds=200)
    assert bar.exact is not None and sympy.simplify(bar.exact - sympy.sqrt(3) / 3) == 0
    assert_tight(bar, mpmath.sqrt(3) / 3)
    assert bar.compare(F(577, 1000)) == 1 and bar.compare(F(578, 1000)) == -1
    assert bar.argmax == pytest.approx(7 * float(sympy.pi) / 6)


def test_budget_exhaustion_is_an_outcome() -> None:
    bar = alpha_bar_expression(R(49, 10) * sympy.exp(-(t**2)) + R(1, 10), budget_seconds=0.01)
    assert bar.problem is not None and "time budget" in bar.problem
    assert bar.upper_bound is None


@settings(max_examples=50, deadline=None)
@given(
    rho0=st.fractions(min_value=F(1, 100), max_value=100, max_denominator=100),
    rho_inf=st.fractions(min_value=F(1, 100), max_value=100, max_denominator=100),
    rate=st.fractions(min_value=F(1, 100), max_value=10, max_denominator=100),
)
def test_numeric_route_agrees_with_closed_form(
    rho0: Fraction, rho_inf: Fraction, rate: Fraction
) -> None:
    closed = alpha_bar_exponential(rho0, rho_inf, rate)
    r0, ri, g = (R(q.numerator, q.denominator) for q in (rho0, rho_inf, rate))
    expr = (r0 - ri) * sympy.exp(-g * t) + ri
    bar = alpha_bar_expression(expr, route="numeric")
    assert closed.upper_bound is not None and bar.upper_bound is not None
    assert bar.upper_bound >= closed.upper_bound
    sup = closed.upper_bound
    assert bar.upper_bound - sup <= (abs(sup) * F(1, 10**9) if sup else F(1, 10**12))
    assert bar.lower_bound is not None and bar.lower_bound <= sup


# --------------------------------------------------------------------------- combine_max


def test_combine_max_exact_parts() -> None:
    y = alpha_bar_exponential(F(5), F(1, 10), F(3, 2))
    z = alpha_bar_exponential(F(5), F(1, 10), F(4, 5))
    both = combine_max([z, y])
    assert both.sup == "147/100" and both.upper_bound == F(147, 100)
    assert both.compare(F(147, 100)) == 0 and both.compare(F(3, 2)) == -1


def test_combine_max_invalid_part() -> None:
    good = alpha_bar_exponential(F(5), F(1, 10), F(3, 2))
    bad = alpha_bar_exponential(F(5), F(0), F(3, 2))
    both = combine_max([good, bad])
    assert not both.valid and both.problem == bad.problem


def test_combine_max_with_an_enclosure() -> None:
    y = alpha_bar_exponential(F(5), F(1, 10), F(3, 2))
    g = alpha_bar_expression(R(49, 10) * sympy.exp(-(t**2)) + R(1, 10))
    both = combine_max([y, g])
    assert both.sup is None and both.upper_bound == g.upper_bound
    assert both.compare(F(2)) == 1 and both.compare(F(3)) == -1
    with pytest.raises(ValueError):
        combine_max([])


# --------------------------------------------------------------------------- budget


def test_deadline() -> None:
    d = Deadline(0.05)
    assert not d.expired() and 0 < d.remaining() <= 0.05
    d.check()
    time.sleep(0.06)
    assert d.expired() and d.remaining() == 0
    with pytest.raises(BudgetExceeded):
        d.check("unit test")
    assert Deadline(None).remaining() == float("inf")
    assert Deadline(10).sub(0.01).remaining() <= 0.01


def _spin(seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


def test_time_limit_interrupts_and_restores() -> None:
    import signal

    before = signal.getsignal(signal.SIGALRM)
    t0 = time.monotonic()
    with pytest.raises(BudgetExceeded):
        with time_limit(0.05):
            _spin(5)
    assert time.monotonic() - t0 < 1
    assert signal.getsignal(signal.SIGALRM) == before
    assert signal.getitimer(signal.ITIMER_REAL)[0] == 0
    with time_limit(1):
        _spin(0.01)
    assert signal.getitimer(signal.ITIMER_REAL)[0] == 0


def test_time_limit_nesting_cannot_extend_outer() -> None:
    t0 = time.monotonic()
    with pytest.raises(BudgetExceeded):
        with time_limit(0.05):
            with time_limit(10):
                _spin(5)
    assert time.monotonic() - t0 < 1
    # an inner limit that expires first is caught inside; the outer one still holds
    with pytest.raises(BudgetExceeded):
        with time_limit(0.2):
            with pytest.raises(BudgetExceeded):
                with time_limit(0.02):
                    _spin(5)
            _spin(5)
    assert time.monotonic() - t0 < 2


def test_time_limit_swallowed_interrupt_is_reraised() -> None:
    with pytest.raises(BudgetExceeded):
        with time_limit(0.02):
            try:
                _spin(5)
            except Exception:  # noqa: BLE001 - library code that swallows everything
                pass


def test_time_limit_outside_main_thread_is_a_no_op() -> None:
    result: list[str] = []

    def work() -> None:
        with time_limit(0.01):
            _spin(0.05)
        result.append("done")

    th = threading.Thread(target=work)
    th.start()
    th.join()
    assert result == ["done"]


# --------------------------------------------------------------------------- verdict soundness


ROOT3_3_EXPR = 2 + sympy.sin(t)  # sup alpha = sqrt(3)/3 (irrational)


def _near_root3_3(offset: Fraction) -> Fraction:
    """A rational within 1e-40 of sqrt(3)/3 + offset (exactly on the chosen side)."""
    with mpmath.workdps(80):
        value = mpmath.sqrt(3) / 3
        q = Fraction(int(mpmath.floor(value * 10**60)), 10**60)  # below sqrt(3)/3 by < 1e-60
    return q + offset + (Fraction(1, 10**50) if offset > 0 else Fraction(0))


def _alpha_rat(s: mpmath.mpf, a: mpmath.mpf) -> mpmath.mpf:
    """alpha of rho = 1 + a t/(1 + t^2), written out: a (t^2 - 1)/((1 + t^2)(1 + t^2 + a t))."""
    return a * (s**2 - 1) / ((1 + s**2) * (1 + s**2 + a * s))


@pytest.mark.parametrize("which", ["symbolic", "rational"])
def test_claims_1e30_either_side_of_an_irrational_sup(which: str) -> None:
    """compare() must decide (or refuse) a rational 1e-30 from the sup; never call it equal."""
    if which == "symbolic":
        bar = alpha_bar_expression(ROOT3_3_EXPR, route="symbolic")
    else:
        bar = alpha_bar("1 + 1.5*t/(1 + t**2)")
    assert bar.valid
    if which == "rational":
        with mpmath.workdps(100):
            a = mpmath.mpf(3) / 2
            x = mpmath.findroot(lambda s: mpmath.diff(lambda u: _alpha_rat(u, a), s), 2)
            true = _alpha_rat(x, a)
            below = Fraction(int(mpmath.floor(true * 10**60)), 10**60) - Fraction(1, 10**30)
        above = below + 2 * Fraction(1, 10**30)
    else:
        below, above = _near_root3_3(-Fraction(1, 10**30)), _near_root3_3(Fraction(1, 10**30))
    assert bar.compare(below) in (1, None) and bar.compare(above) in (-1, None)
    assert bar.compare(below) == 1 and bar.compare(above) == -1  # both decidable here


def test_c2_c3_thresholds_1e30_either_side_of_sqrt3_over_3() -> None:
    from ppc_verify.theorem import evaluate_conditions

    bar = alpha_bar_expression(ROOT3_3_EXPR, route="symbolic")
    assert bar.exact is not None
    for offset, c2_holds in ((-Fraction(1, 10**30), False), (Fraction(1, 10**30), True)):
        q = _near_root3_3(offset)
        # C2: h3 - h2 - 2 h5 alpha_y > 0 with h5 = 1/2: alpha_y < h3 - h2 = q
        # C3: h4 phi - h6 alpha_z > 0 with h6 = phi = 1: alpha_z < h4 = q
        gains = {
            "h1": F(100), "h2": F(1), "h3": 1 + q, "h4": q, "h5": F(1, 2), "h6": F(1),
            "a2": F(1, 10), "a4": F(1, 10), "phi": F(1),
        }
        results = {r.id: r for r in evaluate_conditions(gains, bar, bar)}
        assert results["C2"].holds is c2_holds and results["C3"].holds is c2_holds


PW_BREAK = "Piecewise((2 - t**2/2, t < 1), (0.5 + exp(1 - t), True))"  # alpha rises to 2/3 at 1


@pytest.mark.parametrize(
    ("expr", "sup"),
    [
        (PW_BREAK, F(2, 3)),
        # rational pieces: alpha = 4.9u/(4.9u^2 + 0.1), u = 1 - t/2, max 7/2 at t = 12/7
        ("Piecewise((4.9*(1 - t/2)**2 + 0.1, t < 2), (0.1, True))", F(7, 2)),
        # alpha increasing on [0, 1] (rho = 3 - t**2) up to alpha(1) = 1 at the break
        ("Piecewise((3 - t**2, t < 1), (1 + exp(2*(1 - t)), True))", F(1)),
        # three pieces: the tail region does not start at the maximizing break, so only the
        # right end of the increasing box [.., 1] bounds the sup 2/3
        (
            "Piecewise((2 - t**2/2, t < 1), (0.5 + exp(1 - t), t < 2),"
            " (0.5 + exp(-1)/2 + exp(3 - 2*t)/2, True))",
            F(2, 3),
        ),
    ],
)
def test_numeric_route_never_below_a_sup_at_a_piece_boundary(expr: str, sup: Fraction) -> None:
    bar = alpha_bar_expression(expr, route="numeric")
    assert bar.valid and bar.upper_bound is not None and bar.lower_bound is not None
    assert bar.upper_bound >= sup >= bar.lower_bound
    assert bar.upper_bound - sup <= sup * F(1, 10**9)


def test_unproven_symbolic_candidate_never_decides(monkeypatch: pytest.MonkeyPatch) -> None:
    """When the rigorous route fails, sympy's candidate is not returned as a bound."""
    from ppc_verify.bounds import Failure, Outcome, _route_order  # white-box: the route order

    forced = Failure(Outcome.non_finite_bound)
    monkeypatch.setattr(_route_order, "numeric", lambda an, *a, **k: forced)
    bar = alpha_bar_expression(parse("2 + sin(t)"))
    assert not bar.valid and bar.upper_bound is None
    assert bar.problem is not None and "could not prove" in bar.problem
    assert bar.compare(F(1)) is None


def test_rational_funnel_of_the_audit_is_proven_exactly() -> None:
    bar = alpha_bar("1 + 2*t/(1 + t**2)")
    assert bar.valid and bar.tail_proven and bar.method.startswith("exact (rational")
    with mpmath.workdps(60):
        rho = lambda s: 1 + 2 * s / (1 + s**2)  # noqa: E731
        f = lambda s: -mpmath.diff(rho, s) / rho(s)  # noqa: E731
        true = f(mpmath.findroot(lambda s: mpmath.diff(f, s), 2))
        assert bar.upper_bound is not None and bar.lower_bound is not None
        assert frac_mp(bar.lower_bound) <= true <= frac_mp(bar.upper_bound)


def test_exponential_family_written_out_is_the_closed_form_without_sympy() -> None:
    code = (
        "import sys\n"
        "from ppc_verify.bounds import alpha_bar\n"
        "b = alpha_bar('(5 - 0.1)*exp(-0.8*t) + 0.1')\n"
        "assert 'sympy' not in sys.modules, 'sympy imported'\n"
        "print(b.sup, b.method)\n"
    )
    assert _run_python(code).startswith("98/125 closed form")


@settings(max_examples=300, deadline=None)
@given(st.fractions() | st.integers(-(10**30), 10**30).map(F))
def test_exact_spelling_of_a_rational_alpha_bar(q: Fraction) -> None:
    """ᾱ's ``sup`` and JSON ``upper_bound`` spell a rational as ``p/q`` in lowest terms, ``p`` when
    integral, negatives with a leading minus, and read back as the same Fraction."""
    bar = AlphaBar.from_rational(q)
    text = bar.to_json()["upper_bound"]
    assert text == bar.sup
    if q.denominator == 1:
        assert text == str(q.numerator)
    else:
        num, den = text.split("/")
        assert (int(num), int(den)) == (q.numerator, q.denominator) and int(den) > 1
    assert F(text) == q


def test_engine_outcomes_are_distinct_messages_with_named_fields() -> None:
    """Each outcome of the bounds engine is its own member (no two share a message, which would
    make them aliases) and renders completely from the fields its message names."""
    from string import Formatter

    from ppc_verify.bounds import Outcome, failure

    assert len(list(Outcome)) == len(Outcome.__members__)
    for outcome in Outcome:
        fields = {name for _, name, _, _ in Formatter().parse(outcome.value) if name}
        message = failure(outcome, **dict.fromkeys(fields, 7)).message
        assert "{" not in message and "}" not in message, outcome
    tail = failure(Outcome.tail_unproven, t=F(4097), note="")
    assert tail.message == "could not prove a bound on alpha(t) for t >= T (tried T up to 4097)"
    assert str(failure(Outcome.numeric_out_of_share, seconds=6.0)) == (
        "ran out of its share (6 s) of the time budget"
    )


def test_an_objective_unbounded_above_is_decided_on_the_outcome() -> None:
    """sup_t e^t = +inf: the tail proves f' >= 0 and f -> oo (the unbounded outcome), so the
    extremum is +inf, never a number; the same for inf_t (-e^t) = -inf."""
    from ppc_verify.bounds import extremum

    sup = extremum("exp(t)")
    assert sup.valid and sup.lower == sup.upper == float("inf")
    assert sup.method == "tail: unbounded above" and sup.compare(10**9) == 1
    inf = extremum("-exp(t)", kind="inf")
    assert inf.valid and inf.lower == inf.upper == -float("inf") and inf.compare(-(10**9)) == -1


def test_rational_is_the_sup_exactly_when_it_is_rational() -> None:
    """`AlphaBar.rational`: the closed form's 147/100, a rational sympy form, never an enclosure
    or an irrational exact value (the conditions' exact slacks read it)."""
    bar = alpha_bar("4.9*exp(-1.5*t) + 0.1")
    assert bar.rational == F(147, 100) == F(bar.sup or "")
    assert AlphaBar("3/2", 1.5, F(2), F(1), "m", True, None, exact=R(3, 2)).rational == F(3, 2)
    assert AlphaBar("sqrt(2)", 1.4, F(3, 2), F(7, 5), "m", True, None, exact=sympy.sqrt(2)).rational is None
    assert AlphaBar(None, 1.5, F(2), F(1), "m", True, None).rational is None
    assert combine_max([bar, AlphaBar.from_rational(F(1, 3))]).rational == F(147, 100)


def test_the_bounds_face_loads_every_name_it_lists() -> None:
    import ppc_verify.bounds as face

    assert all(getattr(face, name) is not None for name in face.__all__)
    with pytest.raises(AttributeError):
        face.__getattr__("no_such_name")
