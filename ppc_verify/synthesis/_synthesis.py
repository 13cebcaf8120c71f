"""Gain synthesis (see docs/synthesis.md): a geometric program, solved by Clarabel, certified exactly.

With ``d = h3 − h2`` each condition of Theorem 1 is a posynomial ``P_k < 1`` in the positive
variables ``(h1, d, h4, h5, h6, a2, a4, φ)``::

    C1  d²/(4 h1 h4)          C2  2 ᾱ_y h5/d         C3  ᾱ_z h6/(h4 φ)
    C4  a2 d/(2 h6) + a4/φ    C5  h4/h5

(C2/C3 vanish when ᾱ ≤ 0). The margin of a set of gains is ``min_k 1/P_k``: every condition
holds iff it is > 1. The solver's point is only a candidate: it is rounded to short rationals and
re-verified with :func:`evaluate_conditions`, the code ``check`` uses. cvxpy is imported lazily.

The stages live in sibling modules: reading the options (``_options``), the setup (``_setup``),
the programs (``_program``), solving (``_solver``), exact rounding (``_rounding``), explanations
(``_explain``), the objectives (``_objectives``) and the result (``_result``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from .._numbers import format_exact
from ..design import Design, Outcome
from ._explain import alpha_conflicts, exact_conflicts
from ._objective import SynthesisObjective
from ._objective import objective as objective_named
from ._objectives import Finish
from ._options import check_range, normalise_bounds, normalise_box, normalise_fixed, normalise_margin
from ._result import Certificate
from ._rounding import VerifiedGains, already_passing, exact_margin, gains_from, objective_of, verify
from ._setup import DEFAULT_BOUNDS, Setup, setup
from ._solver import Run

if TYPE_CHECKING:
    from ..theorem import Bound

__all__ = ["BALANCED_BOX", "synthesize"]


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
    """Certified gains only, no simulation (``pv.synthesize_validated`` also validates by simulation).

    Gains satisfying Theorem 1 for ``design``, certified exactly (see docs/synthesis.md); the
    closed loop is not simulated and no other candidate is tried: for gains that also pass the
    validation simulation ``check`` runs, and for ``--funnel-rates``, use
    :func:`ppc_verify.synthesize_validated` (what ``ppc-verify synthesize`` calls).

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

    Returns
    -------
    Certificate
        The gains, their exact margin and conditions, and how they were found. Infeasible
        constraints are a result (``outcome == "infeasible"`` with ``conflicts``), not an error.

    Raises
    ------
    InputError
        On malformed arguments (an unknown objective or gain name, a bound that is not a number).
    """
    started = time.perf_counter()
    obj = objective_named(objective)
    m = normalise_margin(margin)
    user_fixed, user_bounds = normalise_fixed(fixed), normalise_bounds(bounds)
    bars: dict[str, Bound] = dict(alpha) if alpha is not None else _design_bars(design)
    used = {w: bars[w].upper_bound if bars[w].problem is None else None for w in ("y", "z")}
    req = _Request(
        design=design, fixed=user_fixed, bounds=user_bounds,
        objective=obj.runs_as, margin=m,
        ay=used["y"] if used["y"] is not None else Fraction(0),
        az=used["z"] if used["z"] is not None else Fraction(0),
        options=dict(solver_options or {}), bars=bars, used=used, problems=alpha_conflicts(bars),
        started=started,
    )
    check_range({"alpha_bar.y": req.ay, "alpha_bar.z": req.az, **{f"gains.{n}": v for n, v in req.fixed.items()},
                 **{f"bounds.{n}": e for n, (lo, hi) in req.bounds.items() for e in (lo, hi) if e is not None},
                 **{f"gains.{n}": v for n, v in design.gains.given().items()}})
    return replace(_widening(req, default_boxes(obj, normalise_box(box))), objective=obj.name)


@dataclass(frozen=True)
class _Request:
    """What one call of :func:`synthesize` asks, read and checked (the same for every default box)."""

    design: Design
    fixed: dict[str, Fraction]
    bounds: dict[str, tuple[Fraction | None, Fraction | None]]
    objective: SynthesisObjective     # balanced runs as max-margin (its box is the first default box)
    margin: Fraction | None
    ay: Fraction                      # the ᾱ bounds used (certified ≥ the suprema; 0 when unknown)
    az: Fraction
    options: dict[str, Any]
    bars: dict[str, Bound]
    used: dict[str, Fraction | None]
    problems: list[str]               # why Theorem 1 cannot be applied (ᾱ unknown), if it cannot
    started: float


def _widening(req: _Request, ladder: list[tuple[Fraction, Fraction]]) -> Certificate:
    """Synthesis in the first default box, then in wider ones while nothing fits inside."""
    cert = _synthesize(req, ladder[0])
    # the conditions hold for every finite ᾱ, but a large ᾱ may need gains beyond the first box
    for wider in ladder[1:]:
        if cert.outcome == "certified" or (cert.outcome == "infeasible" and not cert.limited_by_default_bounds):
            break
        low, high = (format_exact(q) for q in wider)
        retry = _synthesize(req, wider)
        if retry.outcome == "certified":
            first = "[" + ", ".join(format_exact(q) for q in ladder[0]) + "]"
            note = (f"nothing satisfies the conditions within the default bounds {first}; the free "
                    f"gains without bounds of their own were allowed [{low}, {high}]")
            return replace(retry, notes=(note, *retry.notes), solve_time_s=retry.solve_time_s + cert.solve_time_s)
        cert = replace(retry, notes=(*retry.notes, f"also {retry.outcome} with default bounds [{low}, {high}]"),
                       solve_time_s=retry.solve_time_s + cert.solve_time_s)
    return cert


BALANCED_BOX = (Fraction(1, 3), Fraction(3))
"""The default box of ``balanced``: centred (in log scale) on 1, the centre of :data:`DEFAULT_BOUNDS`."""
_WIDER_BOUNDS = ((Fraction(1, 10**6), Fraction(10**6)), (Fraction(1, 10**9), Fraction(10**9)))
"""Tried in turn when nothing satisfies the conditions within the default bounds (large ᾱ)."""
_BALANCED_LADDER = ((Fraction(1, 10), Fraction(10)), (Fraction(1, 100), Fraction(100)), DEFAULT_BOUNDS)


def default_boxes(obj: SynthesisObjective, box: tuple[Fraction, Fraction] | None) -> list[tuple[Fraction, Fraction]]:
    """The default boxes tried in turn while nothing satisfies the conditions inside them."""
    if not obj.own_box:
        first = box or DEFAULT_BOUNDS
        return [first, *(b for b in _WIDER_BOUNDS if b[0] < first[0] and b[1] > first[1])]
    first = box or BALANCED_BOX
    rest = [b for b in (*_BALANCED_LADDER, *_WIDER_BOUNDS) if b[0] < first[0] and b[1] > first[1]]
    return [first, *rest]


def _synthesize(req: _Request, defaults: tuple[Fraction, Fraction]) -> Certificate:
    """One synthesis with ``defaults`` as the bounds of the free gains that have none of their own."""
    s = setup(req.design, req.fixed, req.bounds, req.objective, req.margin, req.ay, req.az, defaults)
    run = Run(s, req.options)
    finish = _finisher(req, s, run)
    if req.problems:
        return finish("infeasible", None, "none", "Theorem 1 cannot be applied", req.problems)
    conflicts = exact_conflicts(s, req.bars)
    if conflicts:
        if not req.objective.starts_from_design and set(req.design.gains.given()) - set(req.fixed):
            s.notes.append("gains given in the design count as fixed: objective 'repair' changes them "
                           "(or remove them from the design)")
        return finish("infeasible", None, "none", "the fixed gains and bounds exclude every solution",
                      conflicts)
    if req.objective.starts_from_design:
        unchanged = already_passing(req.design, s, req.bars)
        if unchanged is not None:
            return finish("certified", unchanged, "unchanged", "the design already satisfies every condition",
                          status="not-solved")
    if not s.free:
        return _every_gain_fixed(s, req.bars, finish)
    return req.objective.run(run, req.bars, finish)


def _finisher(req: _Request, s: Setup, run: Run) -> Finish:
    """The function that turns an outcome of this synthesis into its :class:`Certificate`."""
    def finish(outcome: Outcome, cand: VerifiedGains | None, method: str, message: str,
               conflicts: list[str] | None = None, relax: dict[str, float] | None = None,
               status: str | None = None, solver_value: float | None = None) -> Certificate:
        value: Fraction | None = None
        if cand is not None:
            value = objective_of(s, cand)
        return Certificate(
            outcome=outcome, objective=req.objective.name, gains=dict(cand.gains) if cand else {},
            objective_value=value, margin=cand.margin if cand else None,
            solver=run.solver, status=status or (run.statuses[0] if run.statuses else "not-solved"),
            solve_time_s=run.seconds, total_time_s=time.perf_counter() - req.started,
            method=method,  # type: ignore[arg-type]
            conditions=tuple(cand.results) if cand else (), fixed=dict(s.fixed),
            bounds=dict(s.user_bounds), alpha_bar=req.used, conflicts=tuple(conflicts or ()),
            relaxations=dict(relax or {}), notes=tuple(s.notes + run.notes), message=message,
            solver_value=solver_value, limited_by_default_bounds=run.default_limited,
        )
    return finish


def _every_gain_fixed(s: Setup, bars: dict[str, Bound], finish: Finish) -> Certificate:
    """Nothing to solve: the fixed gains pass (with the margin asked for) or they do not."""
    gains = gains_from({}, s)
    assert gains is not None
    results, ok = verify(gains, bars)
    cand = VerifiedGains(gains, results, exact_margin(gains, s), None)
    if ok and cand.margin >= s.margin:
        return finish("certified", cand, "unchanged", "every gain is fixed; they satisfy every condition",
                      status="not-solved")
    return finish("infeasible", None, "none", "every gain is fixed", [
        f"{r.id} fails with every gain fixed ({r.text}; slack {r.slack})" for r in results if not r.holds
    ] or [f"every gain is fixed; the margin {float(cand.margin):.6g} is below {float(s.margin):.6g}"])


def _design_bars(design: Design) -> dict[str, Bound]:
    from ..theorem import design_alpha_bars

    return dict(design_alpha_bars(design))
