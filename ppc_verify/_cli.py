"""The ``ppc-verify`` command line: parses arguments, calls the core, prints, exits.

Exit codes: 0 every design passes, 1 a design fails, 2 invalid input (SPEC §4).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from . import __version__

if TYPE_CHECKING:
    from ._report import CheckReport

EXIT_PASS, EXIT_FAIL, EXIT_INVALID = 0, 1, 2

_DESCRIPTION = """\
Verify multi-agent consensus designs against Theorem 1 of Hou & Cheng (2024):
exact bounds alpha_bar from the performance functions, conditions C0-C5 with exact
slacks, the switching-topology assumptions, and the closed-loop simulation.

exit codes: 0 every design passes, 1 a design fails, 2 invalid input."""


class _Parser(argparse.ArgumentParser):
    """argparse that exits with code 2 and a one-line hint (its default is also 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(EXIT_INVALID, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="ppc-verify", description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"ppc-verify {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    check = commands.add_parser(
        "check", help="verify design files against Theorem 1",
        description="Verify each design file: alpha_bar, C0-C5, Assumptions 2 and 3, simulation. "
        "Exit 0 if every design passes, 1 if one fails, 2 if an input is invalid.",
    )
    check.add_argument("files", nargs="+", metavar="FILE",
                       help="design files, directories (every *.json below, sorted) or globs")
    check.add_argument("--format", choices=["text", "json", "junit", "github"], default="text",
                       help="output format (default: text): json (SPEC §4), junit (JUnit XML), "
                       "github (GitHub Actions ::error commands plus the text report)")
    check.add_argument("--output", metavar="OUT",
                       help="write the chosen format to OUT; the terminal gets the text report")
    check.add_argument("--jobs", type=int, default=1, metavar="N",
                       help="check N designs in parallel (results keep the input order)")
    check.add_argument("--no-simulate", action="store_true",
                       help="skip the closed-loop validation simulation")
    check.add_argument("--budget", type=float, default=10.0, metavar="SECONDS",
                       help="time budget for symbolic work per performance function (default: 10)")
    check.add_argument("--ascii", action="store_true", help="plain ASCII marks in text output")
    check.add_argument("--strict", action="store_true",
                       help="warnings fail the design (F1, funnel compatibility, failing or undecided)")
    check.add_argument("--counterexample", metavar="OUT.json",
                       help="write the design with the counterexample's initial_state (one design only)")
    check.add_argument("--max-file-bytes", type=int, default=1_000_000, metavar="BYTES",
                       help="refuse design files larger than this (default: 1000000)")

    alpha = commands.add_parser(
        "alpha", help="the exact supremum of alpha(t) = -rho'(t)/rho(t) for one expression",
        description="Compute alpha_bar = sup_{t>=0} -rho'(t)/rho(t) for an expression in t, "
        "exactly when possible, else as a certified rational upper bound. "
        "Exit 0 when a bound is certified, 1 when rho is not usable or no bound is proven, "
        "2 when the expression is refused.",
    )
    alpha.add_argument("expr", metavar="EXPR", help='performance function, e.g. "4.9*exp(-1.5*t) + 0.1"')
    alpha.add_argument("--format", choices=["text", "json"], default="text")
    alpha.add_argument("--budget", type=float, default=10.0, metavar="SECONDS",
                       help="time budget (default: 10)")

    synth = commands.add_parser(
        "synthesize", help="gains that satisfy Theorem 1 with the largest margin",
        description="Find gains satisfying C0-C5 (a geometric program solved by Clarabel), "
        "round them to short rationals and re-verify them exactly. Gains already in the design "
        "are kept fixed (except with --objective repair). Exit 0 when a certificate is found, "
        "1 when the constraints are infeasible (the conflicting conditions are named), "
        "2 on invalid input.",
    )
    synth.add_argument("file", metavar="FILE", help="design file (gains may be partial or absent)")
    synth.add_argument("-o", "--output", metavar="OUT",
                       help="write the whole design with the gains and a certificate block to OUT")
    synth.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                       help="fix a gain to an exact value, e.g. --fix phi=1 (repeatable)")
    synth.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI",
                       help="bound a gain, e.g. --bound h1=0.1:100 (repeatable; default 1e-3:1e3)")
    synth.add_argument("--objective", choices=["max-margin", "min-phi", "repair"], default="max-margin",
                       help="max-margin (default), min-phi (smallest phi with --margin), or repair "
                       "(smallest change of the design's gains)")
    synth.add_argument("--margin", metavar="M", help="required margin (default 1.01 for min-phi/repair)")
    synth.add_argument("--format", choices=["text", "json"], default="text")
    synth.add_argument("--no-simulate", action="store_true",
                       help="skip the validation simulation of the certificate")
    synth.add_argument("--ascii", action="store_true", help="plain ASCII marks in text output")

    sim = commands.add_parser(
        "simulate", help="the closed loop of protocol (u1), with plots like the paper's Figs. 2-3",
        description="Simulate the closed loop from the design's initial_state (or, without one, "
        "the first seeded random state inside the funnels), checking Assumption 3 at every switch "
        "and the funnels throughout. Exit 0 when the funnels hold, 1 on a funnel breach, an "
        "Assumption 3 violation or an integrator error, 2 on invalid input.",
    )
    sim.add_argument("file", metavar="FILE", help="design file")
    sim.add_argument("--horizon", metavar="T", help="simulated time in seconds (default: simulation.horizon)")
    sim.add_argument("--plot", metavar="OUT.png", help="draw relative errors with their funnels and the states")
    sim.add_argument("--save", metavar="OUT", help="save trajectories to OUT.npz or OUT.csv")
    sim.add_argument("--format", choices=["text", "json"], default="text")

    schema = commands.add_parser(
        "schema", help="print a JSON Schema",
        description="Print the JSON Schema of the design file or of the check report.",
    )
    schema.add_argument("which", nargs="?", choices=["design", "report", "certificate"], default="design")
    return parser


def _write(text: str) -> None:
    try:
        sys.stdout.write(text)
    except UnicodeEncodeError:
        sys.stdout.write(text.encode("ascii", "replace").decode("ascii"))
    sys.stdout.flush()


def _cmd_check(args: argparse.Namespace) -> int:
    from ._check import check_files
    from ._reporters import reporter_named

    if args.jobs < 1:
        sys.stderr.write("ppc-verify check: --jobs must be at least 1\n")
        return EXIT_INVALID
    if not 0 < args.budget < 1e6 or args.max_file_bytes < 1:
        sys.stderr.write("ppc-verify check: --budget and --max-file-bytes must be positive\n")
        return EXIT_INVALID
    if args.counterexample:
        from ._atomic import check_writable

        problem = None if len(args.files) == 1 else "takes exactly one design file"
        problem = problem or check_writable(args.counterexample)
        if problem:
            sys.stderr.write(f"ppc-verify check: --counterexample: {problem}\n")
            return EXIT_INVALID
    reports = check_files(
        args.files, simulate=not args.no_simulate, budget_seconds=args.budget, jobs=args.jobs,
        max_file_bytes=args.max_file_bytes, strict=args.strict,
    )
    ascii_only = args.ascii or not _stdout_is_unicode()
    if args.output:
        rendered = reporter_named(args.format).render(reports)
        try:
            with open(args.output, "w", encoding="utf-8") as handle:
                handle.write(rendered)
        except OSError as exc:
            sys.stderr.write(f"ppc-verify check: cannot write {args.output}: {exc.strerror or exc}\n")
            return EXIT_INVALID
        _write(reporter_named("text", ascii_only=ascii_only).render(reports))
    else:
        _write(reporter_named(args.format, ascii_only=ascii_only).render(reports))
    if args.counterexample and _write_counterexample(reports, args.counterexample) is not None:
        return EXIT_INVALID
    if any(r.verdict == "error" for r in reports):
        return EXIT_INVALID
    return EXIT_FAIL if any(r.verdict == "fail" for r in reports) else EXIT_PASS


def _write_counterexample(reports: list[CheckReport], out: str) -> int | None:
    """Write the counterexample design of the one checked design (a note when there is none)."""
    from ._counterexample import write_counterexample_design
    from ._errors import InputError

    if len(reports) != 1:
        sys.stderr.write("ppc-verify check: --counterexample takes exactly one design file\n")
        return EXIT_INVALID
    report = reports[0]
    found = report.compatibility.counterexample if report.compatibility is not None else None
    if found is None or report.file is None:
        sys.stderr.write("ppc-verify check: no counterexample to write (F1 does not fail at t = 0)\n")
        return None
    try:
        write_counterexample_design(report.file, found, out)
    except (InputError, OSError) as exc:
        sys.stderr.write(f"ppc-verify check: cannot write {out}: {exc}\n")
        return EXIT_INVALID
    sys.stderr.write(f"ppc-verify check: wrote the counterexample design to {out}\n")
    return None


def _stdout_is_unicode() -> bool:
    encoding = (getattr(sys.stdout, "encoding", None) or "").lower()
    return "utf" in encoding


def _cmd_alpha(args: argparse.Namespace) -> int:
    from ._alpha import alpha_bar
    from ._errors import InputError

    if not 0 < args.budget < 1e6:
        sys.stderr.write("ppc-verify alpha: --budget must be a positive number of seconds\n")
        return EXIT_INVALID
    try:
        bar = alpha_bar(args.expr, budget_seconds=args.budget)
    except InputError as exc:
        sys.stderr.write(f"ppc-verify alpha: {exc}\n")
        return EXIT_INVALID
    data = {"expr": args.expr, **bar.to_json()}
    if args.format == "json":
        _write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    else:
        if bar.problem:
            _write(f"alpha_bar: not available: {bar.problem}\n")
        else:
            _write(
                f"sup         {data['sup'] if data['sup'] is not None else '(not known exactly)'}\n"
                f"value       {data['value']!r}\n"
                f"upper bound {data['upper_bound']}\n"
                f"argmax      {data['argmax']}\n"
                f"method      {data['method']}\n"
            )
    return EXIT_FAIL if bar.problem or bar.upper_bound is None else EXIT_PASS


def _cmd_synthesize(args: argparse.Namespace) -> int:
    from ._design import load_design
    from ._errors import InputError
    from ._numbers import parse_exact
    from ._synthesis import certificate_json, parse_bound, parse_fix, render_certificate, synthesize

    try:
        design = load_design(args.file)
        fixed = dict(parse_fix(item) for item in args.fix)
        bounds = dict(parse_bound(item) for item in args.bound)
        try:
            margin = None if args.margin is None else parse_exact(args.margin)
        except ValueError as exc:
            raise InputError(f"--margin: {exc}") from None
        cert = synthesize(design, fixed=fixed, bounds=bounds, objective=args.objective, margin=margin)
        validation = None
        if cert.feasible:
            result, validation = cert.validated_design(design, simulate=not args.no_simulate)
            if args.output:
                _write_design(result, args.output)
    except InputError as exc:
        sys.stderr.write(f"ppc-verify synthesize: {exc}\n")
        return EXIT_INVALID
    if args.format == "json":
        data = certificate_json(cert)
        data["validation"] = validation
        _write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    else:
        ascii_only = args.ascii or not _stdout_is_unicode()
        text = render_certificate(cert, ascii_only=ascii_only)
        if validation is not None:
            status = validation["status"]
            text += f"\nvalidation simulation: {status}" + (
                "" if status == "ok" else f" - the conditions hold but the closed loop does not: "
                f"{validation.get('message') or ''}"
            )
        if cert.feasible and args.output:
            text += f"\nwrote {args.output}"
        _write(text.rstrip("\n") + "\n")
    if not cert.feasible:
        return EXIT_FAIL
    return EXIT_PASS if validation is None or validation["status"] == "ok" else EXIT_FAIL


def _write_design(design: object, path: str) -> None:
    """Write a design file with exact numbers (as strings where not integral)."""
    from ._errors import InputError

    data = design.model_dump(mode="json", by_alias=True, exclude_unset=True)  # type: ignore[attr-defined]
    try:
        with open(path, "w", encoding="utf-8") as handle:
            json.dump(data, handle, indent=2, ensure_ascii=False)
            handle.write("\n")
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ._design import load_design
    from ._errors import InputError, PPCVerifyError
    from ._numbers import parse_exact

    try:
        design = load_design(args.file)
        try:
            horizon = None if args.horizon is None else parse_exact(args.horizon)
        except ValueError as exc:
            raise InputError(f"--horizon: {exc}") from None
        if args.save and not args.save.endswith((".npz", ".csv")):
            raise InputError("--save: the file name must end in .npz or .csv")
        from ._simulation import sample_initial_states, simulate

        initial = None
        if design.initial_state is None:
            initial = sample_initial_states(design, 1, design.simulation.seed)[0]
        result = simulate(
            design, horizon=horizon, initial_state=initial, keep_trajectories=bool(args.plot or args.save)
        )
        if args.save:
            from ._plot import save_simulation

            save_simulation(result, args.save)
        if args.plot:
            from ._plot import plot_simulation

            plot_simulation(result, design, args.plot)
    except PPCVerifyError as exc:  # invalid input, or matplotlib missing for --plot
        sys.stderr.write(f"ppc-verify simulate: {exc}\n")
        return EXIT_INVALID
    if args.format == "json":
        _write(json.dumps(result.to_json(), indent=2, ensure_ascii=False) + "\n")
    else:
        text = result.summary()
        if initial is not None:
            text += "\n  (no initial_state in the design: simulated the first seeded sample inside the funnels)"
        for label, path in (("plot", args.plot), ("trajectories", args.save)):
            if path:
                text += f"\n  wrote {label} to {path}"
        _write(text.rstrip("\n") + "\n")
    return EXIT_PASS if result.status == "ok" else EXIT_FAIL


def _cmd_schema(args: argparse.Namespace) -> int:
    from ._schemas import schema_of

    _write(json.dumps(schema_of(args.which), indent=2, ensure_ascii=False) + "\n")
    return EXIT_PASS


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_INVALID
    handler = {
        "check": _cmd_check,
        "alpha": _cmd_alpha,
        "synthesize": _cmd_synthesize,
        "simulate": _cmd_simulate,
        "schema": _cmd_schema,
    }[args.command]
    try:
        return handler(args)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return EXIT_PASS


def console_main() -> None:
    """Entry point of the ``ppc-verify`` console script."""
    sys.exit(main())
