"""The problem setup of one synthesis: which GP variables are constant, their boxes, how h2, h3 follow from d.

With ``d = h3 − h2`` the geometric program has the variables ``(h1, d, h4, h5, h6, a2, a4, φ)``
(see docs/synthesis.md, 'The reformulation, and why it is exact'); :func:`setup` turns the design, the fixed
values and the bounds into a :class:`Setup` the programs, the rounding and the explanations share.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from .._errors import InputError
from .._numbers import format_exact, parse_decimal
from ..design import REQUIRED_GAINS, UNCONDITIONED_GAINS, Design
from ..theorem import THEOREM_1
from ._objective import SynthesisObjective
from ._objective import objective as objective_named
from ._options import GP_RANGE, check_bound
from ._posynomials import DIRECT_GAINS, VARIABLES

__all__ = ["CONDITION_VARIABLES", "DEFAULT_A3", "DEFAULT_BOUNDS", "DEFAULT_MARGIN", "H23", "Setup", "setup"]


DEFAULT_BOUNDS = (Fraction(1, 1000), Fraction(1000))
"""Bounds of every free variable unless the caller gives others (they keep the GP bounded)."""


DEFAULT_MARGIN = Fraction(101, 100)
"""Margin required by ``min-phi`` and ``repair`` unless the caller gives one."""


DEFAULT_A3 = Fraction(1, 2)
"""``a3`` enters no condition; it is written so that the design is complete."""


CONDITION_VARIABLES = {c.id: c.variables for c in THEOREM_1.posynomial}
"""The GP variables of each condition, in the order its text names them (messages)."""


@dataclass
class H23:
    """How ``h2`` and ``h3`` follow from ``d``.

    ``fixed``: both given; ``h2`` / ``h3``: that one is a constant and the other moves with d;
    ``free``: neither given, ``h2`` is chosen after solving, inside its bounds.
    """

    mode: Literal["fixed", "h2", "h3", "free"]
    h2: Fraction | None
    h3: Fraction | None
    box2: tuple[Fraction, Fraction]
    box3: tuple[Fraction, Fraction]
    prefer_h2: Fraction = Fraction(1)

    def split(self, d: Fraction) -> tuple[Fraction, Fraction]:
        if self.mode == "fixed":
            assert self.h2 is not None and self.h3 is not None
            return self.h2, self.h3
        if self.mode == "h2":
            assert self.h2 is not None
            return self.h2, self.h2 + d
        if self.mode == "h3":
            assert self.h3 is not None
            return self.h3 - d, self.h3
        lo = max(self.box2[0], self.box3[0] - d)
        hi = min(self.box2[1], self.box3[1] - d)
        h2 = min(max(self.prefer_h2, lo), hi)
        return h2, h2 + d


@dataclass
class Setup:
    """One synthesis problem: the constant and free GP variables, their boxes, the margin to reach."""

    objective: SynthesisObjective     # what is solved (balanced solves max-margin)
    ay: Fraction                      # the ᾱ bounds used (certified ≥ the suprema)
    az: Fraction
    const: dict[str, Fraction]        # GP variables held constant (fixed), by name
    box: dict[str, tuple[Fraction, Fraction]]   # bounds of the free GP variables (incl. d)
    h23: H23
    extra: dict[str, Fraction]        # a1, a3, a5 to write
    fixed: dict[str, Fraction]        # every fixed gain (user's and, unless repair, the design's)
    user_bounds: dict[str, tuple[Fraction, Fraction]]
    user_ends: set[tuple[str, str]]   # (name, "lo" | "hi") the caller bounded (others are defaults)
    start: dict[str, Fraction]        # repair: the design's gains (ratios are measured from them)
    margin: Fraction                  # the margin the result must reach (> 1 means "hold")
    margin_given: bool
    notes: list[str] = field(default_factory=list)

    @property
    def free(self) -> tuple[str, ...]:
        return tuple(n for n in VARIABLES if n not in self.const)

    @property
    def d_negative(self) -> bool:
        return "d" in self.const and self.const["d"] <= 0


def all_fixed(cid: str, s: Setup) -> bool:
    return all(v in s.const for v in CONDITION_VARIABLES[cid])


_NEGLIGIBLE = Fraction(1, 10**6)
"""With ᾱ_y <= 0 the floor of ``d`` makes its terms this small relative to the largest margin."""


def _d_floor(ay: Fraction, ranges: Mapping[str, tuple[Fraction, Fraction]], d_hi: Fraction) -> Fraction:
    """A positive lower bound for ``d = h3 − h2`` when the bounds allow any ``d > 0``.

    The GP needs one; it must not cut off what matters (see docs/synthesis.md, 'The floor of
    h3 − h2'). With ᾱ_y > 0, C2 forces ``d > 2 ᾱ_y h5 >= 2 ᾱ_y h5_lo`` at every solution, so that
    floor excludes nothing. With ᾱ_y <= 0, ``d`` enters only C1 and C4, which it makes harder:
    the margin's supremum is approached as ``d → 0``. C5 caps every margin at
    ``S = h5_hi/h4_lo``, and below the floor chosen here both ``d``-terms stay under
    ``10⁻⁶/S``, at most a relative ``10⁻⁶`` of any left side at a point of margin ≤ S.
    """
    (h1, _), (h4, _), (_, h5_hi), (h5_lo, _) = ranges["h1"], ranges["h4"], ranges["h5"], ranges["h5"]
    if ay > 0:
        floor = 2 * ay * h5_lo
    else:
        cap = h5_hi / h4
        tiny = _NEGLIGIBLE / cap
        root = Fraction(math.sqrt(float(4 * h1 * h4 * tiny)) * (1 - 1e-9))   # C1: d²/(4 h1 h4) <= tiny
        floor = min(root, 2 * ranges["h6"][0] * tiny / ranges["a2"][1])       # C4: a2 d/(2 h6) <= tiny
        floor = parse_decimal(f"{float(floor) * (1 - 1e-6):.2e}") if float(floor) > 0 else floor
    return min(max(floor, 1 / GP_RANGE), d_hi / 2)


def _widen(box: tuple[Fraction, Fraction], value: Fraction | None) -> tuple[Fraction, Fraction]:
    if value is None or value <= 0:
        return box
    return min(box[0], value), max(box[1], value)


def setup(
    design: Design,
    fixed: dict[str, Fraction],
    bounds: dict[str, tuple[Fraction | None, Fraction | None]],
    objective: SynthesisObjective | str,
    margin: Fraction | None,
    ay: Fraction,
    az: Fraction,
    defaults: tuple[Fraction, Fraction] = DEFAULT_BOUNDS,
) -> Setup:
    """The setup of one synthesis (``defaults``: the bounds of free gains without bounds of their own)."""
    objective = objective_named(objective)
    notes: list[str] = []
    effective, start = objective.effective_gains(design.gains.given(), fixed, notes)
    boxes, user_bounds = _boxes(bounds, defaults, effective, fixed, start)
    const = {n: effective[n] for n in DIRECT_GAINS if n in effective}
    free_box = {n: boxes[n] for n in DIRECT_GAINS if n not in const}
    h23 = _h2_h3(effective, start, boxes, objective, ay, const, free_box, notes)
    default = DEFAULT_MARGIN if objective.needs_margin else Fraction(1)
    required = margin if margin is not None else default
    return Setup(
        objective=objective, ay=ay, az=az, const=const, box=free_box, h23=h23,
        extra=_unconditioned(effective, start, notes),
        fixed=effective, user_bounds=user_bounds, start=start, margin=required,
        user_ends={(n, end) for n, pair in bounds.items() for end, q in zip(("lo", "hi"), pair, strict=True)
                   if q is not None},
        margin_given=margin is not None, notes=notes,
    )


def _boxes(
    bounds: dict[str, tuple[Fraction | None, Fraction | None]],
    defaults: tuple[Fraction, Fraction],
    effective: dict[str, Fraction],
    fixed: dict[str, Fraction],
    start: dict[str, Fraction],
) -> tuple[dict[str, tuple[Fraction, Fraction]], dict[str, tuple[Fraction, Fraction]]]:
    """The box of every gain a condition uses, and the boxes the caller gave (a fixed value must fit)."""
    user_bounds: dict[str, tuple[Fraction, Fraction]] = {}
    boxes: dict[str, tuple[Fraction, Fraction]] = {}
    for name in REQUIRED_GAINS:
        lo, hi = bounds.get(name, (None, None))
        box = (defaults[0] if lo is None else lo, defaults[1] if hi is None else hi)
        if lo is None and hi is None:
            box = _widen(box, start.get(name))   # repair: a design value outside the defaults is kept
        elif name in bounds:
            check_bound(name, box[0], box[1], f"bounds.{name}")
            user_bounds[name] = box
        boxes[name] = box
        if name in effective and name in bounds and not box[0] <= effective[name] <= box[1]:
            origin = "fixed" if name in fixed else "taken from the design (so fixed)"
            raise InputError(
                f"{name} = {format_exact(effective[name])} is {origin} but outside its bounds "
                f"[{format_exact(box[0])}, {format_exact(box[1])}]",
                f"bounds.{name}",
            )
    return boxes, user_bounds


def _h2_h3(
    effective: dict[str, Fraction],
    start: dict[str, Fraction],
    boxes: dict[str, tuple[Fraction, Fraction]],
    objective: SynthesisObjective,
    ay: Fraction,
    const: dict[str, Fraction],
    free_box: dict[str, tuple[Fraction, Fraction]],
    notes: list[str],
) -> H23:
    """How h2 and h3 follow from ``d = h3 − h2``; sets ``d`` in ``const`` or its range in ``free_box``."""
    h2, h3 = effective.get("h2"), effective.get("h3")
    b2, b3 = boxes["h2"], boxes["h3"]
    if h2 is not None and h3 is not None:
        const["d"] = h3 - h2
        return H23("fixed", h2, h3, b2, b3)
    if h2 is None and h3 is None and objective.starts_from_design:
        # repair changes only one of h2, h3 (only d = h3 - h2 matters): keep h2 when it is known
        if start.get("h2", 0) > 0:
            h2 = min(max(start["h2"], b2[0]), b2[1])
        elif start.get("h3", 0) > 0:
            h3 = min(max(start["h3"], b3[0]), b3[1])
    if h2 is not None:
        h23 = H23("h2", h2, None, b2, b3)
        d_lo, d_hi = b3[0] - h2, b3[1] - h2
        what = f"h3 <= {format_exact(b3[1])} (its upper bound) while h2 = {format_exact(h2)}"
    elif h3 is not None:
        h23 = H23("h3", None, h3, b2, b3)
        d_lo, d_hi = h3 - b2[1], h3 - b2[0]
        what = f"h2 >= {format_exact(b2[0])} (its lower bound) while h3 = {format_exact(h3)}"
    else:
        h23 = H23("free", None, None, b2, b3)
        d_lo, d_hi = b3[0] - b2[1], b3[1] - b2[0]
        what = f"h3 <= {format_exact(b3[1])} and h2 >= {format_exact(b2[0])} (bounds)"
    if d_hi <= 0:
        free_box["d"] = (Fraction(0), d_hi)      # empty: reported as a C2 conflict
        notes.append(f"h3 - h2 > 0 is impossible: {what}")
        return h23
    if d_lo <= 0:
        ranges = {n: (const[n], const[n]) if n in const else free_box[n] for n in DIRECT_GAINS}
        d_lo = _d_floor(ay, ranges, d_hi)
    free_box["d"] = (d_lo, d_hi)
    return h23


def _unconditioned(effective: dict[str, Fraction], start: dict[str, Fraction], notes: list[str]) -> dict[str, Fraction]:
    """``a1``, ``a3``, ``a5`` to write (they enter no condition; a1, a3 must be > 0 when given)."""
    extra: dict[str, Fraction] = {n: effective[n] if n in effective else start[n]
                                  for n in UNCONDITIONED_GAINS if n in effective or n in start}
    for name, default in (("a1", Fraction(1)), ("a3", DEFAULT_A3)):
        if name in start and start[name] <= 0:        # repair: C0 needs a1, a3 > 0 when given
            extra[name] = default
            notes.append(f"{name} = {format_exact(start[name])} is not positive: "
                         f"replaced by {format_exact(default)}")
    extra.setdefault("a3", DEFAULT_A3)
    return extra
