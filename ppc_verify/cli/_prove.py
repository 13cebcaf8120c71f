"""``ppc-verify prove``: parser and command (see docs/proof.md, "CLI"). It parses, calls
`ppc_verify.proof.prove` and prints; progress goes to stderr.

Exit codes: 0 proven, 1 refuted, 3 undecided, 2 invalid input.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ._output import EXIT_FAIL, EXIT_INVALID, EXIT_PASS, output_problem, write_stdout

__all__ = ["EXIT_UNDECIDED", "add_parser", "cmd_prove"]

EXIT_UNDECIDED = 3
"""Neither proven nor refuted (the budget, a limit, or an enclosure too wide to decide)."""


def add_parser(commands: Any, common: list[Any]) -> None:
    """Register ``prove`` on the sub-command parsers."""
    p = commands.add_parser(
        "prove", parents=common, help="prove or refute the funnels by rigorous enclosures of the closed loop",
        description="Enclose every solution of the closed loop from a set of initial states rigorously "
        "(validated Taylor integration in arb ball arithmetic) and decide: proven (every active edge "
        "stays inside both funnels on [0, T] with a certified margin, Assumption 3 holds at every "
        "switch), refuted (a certified breach or Assumption 3 violation), or undecided. "
        "Exit 0 proven, 1 refuted, 3 undecided, 2 invalid input.",
    )
    p.add_argument("file", metavar="FILE", help="design file")
    p.add_argument("--horizon", metavar="T", help="exact horizon in seconds (default: simulation.horizon)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--radius", metavar="R", help="the initial state ± R in every coordinate (exact)")
    group.add_argument("--box", metavar="FILE",
                       help='a JSON box {"lower": {"x", "v"}, "upper": {"x", "v"}} of initial states')
    group.add_argument("--region", metavar="C",
                       help="the falsifier's admissible region scaled by C in (0, 1): every state with "
                       "|ŷ|, |ẑ| ≤ C on the first graph at t = 0 (exact; with --find-region the largest C tried)")
    p.add_argument("--find-region", action="store_true",
                   help="the largest C proven, by bisection over full proofs (every C tried is reported); "
                   "not with --radius or --box")
    p.add_argument("--region-steps", type=int, default=6, metavar="K",
                   help="bisection steps after the first C of --find-region (default: 6)")
    p.add_argument("--budget", type=float, default=120.0, metavar="S", help="seconds in all (default: 120)")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="pieces in N local processes")
    p.add_argument("--dask-scheduler", metavar="ADDRESS", help="send pieces to an existing Dask cluster")
    p.add_argument("--max-pieces", type=int, default=64, metavar="K", help="split a box into at most K pieces")
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("-o", "--output", metavar="OUT.json", help="write the JSON result to OUT.json")
    p.add_argument("--plot", metavar="OUT.png",
                   help="draw the enclosure bands of ŷ and ẑ of the worst edges against ±1 (needs matplotlib)")


def _progress(p: Any) -> None:
    if p.scale is not None:
        sys.stderr.write(f"prove: region c = {p.scale}: {p.outcome}\n")
        sys.stderr.flush()
        return
    sys.stderr.write(f"prove: {p.done} pieces decided, {p.open} open (proven {p.proven:.1%}, "
                     f"refuted {p.refuted:.1%}, undecided {p.undecided:.1%})\n")
    sys.stderr.flush()


def cmd_prove(args: argparse.Namespace) -> int:
    from .._atomic import check_writable, write_text_atomic
    from .._errors import InputError, PPCVerifyError
    from ..design import load_design
    from ..proof import prove
    from ..report import render_proof

    written = ""
    try:
        if args.find_region and (args.radius is not None or args.box is not None):
            flag = "--radius" if args.radius is not None else "--box"
            raise InputError(f"--find-region cannot be combined with {flag}: it searches the admissible region")
        if args.output and (problem := check_writable(args.output)):
            raise InputError(f"-o: {problem}")
        if args.plot:
            from ..report import plot_format_problem

            if problem := (plot_format_problem(args.plot) or output_problem(args.plot, inputs=[args.file])):
                raise InputError(f"--plot {problem}")
        design = load_design(args.file)
        result = prove(design, horizon=args.horizon, radius=args.radius, box=args.box, region=args.region,
                       find_region=args.find_region, region_steps=args.region_steps, budget=args.budget,
                       workers=args.workers, dask_scheduler=args.dask_scheduler, max_pieces=args.max_pieces,
                       progress=_progress, bands=bool(args.plot))
        data = result.to_json()
        text = json.dumps(data, indent=2, ensure_ascii=False) + "\n"
        if args.output:
            write_text_atomic(args.output, text)
        if args.plot:
            from ..report import plot_proof

            written = f"  wrote plot to {plot_proof(data, args.plot)}\n"
    except PPCVerifyError as exc:
        sys.stderr.write(f"ppc-verify prove: {exc}\n")
        return EXIT_INVALID
    except OSError as exc:
        sys.stderr.write(f"ppc-verify prove: {exc}\n")
        return EXIT_INVALID
    write_stdout(text if args.format == "json" else render_proof(result) + written)
    return {"proven": EXIT_PASS, "refuted": EXIT_FAIL}.get(result.status, EXIT_UNDECIDED)
