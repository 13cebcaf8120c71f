"""One piece of the initial set proven, refuted or left undecided, segment by segment.

The dwell segments are walked between the exact switching instants (the simulator's); at the
start of each segment Assumption 3 is decided on the enclosure for every edge of the incoming
graph, then the segment is integrated by validated steps (`ppc_verify.proof._lohner.step`), and
after every step the active edges' ``|ŷ|``, ``|ẑ|`` are bounded rigorously over the whole step
(`ppc_verify.proof._decide`). See docs/proof.md, "Decisions".
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from flint import arb

from ._bounds_adapter import fraction_to_arb
from ._control import ControlBound
from ._decide import first_crossing, sup_abs
from ._decide import float_down as _down
from ._decide import float_up as _up
from ._funnels import FunnelUndefined
from ._lohner import (
    Doubleton,
    StepFailure,
    StepResult,
    center_series,
    initial_doubleton,
    start_series,
    step,
    suggested_step,
)
from ._system import GraphLoop, ProofSystem

__all__ = ["BREACH_THRESHOLD", "PieceOutcome", "ProverSettings", "prove_piece"]

BREACH_THRESHOLD = Fraction(1) - Fraction(1, 10**6)
"""``|ŝ| ≥ 1 − 10⁻⁶`` is a breach: the simulator's threshold (``DEFAULT_BREACH_MARGIN``)."""


@dataclass(frozen=True)
class ProverSettings:
    """The integrator's knobs (none of them affects soundness, only what is decided)."""

    order: int = 12
    tolerance: float = 1e-13
    max_step: float = 0.25
    min_step: float = 1e-12
    bisection_tolerance: float = 1e-10
    remainder: float = 10.0  # a step's remainders may reach this many tolerances (else it is shortened)


@dataclass
class _Closest:
    bound: arb
    t: tuple[float, float]
    edge: tuple[int, int]
    graph: str
    coordinate: int

    def to_json(self) -> dict[str, Any]:
        return {"bound": _up(self.bound), "t": list(self.t), "edge": list(self.edge),
                "graph": self.graph, "coordinate": self.coordinate}


@dataclass
class PieceOutcome:
    """What one piece of the initial set came to (docs/proof.md, "Outcomes")."""

    lower: list[Fraction]
    upper: list[Fraction]
    status: str = "undecided"  # proven | refuted | undecided
    refutation: str | None = None  # breach | assumption3
    reason: str = ""
    margins: dict[str, float | None] = field(default_factory=lambda: {"y": None, "z": None})
    closest: dict[str, dict[str, Any] | None] = field(default_factory=lambda: {"y": None, "z": None})
    breach: dict[str, Any] | None = None
    where: dict[str, Any] | None = None
    t_reached: float = 0.0
    steps: int = 0
    width: float = 0.0
    wall_time: float = 0.0
    depth: int = 0
    control: dict[str, Any] | None = None  # the certified peak |u| (proof/_control.py)
    contributions: list[float] = field(default_factory=list)
    """Each initial coordinate's share of the set's width where the piece stopped
    (`Doubleton.contributions`): where `prove` splits an undecided piece (not in the JSON)."""

    @property
    def share(self) -> float:
        return 0.5 ** self.depth

    def to_json(self) -> dict[str, Any]:
        return {
            "status": self.status, "refutation": self.refutation, "reason": self.reason,
            "lower": [str(q) for q in self.lower], "upper": [str(q) for q in self.upper],
            "share": self.share, "depth": self.depth, "margins": dict(self.margins),
            "closest": dict(self.closest), "breach": self.breach, "where": self.where,
            "t_reached": self.t_reached, "steps": self.steps, "width": self.width,
            "wall_time": self.wall_time, "control": self.control,
        }


class _Tracker:
    """The certified suprema of ``|ŷ|`` and ``|ẑ|`` so far and where they are attained."""

    def __init__(self) -> None:
        self.upper: dict[str, arb] = {"y": arb(0), "z": arb(0)}
        self.lower: dict[str, arb] = {"y": arb(0), "z": arb(0)}
        self.closest: dict[str, _Closest | None] = {"y": None, "z": None}
        self.possible: float | None = None  # earliest time a breach may happen


def _decide_a3(system: ProofSystem, g: GraphLoop, tq: Fraction, s: Doubleton) -> tuple[str, dict[str, Any] | None]:
    """Assumption 3 at ``tq`` for every edge of ``g`` on the whole set: holds | fails | undecided."""
    if not g.index:
        return "holds", None
    try:
        ry, rz = system.rho_balls(g, fraction_to_arb(tq))
    except FunnelUndefined as exc:
        return "undecided", {"why": str(exc)}
    d = system.dimension
    open_entry: dict[str, Any] | None = None
    for which, rows, rho in (("y", g.rows_y, ry), ("z", g.rows_z, rz)):
        for pos, value in enumerate(s.linear(rows)):
            mag = abs(value / rho[pos // d])
            info = {"edge": list(g.written[pos // d]), "graph": g.name, "which": which,
                    "coordinate": pos % d, "t": float(tq), "abs_lower": _down(mag), "abs_upper": _up(mag)}
            if mag >= 1:
                return "fails", info
            if not mag < 1 and open_entry is None:
                open_entry = info
    if open_entry is not None:
        return "undecided", open_entry
    return "holds", None


def prove_piece(
    system: ProofSystem, lower: list[Fraction], upper: list[Fraction], horizon: Fraction,
    deadline: float, settings: ProverSettings = ProverSettings(), depth: int = 0,
    observer: Callable[[Fraction, GraphLoop, StepResult], None] | None = None,
) -> PieceOutcome:
    """Prove, refute or leave undecided the box ``[lower, upper]`` of initial states on [0, horizon].

    ``observer(t₀, graph, step)`` sees every validated step (its set at the end and the active
    edges' polynomial enclosures), e.g. for plots and tests."""
    started = time.monotonic()
    out = PieceOutcome(list(lower), list(upper), depth=depth)
    peak = ControlBound(system)
    try:
        start = initial_doubleton(lower, upper, system.into, system.back, system.projector)
        _walk(system, start, horizon, deadline, settings, out, peak.chained(observer))
    finally:
        out.wall_time = time.monotonic() - started
        out.control = peak.to_json()
    return out


def _walk(
    system: ProofSystem, s: Doubleton, horizon: Fraction, deadline: float, settings: ProverSettings,
    out: PieceOutcome, observer: Callable[[Fraction, GraphLoop, StepResult], None] | None,
) -> None:
    bounds = [Fraction(0), *system.instants(horizon), horizon]
    track = _Tracker()
    threshold = fraction_to_arb(BREACH_THRESHOLD)
    order = settings.order
    last_h = math.inf
    factor = 1.0  # the remainders' own step-size estimate against the center's (a heuristic)
    escape: _Escape | None = None
    escape_steps = 0
    for k in range(len(bounds) - 1):
        t0q, t1q = bounds[k], bounds[k + 1]
        g = system.graph_at(t0q)
        if escape is not None:  # a certificate holds only inside its own dwell segment
            _refuted_by_escape(out, track, s, float(t0q), escape)
            return
        verdict, info = _decide_a3(system, g, t0q, s)
        if verdict != "holds":
            assert info is not None
            when = "t = 0" if t0q == 0 else f"the switching instant t = {t0q}"
            if verdict == "fails":
                out.status, out.refutation = "refuted", "assumption3"
                out.reason = (f"Assumption 3 fails at {when}: edge {info['edge']} of graph {g.name!r} switches in "
                              f"with |{'ŷ' if info['which'] == 'y' else 'ẑ'}| ≥ {info['abs_lower']:.9g} ≥ 1 "
                              "for every state of the set")
                out.breach = {"kind": "assumption3", **info, "t": [float(t0q), float(t0q)]}
            else:
                out.reason = f"Assumption 3 at {when} is not decided on the enclosure (it straddles |ŝ| = 1)"
                out.where = {"t": float(t0q), **info}
            _finish(out, track, s, float(t0q))
            return
        t = t0q
        while t < t1q:
            if time.time() > deadline:
                out.reason = f"the budget ran out at t = {float(t):.9g}"
                out.where = {"t": float(t), "why": "budget", "width": s.width()}
                _finish(out, track, s, float(t))
                return
            try:
                center = center_series(system, g, t, s.c, order)
                start = start_series(system, g, t, s, order)
            except StepFailure as exc:
                _undecided(out, track, s, t, str(exc))
                return
            scale = 1.0 + max(float(c.abs_upper()) for c in s.states())  # the design's coordinates
            h_float = min(factor * suggested_step(center[0], order, settings.tolerance * scale),
                          settings.max_step, 2 * last_h)
            first = True
            result = None
            why = ""
            while result is None:
                h = Fraction(h_float) if h_float < float(t1q - t) else t1q - t
                if t + h > t1q or t1q - (t + h) < h / 16:  # a retry (ratio ≤ 0.9) is never snapped back
                    h = t1q - t
                try:
                    result = step(system, g, t, h, s, order, center, settings.remainder * settings.tolerance * scale,
                                  start)
                except StepFailure as exc:
                    why = str(exc)
                    h_float = float(h) * (exc.ratio if exc.ratio is not None else 0.5)
                    if first and exc.ratio is not None:  # learn from the remainder's estimates only
                        factor = max(factor * exc.ratio, 1e-3)
                    first = False
                    if h_float < settings.min_step or (escape is not None and h_float < 1e-6 * _TIGHT * escape.t2):
                        if escape is not None:
                            _refuted_by_escape(out, track, s, float(t), escape)
                            return
                        _undecided(out, track, s, t, f"the step size fell below {settings.min_step:g} ({why})")
                        return
            if first:
                factor = min(1.0, factor * 1.25)
            if h < t1q - t:
                last_h = float(h)
            if observer is not None:
                observer(t, g, result)
            if _check_step(system, g, t, result, track, threshold, settings, out):
                return
            s = result.state
            t += result.h
            out.steps += 1
            found = _escape(system, g, t, t1q, s, track)
            if found is not None and (escape is None or found.t2 < escape.t2):
                escape = found
            if escape is not None:
                escape_steps += 1
            if escape is not None and (escape.t2 - float(t) < _TIGHT * escape.t2 or escape_steps > _ESCAPE_STEPS
                                       or time.time() > deadline):
                _refuted_by_escape(out, track, s, float(t), escape)
                return
    out.status = "proven"
    _finish(out, track, s, float(horizon))
    out.reason = (f"every active edge stays inside both funnels on [0, {horizon}] for every initial state "
                  "of the set, and Assumption 3 holds at every switching instant")


def _check_step(
    system: ProofSystem, g: GraphLoop, t: Fraction, result: Any, track: _Tracker, threshold: arb,
    settings: ProverSettings, out: PieceOutcome,
) -> bool:
    """Bound the active edges over the step; True when a breach is certified (``out`` filled)."""
    hb = fraction_to_arb(result.h)
    t0 = fraction_to_arb(t)
    for e in result.entries:
        ub, a, b, lb = sup_abs(e.coefficients, e.spread, hb, track.lower[e.which],
                               settings.bisection_tolerance, cap=e.bound)
        track.lower[e.which] = lb
        if ub > track.upper[e.which] or track.closest[e.which] is None:
            if not ub < track.upper[e.which]:
                track.upper[e.which] = ub if track.closest[e.which] is None else ub.union(track.upper[e.which]).upper()
                track.closest[e.which] = _Closest(ub, (_down(t0 + a), _up(t0 + b)), g.written[e.edge], g.name,
                                                  e.coordinate)
        if ub < threshold:
            continue
        possible, certain = first_crossing(e.coefficients, e.spread, hb, threshold)
        if possible is not None and track.possible is None:
            track.possible = max(0.0, _down(t0 + possible))  # times are >= 0
        if certain is not None:
            t_hi = _up(t0 + certain)
            t_lo = track.possible if track.possible is not None else max(0.0, _down(t0))
            symbol = "ŷ" if e.which == "y" else "ẑ"
            out.status, out.refutation = "refuted", "breach"
            out.breach = {"kind": "breach", "t": [t_lo, t_hi], "edge": list(g.written[e.edge]), "graph": g.name,
                          "which": e.which, "coordinate": e.coordinate, "threshold": float(BREACH_THRESHOLD)}
            out.reason = (f"|{symbol}| ≥ 1 − 1e-6 on edge {list(g.written[e.edge])} of graph {g.name!r} for every "
                          f"initial state of the set, first at some t in [{t_lo:.9g}, {t_hi:.9g}]")
            _finish(out, track, result.state, t_hi)
            return True
    return False


_TIGHT = 0.02
"""Once an escape certificate exists, integration goes on (to tighten its time) until it is this
share of the certified time away from it, or for `_ESCAPE_STEPS` steps at most."""
_ESCAPE_STEPS = 300

_ESCAPE_FROM = 0.9
"""An escape certificate is looked for on edges whose certified ``|ŷ|`` bound reached this."""


@dataclass(frozen=True)
class _Escape:
    """``ρ_y(t₂) − |y(t₁)| + ∫_{t₁}^{t₂} ρ_z < 0`` for every state of the set: some funnel of the
    edge is left by ``t₂`` (docs/proof.md, "Refuted")."""

    t1: float
    t2: float
    edge: tuple[int, int]
    graph: str
    coordinate: int


def _escape(
    system: ProofSystem, g: GraphLoop, t1: Fraction, t_end: Fraction, s: Doubleton, track: _Tracker,
    parts: int = 128,
) -> _Escape | None:
    """An escape certificate on ``[t₁, t_end]`` for an active edge close to its y funnel, if one
    is found: while both funnels hold, ``|y(t)| ≥ |y(t₁)| − ∫ |z| > |y(t₁)| − ∫ ρ_z``."""
    if not track.upper["y"] >= _ESCAPE_FROM or t_end <= t1:
        return None
    d = system.dimension
    try:
        ry1, _ = system.rho_balls(g, fraction_to_arb(t1))
        grid = [fraction_to_arb(t1 + (t_end - t1) * k / parts) for k in range(parts + 1)]
        values_y = [system.rho_balls(g, t)[0] for t in grid]
        chunks = [system.rho_balls(g, grid[k].union(grid[k + 1]))[1] for k in range(parts)]
    except FunnelUndefined:
        return None
    for pos, y in enumerate(s.linear(g.rows_y)):
        edge = pos // d
        gap = abs(y).lower() / ry1[edge]
        if not gap.upper() >= _ESCAPE_FROM:
            continue
        integral = arb(0)
        for k in range(parts):
            integral = integral + (grid[k + 1] - grid[k]) * chunks[k][edge]
            if values_y[k + 1][edge].upper() - abs(y).lower() + integral.upper() < 0:
                t2 = _up(grid[k + 1])
                return _Escape(float(t1), t2, g.written[edge], g.name, pos % d)
    return None


def _refuted_by_escape(out: PieceOutcome, track: _Tracker, s: Doubleton, t: float, esc: _Escape) -> None:
    t_lo = track.possible if track.possible is not None else t
    out.status, out.refutation = "refuted", "breach"
    out.breach = {"kind": "funnel-exit", "t": [t_lo, esc.t2], "edge": list(esc.edge), "graph": esc.graph,
                  "which": "y", "coordinate": esc.coordinate, "threshold": float(BREACH_THRESHOLD),
                  "certificate": {"t1": esc.t1, "t2": esc.t2}}
    out.reason = (f"edge {list(esc.edge)} of graph {esc.graph!r} leaves its y or z funnel for every initial state "
                  f"of the set, at some t in [{t_lo:.9g}, {esc.t2:.9g}] (the enclosure at t = {esc.t1:.9g} and "
                  "ρ_y(t₂) − |y(t₁)| + ∫ρ_z < 0)")
    _finish(out, track, s, t)


def _undecided(out: PieceOutcome, track: _Tracker, s: Doubleton, t: Fraction, why: str) -> None:
    out.reason = f"the enclosure could not be continued past t = {float(t):.9g}: {why}"
    margin = {w: _down(1 - track.upper[w]) for w in ("y", "z")}
    out.where = {"t": float(t), "why": why, "width": s.width(), "margin_so_far": margin}
    _finish(out, track, s, float(t))


def _finish(out: PieceOutcome, track: _Tracker, s: Doubleton, t: float) -> None:
    out.t_reached = t
    out.width = s.width()
    out.contributions = s.contributions()
    for w in ("y", "z"):
        closest = track.closest[w]
        out.closest[w] = closest.to_json() if closest is not None else None
        out.margins[w] = _down(1 - track.upper[w]) if out.status == "proven" else None
