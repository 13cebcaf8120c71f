"""`prove`: the initial set (a box, or the falsifier's admissible region scaled by ``c``) split
into pieces, each proven, refuted or undecided, on a process pool or a Dask cluster (the
falsifier's executors), with the same pieces on every engine; `find_region` bisects ``c``.

A piece that is undecided for a reason other than the budget is halved along the initial
coordinate contributing most to its width where it stopped (`split_coordinate`), generation by
generation, until it is decided or ``max_pieces`` is reached (docs/proof.md, "Sets by subdivision").
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._errors import InputError
from ..design import Design
from ._bands import BandRecorder
from ._control import control_summary
from ._result import ProofResult, ProofStatus
from ._run import PieceOutcome, ProverSettings, prove_piece

if TYPE_CHECKING:
    from ._region import Region

__all__ = ["ProofProgress", "initial_box", "prove"]


@dataclass(frozen=True)
class ProofProgress:
    """Where a proof is: pieces decided and open, and the decided shares of the volume."""

    done: int
    open: int
    proven: float
    refuted: float
    undecided: float
    scale: str | None = None
    """With ``find_region``: the ``c`` whose proof just finished (and its ``outcome``)."""
    outcome: str | None = None


def _exact(value: Any, what: str) -> Fraction:
    try:
        q = Fraction(str(value)) if not isinstance(value, Fraction) else value
    except (ValueError, ZeroDivisionError):
        raise InputError(f"{what} must be a number (got {value!r})") from None
    return q


def _flatten(design: Design, values: Any, what: str) -> list[Fraction]:
    """``x`` or ``v`` as written in a design (N numbers, or N rows of d) in the state layout."""
    n, d = design.agents, design.dimension
    rows = list(values)
    if len(rows) != n:
        raise InputError(f"{what} needs {n} entries (one per agent), got {len(rows)}")
    out: list[Fraction] = []
    for a, row in enumerate(rows):
        items = list(row) if isinstance(row, (list, tuple)) else [row]
        if len(items) != d:
            raise InputError(f"{what}[{a}] needs {d} coordinates")
        out.extend(_exact(v, f"{what}[{a}]") for v in items)
    return out


def initial_box(
    design: Design, radius: Any = None, box: Mapping[str, Any] | str | Path | None = None,
) -> tuple[list[Fraction], list[Fraction], dict[str, Any]]:
    """The initial set as exact bounds in the state layout (positions then velocities, agent-major)
    and its description: the design's initial state, that state ± ``radius`` in every coordinate,
    or a box ``{"lower": {"x", "v"}, "upper": {"x", "v"}}`` (a mapping or a JSON file)."""
    if box is not None:
        if radius is not None:
            raise InputError("give either a radius or a box, not both")
        data = json.loads(Path(box).read_text(encoding="utf-8")) if isinstance(box, (str, Path)) else box
        try:
            lower = _flatten(design, data["lower"]["x"], "lower.x") + _flatten(design, data["lower"]["v"], "lower.v")
            upper = _flatten(design, data["upper"]["x"], "upper.x") + _flatten(design, data["upper"]["v"], "upper.v")
        except (KeyError, TypeError):
            raise InputError('a box is {"lower": {"x": [...], "v": [...]}, '
                             '"upper": {"x": [...], "v": [...]}}') from None
        if any(lo > hi for lo, hi in zip(lower, upper, strict=True)):
            raise InputError("a box needs lower ≤ upper in every coordinate")
        return lower, upper, {"kind": "box", "lower": [str(q) for q in lower], "upper": [str(q) for q in upper]}
    state = design.initial_values()
    if state is None:
        raise InputError("prove needs the design's initial_state (or a box of initial states)")
    n, d = design.agents, design.dimension
    center = [state.exact_x(a, k) for a in range(n) for k in range(d)]
    center += [state.exact_v(a, k) for a in range(n) for k in range(d)]
    r = Fraction(0) if radius is None else _exact(radius, "radius")
    if r < 0:
        raise InputError("radius must be ≥ 0")
    kind = "initial_state" if r == 0 else "radius"
    return [q - r for q in center], [q + r for q in center], {"kind": kind, "radius": str(r)}


_SYSTEMS: dict[str, Any] = {}


def _system_of(payload: str) -> Any:
    """The `ProofSystem` of a design payload, built once per process."""
    from ..design import design_from_data
    from ._system import ProofSystem

    system = _SYSTEMS.get(payload)
    if system is None:
        _SYSTEMS.clear()
        system = _SYSTEMS[payload] = ProofSystem(design_from_data(json.loads(payload)))
    return system


def prove_unit(payload: str, lower: list[str], upper: list[str], horizon: str, deadline: float, depth: int,
               settings: ProverSettings, bands: bool = False) -> tuple[PieceOutcome, list[dict[str, Any]] | None]:
    """One work unit: one piece (exact bounds as strings) on a worker, with its enclosure bands
    when ``bands`` (`ppc_verify.proof._bands`)."""
    recorder = BandRecorder() if bands else None
    outcome = prove_piece(_system_of(payload), [Fraction(q) for q in lower], [Fraction(q) for q in upper],
                          Fraction(horizon), deadline, settings, depth, recorder)
    return outcome, recorder.result() if recorder is not None else None


def split_coordinate(lower: list[Fraction], upper: list[Fraction], contributions: list[float]) -> int:
    """The coordinate along which an undecided piece is halved: the one of positive width whose
    direction contributes most to the set's width where the piece stopped (``contributions``,
    `Doubleton.contributions`), else the widest (the smallest index on ties). A heuristic: every
    choice halves the piece into two that cover it exactly."""
    widths = [hi - lo for lo, hi in zip(lower, upper, strict=True)]
    if len(contributions) == len(widths) and any(w > 0 and c > 0 for w, c in zip(widths, contributions, strict=True)):
        return max((i for i in range(len(widths)) if widths[i] > 0), key=lambda i: (contributions[i], -i))
    return max(range(len(widths)), key=lambda i: (widths[i], -i))


def _split(piece: PieceOutcome) -> list[tuple[list[Fraction], list[Fraction], int]]:
    k = split_coordinate(piece.lower, piece.upper, piece.contributions)
    mid = (piece.lower[k] + piece.upper[k]) / 2
    left_hi, right_lo = list(piece.upper), list(piece.lower)
    left_hi[k], right_lo[k] = mid, mid
    return [(list(piece.lower), left_hi, piece.depth + 1), (right_lo, list(piece.upper), piece.depth + 1)]


def prove(
    design: Design, *, horizon: Any = None, radius: Any = None, box: Mapping[str, Any] | str | Path | None = None,
    region: Any = None, find_region: bool = False, region_steps: int = 6,
    budget: float = 120.0, workers: int = 1, dask_scheduler: str | None = None, max_pieces: int = 64,
    progress: Callable[[ProofProgress], None] | None = None, settings: ProverSettings | None = None,
    bands: bool = False,
) -> ProofResult:
    """Prove, refute or leave undecided that the closed loop of protocol (u1) keeps every active
    edge inside both funnels on ``[0, horizon]`` for every initial state of the set.

    Parameters
    ----------
    design
        The design (``gains.phi`` is required).
    horizon
        Exact (a number or a string such as ``"5"`` or ``"1/2"``); ``simulation.horizon`` when None.
    radius, box
        The initial set: the design's initial state (neither), that state ± ``radius`` in every
        coordinate, or a box (see `initial_box`).
    region
        The falsifier's admissible region scaled by ``c = region`` (``0 < c < 1``, exact): every
        state with ``|ŷ|, |ẑ| ≤ c`` on the first graph at ``t = 0`` in the search space's
        normalized coordinates (`ppc_verify.proof._region`). With ``find_region``: the largest
        ``c`` tried (default the falsifier's 0.999).
    find_region
        Bisect ``c`` over full proofs (``region_steps`` halvings after the first), each with an
        equal share of what is left of ``budget``; the result is the proof of the largest ``c`` proven (or of the
        last one tried) with every ``c`` tried and its outcome in ``find_region``.
    budget
        Seconds for the whole proof; what is not decided then is undecided.
    workers, dask_scheduler
        Where the pieces run (`ppc_verify.falsification._executors.open_executor`).
    max_pieces
        How many pieces a box may be split into at most.
    progress
        Called after every generation of pieces (and, with ``find_region``, after every ``c``).
    bands
        Record the enclosure bands of ``ŷ``, ``ẑ`` per step (``ProofResult.bands``, for plots).

    Returns
    -------
    ProofResult
        ``proven``, ``refuted`` or ``undecided``, never a guess (docs/proof.md).
    """
    started = time.monotonic()
    horizon_q = _exact(design.simulation.horizon if horizon is None else horizon, "horizon")
    if horizon_q <= 0:
        raise InputError("the horizon must be positive")
    if design.gains.phi is None:
        raise InputError("gains.phi is required to prove protocol (u1)", path="gains.phi")
    if (region is not None or find_region) and (radius is not None or box is not None):
        flag = "--find-region" if find_region else "--region"
        other = "--radius" if radius is not None else "--box"
        raise InputError(f"{flag} cannot be combined with {other}: give one initial set")
    settings = settings or ProverSettings()
    job = _Job(design, horizon_q, workers, dask_scheduler, max_pieces, progress, settings, bands)
    if find_region:
        from ..falsification import DEFAULT_REGION

        return _find_region(job, _scale(str(DEFAULT_REGION) if region is None else region), region_steps,
                            float(budget), started)
    if region is not None:
        return job.run_region(_scale(region), time.time() + float(budget), started)
    lower, upper, described = initial_box(design, radius, box)
    return job.run(lower, upper, described, None, time.time() + float(budget), started)


def _scale(value: Any) -> Fraction:
    c = _exact(value, "--region")
    if not 0 < c < 1:
        raise InputError(f"--region must be in (0, 1), got {value}")
    return c


@dataclass(frozen=True)
class _Job:
    """One proof's fixed settings: where pieces run, how many, what is recorded."""

    design: Design
    horizon: Fraction
    workers: int
    dask_scheduler: str | None
    max_pieces: int
    progress: Callable[[ProofProgress], None] | None
    settings: ProverSettings
    bands: bool

    def run_region(self, scale: Fraction, deadline: float, started: float) -> ProofResult:
        from ._region import region_of
        from ._system import ProofSystem

        region = region_of(ProofSystem(self.design), scale)
        lower, upper = region.hull()
        described = {"kind": "region", "scale": str(scale), "lower": [str(q) for q in lower],
                     "upper": [str(q) for q in upper]}
        # the first component's root is pinned at 0 (x and v): a box with some coordinates of
        # width 0 and others not was not enclosed by an earlier integrator, so those are widened
        # by a negligible pad (kept: a larger set, sound for proven; refutations are checked by `meets`)
        widths = [hi - lo for lo, hi in zip(lower, upper, strict=True) if hi > lo]
        if widths and len(widths) < len(lower):
            pad = min(widths) / 2**21
            flat = [lo == hi for lo, hi in zip(lower, upper, strict=True)]
            lower = [lo - pad if f else lo for lo, f in zip(lower, flat, strict=True)]
            upper = [hi + pad if f else hi for hi, f in zip(upper, flat, strict=True)]
            described["pad"] = str(pad)
        return self.run(lower, upper, described, region, deadline, started)

    def run(self, lower: list[Fraction], upper: list[Fraction], described: dict[str, Any], region: Region | None,
            deadline: float, started: float) -> ProofResult:
        """The pieces of ``[lower, upper]`` (those meeting ``region`` when given), generation by generation."""
        from ..falsification import design_payload, open_executor

        unit = functools.partial(prove_unit, design_payload(self.design))
        final: list[PieceOutcome] = []
        bands: dict[int, list[dict[str, Any]]] = {}
        outside = [0, 0.0]
        queue = [(lower, upper, 0)]
        with open_executor(self.workers, self.dask_scheduler) as (executor, engine):
            while queue:
                futures = [executor.submit(unit, [str(q) for q in lo], [str(q) for q in hi], str(self.horizon),
                                           deadline, depth, self.settings, self.bands) for lo, hi, depth in queue]
                outcomes = [f.result() for f in futures]
                queue = []
                room = self.max_pieces - len(final) - len(outcomes)
                for piece, piece_bands in outcomes:
                    splittable = (piece.status == "undecided" and (piece.where or {}).get("why") != "budget"
                                  and any(lo != hi for lo, hi in zip(piece.lower, piece.upper, strict=True)))
                    if splittable and room >= 1 and time.time() < deadline:
                        for child in _split(piece):
                            if region is not None and region.misses(child[0], child[1]):
                                outside[0] += 1
                                outside[1] += 0.5 ** child[2]
                            else:
                                queue.append(child)
                        room -= 1
                    else:
                        if region is not None and piece.status == "refuted" and not region.meets(piece.lower,
                                                                                                  piece.upper):
                            piece.status, piece.refutation = "undecided", None
                            piece.reason = ("refuted on a piece that may miss the region (it meets it only "
                                            "within the rounding of ρ(0)): " + piece.reason)
                        final.append(piece)
                        if piece_bands is not None:
                            bands[id(piece)] = piece_bands
                if self.progress is not None:
                    share = {s: sum(p.share for p in final if p.status == s)
                             for s in ("proven", "refuted", "undecided")}
                    self.progress(ProofProgress(len(final), len(queue), share["proven"], share["refuted"],
                                                share["undecided"]))
        final.sort(key=lambda p: (p.lower, p.upper))
        if region is not None:
            described = {**described, "pieces_outside": outside[0], "share_outside": outside[1]}
        recorded = tuple({"piece": k, **s} for k, p in enumerate(final) for s in bands.get(id(p), []))
        result = _assemble(self.design, self.horizon, described, final, time.monotonic() - started, engine)
        return replace(result, bands=recorded if self.bands else None,
                       region={"scale": str(region.scale), "scale_float": float(region.scale)}
                       if region is not None else None)


def _find_region(job: _Job, top: Fraction, steps: int, budget: float, started: float) -> ProofResult:
    """The largest ``c ≤ top`` proven by bisection over full proofs (module docstring of `prove`)."""
    deadline = time.time() + budget
    tried: list[dict[str, Any]] = []
    lo: Fraction | None = None
    hi = top
    c = top
    best: ProofResult | None = None
    last: ProofResult | None = None
    for k in range(steps + 1):
        now = time.time()
        if now >= deadline and tried:
            break
        outcome = job.run_region(c, now + (deadline - now) / (steps + 1 - k), time.monotonic())
        tried.append({"scale": str(c), "scale_float": float(c), "status": outcome.status,
                      "wall_time": outcome.wall_time})
        if job.progress is not None:
            shares = outcome.shares
            job.progress(ProofProgress(len(outcome.pieces), 0, shares["proven"], shares["refuted"],
                                       shares["undecided"], scale=str(c), outcome=outcome.status))
        last = outcome
        if outcome.status == "proven":
            lo, best = c, outcome
            if c == top:
                break
        else:
            hi = c
        c = ((lo if lo is not None else Fraction(0)) + hi) / 2
    chosen = best if best is not None else last
    assert chosen is not None
    summary = {"tried": tried, "largest_proven": None if lo is None else str(lo),
               "largest_proven_float": None if lo is None else float(lo), "top": str(top), "steps": steps}
    return replace(chosen, find_region=summary, wall_time=time.monotonic() - started)


def _assemble(design: Design, horizon: Fraction, described: dict[str, Any], pieces: list[PieceOutcome],
              wall_time: float, engine: str) -> ProofResult:
    status: ProofStatus
    refuted = [p for p in pieces if p.status == "refuted"]
    undecided = [p for p in pieces if p.status == "undecided"]
    margins: dict[str, float | None] = {"y": None, "z": None}
    closest: dict[str, Any] = {"y": None, "z": None}
    breach = None
    refutation = None
    if refuted:
        status, first = "refuted", min(refuted, key=lambda p: p.breach["t"][1] if p.breach else 0.0)
        breach, refutation, reason = first.breach, first.refutation, first.reason
    elif undecided:
        status, reason = "undecided", undecided[0].reason
    else:
        status = "proven"
        for w in ("y", "z"):
            values = [p.margins[w] for p in pieces]
            if all(v is not None for v in values):
                worst = min(pieces, key=lambda p: p.margins[w] or 0.0)
                margins[w], closest[w] = worst.margins[w], worst.closest[w]
        reason = pieces[0].reason if len(pieces) == 1 else (
            f"all {len(pieces)} pieces of the initial set are proven: " + pieces[0].reason)
    return ProofResult(status, design.name or "", float(horizon), str(horizon), described, tuple(pieces),
                       wall_time, engine, refutation, reason, margins, closest, breach,
                       control=control_summary(design, horizon, pieces))
