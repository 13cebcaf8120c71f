"""The ``report`` and ``completion`` commands of the command line (see docs/cli.md, "report:
one HTML page" and "Shell completion")."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .._atomic import write_text_atomic
from .._budget import SYMBOLIC_BUDGET_SECONDS
from ._options import terminal_of
from ._output import EXIT_INVALID, EXIT_PASS, exit_code_of, output_problem, write_stdout

__all__ = ["add_report_parsers", "cmd_completion", "cmd_report"]


def add_max_file_bytes(parser: argparse.ArgumentParser) -> None:
    from .._limits import MAX_FILE_BYTES

    parser.add_argument("--max-file-bytes", type=int, default=MAX_FILE_BYTES, metavar="BYTES",
                        help=f"refuse design files larger than this (default: {MAX_FILE_BYTES})")


def add_report_parsers(commands: Any, common: list[Any]) -> None:
    """The ``report`` and ``completion`` subcommands."""
    report = commands.add_parser(
        "report", parents=common, help="one self-contained HTML page: verdicts, conditions, funnel plots",
        description="Check each design as check does and write one HTML page (no network needed): "
        "verdict, alpha_bar, every condition with its slack and fix, the assumptions, the funnel "
        "plots (inline SVG) and the certificate when present. Exit codes as for check.",
    )
    report.add_argument("files", nargs="*", metavar="FILE",
                        help="design files, directories or globs (default: paths in [tool.ppc-verify])")
    report.add_argument("-o", "--output", metavar="OUT.html", default="report.html",
                        help="the page to write (default: report.html)")
    report.add_argument("--title", default="ppc-verify report", help="the page title")
    report.add_argument("--no-plots", action="store_true", help="leave out the funnel plots (no extra simulation)")
    report.add_argument("--no-simulate", action="store_true", help="skip the validation simulation")
    report.add_argument("--budget", type=float, default=SYMBOLIC_BUDGET_SECONDS, metavar="SECONDS",
                        help="time budget for symbolic work per performance function (default: 10)")
    report.add_argument("--jobs", type=int, default=1, metavar="N", help="check N designs in parallel")
    add_max_file_bytes(report)

    completion = commands.add_parser(
        "completion", help="print a shell completion script (bash, zsh, fish)",
        description='Print the completion script of a shell: eval "$(ppc-verify completion bash)" in '
        "~/.bashrc, ppc-verify completion zsh > ~/.zfunc/_ppc-verify, ppc-verify completion fish > "
        "~/.config/fish/completions/ppc-verify.fish.",
    )
    completion.add_argument("shell", choices=["bash", "zsh", "fish"])


def cmd_report(args: argparse.Namespace) -> int:
    from ..report import HtmlReporter, report_entries, summary_line
    from ..verdict import CheckOptions, expand_inputs

    terminal = terminal_of(args)
    items = expand_inputs(args.files, exclude=args.exclude, exclude_root=args.exclude_root)
    problem = output_problem(args.output, inputs=[item.path for item in items if item.ok],
                             suffixes=HtmlReporter.suffixes)
    if problem:
        sys.stderr.write(f"ppc-verify report: --output {problem}\n")
        return EXIT_INVALID
    entries = []
    with terminal.bar("report", len(items)) as advance:
        options = CheckOptions(simulate=not args.no_simulate, budget_seconds=args.budget, jobs=args.jobs,
                               max_file_bytes=args.max_file_bytes)
        for entry in report_entries(items, options, plots=not args.no_plots):
            note = f"; {entry.plot_note}" if entry.plot_note else ""
            terminal.info(f"{entry.report.file}: {entry.report.verdict}{note}")
            advance(entry.report.file or "")
            entries.append(entry)
    write_text_atomic(args.output, HtmlReporter(title=args.title).render_entries(entries))
    reports = [entry.report for entry in entries]
    if not terminal.quiet:
        write_stdout(f"wrote {args.output}: {summary_line(reports)}\n")
    return exit_code_of(reports)


def cmd_completion(args: argparse.Namespace) -> int:
    from ._completion import completion_script
    from ._main import build_parser

    write_stdout(completion_script(build_parser(), args.shell))
    return EXIT_PASS


