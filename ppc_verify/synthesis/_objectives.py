"""Running the objectives: max-margin, and min-phi/repair (optimise subject to a margin).

Each returns a :class:`~._result.Certificate` through ``finish``: certified gains (rounded and
verified exactly), an infeasibility with an exact proof, or a failure that says what was tried
(see docs/synthesis.md, 'Honest solving').
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import TYPE_CHECKING

from ._explain import active_bounds, explain, proof_alpha
from ._posynomials import prove_infeasible
from ._program import gp_data, max_margin_problem, moving_anchor, repair_data, repair_problem
from ._result import Certificate
from ._rounding import VerifiedGains, certify, objective_of, witness
from ._setup import Setup
from ._solver import Run, Solve

if TYPE_CHECKING:
    from ..theorem import Bound

__all__ = ["Finish", "run_max_margin", "run_target", "solve_repair"]


_HEADROOMS = (Fraction(1, 1000), Fraction(1, 100))
"""min-phi/repair solve with margin × (1 + headroom) so that short rounded gains keep the margin."""


_TRIED = ("rounding to 3 to 17 significant digits, exact coordinate ascent of the margin from the rounded "
          "point, a second solve with tolerances 1e-12, and an exact proof of infeasibility (the infimum of "
          "each condition over the bounds, a Farkas certificate)")


Finish = Callable[..., Certificate]
"""Turns an outcome into the synthesis' :class:`Certificate`: ``finish(outcome, gains, method, message,
conflicts=None, relax=None, status=None, solver_value=None)``."""


def _fallback(run: Run, bars: dict[str, Bound], finish: Finish, why: str) -> Certificate:
    """The solver gave nothing usable: the constructive witness, if it fits, else a failure."""
    cand = witness(run.setup, bars)
    if cand is not None and cand.margin >= run.setup.margin:
        run.note(f"{why}; the constructive witness is used (a certificate, not an optimum)")
        return finish("certified", cand, "witness", "the constructive witness (not optimal)")
    return finish("failed", None, "none", f"{why}; no certificate (the constructive witness does not fit "
                  "the fixed gains and bounds)")


def _why(result: Solve) -> str:
    text = f"the solver returned status {result.status}"
    return text + (f" ({result.error})" if result.error else "")


def run_max_margin(run: Run, bars: dict[str, Bound], finish: Finish) -> Certificate:
    """max-margin: the largest margin within the bounds, rounded to short gains that keep most of it."""
    s = run.setup
    result = run.solve("max-margin", max_margin_problem(s), gp_data(s))
    status = result.status
    required = s.margin if s.margin_given else Fraction(1)
    if result.values is None or result.value is None:
        if status in ("infeasible", "infeasible_inaccurate"):
            return _no_solution(run, bars, finish, required, f"the solver reports status {status}", status)
        return _fallback(run, bars, finish, _why(result))
    best = result.value
    if status != "optimal":
        # an inaccurate or interrupted solve proves nothing: use its point only if it verifies
        cand = certify(result.values, s, bars, [required])
        if cand is None:
            return _fallback(run, bars, finish, _why(result) + " and its point does not verify")
        run.note(f"solver status {status}: the point was verified exactly, but may not be optimal")
        return finish("certified", cand, "solver", f"margin {float(cand.margin):.6g} "
                      f"(solver status {status})", status=status, solver_value=best)
    # prefer short gains that keep 99.5 % of the optimum; else any that reach the required margin
    floors = [max(required, Fraction(best * 0.995).limit_denominator(10**6)), required]
    cand = certify(result.values, s, bars, floors) if best >= float(required) * (1 - 1e-6) else None
    if cand is None and best >= float(required) * (1 - 1e-6):
        cand = _tighter(run, bars, required)
    if cand is None:
        if best >= float(required) * (1 - 1e-6):
            why = f"rounding the solver's point (margin {best:.9g}) never verified exactly"
        else:
            why = f"the largest margin the solver finds is {best:.9g} < " + (
                "1" if required == 1 else f"the requested {float(required):.6g}")
        return _no_solution(run, bars, finish, required, why, status)
    for text in active_bounds(result.values, s):
        run.note(f"at the optimum, {text}")
    return finish("certified", cand, "solver",
                  f"margin {float(cand.margin):.6g} (solver optimum {best:.6g})", status=status,
                  solver_value=best)


def _tighter(run: Run, bars: dict[str, Bound], required: Fraction) -> VerifiedGains | None:
    """A second max-margin solve with tolerances 1e-12, its point rounded and polished exactly."""
    s = run.setup
    result = run.solve("max-margin", max_margin_problem(s), gp_data(s), tighter=True)
    if result.values is None:
        return None
    cand = certify(result.values, s, bars, [required])
    if cand is not None:
        run.note("found by a second solve with tolerances 1e-12 (the first point did not verify)")
    return cand


def _no_solution(run: Run, bars: dict[str, Bound], finish: Finish, m: Fraction, why: str,
                 status: str) -> Certificate:
    """No verified gains: "infeasible" only with an exact proof, else "no certificate found"."""
    s = run.setup
    conflicts, relax = explain(run, m)
    alphas = proof_alpha(bars, s)
    proof = None if alphas is None else prove_infeasible(s.const, alphas[0], alphas[1], s.box, max(m, Fraction(1)))
    if proof is not None:
        head = "no gains satisfy the conditions" if m <= 1 else f"no gains reach margin {float(m):.6g}"
        lead = [] if why.startswith("rounding") else [f"{why}."]
        return finish("infeasible", None, "none", head, [*lead, *conflicts, f"proof: {proof}"], relax, status)
    cand = witness(s, bars)
    if cand is not None and cand.margin >= m:
        run.note(f"{why}; the constructive witness is used (a certificate, not an optimum)")
        return finish("certified", cand, "witness", "the constructive witness (not optimal)")
    run.note(f"tried: {_TRIED}")
    diagnosis = [f"numerically (not a proof): {text}" for text in conflicts]
    return finish("failed", None, "none", f"no certificate found ({why}); infeasibility is not proven",
                  [f"{why}; no exact proof of infeasibility was found.", *diagnosis], relax, status)


def run_target(run: Run, bars: dict[str, Bound], finish: Finish) -> Certificate:
    """min-phi and repair: optimise subject to margin >= m.

    The GP is solved with the margin raised by a small headroom so that the rounded, readable
    gains still reach ``m``; if the headroom makes it infeasible, it is solved at ``m`` itself.
    """
    s = run.setup
    m = s.margin
    attempts = [(_HEADROOMS[0], [m]), (Fraction(0), [m, Fraction(1)])]
    result: Solve | None = None
    while attempts:
        headroom, floors = attempts.pop(0)
        solve_margin = m * (1 + headroom)
        result = _solve_target(run, solve_margin)
        if result.values is None:
            if result.status in ("infeasible", "infeasible_inaccurate") and headroom:
                continue          # maybe only the headroom is too much: try without it
            break
        cand = certify(result.values, s, bars, floors, _near_optimum(s, result))
        if cand is None:
            if headroom == _HEADROOMS[0]:
                attempts = [(_HEADROOMS[1], [m]), *attempts]   # pull further into the interior
            continue
        for text in active_bounds(result.values, s):
            run.note(f"at the optimum, {text}")
        for text in s.objective.solved_notes(s, result.values):
            run.note(text)
        if result.status != "optimal":
            run.note(f"solver status {result.status}: the point was verified exactly, but may not be optimal")
        if headroom:
            run.note(f"solved with margin {float(solve_margin):.6g} so that the rounded gains keep "
                     f"{float(m):.6g}")
        if cand.margin < m:
            run.note(f"after rounding the margin is {float(cand.margin):.9g}, just below the requested "
                     f"{float(m):.6g}; every condition holds exactly")
        label = s.objective.value_label
        value = float(objective_of(s, cand))
        summary = f"{label} {value:.6g}, margin {float(cand.margin):.6g}"
        return finish("certified", cand, "solver", summary, status=result.status, solver_value=result.value)
    assert result is not None
    last = result
    if last.status in ("infeasible", "infeasible_inaccurate"):
        best = run.solve("max-margin", max_margin_problem(s), gp_data(s))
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


def _near_optimum(s: Setup, result: Solve) -> Callable[[dict[str, Fraction]], bool] | None:
    """Whether rounded gains keep the objective within 0.1 % of the solver's optimum."""
    if result.value is None:
        return None
    limit = Fraction(result.value) * Fraction(1001, 1000)
    return s.objective.near_optimum(s, limit)


def _solve_target(run: Run, m: Fraction) -> Solve:
    return run.setup.objective.solve_target(run, m)


def solve_repair(run: Run, m: Fraction) -> Solve:
    """repair's program at margin ``m``, its weight re-centred (see :func:`~._program.repair_problem`)."""
    s = run.setup
    forced = Fraction(1)
    if s.h23.mode in ("h2", "h3"):
        anchor = "h2" if s.h23.mode == "h2" else "h3"
        g0, g = s.start.get(anchor), getattr(s.h23, anchor)
        if g0 is not None and g0 > 0 and g is not None and g != g0:
            forced = max(g / g0, g0 / g)      # the anchor had to be moved into its bounds
    moving = moving_anchor(s)
    w = _initial_weight(s, moving)
    last: Solve | None = None
    for _ in range(4):
        result = run.solve("repair", repair_problem(s, w), repair_data(s, m, w, forced), (moving, w))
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


def _initial_weight(s: Setup, moving: str | None) -> float:
    if moving == "h3":
        h2, h3 = float(s.h23.h2), float(s.start["h3"])  # type: ignore[arg-type]
        return h2 / h3 if h3 > h2 else 0.5
    if moving == "h2":
        h2, h3 = float(s.start["h2"]), float(s.h23.h3)  # type: ignore[arg-type]
        return h2 / h3 if h3 > h2 else 0.5
    return 0.5


def _weight(s: Setup, moving: str, d: float) -> float:
    """The weight that makes the monomial lower bound exact at the current point."""
    if moving == "h3":
        u = float(s.h23.h2)  # type: ignore[arg-type]
    else:
        g0 = float(s.start["h2"])
        h2 = float(s.h23.h3) - d  # type: ignore[arg-type]
        u = g0 * max(h2 / g0, g0 / h2) if h2 > 0 else g0
    return min(max(u / (u + d), 1e-9), 1 - 1e-9)
