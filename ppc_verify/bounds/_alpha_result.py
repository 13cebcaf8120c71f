"""The ᾱ result (`AlphaBar`), the exponential family's closed form, and the max over several.

`AlphaBar` is the one contract of every route of the bounds engine (see ``_entry_points``); the closed
form needs no sympy (see docs/theory.md, "ᾱ: the rate bound").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from .._numbers import finite_float, format_exact, log_of

if TYPE_CHECKING:
    import sympy

__all__ = [
    "AlphaBar",
    "alpha_bar_exponential",
    "combine_max",
    "invalid_bar",
    "rational_bar",
    "short_above",
    "short_below",
]

REL_TOL = 1e-10  # branch-and-bound stops when upper - lower <= REL_TOL * |lower| ...
CLOSED_FORM = "closed form (exponential family)"
CLOSED_FORM_TEXT = "closed form (exponential family, recognized from the expression)"


def _sign(x: Fraction) -> int:
    return (x > 0) - (x < 0)


@dataclass(frozen=True)
class AlphaBar:
    """ᾱ of one performance function (or the max over several), with how it was obtained.

    ``upper_bound`` is certified ``>= sup`` and within 1e-9 relative of it (1e-12 absolute when
    the sup is 0); ``lower_bound`` is certified ``<= sup``. When ``problem`` is set, ρ is not a
    usable performance function (or nothing could be proven) and ``sup``/``upper_bound`` are None.
    """

    sup: str | None
    value: float | None
    upper_bound: Fraction | None
    lower_bound: Fraction | None
    method: str
    tail_proven: bool
    argmax: float | str | None
    problem: str | None = None
    exact: sympy.Expr | None = None
    _refine: Callable[[float], tuple[Fraction, Fraction] | None] | None = field(
        default=None, repr=False, compare=False
    )
    _parts: tuple[AlphaBar, ...] = field(default=(), repr=False, compare=False)
    _decide: Callable[[Fraction], int | None] | None = field(default=None, repr=False, compare=False)

    @property
    def valid(self) -> bool:
        return self.problem is None and self.upper_bound is not None

    @property
    def rational(self) -> Fraction | None:
        """ᾱ exactly as a Fraction when it is a known rational number (None: irrational, or only
        enclosed). Every route that writes ``sup`` without a sympy form writes a rational with
        ``upper_bound == lower_bound == sup``; a sympy form is rational when it is a Rational."""
        if self.sup is None:
            return None
        if self.exact is not None:
            return Fraction(int(self.exact.p), int(self.exact.q)) if self.exact.is_Rational else None
        return self.upper_bound

    @classmethod
    def from_rational(cls, sup: Fraction, *, method: str = "given exactly") -> AlphaBar:
        """A ᾱ known exactly as a rational (e.g. from the closed form, or for tests)."""
        return rational_bar(Fraction(sup), method, 0.0)

    @classmethod
    def invalid(cls, problem: str, *, method: str = "given") -> AlphaBar:
        """A ᾱ that is not available: ``problem`` says why ρ cannot be used."""
        return invalid_bar(problem, method)

    def compare(self, q: Fraction | int | str) -> int | None:
        """Rigorous sign of ``sup − q``: −1, 0, +1, or None when it cannot be decided."""
        q = Fraction(q)
        if not self.valid:
            return None
        if self._parts:
            # sign(max_i s_i - q) = max_i sign(s_i - q)
            signs = [p.compare(q) for p in self._parts]
            if 1 in signs:
                return 1
            if None in signs:
                return None
            return max(s for s in signs if s is not None)
        ub, lb = self.upper_bound, self.lower_bound
        assert ub is not None
        if lb is not None and lb == ub:
            return _sign(ub - q)
        if q > ub:
            return -1
        if lb is not None and q < lb:
            return 1
        if self._decide is not None:
            return self._decide(q)
        if self.exact is not None:
            import sympy

            from ._arb_eval import sign_of_constant

            s = sign_of_constant(self.exact - sympy.Rational(q.numerator, q.denominator))
            if s is not None:
                return s
        if self._refine is not None:
            tol = REL_TOL
            for _ in range(3):
                tol /= 1000.0
                bounds = self._refine(tol)
                if bounds is None:
                    break
                lo, hi = bounds
                if q > hi:
                    return -1
                if q < lo:
                    return 1
        return None

    def to_json(self) -> dict[str, Any]:
        return {
            "sup": self.sup,
            "value": self.value,
            "upper_bound": None if self.upper_bound is None else format_exact(self.upper_bound),
            "method": self.method,
            "argmax": self.argmax,
            "tail_proven": self.tail_proven,
            "problem": self.problem,
        }


def invalid_bar(problem: str, method: str) -> AlphaBar:
    """An `AlphaBar` with no bound: ``problem`` says why."""
    return AlphaBar(None, None, None, None, method, False, None, problem=problem)


def rational_bar(
    sup: Fraction, method: str, argmax: float | str, exact: sympy.Expr | None = None
) -> AlphaBar:
    """An `AlphaBar` known exactly as the rational ``sup``."""
    return AlphaBar(format_exact(sup), finite_float(sup), sup, sup, method, True, argmax, exact=exact)


# --------------------------------------------------------------------------- closed form


def _as_fraction(v: Any) -> Fraction:
    if isinstance(v, float):
        return Fraction(repr(v))  # the decimal written, not the binary double
    return Fraction(v)


def alpha_bar_exponential(rho0: Any, rho_inf: Any, rate: Any) -> AlphaBar:
    """ᾱ of ``ρ(t) = (ρ0 − ρ∞) e^{−g t} + ρ∞`` in exact rational arithmetic.

    With ``a = ρ0 − ρ∞``: ``α(t) = g a e^{−gt}/ρ(t) = g (1 − ρ∞/ρ(t))``.

    * ``ρ0 <= 0``: invalid (ρ(0) <= 0).
    * ``g = 0`` or ``a = 0``: ρ constant, α ≡ 0, sup 0 at t = 0.
    * ``g > 0``: ρ → ρ∞ monotonically. ``ρ∞ < 0``: ρ crosses 0 at ``t = ln(a/(−ρ∞))/g``
      (invalid); ``ρ∞ = 0``: inf ρ = 0 (invalid). ``ρ∞ > 0, a > 0``: ρ decreases, ρ∞/ρ
      increases, α decreases: sup ``g a/ρ0`` at 0. ``a < 0``: ρ increases to ρ∞, α < 0 increases
      to 0: sup 0, not attained (argmax "inf").
    * ``g < 0``: e^{−gt} grows. ``a < 0``: ρ → −∞, crossing 0 at ``t = ln(ρ∞/(ρ∞ − ρ0))/|g|``
      (invalid). ``a > 0``: ρ increases from ρ0 to ∞, so inf ρ = ρ0 > 0 (valid even when
      ρ∞ <= 0). ``ρ∞ > 0``: ρ∞/ρ decreases, α = g(1 − ρ∞/ρ) decreases: sup ``g a/ρ0`` (< 0)
      at 0. ``ρ∞ = 0``: α ≡ g. ``ρ∞ < 0``: 1 − ρ∞/ρ decreases to 1, α increases to g: sup g,
      not attained.
    """
    r0, ri, g = _as_fraction(rho0), _as_fraction(rho_inf), _as_fraction(rate)
    a = r0 - ri
    if r0 <= 0:
        return invalid_bar(f"rho(0) = rho0 = {format_exact(r0)} <= 0", CLOSED_FORM)
    if g == 0 or a == 0:
        return rational_bar(Fraction(0), f"{CLOSED_FORM}: rho is constant, alpha = 0", 0.0)
    at_zero = g * a / r0
    if g > 0:
        if ri < 0:
            return invalid_bar(
                f"rho(t) <= 0 at t = {_crossing(a / -ri, g)} (rho reaches 0: rho_inf = {format_exact(ri)} < 0)",
                CLOSED_FORM,
            )
        if ri == 0:
            return invalid_bar("inf rho = 0 (rho -> 0 as t -> infinity: rho_inf = 0)", CLOSED_FORM)
        if a > 0:
            return rational_bar(at_zero, f"{CLOSED_FORM}: g (rho0 - rho_inf)/rho0 at t = 0", 0.0)
        return AlphaBar(
            "0", 0.0, Fraction(0), Fraction(0),
            f"{CLOSED_FORM}: rho0 < rho_inf, alpha < 0 increases to 0 (not attained)",
            True, "inf",
        )
    if a < 0:
        return invalid_bar(
            f"rho(t) <= 0 at t = {_crossing(ri / (ri - r0), -g)} (rho reaches 0: rate < 0 and rho0 < rho_inf)",
            CLOSED_FORM,
        )
    if ri >= 0:
        return rational_bar(
            at_zero, f"{CLOSED_FORM}: rate < 0, alpha decreases, sup at t = 0", 0.0
        )
    return AlphaBar(
        format_exact(g), finite_float(g), g, g,
        f"{CLOSED_FORM}: rate < 0 and rho_inf < 0, alpha increases to the rate (not attained)",
        True, "inf",
    )


def _crossing(ratio: Fraction, rate: Fraction) -> str:
    """``ln(ratio)/rate`` (the instant ρ reaches 0) as text, for any sizes."""
    t0 = finite_float(Fraction(log_of(ratio)) / rate)
    return f"{t0:.6g}" if t0 is not None else "a finite instant beyond float range"


# --------------------------------------------------------------------------- helpers


def _simplest_between(lo: Fraction, hi: Fraction) -> Fraction:
    """The rational with the smallest denominator in [lo, hi] (continued fractions)."""
    if lo > hi:
        raise ValueError("empty interval")
    if lo <= 0 <= hi:
        return Fraction(0)
    if hi < 0:
        return -_simplest_between(-hi, -lo)
    fl = lo.numerator // lo.denominator
    if fl == lo:
        return Fraction(fl)
    if fl + 1 <= hi:
        return Fraction(fl + 1)
    return fl + 1 / _simplest_between(1 / (hi - fl), 1 / (lo - fl))


def _slack(x: Fraction) -> Fraction:
    return abs(x) / 2**42 if x != 0 else Fraction(1, 10**15)


def short_above(x: Fraction) -> Fraction:
    """A short rational >= x, within ~2e-13 relative (1e-15 absolute at 0)."""
    return _simplest_between(x, x + _slack(x))


def short_below(x: Fraction) -> Fraction:
    """A short rational <= x, within ~2e-13 relative (1e-15 absolute at 0)."""
    return _simplest_between(x - _slack(x), x)


def combine_max(bars: Sequence[AlphaBar]) -> AlphaBar:
    """ᾱ over several functions: the max. Exact when the largest part is decided exactly;
    any invalid part makes the result invalid with that part's problem."""
    if not bars:
        raise ValueError("combine_max needs at least one AlphaBar")
    if len(bars) == 1:
        return bars[0]
    for b in bars:
        if not b.valid:
            return invalid_bar(b.problem or "no certified bound", b.method)
    uppers = [b.upper_bound for b in bars]
    lowers = [b.lower_bound for b in bars]
    upper = max(u for u in uppers if u is not None)
    lower = max((x for x in lowers if x is not None), default=None)
    winner: AlphaBar | None = None
    for i, b in enumerate(bars):
        lb = b.lower_bound
        if lb is not None and all(
            o.upper_bound is not None and o.upper_bound <= lb for j, o in enumerate(bars) if j != i
        ):
            winner = b
            break
    if winner is None:
        exact_parts = [b for b in bars if b.sup is not None]
        if len(exact_parts) == len(bars):
            # all exact: decide the largest by exact comparisons
            best = bars[0]
            decided = True
            for b in bars[1:]:
                s = _compare_exact(b, best)
                if s is None:
                    decided = False
                    break
                if s > 0:
                    best = b
            winner = best if decided else None
    tail = all(b.tail_proven for b in bars)
    value = max(b.value for b in bars if b.value is not None)
    if winner is not None and winner.sup is not None:
        method = f"max over {len(bars)} functions; largest: {winner.method}"
        return AlphaBar(
            winner.sup, winner.value, winner.upper_bound, winner.lower_bound, method, tail,
            winner.argmax, exact=winner.exact, _parts=tuple(bars),
        )
    method = f"max over {len(bars)} functions (enclosure of the largest)"
    return AlphaBar(
        None, value, upper, lower, method, tail,
        winner.argmax if winner is not None else None, _parts=tuple(bars),
    )


def _compare_exact(a: AlphaBar, b: AlphaBar) -> int | None:
    """Sign of sup(a) − sup(b) for two exact bars."""
    if a.lower_bound == a.upper_bound and a.upper_bound is not None:
        return _neg(b.compare(a.upper_bound))
    if b.lower_bound == b.upper_bound and b.upper_bound is not None:
        return a.compare(b.upper_bound)
    if a.exact is not None and b.exact is not None:
        from ._arb_eval import sign_of_constant

        return sign_of_constant(a.exact - b.exact)
    return None


def _neg(s: int | None) -> int | None:
    return None if s is None else -s
