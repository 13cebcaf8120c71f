"""Gain synthesis (see docs/synthesis.md): a geometric program, solved by Clarabel, certified exactly.

With ``d = h3 − h2`` each condition of Theorem 1 is a posynomial ``P_k < 1`` in the positive
variables ``(h1, d, h4, h5, h6, a2, a4, φ)``::

    C1  d²/(4 h1 h4)          C2  2 ᾱ_y h5/d         C3  ᾱ_z h6/(h4 φ)
    C4  a2 d/(2 h6) + a4/φ    C5  h4/h5

(C2/C3 vanish when ᾱ ≤ 0). The margin of a set of gains is ``min_k 1/P_k``: every condition
holds iff it is > 1. The solver's point is only a candidate: it is rounded to short rationals and
re-verified with :func:`evaluate_conditions`, the code ``check`` uses. cvxpy is imported lazily.
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Literal

from .._errors import InputError
from ..design._model import Design
from ..design._numbers import format_exact, parse_decimal, parse_exact
from ..design._settings import GAIN_NAMES, Gains
from ..theorem._conditions import CONDITION_TEXT, ConditionResult, evaluate_conditions
from ._certificate import OBJECTIVES, AlphaUsed, CertificateRecord
from ._posynomials import centre, prove_infeasible, sides

if TYPE_CHECKING:
    from ..theorem._conditions import Bound

__all__ = [
    "Certificate",
    "BALANCED_BOX",
    "DEFAULT_BOUNDS",
    "DEFAULT_MARGIN",
    "certificate_json",
    "parse_bound",
    "parse_fix",
    "render_certificate",
    "synthesize",
]

Objective = Literal["balanced", "max-margin", "min-phi", "repair"]
Outcome = Literal["certified", "infeasible", "failed"]

DEFAULT_BOUNDS = (Fraction(1, 1000), Fraction(1000))
"""Bounds of every free variable unless the caller gives others (they keep the GP bounded)."""
_WIDER_BOUNDS = ((Fraction(1, 10**6), Fraction(10**6)), (Fraction(1, 10**9), Fraction(10**9)))
"""Tried in turn when nothing satisfies the conditions within the default bounds (large ᾱ)."""
DEFAULT_MARGIN = Fraction(101, 100)
"""Margin required by ``min-phi`` and ``repair`` unless the caller gives one."""
DEFAULT_A3 = Fraction(1, 2)
"""``a3`` enters no condition; it is written so that the design is complete."""

VARIABLES = ("h1", "d", "h4", "h5", "h6", "a2", "a4", "phi")
"""The variables of the geometric program (``d = h3 − h2``)."""
_DIRECT = ("h1", "h4", "h5", "h6", "a2", "a4", "phi")
_BOUNDABLE = ("h1", "h2", "h3", "h4", "h5", "h6", "a2", "a4", "phi")
_UNUSED = ("a1", "a3", "a5")
_WRITTEN = ("h1", "h2", "h3", "h4", "h5", "h6", "a1", "a2", "a3", "a4", "a5", "phi")

# variables of each condition, in the order its text names them (messages)
_CONDITION_VARIABLES = {
    "C1": ("h1", "h4", "d"), "C2": ("d", "h5"), "C3": ("h4", "phi", "h6"),
    "C4": ("h6", "phi", "a2", "d", "a4"), "C5": ("h5", "h4"),
}
_LEFT_SIDE = {
    "C1": "(h3 - h2)^2/(4 h1 h4)", "C2": "2 alpha_y h5/(h3 - h2)", "C3": "alpha_z h6/(h4 phi)",
    "C4": "a2 (h3 - h2)/(2 h6) + a4/phi", "C5": "h4/h5",
}

_HEADROOMS = (Fraction(1, 1000), Fraction(1, 100))
"""min-phi/repair solve with margin × (1 + headroom) so that short rounded gains keep the margin."""
_DIGITS = (3, 4, 5, 6, 8, 10, 12, 15, 17)
_SOLVER_LIMIT = Fraction(10) ** 12
"""Fixed values beyond [1e-12, 1e12] are refused: the solver works in floating point."""


# --------------------------------------------------------------------------- parsing helpers


def parse_fix(text: str) -> tuple[str, Fraction]:
    """``"phi=1"`` → ``("phi", Fraction(1))`` (the value is read exactly: ``0.1`` is 1/10)."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name or not value.strip():
        raise InputError(f"expects NAME=VALUE (e.g. phi=1), got {text!r}", "--fix")
    _check_name(name, GAIN_NAMES, "--fix")
    try:
        return name, parse_exact(value.strip())
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: {exc}", "--fix") from None


def parse_bound(text: str, extra: tuple[str, ...] = ()) -> tuple[str, tuple[Fraction | None, Fraction | None]]:
    """``"h1=0.1:100"`` → ``("h1", (1/10, 100))``; an empty end keeps the default bound.

    ``extra``: further names allowed (``rate_y``, ``rate_z`` with ``--funnel-rates``)."""
    name, sep, rest = text.partition("=")
    name = name.strip()
    lo_text, colon, hi_text = rest.partition(":")
    if not sep or not name or not colon:
        raise InputError(f"expects NAME=LO:HI (e.g. h1=0.1:100), got {text!r}", "--bound")
    _check_name(name, (*_BOUNDABLE, *extra), "--bound")
    ends: list[Fraction | None] = []
    for label, part in (("lower", lo_text), ("upper", hi_text)):
        if not part.strip():
            ends.append(None)
            continue
        try:
            ends.append(parse_exact(part.strip()))
        except (TypeError, ValueError) as exc:
            raise InputError(f"{name}: {label} bound: {exc}", "--bound") from None
    lo, hi = ends
    _check_bound(name, lo, hi, "--bound")
    return name, (lo, hi)


def _check_name(name: str, allowed: tuple[str, ...], path: str) -> None:
    if name not in allowed:
        hint = ""
        if name in _UNUSED:
            hint = f" ({name} enters no condition: fix it instead)"
        elif name in ("rate_y", "rate_z"):
            hint = f" ({name} is a decision variable only with --funnel-rates)"
        raise InputError(f"unknown gain {name!r}{hint}; expected one of {', '.join(allowed)}", path)


def _check_bound(name: str, lo: Fraction | None, hi: Fraction | None, path: str) -> None:
    for end in (lo, hi):
        if end is not None and end <= 0:
            raise InputError(f"{name}: bounds must be > 0 (every gain is positive), got {format_exact(end)}",
                             path)
    if lo is not None and hi is not None and lo > hi:
        raise InputError(f"{name}: lower bound {format_exact(lo)} is above upper bound {format_exact(hi)}",
                         path)


def _normalise_fixed(fixed: Mapping[str, Any] | None) -> dict[str, Fraction]:
    out: dict[str, Fraction] = {}
    for name, value in (fixed or {}).items():
        _check_name(name, GAIN_NAMES, f"fixed.{name}")
        try:
            q = parse_exact(value)
        except (TypeError, ValueError) as exc:
            raise InputError(str(exc), f"fixed.{name}") from None
        if q != 0 and not 1 / _SOLVER_LIMIT <= abs(q) <= _SOLVER_LIMIT:
            raise InputError(f"{format_exact(q)} is outside [1e-12, 1e12], beyond what the solver can use",
                             f"fixed.{name}")
        out[name] = q
    return out


def _normalise_bounds(bounds: Mapping[str, Any] | None) -> dict[str, tuple[Fraction | None, Fraction | None]]:
    out: dict[str, tuple[Fraction | None, Fraction | None]] = {}
    for name, pair in (bounds or {}).items():
        _check_name(name, _BOUNDABLE, f"bounds.{name}")
        try:
            lo_raw, hi_raw = pair
        except (TypeError, ValueError):
            raise InputError("expected a pair (lo, hi)", f"bounds.{name}") from None
        try:
            lo = None if lo_raw is None else parse_exact(lo_raw)
            hi = None if hi_raw is None else parse_exact(hi_raw)
        except (TypeError, ValueError) as exc:
            raise InputError(str(exc), f"bounds.{name}") from None
        _check_bound(name, lo, hi, f"bounds.{name}")
        out[name] = (lo, hi)
    return out


# --------------------------------------------------------------------------- the certificate


@dataclass(frozen=True)
class Certificate:
    """The result of :func:`synthesize`: exact gains and their exact verification, or why not.

    ``outcome`` is ``certified`` (``gains`` pass C0–C5 exactly), ``infeasible`` (proven, by the
    fixed values themselves or by an exact proof, the entry ``proof: …`` of ``conflicts``) or ``failed`` (no
    certificate found and infeasibility not proven; ``message`` says what happened, the notes
    what was tried).
    """

    outcome: Outcome
    objective: Objective
    gains: dict[str, Fraction]
    objective_value: Fraction | None
    margin: Fraction | None
    solver: str
    status: str
    solve_time_s: float
    total_time_s: float
    method: Literal["solver", "witness", "unchanged", "none"]
    conditions: tuple[ConditionResult, ...]
    fixed: dict[str, Fraction]
    bounds: dict[str, tuple[Fraction, Fraction]]
    alpha_bar: dict[str, Fraction | None]
    conflicts: tuple[str, ...] = ()
    relaxations: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    message: str = ""
    solver_value: float | None = None
    """The GP's optimum before rounding (margin, phi or ratio), for comparison."""
    limited_by_default_bounds: bool = False
    """Infeasible: the conflict involves a default bound (so wider default bounds were tried)."""

    @property
    def feasible(self) -> bool:
        """True when the gains are certified (exactly verified)."""
        return self.outcome == "certified"

    def _repr_html_(self) -> str:
        """Jupyter display: outcome, gains and every condition's exact slack."""
        from ..report._html import certificate_html

        return certificate_html(self)

    def to_record(self) -> CertificateRecord:
        """The ``certificate`` block written into the design file."""
        from .._version import __version__

        if not self.feasible or self.margin is None or self.objective_value is None:
            raise InputError(f"synthesis is {self.outcome}: there is no certificate to record")
        ay, az = self.alpha_bar["y"], self.alpha_bar["z"]
        assert ay is not None and az is not None
        return CertificateRecord(
            objective=self.objective,
            objective_value=format_exact(self.objective_value),
            margin=format_exact(self.margin),
            margin_value=float(self.margin),
            method="solver" if self.method == "none" else self.method,
            solver=self.solver,
            status=self.status,
            solve_time_s=round(self.solve_time_s, 6),
            alpha_bar=AlphaUsed(y=format_exact(ay), z=format_exact(az)),
            conditions={c.id: c.slack or "" for c in self.conditions},
            fixed=sorted(self.fixed, key=_WRITTEN.index),  # type: ignore[arg-type]
            bounds={n: [format_exact(lo), format_exact(hi)] for n, (lo, hi) in self.bounds.items()},  # type: ignore[misc]
            notes=list(self.notes)[:50],
            validation=None,
            ppc_verify_version=__version__,
        )

    def design_with_gains(self, design: Design, *, validation: dict[str, Any] | None = None) -> Design:
        """``design`` with the synthesized gains filled in and the ``certificate`` block set
        (``validation``: the outcome of the validation simulation, recorded in the block)."""
        record = self.to_record()
        if validation is not None:
            record = record.model_copy(update={"validation": validation})
        gains = Gains.model_validate({n: self.gains[n] for n in _WRITTEN if n in self.gains})
        return design.model_copy(update={"gains": gains, "certificate": record})

    def validated_design(self, design: Design, *, simulate: bool = True) -> tuple[Design, dict[str, Any] | None]:
        """The design with the gains, validated by the same simulation ``check`` runs.

        Returns the design (its certificate block records the validation outcome) and that
        outcome, ``None`` when ``simulate`` is false. A closed loop that fails is reported in
        the outcome (the conditions hold, the validation does not), never hidden."""
        candidate = self.design_with_gains(design)
        if not simulate:
            return candidate, None
        from ..verdict._check import validation_report

        outcome = validation_report(candidate).model_dump(mode="json")
        return self.design_with_gains(design, validation=outcome), outcome


# --------------------------------------------------------------------------- problem setup


@dataclass
class _H23:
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
class _Setup:
    objective: Objective
    ay: Fraction                      # the ᾱ bounds used (certified ≥ the suprema)
    az: Fraction
    const: dict[str, Fraction]        # GP variables held constant (fixed), by name
    box: dict[str, tuple[Fraction, Fraction]]   # bounds of the free GP variables (incl. d)
    h23: _H23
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


def _setup(
    design: Design,
    fixed: dict[str, Fraction],
    bounds: dict[str, tuple[Fraction | None, Fraction | None]],
    objective: Objective,
    margin: Fraction | None,
    ay: Fraction,
    az: Fraction,
    defaults: tuple[Fraction, Fraction] = DEFAULT_BOUNDS,
) -> _Setup:
    given = design.gains.given()
    notes: list[str] = []
    if objective == "repair":
        effective = dict(fixed)
        start = {n: v for n, v in given.items() if n not in fixed}
    else:
        effective = {**given, **fixed}
        start = {}
        if objective == "min-phi":
            if "phi" in fixed:
                raise InputError("min-phi minimises phi: do not fix it", "fixed.phi")
            if "phi" in given:
                effective.pop("phi")
                notes.append(f"the design's phi = {format_exact(given['phi'])} is ignored: "
                             "min-phi chooses phi")

    user_bounds: dict[str, tuple[Fraction, Fraction]] = {}
    boxes: dict[str, tuple[Fraction, Fraction]] = {}
    for name in _BOUNDABLE:
        lo, hi = bounds.get(name, (None, None))
        box = (defaults[0] if lo is None else lo, defaults[1] if hi is None else hi)
        if lo is None and hi is None:
            box = _widen(box, start.get(name))   # repair: a design value outside the defaults is kept
        elif name in bounds:
            _check_bound(name, box[0], box[1], f"bounds.{name}")
            user_bounds[name] = box
        boxes[name] = box
        if name in effective and name in bounds and not box[0] <= effective[name] <= box[1]:
            origin = "fixed" if name in fixed else "taken from the design (so fixed)"
            raise InputError(
                f"{name} = {format_exact(effective[name])} is {origin} but outside its bounds "
                f"[{format_exact(box[0])}, {format_exact(box[1])}]",
                f"bounds.{name}",
            )

    const = {n: effective[n] for n in _DIRECT if n in effective}
    free_box = {n: boxes[n] for n in _DIRECT if n not in const}

    h2, h3 = effective.get("h2"), effective.get("h3")
    b2, b3 = boxes["h2"], boxes["h3"]
    if h2 is not None and h3 is not None:
        h23 = _H23("fixed", h2, h3, b2, b3)
        const["d"] = h3 - h2
    else:
        if h2 is None and h3 is None and objective == "repair":
            # repair changes only one of h2, h3 (only d = h3 - h2 matters): keep h2 when it is known
            if start.get("h2", 0) > 0:
                h2 = min(max(start["h2"], b2[0]), b2[1])
            elif start.get("h3", 0) > 0:
                h3 = min(max(start["h3"], b3[0]), b3[1])
        if h2 is not None:
            h23 = _H23("h2", h2, None, b2, b3)
            d_lo, d_hi = b3[0] - h2, b3[1] - h2
            what = f"h3 <= {format_exact(b3[1])} (its upper bound) while h2 = {format_exact(h2)}"
        elif h3 is not None:
            h23 = _H23("h3", None, h3, b2, b3)
            d_lo, d_hi = h3 - b2[1], h3 - b2[0]
            what = f"h2 >= {format_exact(b2[0])} (its lower bound) while h3 = {format_exact(h3)}"
        else:
            h23 = _H23("free", None, None, b2, b3)
            d_lo, d_hi = b3[0] - b2[1], b3[1] - b2[0]
            what = f"h3 <= {format_exact(b3[1])} and h2 >= {format_exact(b2[0])} (bounds)"
        if d_hi <= 0:
            free_box["d"] = (Fraction(0), d_hi)      # empty: reported as a C2 conflict
            notes.append(f"h3 - h2 > 0 is impossible: {what}")
        else:
            if d_lo <= 0:
                ranges = {n: (const[n], const[n]) if n in const else free_box[n] for n in _DIRECT}
                d_lo = _d_floor(ay, ranges, d_hi)
            free_box["d"] = (d_lo, d_hi)

    extra = {n: effective[n] if n in effective else start[n] for n in _UNUSED if n in effective or n in start}
    for name, default in (("a1", Fraction(1)), ("a3", DEFAULT_A3)):
        if name in start and start[name] <= 0:        # repair: C0 needs a1, a3 > 0 when given
            extra[name] = default
            notes.append(f"{name} = {format_exact(start[name])} is not positive: "
                         f"replaced by {format_exact(default)}")
    extra.setdefault("a3", DEFAULT_A3)
    default = DEFAULT_MARGIN if objective not in ("max-margin", "balanced") else Fraction(1)
    required = margin if margin is not None else default
    return _Setup(
        objective=objective, ay=ay, az=az, const=const, box=free_box, h23=h23, extra=extra,
        fixed=effective, user_bounds=user_bounds, start=start, margin=required,
        user_ends={(n, end) for n, pair in bounds.items() for end, q in zip(("lo", "hi"), pair, strict=True)
                   if q is not None},
        margin_given=margin is not None, notes=notes,
    )


# --------------------------------------------------------------------------- the conditions as posynomials


def _exact_margin(gains: Mapping[str, Fraction], s: _Setup) -> Fraction:
    """``min_k 1/P_k`` exactly (with the ᾱ bounds used), each condition written ``P_k < 1``.

    > 1 iff every condition holds (for rational ᾱ); a condition that holds for every value of
    its variables does not count; 0 when C2 fails for any h5 (``d <= 0`` with ᾱ_y >= 0).
    """
    sides = _exact_sides(_point(gains), s.ay, s.az)
    if sides is None:
        return Fraction(0)
    return min(1 / p for p in sides.values())


def _exact_sides(point: Mapping[str, Fraction], ay: Fraction, az: Fraction) -> dict[str, Fraction] | None:
    """The left sides ``P_k > 0`` of ``P_k < 1``, for any sign of ``d`` (None: C2 cannot hold)."""
    return sides(point, ay, az)


def _point(gains: Mapping[str, Fraction]) -> dict[str, Fraction]:
    point = {n: gains[n] for n in _DIRECT}
    point["d"] = gains["h3"] - gains["h2"]
    return point


def _data(s: _Setup) -> dict[str, float]:
    """Every number of the GP, by parameter name (the names also fix the GP's structure)."""
    data: dict[str, float] = {}
    for name in s.free:
        lo, hi = s.box[name]
        data[f"lo:{name}"], data[f"hi:{name}"] = float(lo), float(hi)
    for name, q in s.const.items():
        if name != "d" or not s.d_negative:
            data[f"c:{name}"] = float(q)
    if s.d_negative:
        if s.const["d"] < 0:
            data["negd"] = float(-s.const["d"])
            data["nay"] = float(-s.ay)
    elif s.ay > 0:
        data["ay"] = float(s.ay)
    if s.az > 0:
        data["az"] = float(s.az)
    return data


def _gp_sides(x: Mapping[str, Any], p: Mapping[str, Any], s: _Setup) -> dict[str, Any]:
    """The left sides ``P_k`` as DGP expressions: free gains are Variables, numbers Parameters.

    C1 and C4 use ``|d|`` (a fixed ``d <= 0`` is possible only with ᾱ_y < 0).
    """
    v: dict[str, Any] = {n: x[n] if n in x else p.get(f"c:{n}") for n in VARIABLES}
    h1, h4, h5, h6, a2, a4, phi = (v[n] for n in _DIRECT)
    out: dict[str, Any] = {}
    if s.d_negative:
        if "negd" in p:
            out["C1"] = p["negd"] ** 2 / (4 * h1 * h4)
            out["C2"] = p["negd"] / (2 * p["nay"] * h5)
            out["C4"] = a2 * p["negd"] / (2 * h6) + a4 / phi
        else:
            out["C4"] = a4 / phi
    else:
        d = v["d"]
        out["C1"] = d**2 / (4 * h1 * h4)
        if "ay" in p:
            out["C2"] = 2 * p["ay"] * h5 / d
        out["C4"] = a2 * d / (2 * h6) + a4 / phi
    if "az" in p:
        out["C3"] = p["az"] * h6 / (h4 * phi)
    out["C5"] = h4 / h5
    return {k: out[k] for k in ("C1", "C2", "C3", "C4", "C5") if k in out}


def _box(x: Mapping[str, Any], p: Mapping[str, Any]) -> list[Any]:
    cons = []
    for name, var in x.items():
        cons += [p[f"lo:{name}"] / var <= 1, var / p[f"hi:{name}"] <= 1]
    return cons


# --------------------------------------------------------------------------- running the solver


@dataclass
class _Solve:
    status: str
    values: dict[str, float] | None       # the GP variables (None: no usable point)
    value: float | None                   # the objective's variable (s, t or phi)
    extra: dict[str, float]               # auxiliary variables (elastic factors)
    seconds: float
    error: str | None = None


@dataclass
class _Compiled:
    problem: Any
    variables: dict[str, Any]
    params: dict[str, Any]
    handles: dict[str, Any]


_TIGHT = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12, "tol_ktratio": 1e-10}
"""Clarabel tolerances of the second, tighter solve (the defaults are about 1e-8)."""
_TRIED = ("rounding to 3 to 17 significant digits, exact coordinate ascent of the margin from the rounded "
          "point, a second solve with tolerances 1e-12, and an exact proof of infeasibility (the infimum of "
          "each condition over the bounds, a Farkas certificate)")

_CACHE: dict[tuple[Any, ...], _Compiled] = {}
_CACHE_SIZE = 64
_CACHE_LOCK = threading.Lock()

Builder = Callable[[Any, dict[str, Any], dict[str, Any]], tuple[Any, dict[str, Any]]]


@dataclass
class _Run:
    """Bookkeeping of one synthesis: solver calls, their time, the notes."""

    setup: _Setup
    solver_options: dict[str, Any]
    solver: str = "CLARABEL"
    seconds: float = 0.0
    statuses: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    default_limited: bool = False     # a conflict involves a default bound (wider ones may help)

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)

    def solve(self, kind: str, build: Builder, data: dict[str, float], shape: tuple[Any, ...] = (),
              tighter: bool = False) -> _Solve:
        """Solve the DGP ``build(cp, variables, parameters)`` with the numbers ``data``.

        Every number is a cvxpy Parameter, so a problem of the same structure (same free gains,
        same conditions, same ``shape``) is compiled once and re-solved from its cache (DPP).
        Every outcome becomes data: solver errors, ``None`` statuses, unusable points.
        """
        started = time.perf_counter()
        key = (kind, tuple(sorted(data)), shape)
        with warnings.catch_warnings(record=True) as caught, _CACHE_LOCK:
            warnings.simplefilter("always")
            import cvxpy as cp

            entry = _CACHE.get(key)
            if entry is None:
                params = {k: cp.Parameter(pos=True, name=k, value=v) for k, v in data.items()}
                variables = {n: cp.Variable(pos=True, name=n) for n in self.setup.free}
                problem, handles = build(cp, variables, params)
                entry = _Compiled(problem, variables, params, handles)
                if len(_CACHE) >= _CACHE_SIZE:
                    _CACHE.pop(next(iter(_CACHE)))
                _CACHE[key] = entry
            else:
                for k, v in data.items():
                    entry.params[k].value = v
            _forget(entry)                # a cached problem must not report an earlier solve
            options = dict(self.solver_options)
            if tighter and "solver" not in options:
                options.update(_TIGHT)
            solver = options.pop("solver", cp.CLARABEL)
            # cvxpy's warm start keeps the cached Clarabel object and its *settings* (say a
            # max_iter from an earlier call): every solve starts afresh unless asked otherwise
            options.setdefault("warm_start", False)
            self.solver = str(solver)
            error = None
            try:
                entry.problem.solve(gp=True, solver=solver, **options)
            except cp.SolverError as exc:
                error = str(exc) or type(exc).__name__
            status = "solver_error" if error is not None else (entry.problem.status or "none")
            values: dict[str, float] | None = None
            value: float | None = None
            extra: dict[str, float] = {}
            if error is None and status in ("optimal", "optimal_inaccurate", "user_limit"):
                values = _read(entry.variables)
                extra = _read(entry.handles) or {}
                value = extra.get("value")
        for w in caught:
            self.note(f"solver warning: {w.message}")
        seconds = time.perf_counter() - started
        self.seconds += seconds
        self.statuses.append(status)
        return _Solve(status, values, value, extra, seconds, error)


def _forget(entry: _Compiled) -> None:
    for var in (*entry.variables.values(), *entry.handles.values()):
        var.value = None
    entry.problem._status = None          # cvxpy keeps the last status on the problem


def _read(variables: Mapping[str, Any]) -> dict[str, float] | None:
    """The variables' values, or None unless every one is a finite positive number."""
    out = {}
    for name, var in variables.items():
        raw = var.value
        if raw is None:
            return None
        value = float(raw)
        if not (math.isfinite(value) and value > 0):
            return None
        out[name] = value
    return out


def _variable_sides(s: _Setup) -> set[str]:
    """Conditions with at least one free variable (the others are decided exactly beforehand)."""
    return {cid for cid in _CONDITION_VARIABLES if not _all_fixed(cid, s)}


def _max_margin_problem(s: _Setup) -> Builder:
    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        margin = cp.Variable(pos=True, name="s")
        cons = _box(x, p) + [side * margin <= 1 for side in _gp_sides(x, p, s).values()]
        return cp.Problem(cp.Maximize(margin), cons), {"value": margin}
    return build


def _min_phi_problem(s: _Setup) -> Builder:
    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        live = _variable_sides(s)
        cons = _box(x, p) + [side * p["m"] <= 1 for cid, side in _gp_sides(x, p, s).items() if cid in live]
        return cp.Problem(cp.Minimize(x["phi"]), cons), {"value": x["phi"]}
    return build


_REPAIR_WEIGHT = 1000
"""Repair minimises t^W · Π u_g: the largest ratio t first, then (l1 in log space) the others."""


def _repair_problem(s: _Setup, w: float) -> Builder:
    """Minimise the largest ratio change t = max_g max(g/g0, g0/g) over the changeable gains.

    Each gain has its own ratio u_g <= t, and the objective ``t^W Π u_g`` also penalises every
    change (an l1 penalty on log-ratios), so gains that need not move stay exactly where they are.
    The moving one of h2, h3 is ``c ± d``; the direction in which its ratio is not a posynomial
    uses the monomial lower bound ``u + v >= (u/w)^w (v/(1-w))^(1-w)`` (exact at ``w = u/(u+v)``,
    a restriction elsewhere, so every point found is feasible); :func:`_solve_target` re-centres w.
    """
    moving = _moving(s)

    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        t = cp.Variable(pos=True, name="t")
        live = _variable_sides(s)
        cons = _box(x, p) + [side * p["m"] <= 1 for cid, side in _gp_sides(x, p, s).items() if cid in live]
        cons += [p["forced"] / t <= 1, 1 / t <= 1]
        ratios, loose = [], []
        for name in _DIRECT:
            if f"g0:{name}" in p:
                u = cp.Variable(pos=True, name=f"u_{name}")
                ratios.append(u)
                cons += [x[name] / (p[f"g0:{name}"] * u) <= 1, p[f"g0:{name}"] / (x[name] * u) <= 1]
            elif name in x:
                # a gain the design lacks (or has <= 0): no ratio to keep, but stay near 1 rather
                # than wherever the interior-point method leaves it
                u = cp.Variable(pos=True, name=f"v_{name}")
                loose.append(u)
                cons += [x[name] / u <= 1, 1 / (x[name] * u) <= 1]
        if moving is not None:
            d, c, g0, k = x["d"], p["mc"], p["mg0"], p["K"]
            u = cp.Variable(pos=True, name=f"u_{moving}")
            ratios.append(u)
            if moving == "h3":     # h3 = c + d with c = h2
                cons += [(c + d) / (g0 * u) <= 1, g0 / (u * k * d ** (1 - w)) <= 1]
            else:                  # h2 = c - d with c = h3
                cons += [g0 / (u * c) + d / c <= 1, c / (k * u**w * d ** (1 - w)) <= 1]
        objective = t**_REPAIR_WEIGHT
        for u in ratios:
            cons.append(u / t <= 1)
            objective = objective * u
        for u in loose:
            objective = objective * u
        return cp.Problem(cp.Minimize(objective), cons), {"value": t}
    return build


def _repair_data(s: _Setup, m: Fraction, w: float, forced: Fraction) -> dict[str, float]:
    data = _data(s)
    data["m"], data["forced"] = float(m), float(forced)
    for name in _DIRECT:
        g0 = s.start.get(name)
        if name in s.free and g0 is not None and g0 > 0:
            data[f"g0:{name}"] = float(g0)
    moving = _moving(s)
    if moving == "h3":
        c, start = float(s.h23.h2 or 0), float(s.start["h3"])
        data["mc"], data["mg0"] = c, start
        data["K"] = (c / w) ** w / (1 - w) ** (1 - w)
    elif moving == "h2":
        c, start = float(s.h23.h3 or 0), float(s.start["h2"])
        data["mc"], data["mg0"] = c, start
        data["K"] = (start / w) ** w / (1 - w) ** (1 - w)
    return data


def _moving(s: _Setup) -> str | None:
    """Repair: which of h2, h3 changes with d and has a design value to be measured from."""
    if "d" not in s.free:
        return None
    if s.h23.mode == "h2" and s.start.get("h3", 0) > 0 and "h3" not in s.fixed:
        return "h3"
    if s.h23.mode == "h3" and s.start.get("h2", 0) > 0 and "h2" not in s.fixed:
        return "h2"
    return None


def _elastic_problem(s: _Setup) -> Builder:
    """One elastic factor r_k >= 1 per condition (P_k m <= r_k); minimise their product.

    The product is the sum of the log-relaxations, an l1 penalty: few conditions are relaxed.
    """
    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        cons = _box(x, p)
        handles: dict[str, Any] = {}
        total: Any = None
        for cid, side in _gp_sides(x, p, s).items():
            r = cp.Variable(pos=True, name=f"r_{cid}")
            handles[cid] = r
            cons += [side * p["m"] / r <= 1, 1 / r <= 1]
            total = r if total is None else total * r
        return cp.Problem(cp.Minimize(total), cons), handles
    return build


# --------------------------------------------------------------------------- rounding and verification


def _round(value: float, digits: int) -> Fraction:
    """``value`` to ``digits`` significant digits, as the exact decimal it prints as."""
    return parse_decimal(f"{value:.{digits - 1}e}")


def _gains_from(values: Mapping[str, Fraction], s: _Setup) -> dict[str, Fraction] | None:
    gains = {n: values[n] if n in values else s.const[n] for n in _DIRECT}
    d = values["d"] if "d" in values else s.const["d"]
    h2, h3 = s.h23.split(d)
    if h2 <= 0 or h3 <= 0:
        return None
    gains["h2"], gains["h3"] = h2, h3
    gains.update(s.extra)
    return gains


def _verify(gains: dict[str, Fraction], bars: dict[str, Bound]) -> tuple[list[ConditionResult], bool]:
    results = evaluate_conditions(gains, bars["y"], bars["z"])
    return results, all(r.holds for r in results)


@dataclass
class _Candidate:
    gains: dict[str, Fraction]
    results: list[ConditionResult]
    margin: Fraction
    digits: int | None


def _certify(
    values: Mapping[str, float],
    s: _Setup,
    bars: dict[str, Bound],
    floors: list[Fraction],
    good: Callable[[dict[str, Fraction]], bool] | None = None,
) -> _Candidate | None:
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
                gains = _gains_from(rounded, s)
                if gains is None:
                    continue
                results, ok = _verify(gains, bars)
                if not ok:
                    continue
                margin = _exact_margin(gains, s)
                if margin >= floor and (not check_objective or good is None or good(gains)):
                    return _Candidate(gains, results, margin, digits)
    return _centred(values, s, bars, floors[-1])


def _centred(values: Mapping[str, float], s: _Setup, bars: dict[str, Bound], floor: Fraction) -> _Candidate | None:
    """Rounding never verified: exact coordinate ascent of the margin from the rounded point
    (see docs/synthesis.md, 'Honest solving')."""
    start = {n: min(max(_round(v, 17), s.box[n][0]), s.box[n][1]) for n, v in values.items()}
    moved = centre(start, s.const, s.ay, s.az, s.box)
    gains = _gains_from(moved, s)
    if gains is None:
        return None
    results, ok = _verify(gains, bars)
    margin = _exact_margin(gains, s)
    if not ok or margin < floor:
        return None
    return _Candidate(gains, results, margin, None)


def _snap_targets(s: _Setup) -> dict[str, Fraction]:
    """Repair: the design's value of each GP variable (d from the design's h2, h3)."""
    if s.objective != "repair":
        return {}
    out = {n: s.start[n] for n in _DIRECT if n in s.start and s.start[n] > 0}
    moving = _moving(s)
    if moving == "h3":
        out["d"] = s.start["h3"] - s.h23.h2  # type: ignore[operator]
    elif moving == "h2":
        out["d"] = s.h23.h3 - s.start["h2"]  # type: ignore[operator]
    return {n: v for n, v in out.items() if v > 0 and n in s.box and s.box[n][0] <= v <= s.box[n][1]}


def _witness(s: _Setup, bars: dict[str, Bound]) -> _Candidate | None:
    """The constructive witness (docs/synthesis.md, 'Honest solving'), if it fits the fixed gains and bounds."""
    if any(n in s.const for n in ("h1", "d", "h4", "h5", "h6", "a2", "a4")) or s.d_negative:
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
    gains = _gains_from(values, s)
    if gains is None:
        return None
    results, ok = _verify(gains, bars)
    if not ok:
        return None
    return _Candidate(gains, results, _exact_margin(gains, s), None)


# --------------------------------------------------------------------------- explanations


def _join(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _named(cid: str, s: _Setup) -> list[str]:
    """The fixed gains a condition involves, written ``name = value``."""
    out = []
    for var in _CONDITION_VARIABLES[cid]:
        if var == "d":
            for n in ("h3", "h2"):
                if n in s.fixed:
                    out.append(f"{n} = {format_exact(s.fixed[n])}")
        elif var in s.const:
            out.append(f"{var} = {format_exact(s.const[var])}")
    return out


def _all_fixed(cid: str, s: _Setup) -> bool:
    return all(v in s.const for v in _CONDITION_VARIABLES[cid])


def _fixed_phrase(names: list[str]) -> str:
    if len(names) == 1:
        return f"{names[0]} is fixed"
    return f"{_join(names)} are {'both' if len(names) == 2 else 'all'} fixed"


def _exact_conflicts(s: _Setup, bars: dict[str, Bound]) -> list[str]:
    """Conflicts decidable before solving: non-positive fixed gains, an empty range for d,
    and conditions whose variables are all fixed (decided exactly, as ``check`` does)."""
    conflicts = []
    bad = [n for n in _WRITTEN if n in s.fixed and s.fixed[n] <= 0 and n != "a5"]
    if bad:
        items = [f"{n} = {format_exact(s.fixed[n])}" for n in bad]
        conflicts.append(f"C0 cannot hold: {_fixed_phrase(items)} (every gain must be > 0)")
        return conflicts
    if "d" in s.box and s.box["d"][1] <= 0:
        conflicts.append(f"C2 cannot hold: {s.notes[-1]}, so h3 - h2 <= 0")
    if s.d_negative and not s.ay < 0:
        d = s.const["d"]
        named = _join([f"h3 = {format_exact(s.fixed['h3'])}", f"h2 = {format_exact(s.fixed['h2'])}"])
        conflicts.append(
            f"C2 cannot hold: h3 - h2 = {format_exact(d)} <= 0 with {named} both fixed "
            f"(C2 needs h3 - h2 > 2 h5 alpha_y, and alpha_y <= {format_exact(s.ay)} is not < 0)"
        )
    if conflicts:
        return conflicts
    # decide the all-fixed conditions exactly with the code check uses
    probe = {n: s.const.get(n, Fraction(1)) for n in _DIRECT}
    both = "d" in s.const
    probe["h2"], probe["h3"] = (s.fixed["h2"], s.fixed["h3"]) if both else (Fraction(1), Fraction(2))
    results = {r.id: r for r in evaluate_conditions(probe, bars["y"], bars["z"])}
    sides = _exact_sides(_point(probe), s.ay, s.az) or {}
    for cid in ("C1", "C2", "C3", "C4", "C5"):
        if not _all_fixed(cid, s):
            continue
        r = results[cid]
        names = _named(cid, s)
        if not r.holds:
            why = f"slack {r.slack}" if r.slack is not None else (r.message or "")
            conflicts.append(f"{cid} cannot hold: {_fixed_phrase(names)} ({CONDITION_TEXT[cid]}; {why})")
        elif cid in sides and s.margin > 1 and 1 / sides[cid] < s.margin:
            conflicts.append(
                f"{cid} holds but only with margin {float(1 / sides[cid]):.6g} < {float(s.margin):.6g}: "
                f"{_fixed_phrase(names)}"
            )
    return conflicts


def _alpha_conflicts(bars: dict[str, Bound]) -> list[str]:
    out = []
    for which, cid in (("y", "C2"), ("z", "C3")):
        bar = bars[which]
        if bar.problem is not None or bar.upper_bound is None:
            reason = bar.problem or "no certified bound on alpha"
            out.append(f"{cid} cannot be evaluated: rho_{which}: {reason} (Theorem 1 cannot be applied)")
    return out


def _explain(run: _Run, m: Fraction) -> tuple[list[str], dict[str, float]]:
    """Elastic GP: which conditions must be relaxed (and by how much) under the constraints.

    When no relaxation is needed at all (the best point sits on the boundary, margin exactly
    ``m``), the conditions binding at that point are reported instead.
    """
    s = run.setup
    m = max(m, Fraction(1))
    result = run.solve("elastic", _elastic_problem(s), {**_data(s), "m": float(m)})
    if result.values is None:
        return [f"the elastic problem that locates the conflict did not solve (status {result.status})"], {}
    needed = {cid: f for cid, f in result.extra.items() if f > 1 + 1e-6}
    target = "< 1" if m == 1 else f"<= 1/{float(m):.6g}"
    conflicts = []
    for cid, factor in needed.items():
        conflicts.append(
            f"{cid} cannot hold under the fixed gains and bounds (its left side {_LEFT_SIDE[cid]} "
            f"must be {target} but stays {factor:.4g} times too large){_involved(cid, s, result.values)}"
        )
    values = {n: Fraction(v) for n, v in result.values.items()}
    gains = _gains_from(values, s)
    sides = (_exact_sides(_point(gains), s.ay, s.az) if gains is not None else None) or {}
    # binding at the least relaxation: P_k m = r_k
    binding = [cid for cid, side in sides.items()
               if float(side * m) >= result.extra.get(cid, 1.0) * (1 - 1e-5)]
    if not needed:
        for cid in binding:
            conflicts.append(
                f"{cid} can at best hold with equality (its left side {_LEFT_SIDE[cid]} must be {target} "
                f"but is at least {target[2:].strip()}){_involved(cid, s, result.values)}"
            )
    run.default_limited = any(_at_default_bound(cid, s, result.values) for cid in (*needed, *binding))
    if needed and len(binding) > len(needed):
        named = sorted({text for cid in binding for text in _named(cid, s)})
        conflicts.append(
            f"the conflict involves {_join(binding)} (binding at the least relaxation)"
            + (f"; fixed: {_join(named)}" if named else "")
        )
    return conflicts, needed


def _at_default_bound(cid: str, s: _Setup, values: Mapping[str, float]) -> bool:
    """Whether a free variable of the condition sits on a bound the caller did not give."""
    for var in _CONDITION_VARIABLES[cid]:
        if var not in values:
            continue
        lo, hi = s.box[var]
        if var == "d":
            user = {("h2", "lo"), ("h2", "hi"), ("h3", "lo"), ("h3", "hi")} <= s.user_ends
            ends = {"lo": user, "hi": user}
        else:
            ends = {"lo": (var, "lo") in s.user_ends, "hi": (var, "hi") in s.user_ends}
        if values[var] <= float(lo) * (1 + 1e-4) and not ends["lo"]:
            return True
        if values[var] >= float(hi) * (1 - 1e-4) and not ends["hi"]:
            return True
    return False


def _involved(cid: str, s: _Setup, values: Mapping[str, float]) -> str:
    """``: h4 = 2 (fixed) and h5 at its upper bound 10``: what pins a condition."""
    involved = [f"{text} (fixed)" for text in _named(cid, s)]
    for var in _CONDITION_VARIABLES[cid]:
        if var in values:
            v = values[var]
            lo, hi = s.box[var]
            label = "h3 - h2" if var == "d" else var
            if v <= float(lo) * (1 + 1e-4):
                involved.append(f"{label} at its lower bound {format_exact(lo)}")
            elif v >= float(hi) * (1 - 1e-4):
                involved.append(f"{label} at its upper bound {format_exact(hi)}")
    return f": {_join(involved)}" if involved else ""


# --------------------------------------------------------------------------- synthesis


GP_RANGE = Fraction(10) ** 100
"""Largest magnitude (and inverse of the smallest nonzero one) the geometric program accepts."""


def _check_range(values: Mapping[str, Fraction]) -> None:
    """Refuse numbers a floating-point solver cannot represent meaningfully (|x| > 1e100 or
    0 < |x| < 1e-100): the exact check handles them, the GP does not."""
    for name, value in values.items():
        if abs(value) > GP_RANGE or (value != 0 and abs(value) < 1 / GP_RANGE):
            raise InputError(
                f"{format_exact(value)[:40]} is outside the range the geometric program can represent "
                "(1e-100 to 1e100 in magnitude)", name,
            )


def synthesize(
    design: Design,
    *,
    fixed: Mapping[str, Any] | None = None,
    bounds: Mapping[str, Any] | None = None,
    objective: str = "balanced",
    margin: Any = None,
    solver_options: Mapping[str, Any] | None = None,
    alpha: Mapping[str, Bound] | None = None,
    box: Any = None,
) -> Certificate:
    """Gains satisfying Theorem 1 for ``design``, certified exactly (see docs/synthesis.md).

    Parameters
    ----------
    fixed : gain name → exact value (``{"phi": 1}``); the design's gains count as fixed too,
        except with ``objective="repair"``, which starts from them.
    bounds : gain name → ``(lo, hi)`` (either may be None); free variables default to ``box``.
    objective : ``balanced`` (largest uniform margin with the free gains in ``box``, default
        :data:`BALANCED_BOX`), ``max-margin`` (the same within :data:`DEFAULT_BOUNDS`),
        ``min-phi`` (smallest phi with margin >= ``margin``) or ``repair`` (smallest largest ratio
        change of the design's gains).
    box : ``(lo, hi)``, the bounds of every free gain that has none of its own; widened in
        steps while nothing satisfies the conditions inside it (large ᾱ).
    margin : required margin (default 1.01 for min-phi and repair; for max-margin, a minimum).
    solver_options : passed to ``cvxpy.Problem.solve`` (``solver`` overrides Clarabel).
    alpha : precomputed ``{"y": AlphaBar, "z": AlphaBar}`` (default: from the design).

    Infeasible constraints are a result (``outcome == "infeasible"`` with ``conflicts``);
    malformed arguments raise :class:`InputError`.
    """
    started = time.perf_counter()
    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r}; expected one of {', '.join(OBJECTIVES)}",
                         "objective")
    obj: Objective = objective  # type: ignore[assignment]
    m: Fraction | None = None
    if margin is not None:
        try:
            m = parse_exact(margin)
        except (TypeError, ValueError) as exc:
            raise InputError(str(exc), "margin") from None
        if m < 1:
            raise InputError(
                f"the margin must be >= 1 (> 1 means every condition holds), got {format_exact(m)}", "margin"
            )
    user_fixed = _normalise_fixed(fixed)
    user_bounds = _normalise_bounds(bounds)
    bars: dict[str, Bound] = dict(alpha) if alpha is not None else _design_bars(design)

    used = {w: bars[w].upper_bound if bars[w].problem is None else None for w in ("y", "z")}
    problems = _alpha_conflicts(bars)
    ay = used["y"] if used["y"] is not None else Fraction(0)
    az = used["z"] if used["z"] is not None else Fraction(0)
    _check_range({"alpha_bar.y": ay, "alpha_bar.z": az, **{f"gains.{n}": v for n, v in user_fixed.items()},
                  **{f"bounds.{n}": e for n, (lo, hi) in user_bounds.items() for e in (lo, hi) if e is not None},
                  **{f"gains.{n}": v for n, v in design.gains.given().items()}})
    options = dict(solver_options or {})
    inner: Objective = "max-margin" if obj == "balanced" else obj
    ladder = _ladder(obj, _normalise_box(box))
    cert = _synthesize(design, user_fixed, user_bounds, inner, m, ay, az, ladder[0], options, bars,
                       used, problems, started)
    # the conditions hold for every finite ᾱ, but a large ᾱ may need gains beyond the first box
    for wider in ladder[1:]:
        if cert.outcome == "certified" or (cert.outcome == "infeasible" and not cert.limited_by_default_bounds):
            break
        low, high = (format_exact(q) for q in wider)
        retry = _synthesize(design, user_fixed, user_bounds, inner, m, ay, az, wider, options, bars, used,
                            problems, started)
        if retry.outcome == "certified":
            first = "[" + ", ".join(format_exact(q) for q in ladder[0]) + "]"
            note = (f"nothing satisfies the conditions within the default bounds {first}; the free "
                    f"gains without bounds of their own were allowed [{low}, {high}]")
            cert = replace(retry, notes=(note, *retry.notes), solve_time_s=retry.solve_time_s + cert.solve_time_s)
            break
        cert = replace(retry, notes=(*retry.notes, f"also {retry.outcome} with default bounds [{low}, {high}]"),
                       solve_time_s=retry.solve_time_s + cert.solve_time_s)
    return replace(cert, objective=obj)


BALANCED_BOX = (Fraction(1, 3), Fraction(3))
"""The default box of ``balanced``: centred (in log scale) on 1, the centre of :data:`DEFAULT_BOUNDS`."""
_BALANCED_LADDER = ((Fraction(1, 10), Fraction(10)), (Fraction(1, 100), Fraction(100)), DEFAULT_BOUNDS)


def _ladder(obj: Objective, box: tuple[Fraction, Fraction] | None) -> list[tuple[Fraction, Fraction]]:
    """The default boxes tried in turn while nothing satisfies the conditions inside them."""
    if obj != "balanced":
        first = box or DEFAULT_BOUNDS
        return [first, *(b for b in _WIDER_BOUNDS if b[0] < first[0] and b[1] > first[1])]
    first = box or BALANCED_BOX
    rest = [b for b in (*_BALANCED_LADDER, *_WIDER_BOUNDS) if b[0] < first[0] and b[1] > first[1]]
    return [first, *rest]


def _normalise_box(box: Any) -> tuple[Fraction, Fraction] | None:
    if box is None:
        return None
    try:
        lo, hi = (parse_exact(q) for q in box)
    except (TypeError, ValueError) as exc:
        raise InputError(f"expected a pair (lo, hi) of positive numbers: {exc}", "box") from None
    _check_bound("box", lo, hi, "box")
    return lo, hi


def _synthesize(
    design: Design,
    user_fixed: dict[str, Fraction],
    user_bounds: dict[str, tuple[Fraction | None, Fraction | None]],
    obj: Objective,
    m: Fraction | None,
    ay: Fraction,
    az: Fraction,
    defaults: tuple[Fraction, Fraction],
    options: dict[str, Any],
    bars: dict[str, Bound],
    used: dict[str, Fraction | None],
    problems: list[str],
    started: float,
) -> Certificate:
    s = _setup(design, user_fixed, user_bounds, obj, m, ay, az, defaults)
    run = _Run(s, options)

    def finish(outcome: Outcome, cand: _Candidate | None, method: str, message: str,
               conflicts: list[str] | None = None, relax: dict[str, float] | None = None,
               status: str | None = None, solver_value: float | None = None) -> Certificate:
        value: Fraction | None = None
        if cand is not None:
            value = _objective_value(s, cand)
        return Certificate(
            outcome=outcome, objective=obj, gains=dict(cand.gains) if cand else {},
            objective_value=value, margin=cand.margin if cand else None,
            solver=run.solver, status=status or (run.statuses[0] if run.statuses else "not-solved"),
            solve_time_s=run.seconds, total_time_s=time.perf_counter() - started,
            method=method,  # type: ignore[arg-type]
            conditions=tuple(cand.results) if cand else (), fixed=dict(s.fixed),
            bounds=dict(s.user_bounds), alpha_bar=used, conflicts=tuple(conflicts or ()),
            relaxations=dict(relax or {}), notes=tuple(s.notes + run.notes), message=message,
            solver_value=solver_value, limited_by_default_bounds=run.default_limited,
        )

    if problems:
        return finish("infeasible", None, "none", "Theorem 1 cannot be applied", problems)
    conflicts = _exact_conflicts(s, bars)
    if conflicts:
        if obj != "repair" and set(design.gains.given()) - set(user_fixed):
            s.notes.append("gains given in the design count as fixed: objective 'repair' changes them "
                           "(or remove them from the design)")
        return finish("infeasible", None, "none", "the fixed gains and bounds exclude every solution",
                      conflicts)

    if obj == "repair":
        unchanged = _unchanged(design, s, bars)
        if unchanged is not None:
            return finish("certified", unchanged, "unchanged", "the design already satisfies every condition",
                          status="not-solved")
    if not s.free:
        gains = _gains_from({}, s)
        assert gains is not None
        results, ok = _verify(gains, bars)
        cand = _Candidate(gains, results, _exact_margin(gains, s), None)
        if ok and cand.margin >= s.margin:
            return finish("certified", cand, "unchanged", "every gain is fixed; they satisfy every condition",
                          status="not-solved")
        return finish("infeasible", None, "none", "every gain is fixed", [
            f"{r.id} fails with every gain fixed ({r.text}; slack {r.slack})" for r in results if not r.holds
        ] or [f"every gain is fixed; the margin {float(cand.margin):.6g} is below {float(s.margin):.6g}"])

    if obj == "max-margin":
        return _run_max_margin(run, bars, finish)
    return _run_target(run, bars, finish)


Finish = Callable[..., Certificate]


def _design_bars(design: Design) -> dict[str, Bound]:
    from ..verdict._check import design_alpha_bars

    return dict(design_alpha_bars(design))


def _objective_value(s: _Setup, cand: _Candidate) -> Fraction:
    if s.objective == "max-margin":
        return cand.margin
    if s.objective == "min-phi":
        return cand.gains["phi"]
    return _largest_ratio(s, cand.gains)


def _largest_ratio(s: _Setup, gains: Mapping[str, Fraction]) -> Fraction:
    worst = Fraction(1)
    for name, g0 in s.start.items():
        g = gains.get(name)
        if g is None or g0 <= 0 or g <= 0:
            continue
        worst = max(worst, g / g0, g0 / g)
    return worst


def _unchanged(design: Design, s: _Setup, bars: dict[str, Bound]) -> _Candidate | None:
    """Repair of a design that already passes (and no margin was asked for): nothing to change."""
    given = {**design.gains.given(), **s.fixed}
    if s.margin_given or any(n not in given for n in ("h1", "h2", "h3", "h4", "h5", "h6", "a2", "a4", "phi")):
        return None
    if any(not lo <= given[n] <= hi for n, (lo, hi) in s.user_bounds.items()):
        return None
    gains = dict(given)
    gains.setdefault("a3", DEFAULT_A3)
    results, ok = _verify(gains, bars)
    if not ok:
        return None
    return _Candidate(gains, results, _exact_margin(gains, s), None)


def _active_bounds(values: Mapping[str, float], s: _Setup) -> list[str]:
    out = []
    for name, v in values.items():
        lo, hi = s.box[name]
        label = "h3 - h2" if name == "d" else name
        if v <= float(lo) * (1 + 1e-5):
            out.append(f"{label} at its lower bound {format_exact(lo)}")
        elif v >= float(hi) * (1 - 1e-5):
            out.append(f"{label} at its upper bound {format_exact(hi)}")
    return out


def _fallback(run: _Run, bars: dict[str, Bound], finish: Finish, why: str) -> Certificate:
    """The solver gave nothing usable: the constructive witness, if it fits, else a failure."""
    cand = _witness(run.setup, bars)
    if cand is not None and cand.margin >= run.setup.margin:
        run.note(f"{why}; the constructive witness is used (a certificate, not an optimum)")
        return finish("certified", cand, "witness", "the constructive witness (not optimal)")
    return finish("failed", None, "none", f"{why}; no certificate (the constructive witness does not fit "
                  "the fixed gains and bounds)")


def _why(result: _Solve) -> str:
    text = f"the solver returned status {result.status}"
    return text + (f" ({result.error})" if result.error else "")


def _run_max_margin(run: _Run, bars: dict[str, Bound], finish: Finish) -> Certificate:
    s = run.setup
    result = run.solve("max-margin", _max_margin_problem(s), _data(s))
    status = result.status
    required = s.margin if s.margin_given else Fraction(1)
    if result.values is None or result.value is None:
        if status in ("infeasible", "infeasible_inaccurate"):
            return _no_solution(run, bars, finish, required, f"the solver reports status {status}", status)
        return _fallback(run, bars, finish, _why(result))
    best = result.value
    if status != "optimal":
        # an inaccurate or interrupted solve proves nothing: use its point only if it verifies
        cand = _certify(result.values, s, bars, [required])
        if cand is None:
            return _fallback(run, bars, finish, _why(result) + " and its point does not verify")
        run.note(f"solver status {status}: the point was verified exactly, but may not be optimal")
        return finish("certified", cand, "solver", f"margin {float(cand.margin):.6g} "
                      f"(solver status {status})", status=status, solver_value=best)
    # prefer short gains that keep 99.5 % of the optimum; else any that reach the required margin
    floors = [max(required, Fraction(best * 0.995).limit_denominator(10**6)), required]
    cand = _certify(result.values, s, bars, floors) if best >= float(required) * (1 - 1e-6) else None
    if cand is None and best >= float(required) * (1 - 1e-6):
        cand = _tighter(run, bars, required)
    if cand is None:
        if best >= float(required) * (1 - 1e-6):
            why = f"rounding the solver's point (margin {best:.9g}) never verified exactly"
        else:
            why = f"the largest margin the solver finds is {best:.9g} < " + (
                "1" if required == 1 else f"the requested {float(required):.6g}")
        return _no_solution(run, bars, finish, required, why, status)
    for text in _active_bounds(result.values, s):
        run.note(f"at the optimum, {text}")
    return finish("certified", cand, "solver",
                  f"margin {float(cand.margin):.6g} (solver optimum {best:.6g})", status=status,
                  solver_value=best)


def _tighter(run: _Run, bars: dict[str, Bound], required: Fraction) -> _Candidate | None:
    """A second max-margin solve with tolerances 1e-12, its point rounded and polished exactly."""
    s = run.setup
    result = run.solve("max-margin", _max_margin_problem(s), _data(s), tighter=True)
    if result.values is None:
        return None
    cand = _certify(result.values, s, bars, [required])
    if cand is not None:
        run.note("found by a second solve with tolerances 1e-12 (the first point did not verify)")
    return cand


def _proof_alpha(bars: dict[str, Bound], s: _Setup) -> tuple[Fraction, Fraction] | None:
    """ᾱ values a proof of infeasibility may use: certified lower bounds of the suprema (a
    condition only gets easier as ᾱ decreases); None when a needed one is unknown."""
    out = []
    for which in ("y", "z"):
        low = getattr(bars[which], "lower_bound", None)
        if low is None:
            if which == "y" and s.d_negative:
                return None
            low = Fraction(0)          # C2 (resp. C3) is then left out of the proof
        out.append(low)
    return out[0], out[1]


def _no_solution(run: _Run, bars: dict[str, Bound], finish: Finish, m: Fraction, why: str,
                 status: str) -> Certificate:
    """No verified gains: "infeasible" only with an exact proof, else "no certificate found"."""
    s = run.setup
    conflicts, relax = _explain(run, m)
    alphas = _proof_alpha(bars, s)
    proof = None if alphas is None else prove_infeasible(s.const, alphas[0], alphas[1], s.box, max(m, Fraction(1)))
    if proof is not None:
        head = "no gains satisfy the conditions" if m <= 1 else f"no gains reach margin {float(m):.6g}"
        lead = [] if why.startswith("rounding") else [f"{why}."]
        return finish("infeasible", None, "none", head, [*lead, *conflicts, f"proof: {proof}"], relax, status)
    cand = _witness(s, bars)
    if cand is not None and cand.margin >= m:
        run.note(f"{why}; the constructive witness is used (a certificate, not an optimum)")
        return finish("certified", cand, "witness", "the constructive witness (not optimal)")
    run.note(f"tried: {_TRIED}")
    diagnosis = [f"numerically (not a proof): {text}" for text in conflicts]
    return finish("failed", None, "none", f"no certificate found ({why}); infeasibility is not proven",
                  [f"{why}; no exact proof of infeasibility was found.", *diagnosis], relax, status)


def _run_target(run: _Run, bars: dict[str, Bound], finish: Finish) -> Certificate:
    """min-phi and repair: optimise subject to margin >= m.

    The GP is solved with the margin raised by a small headroom so that the rounded, readable
    gains still reach ``m``; if the headroom makes it infeasible, it is solved at ``m`` itself.
    """
    s = run.setup
    m = s.margin
    attempts = [(_HEADROOMS[0], [m]), (Fraction(0), [m, Fraction(1)])]
    result: _Solve | None = None
    while attempts:
        headroom, floors = attempts.pop(0)
        solve_margin = m * (1 + headroom)
        result = _solve_target(run, solve_margin)
        if result.values is None:
            if result.status in ("infeasible", "infeasible_inaccurate") and headroom:
                continue          # maybe only the headroom is too much: try without it
            break
        cand = _certify(result.values, s, bars, floors, _near_optimum(s, result))
        if cand is None:
            if headroom == _HEADROOMS[0]:
                attempts = [(_HEADROOMS[1], [m]), *attempts]   # pull further into the interior
            continue
        for text in _active_bounds(result.values, s):
            run.note(f"at the optimum, {text}")
        if s.objective == "min-phi" and "phi" in result.values:
            if result.values["phi"] <= float(s.box["phi"][0]) * (1 + 1e-5):
                run.note("phi sits on its lower bound: Theorem 1 holds for every phi > 0, so min-phi is "
                         "limited only by the bounds")
            else:
                run.note("Theorem 1 holds for every phi > 0: the smallest phi is set by the bounds of the "
                         "other gains listed above")
        if result.status != "optimal":
            run.note(f"solver status {result.status}: the point was verified exactly, but may not be optimal")
        if headroom:
            run.note(f"solved with margin {float(solve_margin):.6g} so that the rounded gains keep "
                     f"{float(m):.6g}")
        if cand.margin < m:
            run.note(f"after rounding the margin is {float(cand.margin):.9g}, just below the requested "
                     f"{float(m):.6g}; every condition holds exactly")
        label = "phi" if s.objective == "min-phi" else "largest ratio change"
        value = float(_objective_value(s, cand))
        summary = f"{label} {value:.6g}, margin {float(cand.margin):.6g}"
        return finish("certified", cand, "solver", summary, status=result.status, solver_value=result.value)
    assert result is not None
    last = result
    if last.status in ("infeasible", "infeasible_inaccurate"):
        best = run.solve("max-margin", _max_margin_problem(s), _data(s))
        why = f"the solver reports status {last.status} for margin {float(m):.6g}"
        if best.value is not None:
            if best.value > 1:
                why = (f"the conditions can hold, but not with margin {float(m):.6g}: the largest margin within "
                       f"the constraints is {best.value:.6g} (lower the margin)")
            else:
                why = f"the largest margin within the constraints is {best.value:.6g} < 1"
        return _no_solution(run, bars, finish, m, why, last.status)
    if last.values is None:
        return _fallback(run, bars, finish, _why(last))
    return _fallback(run, bars, finish, "rounding the solver's point never verified exactly")


def _near_optimum(s: _Setup, result: _Solve) -> Callable[[dict[str, Fraction]], bool] | None:
    """Whether rounded gains keep the objective within 0.1 % of the solver's optimum."""
    if result.value is None:
        return None
    limit = Fraction(result.value) * Fraction(1001, 1000)
    if s.objective == "min-phi":
        return lambda gains: gains["phi"] <= limit
    return lambda gains: _largest_ratio(s, gains) <= limit


def _solve_target(run: _Run, m: Fraction) -> _Solve:
    s = run.setup
    if s.objective == "min-phi":
        return run.solve("min-phi", _min_phi_problem(s), {**_data(s), "m": float(m)})
    forced = Fraction(1)
    if s.h23.mode in ("h2", "h3"):
        anchor = "h2" if s.h23.mode == "h2" else "h3"
        g0, g = s.start.get(anchor), getattr(s.h23, anchor)
        if g0 is not None and g0 > 0 and g is not None and g != g0:
            forced = max(g / g0, g0 / g)      # the anchor had to be moved into its bounds
    moving = _moving(s)
    w = _initial_weight(s, moving)
    last: _Solve | None = None
    for _ in range(4):
        result = run.solve("repair", _repair_problem(s, w), _repair_data(s, m, w, forced), (moving, w))
        if result.values is None:
            return last or result
        last = result            # each iterate is feasible and no worse than the one before
        if moving is None:
            break
        new_w = _weight(s, moving, result.values["d"])
        if abs(new_w - w) < 1e-6:
            break
        w = new_w
    assert last is not None
    return last


def _initial_weight(s: _Setup, moving: str | None) -> float:
    if moving == "h3":
        h2, h3 = float(s.h23.h2), float(s.start["h3"])  # type: ignore[arg-type]
        return h2 / h3 if h3 > h2 else 0.5
    if moving == "h2":
        h2, h3 = float(s.start["h2"]), float(s.h23.h3)  # type: ignore[arg-type]
        return h2 / h3 if h3 > h2 else 0.5
    return 0.5


def _weight(s: _Setup, moving: str, d: float) -> float:
    """The weight that makes the monomial lower bound exact at the current point."""
    if moving == "h3":
        u = float(s.h23.h2)  # type: ignore[arg-type]
    else:
        g0 = float(s.start["h2"])
        h2 = float(s.h23.h3) - d  # type: ignore[arg-type]
        u = g0 * max(h2 / g0, g0 / h2) if h2 > 0 else g0
    return min(max(u / (u + d), 1e-9), 1 - 1e-9)


# --------------------------------------------------------------------------- rendering


_ASCII = {"ᾱ": "alpha", "φ": "phi", "§": "S", "≤": "<=", "≥": ">=", "−": "-", "×": "x", "…": "...",
          "²": "^2", "³": "^3", "⁴": "^4"}


def _marks(ascii_only: bool) -> tuple[str, str]:
    return ("ok", "FAIL") if ascii_only else ("✓", "✗")


def render_certificate(cert: Certificate, *, ascii_only: bool = False) -> str:
    """The text the CLI prints: gains, margin, each condition's slack, solve time, conflicts."""
    ok, bad = _marks(ascii_only)
    # a message that already starts with the outcome ("certified: margin ...") is not repeated
    head = cert.message if cert.message.startswith(cert.outcome) else f"{cert.outcome} - {cert.message}"
    lines = [f"synthesis ({cert.objective}): {head}"]
    if cert.feasible:
        assert cert.margin is not None and cert.objective_value is not None
        lines.append(f"  margin {float(cert.margin):.6g} (exact {format_exact(cert.margin)}): every "
                     "condition's left side times the margin stays <= 1")
        if cert.objective not in ("max-margin", "balanced"):
            label = "phi" if cert.objective == "min-phi" else "largest ratio change"
            value = cert.objective_value
            lines.append(f"  {label}: {float(value):.6g} (exact {format_exact(value)})")
        lines.append("  gains:")
        for name in _WRITTEN:
            if name in cert.gains:
                q = cert.gains[name]
                tag = "  (fixed)" if name in cert.fixed else ""
                lines.append(f"    {name:<4}= {format_exact(q):<14} {float(q):.6g}{tag}")
        lines.append("  conditions:")
        for c in cert.conditions:
            lines.append(f"    {ok if c.holds else bad} {c.id}  {c.text:<46} slack {c.slack}")
    for text in cert.conflicts:
        lines.append(f"  {bad} {text}")
    if cert.relaxations:
        parts = ", ".join(f"{cid} by a factor {f:.4g}" for cid, f in cert.relaxations.items())
        lines.append(f"  relaxation needed: {parts}")
    for note in cert.notes:
        lines.append(f"  note: {note}")
    a = cert.alpha_bar
    alpha = ", ".join(f"alpha_{w} <= {format_exact(v)}" for w, v in a.items() if v is not None)
    if alpha:
        lines.append(f"  using {alpha}")
    lines.append(f"  solver {cert.solver}, status {cert.status}, {cert.solve_time_s * 1e3:.1f} ms in the "
                 f"solver calls, {cert.total_time_s * 1e3:.1f} ms in all")
    text = "\n".join(lines)
    if ascii_only:
        for char, plain in _ASCII.items():
            text = text.replace(char, plain)
        text = text.encode("ascii", "replace").decode("ascii")
    return text


def certificate_json(cert: Certificate) -> dict[str, Any]:
    """A JSON-ready dict of the certificate (exact numbers as strings, floats beside them)."""
    def exact(q: Fraction | None) -> str | None:
        return None if q is None else format_exact(q)

    return {
        "outcome": cert.outcome,
        "feasible": cert.feasible,
        "objective": cert.objective,
        "objective_value": exact(cert.objective_value),
        "objective_value_float": None if cert.objective_value is None else float(cert.objective_value),
        "margin": exact(cert.margin),
        "margin_value": None if cert.margin is None else float(cert.margin),
        "gains": {n: format_exact(cert.gains[n]) for n in _WRITTEN if n in cert.gains},
        "conditions": [
            {"id": c.id, "text": c.text, "slack": c.slack, "slack_value": c.slack_value, "holds": c.holds,
             "exact": c.exact}
            for c in cert.conditions
        ],
        "fixed": {n: format_exact(v) for n, v in cert.fixed.items()},
        "bounds": {n: [format_exact(lo), format_exact(hi)] for n, (lo, hi) in cert.bounds.items()},
        "alpha_bar": {w: exact(v) for w, v in cert.alpha_bar.items()},
        "method": cert.method,
        "solver": cert.solver,
        "status": cert.status,
        "solve_time_s": cert.solve_time_s,
        "total_time_s": cert.total_time_s,
        "conflicts": list(cert.conflicts),
        "relaxations": dict(cert.relaxations),
        "notes": list(cert.notes),
        "message": cert.message,
    }

