"""The command line's shared options and project configuration: ``-q``, ``-v``,
``--no-config``, ``[tool.ppc-verify]`` defaults, and progress around a stream of reports.

See docs/configuration.md and docs/cli.md, "Terminal: colour, progress, -q and -v".
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .._check_report import CheckReport
from ._project import apply_config, load_config
from ._terminal import Terminal

__all__ = ["CONFIGURABLE", "ReplacingAppend", "common_options", "configure", "terminal_of", "with_progress"]

CONFIGURABLE = ("check", "report", "alpha", "synthesize", "simulate")
"""Commands that read defaults from ``[tool.ppc-verify]``."""

INPUT_COMMANDS = ("check", "report")
"""Commands whose inputs may come from the configuration's ``paths``."""


class ReplacingAppend(argparse._AppendAction):
    """A repeatable option whose first use on the command line replaces its default list (the
    configuration's), so that flags on the command line win for lists too; later uses append."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        given = f"_given_{self.dest}"
        if not getattr(namespace, given, False):
            setattr(namespace, self.dest, [])
            setattr(namespace, given, True)
        super().__call__(parser, namespace, values, option_string)


def common_options() -> argparse.ArgumentParser:
    """The parent parser of every command: ``-q``, ``-v``, ``--no-config``."""
    common = argparse.ArgumentParser(add_help=False)
    group = common.add_argument_group("terminal and configuration")
    group.add_argument("-q", "--quiet", action="store_true",
                       help="verdicts only (check: one line per design), no progress")
    group.add_argument("-v", "--verbose", action="store_true",
                       help="also print on stderr the configuration used, each design's route and timing")
    group.add_argument("--no-config", action="store_true",
                       help="ignore [tool.ppc-verify] in pyproject.toml")
    return common


def subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    for action in parser._actions:  # argparse has no public way to reach a subparser
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[command]  # type: ignore[no-any-return]
    raise KeyError(command)


def configure(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, Any]:
    """Apply the configuration to the command's parser defaults (flags given on the command line
    still win when the caller parses again). Returns ``config`` (its path or None), ``paths``
    and ``exclude``/``exclude_root`` for the inputs. Raises InputError for a bad file."""
    settings: dict[str, Any] = {"config": None, "paths": [], "exclude": [], "exclude_root": None}
    if getattr(args, "no_config", False) or args.command not in CONFIGURABLE:
        return settings
    config = load_config()
    if config is None:
        return settings
    commands = tuple(subparser_names(parser))
    special = apply_config(subparser(parser, args.command), args.command, config, commands)
    if args.command in INPUT_COMMANDS and args.command != "check":
        inherited = apply_config(argparse.ArgumentParser(add_help=False), "check",
                                 _only_inputs(config), commands)
        special = {**inherited, **special}
    settings.update(config=config.path, exclude_root=config.root, **special)
    return settings


def _only_inputs(config: Any) -> Any:
    from ._project import Config

    return Config(config.path, {k: v for k, v in config.table.items() if k in ("paths", "exclude")
                                or isinstance(v, dict)})


def subparser_names(parser: argparse.ArgumentParser) -> list[str]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices)
    return []


def terminal_of(args: argparse.Namespace) -> Terminal:
    """The terminal settings for this run (``-q``, ``-v``, colour, progress)."""
    return Terminal.detect(quiet=getattr(args, "quiet", False), verbose=getattr(args, "verbose", False))


def _route(report: CheckReport) -> str:
    """How a design was decided: ᾱ's methods and the validation simulation."""
    parts = [f"alpha_{w}: {bar.method}" for w, bar in (report.alpha_bar or {}).items()]
    sim = report.simulation
    parts.append(f"simulation {sim.status}" + (f" ({sim.runs} runs)" if sim.runs else ""))
    return "; ".join(parts)


def with_progress(
    reports: Iterator[CheckReport], terminal: Terminal, total: int, label: str = "checking"
) -> Iterator[CheckReport]:
    """The reports, unchanged, with a progress bar on stderr and ``-v`` lines per design."""
    with terminal.bar(label, total) as advance:
        last = time.monotonic()
        try:
            for report in reports:
                now = time.monotonic()
                where = report.file or report.name or "design"
                terminal.info(f"{where}: {report.verdict} in {now - last:.2f} s"
                              + ("" if report.verdict == "error" else f" ({_route(report)})"))
                last = now
                advance(Path(where).name)
                yield report
        finally:
            close = getattr(reports, "close", None)
            if close is not None:
                close()
