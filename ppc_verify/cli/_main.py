"""The ``ppc-verify`` command line: parses arguments, calls the core, prints, exits.

Exit codes: 0 every design passes, 1 a design fails, 2 invalid input (docs/cli.md).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .._atomic import write_text_atomic
from .._errors import InputError, OutputError
from .._version import __version__
from ..report._reporters import FORMATS
from ..synthesis._certificate import OBJECTIVES
from ._options import ReplacingAppend, common_options, configure, terminal_of, with_progress
from ._output import (
    EXIT_FAIL,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_PASS,
    emit_reports,
    exit_code_of,
    output_problem,
    silence_stdout,
    stdout_is_unicode,
    write_stdout,
)
from ._report import add_max_file_bytes, add_report_parsers, cmd_completion, cmd_report

if TYPE_CHECKING:
    from ..report._check_report import CheckReport

__all__ = ["EXIT_FAIL", "EXIT_INTERRUPTED", "EXIT_INVALID", "EXIT_PASS", "build_parser", "main"]

_ALPHA_VALUE_OPTIONS = ("--format", "--budget")
"""The options of ``alpha`` that take a value (see :func:`_expression_after_dashes`)."""

_DESCRIPTION = """\
Verify multi-agent consensus designs against Theorem 1 of Hou & Cheng (2024):
exact bounds alpha_bar from the performance functions, conditions C0-C5 with exact
slacks, the switching-topology assumptions, and the closed-loop simulation.

exit codes: 0 every design passes, 1 a design fails, 2 invalid input, 130 interrupted."""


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
    common: list[Any] = [common_options()]

    check = commands.add_parser(
        "check", parents=common, help="verify design files against Theorem 1",
        description="Verify each design file: alpha_bar, C0-C5, Assumptions 2 and 3, simulation. "
        "Exit 0 if every design passes, 1 if one fails, 2 if an input is invalid.",
    )
    check.add_argument("files", nargs="*", metavar="FILE",
                       help="design files, directories (every .json/.yaml/.yml/.toml below, sorted) or globs "
                       "(default: paths in [tool.ppc-verify])")
    check.add_argument("--format", choices=list(FORMATS), default="text",
                       help="output format (default: text): json (one object per design), junit (JUnit XML), "
                       "github (GitHub Actions ::error commands plus the text report), sarif (SARIF 2.1.0)")
    check.add_argument("--output", metavar="OUT",
                       help="write the chosen format to OUT (atomically, at the end; never one of the "
                       "input designs); the terminal gets the text report, design by design")
    check.add_argument("--write", action=ReplacingAppend, default=[], metavar="FORMAT=OUT",
                       help="also write FORMAT (json, junit, github, sarif, text) to OUT, from the same run "
                       "(repeatable)")
    check.add_argument("--jobs", type=int, default=1, metavar="N",
                       help="check N designs in parallel (results keep the input order)")
    check.add_argument("--no-simulate", action="store_true",
                       help="skip the closed-loop validation simulation")
    check.add_argument("--budget", type=float, default=10.0, metavar="SECONDS",
                       help="time budget for symbolic work per performance function (default: 10)")
    check.add_argument("--ascii", action="store_true", help="plain ASCII marks in text output")
    add_max_file_bytes(check)
    check.add_argument("--strict", action="store_true",
                       help="warnings fail the design (F1, funnel compatibility, failing or undecided)")
    check.add_argument("--counterexample", metavar="OUT.json",
                       help="write the design with the counterexample's initial_state (one design only)")
    check.add_argument("--falsify", type=float, metavar="SECONDS",
                       help="also search SECONDS for a counterexample initial state (ppc-verify falsify)")

    alpha = commands.add_parser(
        "alpha", parents=common, help="the exact supremum of alpha(t) = -rho'(t)/rho(t) for one expression",
        description="Compute alpha_bar = sup_{t>=0} -rho'(t)/rho(t) for an expression in t, "
        "exactly when possible, else as a certified rational upper bound. "
        "Exit 0 when a bound is certified, 1 when rho is not usable or no bound is proven, "
        "2 when the expression is refused.",
    )
    alpha.add_argument("expr", metavar="EXPR", help='performance function, e.g. "4.9*exp(-1.5*t) + 0.1"; '
                       'it may start with a minus sign ("-exp(-t) + 2")')
    alpha.add_argument("--format", choices=["text", "json"], default="text")
    alpha.add_argument("--budget", type=float, default=10.0, metavar="SECONDS",
                       help="time budget (default: 10)")

    synth = commands.add_parser(
        "synthesize", parents=common, help="gains that satisfy Theorem 1 with the largest margin",
        description="Find gains satisfying C0-C5 (a geometric program solved by Clarabel), "
        "round them to short rationals and re-verify them exactly. Gains already in the design "
        "are kept fixed (except with --objective repair). Exit 0 when a certificate is found, "
        "1 when the constraints are infeasible (the conflicting conditions are named), "
        "2 on invalid input.",
    )
    synth.add_argument("file", metavar="FILE", help="design file (gains may be partial or absent)")
    synth.add_argument("-o", "--output", metavar="OUT",
                       help="write the whole design with the gains and a certificate block to OUT")
    synth.add_argument("--fix", action=ReplacingAppend, default=[], metavar="NAME=VALUE",
                       help="fix a gain to an exact value, e.g. --fix phi=1 (repeatable)")
    synth.add_argument("--bound", action=ReplacingAppend, default=[], metavar="NAME=LO:HI",
                       help="bound a gain, e.g. --bound h1=0.1:100 (repeatable; default 1e-3:1e3)")
    synth.add_argument("--objective", choices=list(OBJECTIVES), default="balanced",
                       help="balanced (default: largest margin with the free gains in [1/3, 3]), max-margin "
                       "(within the bounds), min-phi (smallest phi with --margin), or repair (smallest change "
                       "of the design's gains); when the validation simulation rejects the result, further "
                       "candidates are tried and reported")
    synth.add_argument("--funnel-rates", action="store_true",
                       help="also choose the rates of exponential-family performance functions so that "
                       "funnel compatibility (F1) holds; bound them with --bound rate_y=LO:HI, rate_z=LO:HI")
    synth.add_argument("--margin", metavar="M", help="required margin (default 1.01 for min-phi/repair)")
    synth.add_argument("--format", choices=["text", "json"], default="text")
    synth.add_argument("--no-simulate", action="store_true",
                       help="skip the validation simulation of the certificate")
    synth.add_argument("--ascii", action="store_true", help="plain ASCII marks in text output")
    add_max_file_bytes(synth)

    sim = commands.add_parser(
        "simulate", parents=common, help="the closed loop of protocol (u1), with plots like the paper's Figs. 2-3",
        description="Simulate the closed loop from the design's initial_state (or, without one, "
        "the first seeded random state inside the funnels), checking Assumption 3 at every switch "
        "and the funnels throughout. Exit 0 when the funnels hold, 1 on a funnel breach, an "
        "Assumption 3 violation or an integrator error, 2 on invalid input.",
    )
    sim.add_argument("file", metavar="FILE", help="design file")
    sim.add_argument("--horizon", metavar="T", help="simulated time in seconds (default: simulation.horizon)")
    sim.add_argument("--plot", metavar="OUT.png",
                     help="draw relative errors with their funnels and the states (format by extension: "
                     "png, pdf, svg, ...)")
    sim.add_argument("--save", metavar="OUT", help="save trajectories to OUT.npz, OUT.csv or OUT.mat (MATLAB)")
    sim.add_argument("--format", choices=["text", "json"], default="text")
    add_max_file_bytes(sim)

    from ._falsify import add_parser as add_falsify_parser

    add_falsify_parser(commands)

    schema = commands.add_parser(
        "schema", parents=common, help="print a JSON Schema",
        description="Print the JSON Schema of the design file or of the check report.",
    )
    schema.add_argument("which", nargs="?", choices=["design", "report", "certificate"], default="design")

    add_report_parsers(commands, common)
    return parser


def _usage_problem(args: argparse.Namespace) -> str | None:
    """A bad value of a numeric option shared by several subcommands."""
    if getattr(args, "max_file_bytes", 1) < 1:
        return "--max-file-bytes must be positive"
    budget = getattr(args, "budget", 1.0)
    if not 0 < budget < 1e6:
        return "--budget must be a positive number of seconds"
    if getattr(args, "jobs", 1) < 1:
        return "--jobs must be at least 1"
    return None


def _extra_outputs(args: argparse.Namespace, inputs: list[str]) -> list[tuple[str, str]] | str:
    """``--write FORMAT=OUT`` pairs, or why one cannot be written (checked before the work)."""
    pairs: list[tuple[str, str]] = []
    used = {os.path.abspath(args.output)} if args.output else set()
    for item in args.write:
        fmt, _, path = item.partition("=")
        if fmt not in FORMATS or not path:
            return f"--write {item!r}: expected FORMAT=OUT with FORMAT one of {', '.join(FORMATS)}"
        problem = output_problem(path, inputs=inputs)
        if problem:
            return f"--write {problem}"
        if os.path.abspath(path) in used:
            return f"--write {path}: this file is already an output of the run"
        used.add(os.path.abspath(path))
        pairs.append((fmt, path))
    return pairs


def _cmd_check(args: argparse.Namespace) -> int:
    from ..report._reporters import VerdictReporter, reporter_named
    from ..verdict._batch import check_inputs
    from ..verdict._inputs import expand_inputs
    from ..verdict._options import CheckOptions
    from ._terminal import colourize_report

    if args.falsify is not None and not 0 < args.falsify < 1e6:
        sys.stderr.write("ppc-verify check: --falsify must be a positive number of seconds\n")
        return EXIT_INVALID
    terminal = terminal_of(args)
    items = expand_inputs(args.files, exclude=args.exclude, exclude_root=args.exclude_root)
    inputs = [item.path for item in items if item.ok]
    if args.output:
        problem = output_problem(args.output, inputs=inputs)
        if problem:
            sys.stderr.write(f"ppc-verify check: --output {problem}\n")
            return EXIT_INVALID
    extra = _extra_outputs(args, inputs)
    if isinstance(extra, str):
        sys.stderr.write(f"ppc-verify check: {extra}\n")
        return EXIT_INVALID
    if args.counterexample:
        problem = None if len(inputs) == 1 and len(items) == 1 else "takes exactly one design file"
        problem = problem or output_problem(args.counterexample, inputs=inputs)
        outputs = [args.output] if args.output else []
        if not problem and os.path.abspath(args.counterexample) in {
            os.path.abspath(path) for path in [*outputs, *(path for _, path in extra)]
        }:
            problem = f"{args.counterexample}: this file is already an output of the run"
        if problem:
            sys.stderr.write(f"ppc-verify check: --counterexample {problem}\n")
            return EXIT_INVALID
    terminal.info(f"{len(inputs)} design file(s) to check")
    reports = check_inputs(items, CheckOptions(
        simulate=not args.no_simulate, budget_seconds=args.budget, jobs=args.jobs,
        max_file_bytes=args.max_file_bytes, strict=args.strict, falsify_seconds=args.falsify,
    ))
    ascii_only = args.ascii or not stdout_is_unicode()
    done, interrupted = emit_reports(
        with_progress(reports, terminal, len(items)), total=len(items), fmt=args.format, output=args.output,
        ascii_only=ascii_only, text=VerdictReporter(ascii_only=ascii_only) if terminal.quiet else None,
        decorate=colourize_report if terminal.colour else None,
    )
    unchecked = len(items) - len(done) if interrupted else 0
    for fmt, path in extra:
        write_text_atomic(path, reporter_named(fmt).render(done, unchecked=unchecked))
    terminal.info(f"done: {len(done)} design(s)")
    if interrupted:
        sys.stderr.write("ppc-verify check: interrupted\n")
        return EXIT_INTERRUPTED
    if args.counterexample and _write_counterexample(done, args.counterexample) is not None:
        return EXIT_INVALID
    return exit_code_of(done)


def _write_counterexample(reports: list[CheckReport], out: str) -> int | None:
    """Write the counterexample design of the one checked design (a note when there is none)."""
    from .._errors import InputError
    from ..theorem._counterexample import write_counterexample_design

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


def _cmd_alpha(args: argparse.Namespace) -> int:
    from .._errors import InputError
    from ..bounds._alpha import alpha_bar

    try:
        bar = alpha_bar(args.expr, budget_seconds=args.budget)
    except InputError as exc:
        sys.stderr.write(f"ppc-verify alpha: {exc}\n")
        return EXIT_INVALID
    data = {"expr": args.expr, **bar.to_json()}
    if args.format == "json":
        write_stdout(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    else:
        if bar.problem:
            write_stdout(f"alpha_bar: not available: {bar.problem}\n")
        else:
            write_stdout(
                f"sup         {data['sup'] if data['sup'] is not None else '(not known exactly)'}\n"
                f"value       {data['value']!r}\n"
                f"upper bound {data['upper_bound']}\n"
                f"argmax      {data['argmax']}\n"
                f"method      {data['method']}\n"
            )
    return EXIT_FAIL if bar.problem or bar.upper_bound is None else EXIT_PASS


def _cmd_synthesize(args: argparse.Namespace) -> int:
    from .._errors import InputError
    from ..design._model import load_design
    from ..design._numbers import parse_exact
    from ..report._synthesis_text import render_synthesis
    from ..synthesis._options import parse_bound, parse_fix
    from ..synthesis._search import search

    try:
        design = load_design(args.file, max_bytes=args.max_file_bytes)
        fixed = dict(parse_fix(item) for item in args.fix)
        extra = ("rate_y", "rate_z") if args.funnel_rates else ()
        parsed = dict(parse_bound(item, extra) for item in args.bound)
        rate_bounds = {n: b for n, b in parsed.items() if n in extra}
        bounds = {n: b for n, b in parsed.items() if n not in extra}
        try:
            margin = None if args.margin is None else parse_exact(args.margin)
        except ValueError as exc:
            raise InputError(f"--margin: {exc}") from None
        # -o may name the input itself (the design gains its gains); the write is atomic
        problem = output_problem(args.output) if args.output else None
        if problem:
            raise InputError(f"--output {problem}")
        with terminal_of(args).spinner("synthesizing"):
            result = search(design, fixed=fixed, bounds=bounds, objective=args.objective, margin=margin,
                            simulate=not args.no_simulate, funnel_rates=args.funnel_rates,
                            rate_bounds=rate_bounds)
        if result.design is not None and args.output:
            write_text_atomic(args.output, design_json(result.design))
    except (InputError, OutputError) as exc:
        sys.stderr.write(f"ppc-verify synthesize: {exc}\n")
        return EXIT_INVALID
    if args.format == "json":
        write_stdout(json.dumps(result.to_json(), indent=2, ensure_ascii=False) + "\n")
    else:
        text = render_synthesis(result, ascii_only=args.ascii or not stdout_is_unicode())
        if result.design is not None and args.output:
            text += f"\nwrote {args.output}"
        write_stdout(_quiet(args, text))
    return EXIT_PASS if result.flies else EXIT_FAIL


def _quiet(args: argparse.Namespace, text: str) -> str:
    """The text, or with ``-q`` its first line only (the outcome)."""
    text = text.rstrip("\n")
    return (text.split("\n", 1)[0] if getattr(args, "quiet", False) else text) + "\n"


def design_json(design: object) -> str:
    """A design file's text, with exact numbers (as strings where not integral)."""
    data = design.model_dump(mode="json", by_alias=True, exclude_unset=True)  # type: ignore[attr-defined]
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"


def _simulate_outputs_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with ``--save`` and ``--plot``, found before the simulation runs."""
    if args.save:
        problem = output_problem(args.save, inputs=[args.file], suffixes=(".npz", ".csv", ".mat"))
        if problem:
            return f"--save {problem}"
    if args.plot:
        from ..report._plot import plot_format_problem

        problem = plot_format_problem(args.plot) or output_problem(args.plot, inputs=[args.file])
        if problem:
            return f"--plot {problem}"
    return None


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .._errors import InputError, PPCVerifyError
    from ..design._model import load_design
    from ..design._numbers import parse_exact

    written: list[tuple[str, str]] = []
    try:
        design = load_design(args.file, max_bytes=args.max_file_bytes)
        try:
            horizon = None if args.horizon is None else parse_exact(args.horizon)
        except ValueError as exc:
            raise InputError(f"--horizon: {exc}") from None
        problem = _simulate_outputs_problem(args)
        if problem:
            raise InputError(problem)
        from ..simulation._simulation import sample_initial_states, simulate

        initial = None
        if design.initial_state is None:
            initial = sample_initial_states(design, 1, design.simulation.seed)[0]
        with terminal_of(args).spinner("simulating"):
            result = simulate(
                design, horizon=horizon, initial_state=initial, keep_trajectories=bool(args.plot or args.save)
            )
        if result.trajectories is not None:
            if args.save:
                from ..report._plot import save_simulation

                written.append(("trajectories", str(save_simulation(result, args.save))))
            if args.plot:
                from ..report._plot import plot_simulation

                written.append(("plot", str(plot_simulation(result, design, args.plot))))
    except PPCVerifyError as exc:  # invalid input, an output that cannot be written, matplotlib missing
        sys.stderr.write(f"ppc-verify simulate: {exc}\n")
        return EXIT_INVALID
    if args.format == "json":
        write_stdout(json.dumps(result.to_json(), indent=2, ensure_ascii=False) + "\n")
    else:
        text = result.summary()
        if initial is not None:
            text += "\n  (no initial_state in the design: simulated the first seeded sample inside the funnels)"
        if (args.plot or args.save) and result.trajectories is None:
            text += "\n  nothing to plot or save: the run stopped before its first step"
        for label, path in written:
            text += f"\n  wrote {label} to {path}"
        write_stdout(_quiet(args, text))
    return EXIT_PASS if result.status == "ok" else EXIT_FAIL


def _cmd_falsify(args: argparse.Namespace) -> int:
    from ._falsify import run

    return run(args, write_stdout)


def _cmd_schema(args: argparse.Namespace) -> int:
    from ..report._schemas import schema_of

    write_stdout(json.dumps(schema_of(args.which), indent=2, ensure_ascii=False) + "\n")
    return EXIT_PASS


def _expression_after_dashes(argv: list[str]) -> list[str]:
    """``alpha -exp(-t)+2``: argparse would take the expression for an option, so an argument
    of ``alpha`` that starts with a single ``-`` (other than ``-h``) is moved behind ``--``."""
    command = next((k for k, a in enumerate(argv) if not a.startswith("-")), None)
    if command is None or argv[command] != "alpha" or "--" in argv[command:]:
        return argv
    kept, expressions = argv[: command + 1], []
    rest = iter(argv[command + 1:])
    for token in rest:
        if token.startswith("--"):
            kept.append(token)
            if "=" not in token and any(o.startswith(token) for o in _ALPHA_VALUE_OPTIONS):
                value = next(rest, None)
                if value is not None:
                    kept.append(value)
        elif token.startswith("-") and len(token) > 1 and token != "-h":
            expressions.append(token)
        else:
            kept.append(token)
    return kept + ["--", *expressions] if expressions else kept


def _parse(argv: Sequence[str] | None) -> argparse.Namespace | int:
    """Parse the command line with the project's ``[tool.ppc-verify]`` defaults under it."""
    parser = build_parser()
    arguments = _expression_after_dashes(list(sys.argv[1:] if argv is None else argv))
    args = parser.parse_args(arguments)
    if args.command is None:
        parser.print_help()
        return EXIT_INVALID
    try:
        settings = configure(parser, args)
    except InputError as exc:
        sys.stderr.write(f"ppc-verify {args.command}: configuration: {exc}\n")
        return EXIT_INVALID
    if settings["config"] is not None:
        args = parser.parse_args(arguments)   # flags on the command line win over the defaults
    args.exclude, args.exclude_root = settings["exclude"], settings["exclude_root"]
    if settings["config"] is not None:
        terminal_of(args).info(f"configuration: {settings['config']}")
    if hasattr(args, "files") and not args.files:
        if not settings["paths"]:
            sys.stderr.write(f"ppc-verify {args.command}: no FILE given (and no paths in [tool.ppc-verify] "
                             "of a pyproject.toml)\n")
            return EXIT_INVALID
        args.files = settings["paths"]
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = _parse(argv)
    if isinstance(args, int):
        return args
    problem = _usage_problem(args)
    if problem:
        sys.stderr.write(f"ppc-verify {args.command}: {problem}\n")
        return EXIT_INVALID
    handler = {
        "check": _cmd_check,
        "alpha": _cmd_alpha,
        "synthesize": _cmd_synthesize,
        "simulate": _cmd_simulate,
        "falsify": _cmd_falsify,
        "schema": _cmd_schema,
        "report": cmd_report,
        "completion": cmd_completion,
    }[args.command]
    try:
        return handler(args)
    except KeyboardInterrupt:
        sys.stderr.write(f"ppc-verify {args.command}: interrupted\n")
        return EXIT_INTERRUPTED
    except OutputError as exc:  # standard output closed or full: one line, no traceback
        silence_stdout()
        sys.stderr.write(f"ppc-verify {args.command}: {exc}\n")
        return EXIT_INVALID


def console_main() -> None:
    """Entry point of the ``ppc-verify`` console script."""
    sys.exit(main())
