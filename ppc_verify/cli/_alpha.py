"""``ppc-verify alpha``: parser and command, and the rule that lets an expression start with a
minus sign (see docs/cli.md, "alpha")."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from .._budget import SYMBOLIC_BUDGET_SECONDS
from ._output import EXIT_FAIL, EXIT_INVALID, EXIT_PASS, write_stdout

__all__ = ["ALPHA_VALUE_OPTIONS", "add_parser", "cmd_alpha", "expression_after_dashes"]

ALPHA_VALUE_OPTIONS = ("--format", "--budget")
"""The options of ``alpha`` that take a value (see :func:`expression_after_dashes`)."""


def add_parser(commands: Any, common: list[Any]) -> None:
    """Register ``alpha`` on the sub-command parsers."""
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
    alpha.add_argument("--budget", type=float, default=SYMBOLIC_BUDGET_SECONDS, metavar="SECONDS",
                       help="time budget (default: 10)")


def cmd_alpha(args: argparse.Namespace) -> int:
    from .._errors import InputError
    from ..bounds import alpha_bar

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


def expression_after_dashes(argv: list[str]) -> list[str]:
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
            if "=" not in token and any(o.startswith(token) for o in ALPHA_VALUE_OPTIONS):
                value = next(rest, None)
                if value is not None:
                    kept.append(value)
        elif token.startswith("-") and len(token) > 1 and token != "-h":
            expressions.append(token)
        else:
            kept.append(token)
    return kept + ["--", *expressions] if expressions else kept
