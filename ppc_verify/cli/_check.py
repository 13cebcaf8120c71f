"""``ppc-verify check``: parser and command (see docs/cli.md, "check")."""

from __future__ import annotations

import argparse
import os
import sys
from typing import TYPE_CHECKING, Any

from .._budget import SYMBOLIC_BUDGET_SECONDS
from ..report import DEFAULT_FORMAT, FORMATS, REPORTERS, format_help
from ._options import ReplacingAppend, terminal_of, with_progress
from ._output import EXIT_INTERRUPTED, EXIT_INVALID, emit_reports, exit_code_of, output_problem, stdout_is_unicode
from ._report import add_max_file_bytes

if TYPE_CHECKING:
    from .._check_report import CheckReport

__all__ = ["add_parser", "cmd_check"]


def add_parser(commands: Any, common: list[Any]) -> None:
    """Register ``check`` on the sub-command parsers."""
    check = commands.add_parser(
        "check", parents=common, help="verify design files against Theorem 1",
        description="Verify each design file: alpha_bar, C0-C5, Assumptions 2 and 3, simulation. "
        "Exit 0 if every design passes, 1 if one fails, 2 if an input is invalid.",
    )
    check.add_argument("files", nargs="*", metavar="FILE",
                       help="design files, directories (every .json/.yaml/.yml/.toml below, sorted) or globs "
                       "(default: paths in [tool.ppc-verify])")
    format_text, write_text = format_help()
    check.add_argument("--format", choices=list(FORMATS), default=DEFAULT_FORMAT, help=format_text)
    check.add_argument("--output", metavar="OUT",
                       help="write the chosen format to OUT (atomically, at the end; never one of the "
                       "input designs); the terminal gets the text report, design by design")
    check.add_argument("--write", action=ReplacingAppend, default=[], metavar="FORMAT=OUT", help=write_text)
    check.add_argument("--jobs", type=int, default=1, metavar="N",
                       help="check N designs in parallel (results keep the input order)")
    check.add_argument("--no-simulate", action="store_true",
                       help="skip the closed-loop validation simulation")
    check.add_argument("--budget", type=float, default=SYMBOLIC_BUDGET_SECONDS, metavar="SECONDS",
                       help="time budget for symbolic work per performance function (default: 10)")
    check.add_argument("--ascii", action="store_true", help="plain ASCII marks in text output")
    add_max_file_bytes(check)
    check.add_argument("--strict", action="store_true",
                       help="warnings fail the design (F1, funnel compatibility, failing or undecided)")
    check.add_argument("--allow-f1-warning", action="store_true",
                       help="F1 failing after t = 0, or undecided, is a warning and the design can pass "
                       "(default: it fails, unless --prove covers F1's window)")
    check.add_argument("--prove", action="store_true",
                       help="prove the initial state's closed loop over F1's window and report the proof; "
                       "a design without a proof fails (no prover in this version: it fails closed)")
    check.add_argument("--counterexample", metavar="OUT.json",
                       help="write the design with the counterexample's initial_state (one design only)")
    check.add_argument("--falsify", type=float, metavar="SECONDS",
                       help="also search SECONDS for a counterexample initial state (ppc-verify falsify)")


def _extra_outputs(args: argparse.Namespace, inputs: list[str]) -> list[tuple[str, str]] | str:
    """``--write FORMAT=OUT`` pairs, or why one cannot be written (checked before the work)."""
    pairs: list[tuple[str, str]] = []
    used = {os.path.abspath(args.output)} if args.output else set()
    for item in args.write:
        fmt, _, path = item.partition("=")
        if fmt not in FORMATS or not path:
            return f"--write {item!r}: expected FORMAT=OUT with FORMAT one of {', '.join(FORMATS)}"
        problem = output_problem(path, inputs=inputs, suffixes=REPORTERS[fmt].suffixes)
        if problem:
            return f"--write {problem}"
        if os.path.abspath(path) in used:
            return f"--write {path}: this file is already an output of the run"
        used.add(os.path.abspath(path))
        pairs.append((fmt, path))
    return pairs


def cmd_check(args: argparse.Namespace) -> int:
    from ..report import VerdictReporter
    from ..verdict import CheckOptions, check_inputs, expand_inputs
    from ._terminal import colourize_report

    if args.falsify is not None and not 0 < args.falsify < 1e6:
        sys.stderr.write("ppc-verify check: --falsify must be a positive number of seconds\n")
        return EXIT_INVALID
    terminal = terminal_of(args)
    items = expand_inputs(args.files, exclude=args.exclude, exclude_root=args.exclude_root)
    inputs = [item.path for item in items if item.ok]
    if args.output:
        problem = output_problem(args.output, inputs=inputs, suffixes=REPORTERS[args.format].suffixes)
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
        allow_f1_warning=args.allow_f1_warning, prove=args.prove,
    ))
    ascii_only = args.ascii or not stdout_is_unicode()
    done, interrupted, stdout_error = emit_reports(
        with_progress(reports, terminal, len(items)), total=len(items), fmt=args.format, output=args.output,
        ascii_only=ascii_only, text=VerdictReporter(ascii_only=ascii_only) if terminal.quiet else None,
        decorate=colourize_report if terminal.colour else None, extra=extra,
    )
    terminal.info(f"done: {len(done)} design(s)")
    if interrupted:
        sys.stderr.write("ppc-verify check: interrupted\n")
        return EXIT_INTERRUPTED
    if args.counterexample and _write_counterexample(done, args.counterexample) is not None:
        return EXIT_INVALID
    if stdout_error is not None:
        raise stdout_error       # every file is written: now the one line, exit 2
    return exit_code_of(done)


def _write_counterexample(reports: list[CheckReport], out: str) -> int | None:
    """Write the counterexample design of the one checked design (a note when there is none)."""
    from .._errors import InputError
    from ..design import load_design, write_counterexample_design

    if len(reports) != 1:
        sys.stderr.write("ppc-verify check: --counterexample takes exactly one design file\n")
        return EXIT_INVALID
    report = reports[0]
    found = report.compatibility.counterexample if report.compatibility is not None else None
    if found is None or report.file is None:
        sys.stderr.write("ppc-verify check: no counterexample to write (F1 does not fail at t = 0)\n")
        return None
    try:
        write_counterexample_design(load_design(report.file), found.initial_state, out)
    except (InputError, OSError) as exc:
        sys.stderr.write(f"ppc-verify check: cannot write {out}: {exc}\n")
        return EXIT_INVALID
    sys.stderr.write(f"ppc-verify check: wrote the counterexample design to {out}\n")
    return None
