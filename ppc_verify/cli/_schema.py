"""``ppc-verify schema``: print a JSON Schema (see docs/cli.md, "schema")."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ._output import EXIT_PASS, write_stdout

__all__ = ["add_parser", "cmd_schema"]


def add_parser(commands: Any, common: list[Any]) -> None:
    """Register ``schema`` on the sub-command parsers."""
    schema = commands.add_parser(
        "schema", parents=common, help="print a JSON Schema",
        description="Print the JSON Schema of the design file or of the check report.",
    )
    schema.add_argument("which", nargs="?", choices=["design", "report", "certificate", "proof"], default="design")


def cmd_schema(args: argparse.Namespace) -> int:
    from ..report import schema_of

    write_stdout(json.dumps(schema_of(args.which), indent=2, ensure_ascii=False) + "\n")
    return EXIT_PASS
