"""The outcomes of the bounds engine that are not a bound: one enumeration, a message each.

A route that cannot prove what it needs returns a `Failure` (an `Outcome` with the values its
message names) instead of a number; the caller decides on the outcome (``failure.outcome is
Outcome.unbounded_above``), never on the text. The message is what the user reads, in the
``problem`` of an `AlphaBar` or an `Extremum` (see docs/theory.md, "Computing ᾱ").
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["Failure", "Outcome", "failure"]


class Outcome(enum.Enum):
    """Why the engine gave no bound; each member's value is its message template.

    ``{rho}`` and ``{alpha}`` name the functions (rendered "rho" and "alpha" unless
    `Failure.render` renames them, e.g. to "the function" for `extremum`)."""

    # preparation: the pieces of rho
    non_smooth = (
        "{rho} contains a non-smooth function (Abs, sign, min/max, ...; sqrt(x**2) becomes "
        "Abs(x)): cannot prove that {rho} is C^1; write the pieces with Piecewise"
    )
    unsupported_piecewise = "unsupported Piecewise: {error}"
    nested_piecewise = "nested Piecewise that could not be flattened"
    overlapping_regions = "{rho} has overlapping Piecewise regions"
    undefined_between = "{rho} is not defined for t in [{start}, {end}) (no Piecewise branch applies)"
    undefined_beyond = "{rho} is not defined for t >= {start} (no Piecewise branch applies)"
    # C^1 at the breaks of a Piecewise rho
    continuity_undecided = "could not prove {rho} is C^1 at t = {t} (continuity of {which} undecided)"
    rho_jumps = "{rho} is not continuous at t = {t} ({rho} jumps from {left} to {right})"
    slope_jumps = "{rho} is not C^1 at t = {t} ({rho}' jumps from {left} to {right})"
    isolated_branch = "could not prove {rho} is continuous at t = {t} (isolated branch)"
    # rho > 0 and inf rho > 0
    undefined_at_zero = "{rho} is not defined (or not finite and real) at t = 0: {rho}(0) = {value}"
    slope_undefined_at_zero = "{rho} is not C^1 at t = 0: {rho}'(0) = {value} (not finite and real)"
    undefined_at = "{rho} is not defined (or not finite and real) at t = {t}: {rho} = {value}"
    nonpositive_at = "{rho}(t) <= 0 at t = {t} ({rho} = {value})"
    positivity_unproven = "could not prove {rho}(t) > 0 near t = {t}"
    infimum_zero = "inf {rho} = 0 ({rho} -> 0 as t -> infinity)"
    nonpositive_far = "{rho}(t) <= 0 for large t ({rho} -> {limit})"
    minus_infinity_far = "{rho}(t) <= 0 for large t ({rho} -> -oo as t -> infinity)"
    infimum_unproven = "could not prove inf {rho} > 0 on t >= {t}{note}"
    # the tail and the branch-and-bound
    unbounded_above = "{alpha}(t) is unbounded above ({alpha} -> oo as t -> infinity)"
    tail_unproven = "could not prove a bound on {alpha}(t) for t >= T (tried T up to {t}){note}"
    not_evaluable_at = "{alpha} could not be evaluated at t = {t}"
    not_enclosable_near = (
        "{alpha} could not be enclosed near t = {t} (is {rho} C^1 there, with {rho}' and {rho}'' finite?)"
    )
    not_evaluable = "{alpha} could not be evaluated at any point"
    non_finite_bound = "could not enclose {alpha} (non-finite bound)"
    inconsistent_enclosure = (
        "internal inconsistency: the branch-and-bound bound is below a value of {alpha}"
    )
    numeric_out_of_share = "ran out of its share ({seconds:g} s) of the time budget"
    # the symbolic route
    trigonometric_unbounded = "trigonometric critical-point equation on an unbounded domain"
    solveset_timeout = "solveset timed out"
    solveset_failed = "solveset failed ({error})"
    critical_points_implicit = "critical points not found explicitly ({kind})"
    critical_points_not_real = "critical points are not explicit real numbers"
    no_limit = "no limit of {alpha} at infinity"
    candidate_not_evaluable = "could not evaluate a candidate value ({error})"
    candidates_undecided = "could not decide which candidate is the largest"
    symbolic_unsupported = "unsupported ({error})"
    symbolic_out_of_share = "ran out of its share of the time budget"


@dataclass(frozen=True)
class Failure:
    """An `Outcome` with the values its message names (``message`` is the text users read)."""

    outcome: Outcome
    values: Mapping[str, object] = field(default_factory=dict)

    @property
    def message(self) -> str:
        return self.render()

    def render(self, *, rho: str = "rho", alpha: str = "alpha") -> str:
        """The message, with the functions named ``rho`` and ``alpha`` (or as given)."""
        return self.outcome.value.format_map({**self.values, "rho": rho, "alpha": alpha})

    def __str__(self) -> str:
        return self.message


def failure(outcome: Outcome, **values: object) -> Failure:
    """``Failure(outcome, values)``; the keywords are the fields of the outcome's message."""
    return Failure(outcome, values)
