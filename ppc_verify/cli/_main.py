"""The ``ppc-verify`` command line: parses arguments, calls the core, prints, exits.

Exit codes: 0 every design passes, 1 a design fails, 2 invalid input (docs/cli.md).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from importlib import import_module
from typing import Any

from .._errors import InputError, OutputError
from .._version import __version__
from ._streams import EXIT_INTERRUPTED, EXIT_INVALID, GuardedStderr, silence_stdout, write_stdout

__all__ = ["EXIT_FAIL", "EXIT_INTERRUPTED", "EXIT_INVALID", "EXIT_PASS", "build_parser", "main"]  # noqa: F822

_DESCRIPTION = """\
Verify multi-agent consensus designs against Theorem 1 of Hou & Cheng (2024):
exact bounds alpha_bar from the performance functions, conditions C0-C5 with exact
slacks, the switching-topology assumptions, and the closed-loop simulation.

exit codes: 0 every design passes, 1 a design fails, 2 invalid input, 130 interrupted."""


# Each command's module, in the order of the help, and the name of its handler. A command's module
# (and what it imports: the reporters, the core) is imported only when that command runs, so
# ``--version`` and each command pay only for what they use (docs/performance.md, "Start-up").
_COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("._check", "cmd_check"),
    "alpha": ("._alpha", "cmd_alpha"),
    "synthesize": ("._synthesize", "cmd_synthesize"),
    "simulate": ("._simulate", "cmd_simulate"),
    "prove": ("._prove", "cmd_prove"),
    "falsify": ("._falsify", "run"),
    "schema": ("._schema", "cmd_schema"),
    "report": ("._report", "cmd_report"),
    "completion": ("._report", "cmd_completion"),
}


def __getattr__(name: str) -> object:
    # the exit codes, re-exported from ._streams on first use
    if name in {"EXIT_FAIL", "EXIT_INTERRUPTED", "EXIT_INVALID", "EXIT_PASS"}:
        return getattr(import_module("._streams", __package__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Parser(argparse.ArgumentParser):
    """argparse that exits with code 2 and a one-line hint (its default is also 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(EXIT_INVALID, f"{self.prog}: error: {message}\n")

    def _print_message(self, message: str, file: Any = None) -> None:
        """``--help`` and ``--version`` go through :func:`write_stdout`: standard output that
        cannot be written is an :class:`OutputError` (argparse itself ignores the failure)."""
        if not message:
            return
        if file is None or file is sys.stdout:
            write_stdout(message)
        else:
            file.write(message)


def _add_command(commands: Any, common: list[Any], name: str) -> None:
    """Register the sub-parser(s) of the command ``name`` (``report`` registers ``completion`` too)."""
    module = import_module(_COMMANDS[name][0], __package__)
    if name == "report":
        module.add_report_parsers(commands, common)
    elif name != "completion":
        module.add_parser(commands, common)


def build_parser(only: str | None = None, *, commands_too: bool = True) -> argparse.ArgumentParser:
    """The whole parser; with ``only``, that command's sub-parser in full and the others as bare
    names (their modules not imported); without ``commands_too``, ``--version`` alone."""
    parser = _Parser(
        prog="ppc-verify", description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"ppc-verify {__version__}")
    if not commands_too:
        return parser
    from ._options import common_options

    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    common: list[Any] = [common_options()]
    wanted = "report" if only == "completion" else only
    for name in _COMMANDS:
        if wanted is None or name == wanted:
            _add_command(commands, common, name)
        elif name not in commands.choices:
            commands.add_parser(name)  # never shown: a command was named, so no list is printed
    return parser


def _named_command(arguments: list[str]) -> str | None:
    """The command when the line starts with one (then only its parser is needed), else None."""
    if arguments and arguments[0] in _COMMANDS:
        return arguments[0]
    return None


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


def _handler(command: str) -> Callable[[argparse.Namespace], int]:
    module_name, function = _COMMANDS[command]
    handler: Callable[..., int] = getattr(import_module(module_name, __package__), function)
    if command != "falsify":
        return handler
    return lambda args: handler(args, write_stdout)


def _parse(argv: Sequence[str] | None) -> argparse.Namespace | int:
    """Parse the command line with the project's ``[tool.ppc-verify]`` defaults under it."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    if arguments[:1] == ["--version"]:
        build_parser(commands_too=False).parse_args(arguments)
    if "alpha" in arguments:
        from ._alpha import expression_after_dashes

        arguments = expression_after_dashes(arguments)
    parser = build_parser(_named_command(arguments))
    args = parser.parse_args(arguments)
    from ._options import configure, terminal_of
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
    """Run the command line; returns the exit code.

    Standard error is guarded (:class:`GuardedStderr`): when it is closed or cannot be written
    the command still runs, writes its files and prints its result, and exits 2 (a diagnostic
    was lost), never with a traceback or an exit code that reads as a verdict."""
    if isinstance(sys.stderr, GuardedStderr):
        return _main(argv)
    guard, previous = GuardedStderr(sys.stderr), sys.stderr
    sys.stderr = guard
    try:
        code = _main(argv)
    finally:
        sys.stderr = previous
    return EXIT_INVALID if guard.failed and code != EXIT_INTERRUPTED else code


def _main(argv: Sequence[str] | None) -> int:
    try:
        args = _parse(argv)
    except OutputError as exc:   # --help or --version to a closed pipe or a full device
        silence_stdout()
        sys.stderr.write(f"ppc-verify: {exc}\n")
        return EXIT_INVALID
    if isinstance(args, int):
        return args
    problem = _usage_problem(args)
    if problem:
        sys.stderr.write(f"ppc-verify {args.command}: {problem}\n")
        return EXIT_INVALID
    handler = _handler(args.command)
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
