"""Exact rounding and re-verification: a solver's point becomes short rational gains that pass C0–C5.

The solver's answer is only a candidate. It is rounded to the fewest significant digits whose
exact verification (:func:`evaluate_conditions`, the code ``check`` uses) holds; failing that,
polished by exact coordinate ascent; the constructive witness is the last resort (see
docs/synthesis.md, 'Honest solving').
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

from .._check_report import ConditionReport
from .._numbers import parse_decimal
from ..design import REQUIRED_GAINS, Design
from ..theorem import evaluate_conditions
from ._posynomials import DIRECT_GAINS, VARIABLES, centre
from ._posynomials import sides as exact_sides
from ._program import moving_anchor
from ._setup import DEFAULT_A3, Setup

if TYPE_CHECKING:
    from ..theorem import Bound

__all__ = [
    "VerifiedGains",
    "already_passing",
    "certify",
    "exact_margin",
    "gains_from",
    "gp_point",
    "largest_ratio",
    "objective_of",
    "verify",
    "witness",
]


_DIGITS = (3, 4, 5, 6, 8, 10, 12, 15, 17)


def exact_margin(gains: Mapping[str, Fraction], s: Setup) -> Fraction:
    """``min_k 1/P_k`` exactly (with the ᾱ bounds used), each condition written ``P_k < 1``.

    > 1 iff every condition holds (for rational ᾱ); a condition that holds for every value of
    its variables does not count; 0 when C2 fails for any h5 (``d <= 0`` with ᾱ_y >= 0).
    """
    sides = exact_sides(gp_point(gains), s.ay, s.az)
    if sides is None:
        return Fraction(0)
    return min(1 / p for p in sides.values())


def gp_point(gains: Mapping[str, Fraction]) -> dict[str, Fraction]:
    """The GP variables of complete gains (``d = h3 − h2``)."""
    point = {n: gains[n] for n in DIRECT_GAINS}
    point["d"] = gains["h3"] - gains["h2"]
    return point


def _round(value: float, digits: int) -> Fraction:
    """``value`` to ``digits`` significant digits, as the exact decimal it prints as."""
    return parse_decimal(f"{value:.{digits - 1}e}")


def gains_from(values: Mapping[str, Fraction], s: Setup) -> dict[str, Fraction] | None:
    """Complete gains from the free GP variables' ``values`` (None: h2 or h3 would not be positive)."""
    gains = {n: values[n] if n in values else s.const[n] for n in DIRECT_GAINS}
    d = values["d"] if "d" in values else s.const["d"]
    h2, h3 = s.h23.split(d)
    if h2 <= 0 or h3 <= 0:
        return None
    gains["h2"], gains["h3"] = h2, h3
    gains.update(s.extra)
    return gains


def verify(gains: dict[str, Fraction], bars: dict[str, Bound]) -> tuple[list[ConditionReport], bool]:
    """C0–C5 decided exactly, by the code ``check`` uses; True when every one holds."""
    results = evaluate_conditions(gains, bars["y"], bars["z"])
    return results, all(r.holds for r in results)


@dataclass
class VerifiedGains:
    """Complete gains that pass C0–C5 exactly, with the results, the exact margin and the digits kept."""

    gains: dict[str, Fraction]
    results: list[ConditionReport]
    margin: Fraction
    digits: int | None


def certify(
    values: Mapping[str, float],
    s: Setup,
    bars: dict[str, Bound],
    floors: list[Fraction],
    good: Callable[[dict[str, Fraction]], bool] | None = None,
) -> VerifiedGains | None:
    """Round the solver's point to the fewest digits whose exact verification holds.

    ``floors`` are margins to reach, tried in order (the first a preference, the last a must);
    ``good`` (tried first, then dropped) says whether the rounding kept the objective near the
    optimum. The conditions themselves must always hold exactly. Repair snaps every value that
    the solver left (numerically) unchanged back to the design's exact value.
    """
    targets = _snap_targets(s)
    passes = [(objective, snap) for objective in ((True, False) if good is not None else (False,))
              for snap in ((True, False) if targets else (False,))]
    for check_objective, snap in passes:
        for floor in floors:
            for digits in _DIGITS:
                rounded = {}
                for name, v in values.items():
                    lo, hi = s.box[name]
                    target = targets.get(name) if snap else None
                    if target is not None and abs(v - float(target)) <= 1e-6 * float(target):
                        rounded[name] = target
                    else:
                        rounded[name] = min(max(_round(v, digits), lo), hi)
                gains = gains_from(rounded, s)
                if gains is None:
                    continue
                results, ok = verify(gains, bars)
                if not ok:
                    continue
                margin = exact_margin(gains, s)
                if margin >= floor and (not check_objective or good is None or good(gains)):
                    return VerifiedGains(gains, results, margin, digits)
    return _centred(values, s, bars, floors[-1])


def _centred(values: Mapping[str, float], s: Setup, bars: dict[str, Bound], floor: Fraction) -> VerifiedGains | None:
    """Rounding never verified: exact coordinate ascent of the margin from the rounded point
    (see docs/synthesis.md, 'Honest solving')."""
    start = {n: min(max(_round(v, 17), s.box[n][0]), s.box[n][1]) for n, v in values.items()}
    moved = centre(start, s.const, s.ay, s.az, s.box)
    gains = gains_from(moved, s)
    if gains is None:
        return None
    results, ok = verify(gains, bars)
    margin = exact_margin(gains, s)
    if not ok or margin < floor:
        return None
    return VerifiedGains(gains, results, margin, None)


def _snap_targets(s: Setup) -> dict[str, Fraction]:
    """Repair: the design's value of each GP variable (d from the design's h2, h3)."""
    if not s.objective.starts_from_design:
        return {}
    out = {n: s.start[n] for n in DIRECT_GAINS if n in s.start and s.start[n] > 0}
    moving = moving_anchor(s)
    if moving == "h3":
        out["d"] = s.start["h3"] - s.h23.h2  # type: ignore[operator]
    elif moving == "h2":
        out["d"] = s.h23.h3 - s.start["h2"]  # type: ignore[operator]
    return {n: v for n, v in out.items() if v > 0 and n in s.box and s.box[n][0] <= v <= s.box[n][1]}


def witness(s: Setup, bars: dict[str, Bound]) -> VerifiedGains | None:
    """The constructive witness (docs/synthesis.md, 'Honest solving'), if it fits the fixed gains and bounds."""
    if any(n in s.const for n in VARIABLES if n != "phi") or s.d_negative:
        return None
    phi = s.const.get("phi")
    if phi is None:
        lo, hi = s.box["phi"]
        phi = min(max(Fraction(1), lo), hi)
    # the witness, scaled so that every condition has margin >= 2
    ay, az = max(s.ay, Fraction(0)), s.az
    d = 8 * ay + 1                      # C2: d >= 2 (2 h5 ay) with h5 = 2
    h6 = phi / (2 * max(az, Fraction(1)))
    values = {"h1": d * d / 2 + 1, "d": d, "h4": Fraction(1), "h5": Fraction(2), "h6": h6,
              "a2": h6 / (2 * d), "a4": phi / 4}
    if "phi" not in s.const:
        values["phi"] = phi
    for name, v in values.items():
        lo, hi = s.box[name]
        if not lo <= v <= hi:
            return None
    gains = gains_from(values, s)
    if gains is None:
        return None
    results, ok = verify(gains, bars)
    if not ok:
        return None
    return VerifiedGains(gains, results, exact_margin(gains, s), None)


def already_passing(design: Design, s: Setup, bars: dict[str, Bound]) -> VerifiedGains | None:
    """Repair of a design that already passes (and no margin was asked for): nothing to change."""
    given = {**design.gains.given(), **s.fixed}
    if s.margin_given or any(n not in given for n in REQUIRED_GAINS):
        return None
    if any(not lo <= given[n] <= hi for n, (lo, hi) in s.user_bounds.items()):
        return None
    gains = dict(given)
    gains.setdefault("a3", DEFAULT_A3)
    results, ok = verify(gains, bars)
    if not ok:
        return None
    return VerifiedGains(gains, results, exact_margin(gains, s), None)


def objective_of(s: Setup, cand: VerifiedGains) -> Fraction:
    """The value of the setup's objective at certified gains."""
    return s.objective.value(s, cand)


def largest_ratio(s: Setup, gains: Mapping[str, Fraction]) -> Fraction:
    worst = Fraction(1)
    for name, g0 in s.start.items():
        g = gains.get(name)
        if g is None or g0 <= 0 or g <= 0:
            continue
        worst = max(worst, g / g0, g0 / g)
    return worst
