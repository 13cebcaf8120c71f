"""``ppc-verify synthesize``: parser and command (see docs/cli.md, "synthesize")."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from .._atomic import write_text_atomic
from .._errors import OutputError
from ..synthesis import OBJECTIVE_REGISTRY
from ..synthesis import cli_help as objective_help
from ._options import ReplacingAppend, terminal_of
from ._output import EXIT_FAIL, EXIT_INVALID, EXIT_PASS, output_problem, stdout_is_unicode, write_stdout
from ._report import add_max_file_bytes

__all__ = ["add_parser", "cmd_synthesize", "design_json", "quiet"]


def add_parser(commands: Any, common: list[Any]) -> None:
    """Register ``synthesize`` on the sub-command parsers."""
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
    synth.add_argument("--objective", choices=list(OBJECTIVE_REGISTRY), default="balanced",
                       help=objective_help())
    synth.add_argument("--funnel-rates", action="store_true",
                       help="also choose the rates of exponential-family performance functions so that "
                       "funnel compatibility (F1) holds; bound them with --bound rate_y=LO:HI, rate_z=LO:HI")
    synth.add_argument("--margin", metavar="M", help="required margin (default 1.01 for min-phi/repair)")
    synth.add_argument("--format", choices=["text", "json"], default="text")
    synth.add_argument("--no-simulate", action="store_true",
                       help="skip the validation simulation of the certificate")
    synth.add_argument("--ascii", action="store_true", help="plain ASCII marks in text output")
    add_max_file_bytes(synth)


def cmd_synthesize(args: argparse.Namespace) -> int:
    from .._errors import InputError
    from .._numbers import parse_exact
    from ..design import load_design
    from ..report import render_synthesis
    from ..synthesis import parse_bound, parse_fix, search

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
        write_stdout(quiet(args, text))
    return EXIT_PASS if result.flies else EXIT_FAIL


def quiet(args: argparse.Namespace, text: str) -> str:
    """The text, or with ``-q`` its first line only (the outcome)."""
    text = text.rstrip("\n")
    return (text.split("\n", 1)[0] if getattr(args, "quiet", False) else text) + "\n"


def design_json(design: object) -> str:
    """A design file's text, with exact numbers (as strings where not integral)."""
    data = design.model_dump(mode="json", by_alias=True, exclude_unset=True)  # type: ignore[attr-defined]
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"
