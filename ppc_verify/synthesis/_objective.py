"""The objectives of synthesis as objects, one class each, and their registry (docs/synthesis.md).

Every place that depends on the objective asks its object: the CLI's ``--objective`` choices and
help, the default margin, which gains are fixed, the default boxes, the program solved, the value
reported, and the candidates tried when the validation fails. A new objective is one class here
(registered by :func:`register`) and its name in ``design._certificate.Objective`` (the design
file's vocabulary, which the design layer cannot import from synthesis; a test pins the two).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from fractions import Fraction
from typing import TYPE_CHECKING, ClassVar

from .._errors import InputError
from .._numbers import format_exact
from ..design import OBJECTIVES, Objective

if TYPE_CHECKING:
    from ..theorem import Bound
    from ._objectives import Finish
    from ._result import Certificate
    from ._rounding import VerifiedGains
    from ._setup import Setup
    from ._solver import Run, Solve

__all__ = ["OBJECTIVE_REGISTRY", "Balanced", "MaxMargin", "MinPhi", "Repair", "SynthesisObjective",
           "cli_help", "objective", "register"]


class SynthesisObjective:
    """What one objective of synthesis does; the defaults are those of a margin objective."""

    name: ClassVar[Objective]
    help: ClassVar[str]
    """Its phrase in the CLI's ``--objective`` help."""
    value_label: ClassVar[str | None] = None
    """What its value is, when it is not the margin (``phi``, ``largest ratio change``)."""
    needs_margin: ClassVar[bool] = False
    """Optimises subject to a margin (default :data:`~._setup.DEFAULT_MARGIN`), not the margin itself."""
    starts_from_design: ClassVar[bool] = False
    """The design's gains are a starting point, not fixed (repair)."""
    own_box: ClassVar[bool] = False
    """``box`` is the objective's own default box (balanced); others use the bounds' defaults."""

    @property
    def runs_as(self) -> SynthesisObjective:
        """The objective whose program is solved (balanced solves max-margin in its own box)."""
        return self

    def __repr__(self) -> str:
        return f"<objective {self.name}>"

    def inapplicable(self, fixed: Mapping[str, Fraction]) -> str | None:
        """Why this objective cannot be asked with these fixed gains (None: it can).

        Asked for, such an objective is an invalid input; as a fallback candidate it is skipped
        (docs/synthesis.md, 'When the validation fails')."""
        return None

    def effective_gains(
        self, given: dict[str, Fraction], fixed: dict[str, Fraction], notes: list[str]
    ) -> tuple[dict[str, Fraction], dict[str, Fraction]]:
        """The gains held fixed, and (repair) the design's gains the result is measured from."""
        return {**given, **fixed}, {}

    def value(self, s: Setup, cand: VerifiedGains) -> Fraction:
        """The objective's value at certified gains."""
        return cand.margin

    def run(self, run: Run, bars: dict[str, Bound], finish: Finish) -> Certificate:
        """Solve and certify (docs/synthesis.md, 'Honest solving')."""
        from ._objectives import run_max_margin

        return run_max_margin(run, bars, finish)

    def solve_target(self, run: Run, m: Fraction) -> Solve:
        """The program of a target objective at margin ``m``."""
        raise NotImplementedError(self.name)

    def near_optimum(self, s: Setup, limit: Fraction) -> Callable[[dict[str, Fraction]], bool]:
        """Whether rounded gains keep the objective below ``limit``."""
        raise NotImplementedError(self.name)

    def solved_notes(self, s: Setup, values: Mapping[str, float]) -> list[str]:
        """Notes on the solver's point of a target objective."""
        return []

    def fallbacks(self, margin: Fraction | None) -> list[tuple[str, tuple[Fraction, Fraction] | None,
                                                          Fraction | None]]:
        """``(objective, box, margin)`` tried in turn when the requested candidate fails validation."""
        from ._synthesis import BALANCED_BOX

        boxes = [BALANCED_BOX, (Fraction(1, 2), Fraction(2)), (Fraction(2, 3), Fraction(3, 2)),
                 (Fraction(1, 10), Fraction(10))]
        return [*(("balanced", b, None) for b in boxes), ("max-margin", None, None), ("min-phi", None, None)]


OBJECTIVE_REGISTRY: dict[str, SynthesisObjective] = {}
"""Objective name → object, in the order of ``design._certificate.OBJECTIVES``."""


def register(cls: type[SynthesisObjective]) -> type[SynthesisObjective]:
    """Class decorator: add one instance of an objective to :data:`OBJECTIVE_REGISTRY`."""
    OBJECTIVE_REGISTRY[cls.name] = cls()
    return cls


def objective(name: str | SynthesisObjective) -> SynthesisObjective:
    """The objective of that name (InputError naming the choices for an unknown one)."""
    if isinstance(name, SynthesisObjective):
        return name
    if name not in OBJECTIVE_REGISTRY:
        raise InputError(f"unknown objective {name!r}; expected one of {', '.join(OBJECTIVE_REGISTRY)}",
                         "objective")
    return OBJECTIVE_REGISTRY[name]


def cli_help() -> str:
    """The ``--objective`` help of ``ppc-verify synthesize``, from the registry."""
    phrases = [f"{o.name} ({o.help})" for o in OBJECTIVE_REGISTRY.values()]
    listed = ", ".join(phrases[:-1]) + ", or " + phrases[-1]
    return (f"{listed}; when the validation simulation rejects the result, further candidates are tried "
            "and reported")


@register
class Balanced(SynthesisObjective):
    """The largest margin with the free gains in a box centred on 1 (default [1/3, 3])."""

    name = "balanced"
    help = "default: largest margin with the free gains in [1/3, 3]"
    own_box = True

    @property
    def runs_as(self) -> SynthesisObjective:
        return OBJECTIVE_REGISTRY["max-margin"]


@register
class MaxMargin(SynthesisObjective):
    """The largest margin within the bounds."""

    name = "max-margin"
    help = "within the bounds"


class _Target(SynthesisObjective):
    """Optimise a value subject to margin >= m (min-phi, repair)."""

    needs_margin = True

    def run(self, run: Run, bars: dict[str, Bound], finish: Finish) -> Certificate:
        from ._objectives import run_target

        return run_target(run, bars, finish)


@register
class MinPhi(_Target):
    """The smallest phi with margin >= m."""

    name = "min-phi"
    help = "smallest phi with --margin"
    value_label = "phi"

    def effective_gains(
        self, given: dict[str, Fraction], fixed: dict[str, Fraction], notes: list[str]
    ) -> tuple[dict[str, Fraction], dict[str, Fraction]]:
        effective = {**given, **fixed}
        reason = self.inapplicable(fixed)
        if reason is not None:
            raise InputError(reason, "fixed.phi")
        if "phi" in given:
            effective.pop("phi")
            notes.append(f"the design's phi = {format_exact(given['phi'])} is ignored: "
                         "min-phi chooses phi")
        return effective, {}

    def inapplicable(self, fixed: Mapping[str, Fraction]) -> str | None:
        return "min-phi minimises phi: do not fix it" if "phi" in fixed else None

    def value(self, s: Setup, cand: VerifiedGains) -> Fraction:
        return cand.gains["phi"]

    def solve_target(self, run: Run, m: Fraction) -> Solve:
        from ._program import gp_data, min_phi_problem

        s = run.setup
        return run.solve("min-phi", min_phi_problem(s), {**gp_data(s), "m": float(m)})

    def near_optimum(self, s: Setup, limit: Fraction) -> Callable[[dict[str, Fraction]], bool]:
        return lambda gains: gains["phi"] <= limit

    def solved_notes(self, s: Setup, values: Mapping[str, float]) -> list[str]:
        if "phi" not in values:
            return []
        if values["phi"] <= float(s.box["phi"][0]) * (1 + 1e-5):
            return ["phi sits on its lower bound: Theorem 1 holds for every phi > 0, so min-phi is "
                    "limited only by the bounds"]
        return ["Theorem 1 holds for every phi > 0: the smallest phi is set by the bounds of the "
                "other gains listed above"]


@register
class Repair(_Target):
    """The smallest largest ratio change of the design's gains."""

    name = "repair"
    help = "smallest change of the design's gains"
    value_label = "largest ratio change"
    starts_from_design = True

    def effective_gains(
        self, given: dict[str, Fraction], fixed: dict[str, Fraction], notes: list[str]
    ) -> tuple[dict[str, Fraction], dict[str, Fraction]]:
        return dict(fixed), {n: v for n, v in given.items() if n not in fixed}

    def value(self, s: Setup, cand: VerifiedGains) -> Fraction:
        from ._rounding import largest_ratio

        return largest_ratio(s, cand.gains)

    def solve_target(self, run: Run, m: Fraction) -> Solve:
        from ._objectives import solve_repair

        return solve_repair(run, m)

    def near_optimum(self, s: Setup, limit: Fraction) -> Callable[[dict[str, Fraction]], bool]:
        from ._rounding import largest_ratio

        return lambda gains: largest_ratio(s, gains) <= limit

    def fallbacks(self, margin: Fraction | None) -> list[tuple[str, tuple[Fraction, Fraction] | None,
                                                          Fraction | None]]:
        larger = [Fraction(11, 10), Fraction(3, 2), Fraction(2)]
        return [("repair", None, m) for m in larger if margin is None or m > margin]


assert tuple(OBJECTIVE_REGISTRY) == OBJECTIVES, "every objective of the design format has one class"
