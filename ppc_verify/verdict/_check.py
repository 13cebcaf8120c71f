"""``check``: the exact verdict of Theorem 1 on one design (docs/theory.md, docs/report-format.md), and
the options of a check run (`CheckOptions`, carried from the caller to the worker processes). Never prints."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

from .._budget import SYMBOLIC_BUDGET_SECONDS
from .._check_report import (
    AlphaReport,
    AssumptionA2,
    Assumptions,
    Assurance,
    CheckReport,
    CompatibilityReport,
    CounterexampleReport,
    ErrorReport,
    Failure,
    FalsificationReport,
    SimulationReport,
)
from .._errors import InputError, Problem
from .._limits import MAX_FILE_BYTES
from .._numbers import format_exact
from ..design import (
    REQUIRED_GAINS,
    Design,
    SwitchingSignal,
    declared_name,
    design_from_data,
    distinct_functions,
    reached_graphs,
    read_design_file,
    signal_of,
)
from ..theorem import (
    THEOREM_1,
    ConditionSet,
    assumption3_initial,
    design_alpha_bars,
    joint_connectivity,
    transformation_reports,
    unused_graphs,
)
from ._proof import PROVEN, default_prover, proof_covers, proof_horizon, run_prover

if TYPE_CHECKING:
    from ..bounds import AlphaBar
    from ..theorem import Construction
    from ._proof import Prover

__all__ = [
    "CheckOptions",
    "check",
    "check_file",
    "check_files",
    "compatibility_warnings",
    "demonstrated",
    "failure_items",
    "failure_records",
    "failures_of",
    "missing_gains",
]


NOT_CHECKED = "not checked: a performance function Theorem 1 cannot use"
"""Reason of F1 when ᾱ found a performance function unusable (the design fails on that)."""
F1_UNPROVEN_RULE = "F1-UNPROVEN"
"""The rule of F1 failing after t = 0 or undecided with no proof covering its window (fail closed)."""
PROOF_RULE = "PROOF"
"""The rule of ``check --prove`` without a proof: refuted, undecided or no prover."""
ASSURANCE_PROVEN: Assurance = "proven"
ASSURANCE_CONDITIONS: Assurance = "conditions-and-simulation"


@dataclass(frozen=True)
class CheckOptions:
    """The settings of a check run; the defaults are those of ``ppc-verify check``."""

    simulate: bool = True
    """Run the validation simulation (``--no-simulate`` turns it off)."""
    budget_seconds: float = SYMBOLIC_BUDGET_SECONDS
    """Time for the bounds of one performance function (``--budget``)."""
    strict: bool = False
    """Warnings (F1 failing or undecided) fail the design (``--strict``)."""
    allow_f1_warning: bool = False
    """F1 failing after t = 0 or undecided is a warning again (``--allow-f1-warning``); by default
    it fails the design unless a proof covers F1's window (fail closed)."""
    prove: bool = False
    """Ask the prover for a proof of the initial state over F1's window (``--prove``); the report
    carries its block, and no proof fails the design."""
    prover: Prover | None = None
    """The prover ``prove`` asks (a picklable callable with ``jobs > 1``); ``None``:
    ``ppc_verify.proof``'s, when that subpackage exists (``verdict._proof.default_prover``)."""
    falsify_seconds: float | None = None
    """Also search that long for a counterexample (``--falsify``)."""
    max_file_bytes: int = MAX_FILE_BYTES
    """Largest design file read (``--max-file-bytes``)."""
    jobs: int = 1
    """Designs checked in parallel (``--jobs``)."""


def missing_gains(design: Design) -> list[str]:
    """Required gains the design leaves out."""
    given = design.gains.given()
    return [name for name in REQUIRED_GAINS if name not in given]


def _alpha_report(bar: AlphaBar, claimed: Fraction | None, functions: int) -> AlphaReport:
    claim_ok: bool | None = None
    undecided = False
    if claimed is not None:
        if bar.problem is not None or bar.upper_bound is None:
            claim_ok = False
        elif bar.upper_bound <= claimed:
            claim_ok = True
        else:
            sign = bar.compare(claimed)
            # an undecided comparison fails (conservative) and says so
            undecided = sign is None
            claim_ok = sign is not None and sign <= 0
    return AlphaReport(
        **bar.to_json(), claimed=None if claimed is None else format_exact(claimed),
        claim_ok=claim_ok, claim_undecided=undecided, functions=functions,
    )


def _claim_failure(which: str, bar: AlphaReport) -> str:
    """The line for a claimed ᾱ that failed: below the sup, undecided, or unconfirmable."""
    head = f"alpha_bar.{which}: claimed {bar.claimed}"
    if bar.problem is not None:
        return f"{head} cannot be confirmed ({bar.problem})"
    if bar.claim_undecided:
        sup = bar.sup if bar.sup is not None else f"≈ {bar.value:.15g}" if bar.value is not None else "(unknown)"
        return (
            f"{head} could not be compared with the supremum {sup} (too close to decide; treated "
            f"as failing): claim a value further from the bound (any claim >= the certified upper "
            f"bound {bar.upper_bound} is decided), or retry with a larger --budget (it helps when "
            "refining the enclosure ran out of time)"
        )
    return f"{head} is below the supremum {bar.sup or bar.upper_bound}"


def check(
    design: Design,
    *,
    simulate: bool = True,
    file: str | None = None,
    budget_seconds: float = SYMBOLIC_BUDGET_SECONDS,
    strict: bool = False,
    falsify_seconds: float | None = None,
    allow_f1_warning: bool = False,
    prove: bool = False,
    prover: Prover | None = None,
) -> CheckReport:
    """The exact verdict of Theorem 1 on a design.

    Parameters
    ----------
    design
        The design, as :func:`ppc_verify.load_design` returns it.
    simulate
        Run the validation simulation.
    file
        The file name the report names.
    budget_seconds
        Time for the bounds of one performance function.
    strict
        F1 failing or undecided fails the design (otherwise it is a warning).
    falsify_seconds
        Also search that long for a counterexample (docs/falsify.md); one found fails the check.
    allow_f1_warning
        F1 failing after t = 0, or undecided, is a warning (by default it fails the design unless
        a proof covers F1's window: fail closed).
    prove
        Ask ``prover`` for a proof of the initial state over F1's window; the report carries its
        block (``proof``), and a design without a proof fails.
    prover
        The prover (:class:`ppc_verify.verdict._proof.Prover`); ``None``: ``ppc_verify.proof``'s
        when it exists, else none (``prove`` then fails closed).

    Returns
    -------
    CheckReport
        ᾱ, C0–C5, A2, A3 at t = 0 and F1 (funnel compatibility, beyond the paper; see
        docs/theory.md); a demonstrated counterexample fails the design.

    Raises
    ------
    InputError
        When the design cannot be checked (missing gains, a refused expression); every failing
        property is a result in the report instead.
    """
    options = CheckOptions(simulate=simulate, budget_seconds=budget_seconds, strict=strict,
                           falsify_seconds=falsify_seconds, allow_f1_warning=allow_f1_warning,
                           prove=prove, prover=prover)
    return check_design(design, options, file=file)


def check_design(
    design: Design, options: CheckOptions, *, file: str | None = None, theorem: ConditionSet = THEOREM_1
) -> CheckReport:
    """:func:`check` with its settings in one object; ``theorem``: the conditions decided (each
    one's report, and a failure for each that fails)."""
    simulate, budget_seconds, strict = options.simulate, options.budget_seconds, options.strict
    falsify_seconds = options.falsify_seconds
    missing = missing_gains(design)
    if missing:
        raise InputError(
            [
                Problem(f"gains.{name}", "required by check (ppc-verify synthesize can fill it)")
                for name in missing
            ]
        )
    epsilons = transformation_reports(design, budget_seconds=budget_seconds)  # refuses an inadmissible ε
    signal = signal_of(design)
    active = reached_graphs(signal)
    bars = design_alpha_bars(design, budget_seconds=budget_seconds, signal=signal)
    claims = design.alpha_bar
    alpha_reports = {
        which: _alpha_report(
            bars[which],
            getattr(claims, which) if claims is not None else None,
            len(distinct_functions(design, which, active)),
        )
        for which in ("y", "z")
    }
    gains = design.gains.given()
    conditions = theorem.evaluate(gains, bars)
    a2 = joint_connectivity(design, signal)
    a2_report = AssumptionA2(
        holds=a2.holds,
        nu=None if a2.nu is None else format_exact(a2.nu),
        nu_shortest=None if a2.nu_shortest is None else format_exact(a2.nu_shortest),
        dwell_time=None if a2.dwell_time is None else format_exact(a2.dwell_time),
        periodic=signal.periodic,
        reason=a2.reason,
        unused_graphs=unused_graphs(design, signal),
    )
    a3 = assumption3_initial(design, signal)
    unusable = next((f"rho_{w}: {b.problem}" for w, b in bars.items() if b.problem), None)
    compat = compatibility_report(
        design, signal, simulate=simulate, budget_seconds=budget_seconds, unusable=unusable
    )
    simulation = _validation(design) if simulate else SimulationReport(
        status="skipped", message="--no-simulate"
    )
    report = CheckReport(
        file=file, name=design.name, verdict="pass", alpha_bar=alpha_reports,  # type: ignore[arg-type]
        transformation=epsilons,
        conditions=conditions, assumptions=Assumptions(A2=a2_report, A3_initial=a3),
        simulation=simulation, compatibility=compat, strict=strict,
        allow_f1_warning=options.allow_f1_warning,
        falsification=None if falsify_seconds is None else falsification_report(design, falsify_seconds),
    )
    if options.prove:
        report.proof = proof_block(design, compat, options)
    report.warnings = compatibility_warnings(report) if _f1_is_a_warning(report) else []
    report.record_failures(_failures(report))
    report.verdict = "fail" if report.failures else "pass"
    report.assurance = assurance_of(report)
    return report


def _validation(design: Design) -> SimulationReport:
    from ..simulation import validation_report  # numpy and scipy: only when simulating

    return validation_report(design)


def proof_block(design: Design, compat: CompatibilityReport, options: CheckOptions) -> dict[str, object]:
    """``check --prove``: the prover's block for the design's initial state over F1's window
    (at least the simulation's horizon), or why there is none (docs/theory.md, "Levels of a PASS")."""
    prover = options.prover if options.prover is not None else default_prover()
    return run_prover(prover, design, horizon=proof_horizon(design, compat.window),
                      budget_seconds=options.budget_seconds)


def _f1_is_a_warning(report: CheckReport) -> bool:
    """F1 failing after t = 0 or undecided is a warning (not a failure): opted out of the
    fail-closed default, or a proof covers F1's window; never under ``strict``."""
    return not report.strict and (report.allow_f1_warning or proof_covers(report))


def assurance_of(report: CheckReport) -> Assurance | None:
    """The level of a PASS: ``proven`` (a proof block that says proven on [0, T] for the initial
    state) or ``conditions-and-simulation``; ``None`` unless the report passes."""
    if report.verdict != "pass":
        return None
    proven = report.proof is not None and report.proof.get("status") == PROVEN
    return ASSURANCE_PROVEN if proven else ASSURANCE_CONDITIONS


def compatibility_report(
    design: Design, signal: SwitchingSignal, *, simulate: bool, budget_seconds: float,
    unusable: str | None = None,
) -> CompatibilityReport:
    """F1 and, when it fails at t = 0 on an edge of the first graph, the counterexample.
    ``unusable``: why a performance function cannot be used (then F1 is not checked)."""
    from ..theorem import compatibility

    if unusable is not None:
        return CompatibilityReport(holds=None, reason=f"{NOT_CHECKED}: {unusable}")

    compat = compatibility(design, signal=signal, budget_seconds=budget_seconds)
    if compat.holds is False:
        from ..theorem import counterexample  # only when F1 fails

        found = counterexample(design, compat, signal)
        if found is not None:
            compat.counterexample = _simulated(*found) if simulate else _not_simulated(found[0])
    return compat


def _not_simulated(report: CounterexampleReport) -> CounterexampleReport:
    report.message = "not simulated (--no-simulate)"
    return report


def _simulated(report: CounterexampleReport, built: Construction) -> CounterexampleReport:
    """The counterexample's simulation: where the closed loop leaves its funnels (or why not)."""
    from ..simulation import SimulationStatus, status_name
    from ..simulation import simulate as run
    from ..theorem import SIMULATION_SECONDS

    try:
        result = run(built.design, horizon=built.horizon, wall_time=SIMULATION_SECONDS)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - an integrator failure is an outcome, never a traceback
        report.status = status_name(SimulationStatus.ERROR)
        report.message = f"simulation failed: {type(exc).__name__}: {exc}"
        return report
    report.status, report.t_event, report.which = status_name(result.status), result.t_event, result.which
    if result.edge is not None:
        report.edge = result.edge
    report.message = result.message
    return report


def demonstrated(report: CheckReport) -> bool:
    """Whether the report carries a counterexample that is proven or simulated to breach."""
    from ..simulation import SimulationStatus

    found = report.compatibility.counterexample if report.compatibility else None
    return found is not None and (found.status == SimulationStatus.FUNNEL_BREACH.value or found.t_bound is not None)


def _theorem_premises_hold(report: CheckReport) -> bool:
    a = report.assumptions
    return all(c.holds for c in report.conditions) and a is not None and a.A2.holds and (
        a.A3_initial.holds is not False
    )


def _counterexample_line(report: CheckReport) -> str:
    from ..simulation import SimulationStatus

    compat = report.compatibility
    assert compat is not None and compat.counterexample is not None
    found = compat.counterexample
    lead = (
        "the conditions of Theorem 1 hold, its conclusion does not"
        if _theorem_premises_hold(report) else "the design's conclusion fails as well"
    )
    when = f"leaves its {found.which} funnel at t = {found.t_event:.4g}" if (
        found.status == SimulationStatus.FUNNEL_BREACH.value and found.t_event is not None and found.which
    ) else "must leave a funnel"
    bound = f", provably before t = {found.t_bound:.4g} whatever the control" if found.t_bound else ""
    worst = ""
    if compat.worst is not None:
        at = "t -> inf" if compat.worst.t is None else f"t = {compat.worst.t:.6g}"
        worst = f"; min rho_z + d/dt rho_y = {compat.worst.margin} at {at}"
    return (
        f"F1 fails: {lead}: from an initial state inside both funnels (edge {found.edge} at "
        f"y^ = 1 - {found.delta}, z^ = 0; see compatibility.counterexample), the closed loop {when}{bound}"
        f"{worst} (funnel compatibility, not part of the paper)"
    )


def compatibility_warnings(report: CheckReport) -> list[str]:
    """F1 failing without a demonstrated counterexample, or undecided (a warning; a failure
    under ``strict``)."""
    compat = report.compatibility
    if compat is None or compat.holds is True or demonstrated(report):
        return []
    if report.alpha_bar is not None and any(bar.problem for bar in report.alpha_bar.values()):
        return []  # F1 was not checked: the design fails on its performance functions already
    if compat.holds is None:
        return [f"F1 (funnel compatibility, not part of the paper) could not be decided: {compat.reason}"]
    return [
        f"F1 (funnel compatibility, not part of the paper) fails for t in {_f1_where(compat)}: there "
        "-d/dt rho_y >= rho_z, so an edge near its position boundary cannot move inward as fast as "
        "the boundary, and a funnel may be left even where the conditions of Theorem 1 hold (--strict fails it)"
    ]


def _f1_where(compat: CompatibilityReport) -> str:
    return ", ".join(f"[{a:.6g}, {'inf' if b is None else f'{b:.6g}'}]" for a, b in compat.window[:4])


def _unproven_lines(report: CheckReport) -> list[str]:
    """F1 failing after t = 0, or undecided, with no proof covering its window: the fail-closed
    failure (empty when :func:`compatibility_warnings` has nothing to say)."""
    if not compatibility_warnings(report):
        return []
    compat = report.compatibility
    assert compat is not None
    proof = report.proof
    if proof is None:
        why = "no proof covers it"
    elif proof.get("status") == PROVEN:
        why = f"the proof covers only [0, {proof.get('horizon')}]"
    else:
        why = f"there is no proof (check --prove: {proof.get('status')})"
    what = (f"could not be decided ({compat.reason})" if compat.holds is None
            else f"fails for t in {_f1_where(compat)}")
    return [
        f"F1 (funnel compatibility, not part of the paper) {what}, and {why}: a funnel may be left "
        "there even where the conditions of Theorem 1 hold, so check fails closed (check --prove "
        "passes it with a proof of the initial state over that window; --allow-f1-warning makes it a warning)"
    ]


def _proof_line(proof: dict[str, object]) -> str:
    """The failure of ``check --prove`` without a proof: refuted, undecided, unavailable."""
    status = proof.get("status")
    detail = proof.get("reason") or proof.get("message") or proof.get("breach")
    head = f"proof: {status}" + (f" ({detail})" if detail else "")
    if status == "refuted":
        return f"{head}: the closed loop provably leaves a funnel from the initial state"
    return f"{head}: check --prove passes only with a proof (fails closed)"
def falsification_report(design: Design, seconds: float) -> FalsificationReport:
    """Run the falsifier for ``seconds`` (seeded by ``simulation.seed``) for the report."""
    from ..falsification import falsify

    data = falsify(design, budget=seconds, seed=design.simulation.seed % 2**32).to_json()
    keys = FalsificationReport.model_fields
    return FalsificationReport(**{k: v for k, v in data.items() if k in keys})


def failure_items(report: CheckReport) -> list[tuple[str, str]]:
    """``(id, line)`` for each failed item of a report, in a fixed order; the ids are short
    (``C2``, ``A2``, ``A3``, ``alpha_bar.y``, ``rho_z``, ``simulation``)."""
    return [(f.id, f.text) for f in failure_records(report)]


def failure_records(report: CheckReport) -> tuple[Failure, ...]:
    """The report's failed items: those ``check`` recorded, else (a report read back from JSON,
    an error report) computed from its results."""
    if report.failure_records or not report.failures:
        return report.failure_records
    return tuple(_failures(report))


def _failures(report: CheckReport) -> list[Failure]:
    """Each failed item of a report as a :class:`Failure`, in a fixed order (computed once, by
    :func:`check_design`)."""
    from ..falsification import FalsifyStatus
    from ..simulation import SimulationStatus

    items: list[Failure] = []
    for which, bar in (report.alpha_bar or {}).items():
        if bar.problem:
            items.append(Failure(f"rho_{which}", "ALPHA", f"rho_{which}: {bar.problem}"))
        if bar.claim_ok is False:
            items.append(Failure(f"alpha_bar.{which}", "ALPHA", _claim_failure(which, bar)))
    for c in report.conditions:
        if not c.holds:
            detail = f"slack {c.slack}" if c.slack is not None else (c.message or "")
            items.append(Failure(c.id, c.id, f"{c.id} fails: {c.text} ({detail})"))
    if report.assumptions is not None:
        if not report.assumptions.A2.holds:
            items.append(Failure("A2", "A2", f"A2 fails: {report.assumptions.A2.reason}"))
        if report.assumptions.A3_initial.holds is False:
            items.append(Failure("A3", "A3", f"A3 fails: {report.assumptions.A3_initial.reason}"))
    if demonstrated(report):
        items.append(Failure("F1", "F1", _counterexample_line(report)))
    elif report.strict:
        items += [Failure("F1", "F1", line) for line in compatibility_warnings(report)]
    elif not _f1_is_a_warning(report):
        items += [Failure("F1", F1_UNPROVEN_RULE, line) for line in _unproven_lines(report)]
    if report.proof is not None and report.proof.get("status") != PROVEN:
        items.append(Failure("proof", PROOF_RULE, _proof_line(report.proof)))
    sim = report.simulation
    if sim.status not in (SimulationStatus.OK.value, "skipped"):
        items.append(Failure("simulation", "SIM",
                             f"simulation: {sim.status}" + (f" ({sim.message})" if sim.message else "")))
    control = sim.control
    if control is not None and control.within is False:
        items.append(Failure("limits.u_max", "UMAX",
                             f"limits.u_max: the simulated peak |u| = {control.peak:.9g} (agent {control.agent}, "
                             f"coordinate {control.coordinate}, t = {control.t:.6g}, run {control.run}) exceeds "
                             f"u_max = {control.u_max}"))
    consensus = sim.consensus
    completed = sim.status == SimulationStatus.OK.value
    if consensus is not None and consensus.required and not consensus.reached and completed:
        items.append(Failure("simulation.consensus", "CONS",
                             f"simulation.consensus: required, not reached within the horizon (disagreement "
                             f"at the end: position {consensus.position:.6g}, velocity {consensus.velocity:.6g}; "
                             f"tolerance {consensus.tolerance})"))
    found = report.falsification
    if found is not None and found.status == FalsifyStatus.COUNTEREXAMPLE.value:
        items.append(Failure("falsify", "falsify", f"falsify: counterexample: edge {found.edge} leaves its "
                             f"{found.which} funnel at t = {found.t_event:.6g} from initial_state "
                             f"{found.initial_state}"))
    return items


def failures_of(report: CheckReport) -> list[str]:
    """One line for each failed item of a report, in a fixed order."""
    return [f.text for f in failure_records(report)]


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
    budget_seconds: float = SYMBOLIC_BUDGET_SECONDS,
    max_file_bytes: int = MAX_FILE_BYTES,
    strict: bool = False,
    falsify_seconds: float | None = None,
    allow_f1_warning: bool = False,
    prove: bool = False,
    prover: Prover | None = None,
) -> CheckReport:
    """Load and check one design file.

    Parameters are those of :func:`check`, and ``max_file_bytes``, the largest file read.

    Returns
    -------
    CheckReport
        The report; invalid input becomes a report with verdict ``error``.
    """
    return check_path(path, CheckOptions(
        simulate=simulate, budget_seconds=budget_seconds, max_file_bytes=max_file_bytes, strict=strict,
        falsify_seconds=falsify_seconds, allow_f1_warning=allow_f1_warning, prove=prove, prover=prover,
    ))


def check_path(path: str | Path, options: CheckOptions) -> CheckReport:
    """:func:`check_file` with its settings in one object."""
    name = ""
    try:
        data = read_design_file(path, max_bytes=options.max_file_bytes)
        name = declared_name(data)
        design = design_from_data(data, base_dir=Path(path).parent)
        name = design.name
        return check_design(design, options, file=str(path))
    except InputError as exc:
        return error_report(str(path), exc, name)


def check_files(arguments: list[str], options: CheckOptions | None = None) -> list[CheckReport]:
    """Check files, directories and globs in input order (in parallel with ``options.jobs > 1``).

    An argument that matches no file, and a path below a directory that cannot be read,
    become reports with verdict ``error``. One report at a time: ``ppc_verify.verdict._batch``.
    """
    from ._batch import check_inputs
    from ._inputs import expand_inputs

    return list(check_inputs(expand_inputs(arguments), options or CheckOptions()))
