"""The ``ppc-verify`` command line: parses arguments, calls the core, prints, exits.

Exit codes: 0 every design passes, 1 a design fails, 2 invalid input (docs/cli.md).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from .._errors import InputError, OutputError
from .._version import __version__
from . import _alpha as alpha_command
from . import _check as check_command
from . import _prove as prove_command
from . import _schema as schema_command
from . import _simulate as simulate_command
from . import _synthesize as synthesize_command
from ._alpha import expression_after_dashes
from ._options import common_options, configure, terminal_of
from ._output import (
    EXIT_FAIL,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_PASS,
    silence_stdout,
    write_stdout,
)
from ._report import add_report_parsers, cmd_completion, cmd_report

__all__ = ["EXIT_FAIL", "EXIT_INTERRUPTED", "EXIT_INVALID", "EXIT_PASS", "build_parser", "main"]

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

    check_command.add_parser(commands, common)
    alpha_command.add_parser(commands, common)
    synthesize_command.add_parser(commands, common)
    simulate_command.add_parser(commands, common)
    prove_command.add_parser(commands, common)

    from ._falsify import add_parser as add_falsify_parser

    add_falsify_parser(commands)

    schema_command.add_parser(commands, common)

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


def _cmd_falsify(args: argparse.Namespace) -> int:
    from ._falsify import run

    return run(args, write_stdout)


def _parse(argv: Sequence[str] | None) -> argparse.Namespace | int:
    """Parse the command line with the project's ``[tool.ppc-verify]`` defaults under it."""
    parser = build_parser()
    arguments = expression_after_dashes(list(sys.argv[1:] if argv is None else argv))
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
        "check": check_command.cmd_check,
        "alpha": alpha_command.cmd_alpha,
        "synthesize": synthesize_command.cmd_synthesize,
        "simulate": simulate_command.cmd_simulate,
        "prove": prove_command.cmd_prove,
        "falsify": _cmd_falsify,
        "schema": schema_command.cmd_schema,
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
