"""``check``: the exact verdict of Theorem 1 on one design (SPEC §1, §4). Never prints."""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from ._conditions import POSITIVE_GAINS, evaluate_conditions
from ._design import Design, load_design
from ._errors import InputError, Problem
from ._jsonload import MAX_FILE_BYTES
from ._numbers import finite_float, format_exact
from ._performance import distinct_functions, edge_function_codes
from ._report import (
    AlphaReport,
    AssumptionA2,
    AssumptionA3,
    Assumptions,
    CheckReport,
    ConditionReport,
    ErrorReport,
    SimulationReport,
)
from ._topology import SwitchingSignal, joint_connectivity, signal_of

if TYPE_CHECKING:
    from ._alpha import AlphaBar

__all__ = [
    "check",
    "check_file",
    "check_files",
    "design_alpha_bars",
    "failure_items",
    "failures_of",
    "missing_gains",
]


DESIGN_BUDGET_FACTOR = 2.0
"""ᾱ of all of a design's performance functions together gets this many times ``--budget``."""
MIN_FUNCTION_BUDGET = 0.5
"""Seconds every performance function gets even when the design's budget is spent."""


def missing_gains(design: Design) -> list[str]:
    """Required gains the design leaves out."""
    given = design.gains.given()
    return [name for name in POSITIVE_GAINS if name not in given]


def design_alpha_bars(design: Design, *, budget_seconds: float = 10.0) -> dict[str, AlphaBar]:
    """ᾱ_y and ᾱ_z of a design: the max over the distinct performance functions of its edges."""
    import time

    from ._alpha import alpha_bar, combine_max

    # one budget for the whole design (however many performance functions it has), shared in turn
    ends = time.monotonic() + DESIGN_BUDGET_FACTOR * budget_seconds
    result: dict[str, AlphaBar] = {}
    for which in ("y", "z"):
        bars = []
        for func in distinct_functions(design, which):
            share = min(budget_seconds, max(ends - time.monotonic(), MIN_FUNCTION_BUDGET))
            try:
                bars.append(alpha_bar(func.spec, budget_seconds=share))
            except InputError as exc:
                # re-anchor the parser's message at the function's own JSON path
                raise InputError(
                    [Problem(p.path if p.path.startswith("performance") else f"{func.path}.expr", p.message)
                     for p in exc.problems]
                ) from None
        result[which] = combine_max(bars) if len(bars) > 1 else bars[0]
    return result


def _alpha_report(bar: AlphaBar, claimed: Fraction | None, functions: int) -> AlphaReport:
    claim_ok: bool | None = None
    if claimed is not None:
        if bar.problem is not None or bar.upper_bound is None:
            claim_ok = False
        elif bar.upper_bound <= claimed:
            claim_ok = True
        else:
            sign = bar.compare(claimed)
            claim_ok = sign is not None and sign <= 0
    data = bar.to_json()
    return AlphaReport(
        sup=data["sup"], value=data["value"], upper_bound=data["upper_bound"],
        method=data["method"], tail_proven=data["tail_proven"], argmax=data["argmax"],
        problem=data["problem"], claimed=None if claimed is None else format_exact(claimed),
        claim_ok=claim_ok, functions=functions,
    )


def assumption3_initial(design: Design, signal: SwitchingSignal | None = None) -> AssumptionA3:
    """Assumption 3 at t = 0: every edge of the first graph starts inside both funnels (decided
    exactly, in O(N + M); see docs/theory.md, 'Assumption 3 at t = 0')."""
    from ._assumption3 import assumption3_at_zero

    state = design.initial_values()
    if state is None:
        return AssumptionA3(
            holds=None, edge=None,
            reason="no initial_state: validation samples random initial states inside the funnels",
        )
    first = (signal or signal_of(design)).cycle[0].graph
    edges = design.graph_edges(first)
    worst: dict[str, float] = {"y": 0.0, "z": 0.0}
    for which in ("y", "z"):
        funcs, codes = edge_function_codes(design, which, edges)
        values, exact = (state.x, state.exact_x) if which == "y" else (state.v, state.exact_v)
        decision = assumption3_at_zero(edges, values, exact, state.rounded, funcs, codes)
        ratios = decision.ratio
        worst[which] = float(ratios.max(initial=0.0))
        failing = np.flatnonzero((decision.inside != 1).any(axis=1))
        bad_rho = decision.rho_bad
        if bad_rho is not None and (len(failing) == 0 or bad_rho <= failing[0]):
            i, j = (int(a) for a in edges[bad_rho])
            why = f"rho_{which}(0) of edge [{i}, {j}] is not a positive real number"
            return _a3_failed(worst, [i, j], which, why)
        if len(failing):
            row = int(failing[0])
            k = int(np.flatnonzero(decision.inside[row] != 1)[0])
            i, j = (int(a) for a in edges[row])
            symbol = "ŷ" if which == "y" else "ẑ"
            ratio = float(ratios[row, k])
            shown = f"{ratio:.6g}" if math.isfinite(ratio) else "a huge value"
            why = (
                f"|{symbol}| = {shown} ≥ 1 on edge [{i}, {j}] of {first} at t = 0"
                if decision.inside[row, k] == 0
                else f"could not decide whether edge [{i}, {j}] starts inside its {which} funnel"
            )
            return _a3_failed(worst, [i, j], which, why)
    return AssumptionA3(holds=True, max_abs_yhat=finite_float(worst["y"]) or 0.0,
                        max_abs_zhat=finite_float(worst["z"]) or 0.0, edge=None)


def _a3_failed(worst: dict[str, float], edge: list[int], which: str, why: str) -> AssumptionA3:
    return AssumptionA3(
        holds=False, max_abs_yhat=finite_float(worst["y"]), max_abs_zhat=finite_float(worst["z"]),
        edge=edge, which=which, reason=why,  # type: ignore[arg-type]
    )


def check(
    design: Design,
    *,
    simulate: bool = True,
    file: str | None = None,
    budget_seconds: float = 10.0,
) -> CheckReport:
    """The exact verdict of Theorem 1 on ``design`` (SPEC §1): ᾱ, C0–C5, A2, A3 at t = 0.

    Raises :class:`InputError` when the design cannot be checked (missing gains, a refused
    expression); every failing property is a result in the report instead.
    """
    missing = missing_gains(design)
    if missing:
        raise InputError(
            [
                Problem(f"gains.{name}", "required by check (ppc-verify synthesize can fill it)")
                for name in missing
            ]
        )
    bars = design_alpha_bars(design, budget_seconds=budget_seconds)
    claims = design.alpha_bar
    alpha_reports = {
        which: _alpha_report(
            bars[which],
            getattr(claims, which) if claims is not None else None,
            len(distinct_functions(design, which)),
        )
        for which in ("y", "z")
    }
    gains = design.gains.given()
    conditions = [
        ConditionReport(
            id=c.id, text=c.text, slack=c.slack, slack_value=c.slack_value, holds=c.holds,
            exact=c.exact, message=c.message, suggestion=c.suggestion,
        )
        for c in evaluate_conditions(gains, bars["y"], bars["z"])
    ]
    signal = signal_of(design)
    a2 = joint_connectivity(design, signal)
    a2_report = AssumptionA2(
        holds=a2.holds,
        nu=None if a2.nu is None else format_exact(a2.nu),
        nu_shortest=None if a2.nu_shortest is None else format_exact(a2.nu_shortest),
        dwell_time=None if a2.dwell_time is None else format_exact(a2.dwell_time),
        periodic=signal.periodic,
        reason=a2.reason,
    )
    a3 = assumption3_initial(design, signal)
    simulation = validation_report(design) if simulate else SimulationReport(
        status="skipped", message="--no-simulate"
    )
    report = CheckReport(
        file=file, name=design.name, verdict="pass", alpha_bar=alpha_reports,  # type: ignore[arg-type]
        conditions=conditions, assumptions=Assumptions(A2=a2_report, A3_initial=a3),
        simulation=simulation,
    )
    report.failures = failures_of(report)
    report.verdict = "fail" if report.failures else "pass"
    return report


def validation_report(design: Design) -> SimulationReport:
    """Run the validation simulation (SPEC §3: the design's ``initial_state``, else seeded random
    initial states inside the funnels) and summarize it for the report."""
    from ._simulation import validate

    try:
        outcome = validate(design)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - an integrator failure is an outcome, never a traceback
        return SimulationReport(status="error", message=f"simulation failed: {type(exc).__name__}: {exc}")
    return SimulationReport(**outcome.to_json())


def failure_items(report: CheckReport) -> list[tuple[str, str]]:
    """``(id, line)`` for each failed item of a report, in a fixed order; the ids are short
    (``C2``, ``A2``, ``A3``, ``alpha_bar.y``, ``rho_z``, ``simulation``)."""
    items: list[tuple[str, str]] = []
    for which, bar in (report.alpha_bar or {}).items():
        if bar.problem:
            items.append((f"rho_{which}", f"rho_{which}: {bar.problem}"))
        if bar.claim_ok is False:
            items.append((
                f"alpha_bar.{which}",
                f"alpha_bar.{which}: claimed {bar.claimed} is below the supremum {bar.sup or bar.upper_bound}"
                if bar.problem is None
                else f"alpha_bar.{which}: claimed {bar.claimed} cannot be confirmed ({bar.problem})",
            ))
    for c in report.conditions:
        if not c.holds:
            detail = f"slack {c.slack}" if c.slack is not None else (c.message or "")
            items.append((c.id, f"{c.id} fails: {c.text} ({detail})"))
    if report.assumptions is not None:
        if not report.assumptions.A2.holds:
            items.append(("A2", f"A2 fails: {report.assumptions.A2.reason}"))
        if report.assumptions.A3_initial.holds is False:
            items.append(("A3", f"A3 fails: {report.assumptions.A3_initial.reason}"))
    sim = report.simulation
    if sim.status not in ("ok", "skipped"):
        items.append(("simulation", f"simulation: {sim.status}" + (f" ({sim.message})" if sim.message else "")))
    return items


def failures_of(report: CheckReport) -> list[str]:
    """One line for each failed item of a report, in a fixed order."""
    return [line for _, line in failure_items(report)]


def error_report(file: str | None, error: InputError, name: str = "") -> CheckReport:
    """The report of a design that could not be checked (verdict ``error``, exit code 2)."""
    return CheckReport(
        file=file, name=name, verdict="error",
        errors=[ErrorReport(path=p.path, message=p.message) for p in error.problems],
        failures=[str(p) for p in error.problems],
    )


def check_file(
    path: str | Path,
    *,
    simulate: bool = True,
    budget_seconds: float = 10.0,
    max_file_bytes: int = MAX_FILE_BYTES,
) -> CheckReport:
    """Load and check one file; invalid input becomes a report with verdict ``error``."""
    name = ""
    try:
        design = load_design(path, max_bytes=max_file_bytes)
        name = design.name
        return check(design, simulate=simulate, file=str(path), budget_seconds=budget_seconds)
    except InputError as exc:
        return error_report(str(path), exc, name)


def _check_one(path: str, simulate: bool, budget_seconds: float, max_file_bytes: int) -> CheckReport:
    return check_file(path, simulate=simulate, budget_seconds=budget_seconds, max_file_bytes=max_file_bytes)


def check_files(
    arguments: list[str],
    *,
    simulate: bool = True,
    budget_seconds: float = 10.0,
    jobs: int = 1,
    max_file_bytes: int = MAX_FILE_BYTES,
) -> list[CheckReport]:
    """Check files, directories and globs in input order (in parallel with ``jobs > 1``).

    An argument that matches no file becomes a report with verdict ``error``.
    """
    from functools import partial

    from ._inputs import expand_inputs

    items = expand_inputs(arguments)
    files = [path for path, matched in items if matched]
    work = partial(
        _check_one, simulate=simulate, budget_seconds=budget_seconds, max_file_bytes=max_file_bytes
    )
    if jobs > 1 and len(files) > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=min(jobs, len(files))) as pool:
            done = iter(list(pool.map(work, files)))
    else:
        done = iter([work(f) for f in files])
    return [
        next(done) if matched else error_report(path, InputError(f"no design file matches {path!r}"))
        for path, matched in items
    ]


Verdict = Literal["pass", "fail", "error"]
