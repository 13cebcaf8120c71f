"""`prove`: the initial set split into pieces, each proven, refuted or undecided, on a process pool
or a Dask cluster (the falsifier's executors), with the same pieces on every engine.

A piece that is undecided for a reason other than the budget is halved along its widest
coordinate, generation by generation, until it is decided or ``max_pieces`` is reached
(docs/proof.md, "Sets by subdivision").
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from .._errors import InputError
from ..design import Design
from ._control import control_summary
from ._result import ProofResult, ProofStatus
from ._run import PieceOutcome, ProverSettings, prove_piece

__all__ = ["ProofProgress", "initial_box", "prove"]


@dataclass(frozen=True)
class ProofProgress:
    """Where a proof is: pieces decided and open, and the decided shares of the volume."""

    done: int
    open: int
    proven: float
    refuted: float
    undecided: float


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
               settings: ProverSettings) -> PieceOutcome:
    """One work unit: one piece (exact bounds as strings) on a worker."""
    return prove_piece(_system_of(payload), [Fraction(q) for q in lower], [Fraction(q) for q in upper],
                       Fraction(horizon), deadline, settings, depth)


def _split(piece: PieceOutcome) -> list[tuple[list[Fraction], list[Fraction], int]]:
    widths = [hi - lo for lo, hi in zip(piece.lower, piece.upper, strict=True)]
    k = max(range(len(widths)), key=lambda i: (widths[i], -i))
    mid = (piece.lower[k] + piece.upper[k]) / 2
    left_hi, right_lo = list(piece.upper), list(piece.lower)
    left_hi[k], right_lo[k] = mid, mid
    return [(list(piece.lower), left_hi, piece.depth + 1), (right_lo, list(piece.upper), piece.depth + 1)]


def prove(
    design: Design, *, horizon: Any = None, radius: Any = None, box: Mapping[str, Any] | str | Path | None = None,
    budget: float = 120.0, workers: int = 1, dask_scheduler: str | None = None, max_pieces: int = 64,
    progress: Callable[[ProofProgress], None] | None = None, settings: ProverSettings | None = None,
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
    budget
        Seconds for the whole proof; what is not decided then is undecided.
    workers, dask_scheduler
        Where the pieces run (`ppc_verify.falsification._executors.open_executor`).
    max_pieces
        How many pieces a box may be split into at most.
    progress
        Called after every generation of pieces.

    Returns
    -------
    ProofResult
        ``proven``, ``refuted`` or ``undecided``, never a guess (docs/proof.md).
    """
    from ..falsification import design_payload, open_executor

    started = time.monotonic()
    horizon_q = _exact(design.simulation.horizon if horizon is None else horizon, "horizon")
    if horizon_q <= 0:
        raise InputError("the horizon must be positive")
    if design.gains.phi is None:
        raise InputError("gains.phi is required to prove protocol (u1)", path="gains.phi")
    lower, upper, described = initial_box(design, radius, box)
    settings = settings or ProverSettings()
    deadline = time.time() + float(budget)
    payload = design_payload(design)
    unit = functools.partial(prove_unit, payload)
    final: list[PieceOutcome] = []
    queue = [(lower, upper, 0)]
    with open_executor(workers, dask_scheduler) as (executor, engine):
        while queue:
            futures = [executor.submit(unit, [str(q) for q in lo], [str(q) for q in hi], str(horizon_q), deadline,
                                       depth, settings) for lo, hi, depth in queue]
            outcomes = [f.result() for f in futures]
            queue = []
            room = max_pieces - len(final) - len(outcomes)
            for piece in outcomes:
                splittable = (piece.status == "undecided" and (piece.where or {}).get("why") != "budget"
                              and any(lo != hi for lo, hi in zip(piece.lower, piece.upper, strict=True)))
                if splittable and room >= 1 and time.time() < deadline:
                    queue.extend(_split(piece))
                    room -= 1
                else:
                    final.append(piece)
            if progress is not None:
                share = {s: sum(p.share for p in final if p.status == s) for s in ("proven", "refuted", "undecided")}
                progress(ProofProgress(len(final), len(queue), share["proven"], share["refuted"], share["undecided"]))
    final.sort(key=lambda p: (p.lower, p.upper))
    return _assemble(design, horizon_q, described, final, time.monotonic() - started, engine)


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
                       control_summary(design, horizon, pieces))
