"""``ppc-verify falsify``: the command line of the falsifier (parses, calls the core, prints).

Exit codes: 1 a counterexample was found (``-o`` writes the design with it as
``initial_state``), 0 none was found (evidence, not a proof), 2 invalid input, 130 interrupted
(the result so far is printed).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ._output import EXIT_FAIL, EXIT_INTERRUPTED, EXIT_INVALID, EXIT_PASS

__all__ = ["add_parser", "run"]


def add_parser(commands: Any, common: list[Any]) -> None:
    """Register ``falsify`` on the CLI's sub-command parsers (``common``: ``-q``, ``-v``, ``--no-config``)."""
    from ..falsification import DEFAULT_BATCH, DEFAULT_BUDGET, DEFAULT_POPULATION, DEFAULT_REGION, OBJECTIVES

    p = commands.add_parser(
        "falsify", parents=common, help="search admissible initial states for a counterexample",
        description="Search initial states inside the funnels (on the first graph at t = 0) for one "
        "from which the closed loop leaves a funnel: a space-filling start, then CMA-ES on the "
        "robustness, populations simulated in batches. Exit 1 when a counterexample is found, "
        "0 when none was found within the budget (evidence, not a proof), 2 on invalid input, "
        "130 when interrupted (the result so far is printed). With --max-sims and no --budget the "
        "search runs to the count, so its result is the same on every machine.",
    )
    p.add_argument("file", metavar="FILE", help="design file")
    # dest: not ``budget``, which the CLI checks as check's symbolic budget (a float, never None)
    p.add_argument("--budget", dest="search_budget", type=float, default=None, metavar="S",
                   help=f"seconds of search (default: {DEFAULT_BUDGET:g}; none with --max-sims, which then "
                   "decides alone)")
    p.add_argument("--max-sims", type=int, metavar="N",
                   help="stop after N simulations; without --budget, no time limit: the same result on "
                   "every machine")
    p.add_argument("--region", type=float, default=DEFAULT_REGION, metavar="c",
                   help=f"search |ŷ|, |ẑ| <= c on the first graph at t = 0 (default: {DEFAULT_REGION:g})")
    p.add_argument("--seed", type=int, default=0, metavar="K", help="seed of the search (default: 0)")
    p.add_argument("--population", type=int, default=DEFAULT_POPULATION, metavar="P",
                   help=f"initial states per generation (default: {DEFAULT_POPULATION})")
    p.add_argument("--batch", type=int, default=DEFAULT_BATCH, metavar="B",
                   help=f"initial states integrated together, one work unit (default: {DEFAULT_BATCH})")
    p.add_argument("-o", "--output", metavar="COUNTEREXAMPLE.json",
                   help="write the design with the counterexample as its initial_state")
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("--all", action="store_true", help="go on after the first counterexample")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="simulate work units in N local processes (default: 1, this process)")
    p.add_argument("--dask-scheduler", metavar="ADDRESS",
                   help="send work units to an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    p.add_argument("--objective", choices=list(OBJECTIVES), default=next(iter(OBJECTIVES)),
                   help="what the search looks for: funnels (robustness 1 - max(|yhat|, |zhat|), the default) "
                        "or control (robustness u_max - peak |u|; needs limits.u_max)")
    p.add_argument("--find-region", action="store_true",
                   help="bisect the largest region c without a violation (the empirical safe region)")


def _progress(p: Any) -> None:
    from ..report import render_progress

    line = f"falsify: {p.note}" if p.note else render_progress(p)
    if sys.stderr.isatty():
        sys.stderr.write("\r" + line.ljust(78))
    else:
        sys.stderr.write(line + "\n")
    sys.stderr.flush()


def _options(args: argparse.Namespace) -> dict[str, Any]:
    return {"max_sims": args.max_sims, "seed": args.seed, "population": args.population,
            "objective": args.objective,
            "batch": args.batch, "workers": args.workers, "dask_scheduler": args.dask_scheduler,
            "progress": None if getattr(args, "quiet", False) else _progress}


def run(args: argparse.Namespace, write: Any) -> int:
    """Run ``falsify`` for parsed ``args``; ``write`` prints to stdout. Returns the exit code."""
    from .._errors import InputError, PPCVerifyError
    from ..design import load_design
    from ..falsification import FalsifyStatus, RegionInterrupted, SearchInterrupted, falsify, find_region
    from ..report import render_falsify, render_region
    from ._output import _sigint_deferred, output_problem
    from ._synthesize import quiet

    interrupted = False
    try:
        if args.output and (problem := output_problem(args.output, inputs=[args.file])):
            raise InputError(f"-o: {problem}")
        design = load_design(args.file)
        if args.find_region:
            try:
                region = find_region(design, budget=args.search_budget, region=args.region, **_options(args))
            except RegionInterrupted as stop:
                region, interrupted = stop.result, True
            _end_progress()
            write(_json(region.to_json()) if args.format == "json" else quiet(args, render_region(region)))
            if interrupted:
                sys.stderr.write("ppc-verify falsify: interrupted\n")
                return EXIT_INTERRUPTED
            return EXIT_PASS
        try:
            result = falsify(design, budget=args.search_budget, region=args.region, all_violations=args.all,
                             **_options(args))
        except SearchInterrupted as stop:
            result, interrupted = stop.result, True
        _end_progress()
        with _sigint_deferred():   # a second Ctrl-C does not cut the output file or the result short
            written = _write_output(args.output, design, result)
    except PPCVerifyError as exc:
        _end_progress()
        sys.stderr.write(f"ppc-verify falsify: {exc}\n")
        return EXIT_INVALID
    write(_json(result.to_json()) if args.format == "json"
          else quiet(args, render_falsify(args.file, result, written=written)))
    if written is None and args.output:
        sys.stderr.write(f"ppc-verify falsify: no counterexample, {args.output} not written"
                         + (" (the file of an earlier run was removed)" if _removed_stale(args.output) else "")
                         + "\n")
    if interrupted:
        sys.stderr.write("ppc-verify falsify: interrupted\n")
        return EXIT_INTERRUPTED
    return EXIT_FAIL if result.status is FalsifyStatus.COUNTEREXAMPLE else EXIT_PASS


def _write_output(output: str | None, design: Any, result: Any) -> str | None:
    """``-o``: write the design with the first counterexample as its initial state; the path
    written, or None when there is no counterexample (or no ``-o``)."""
    from .._errors import InputError
    from ..design import write_counterexample_design

    if not output or not result.counterexamples:
        return None
    state = result.counterexamples[0].initial_state(result.dimension)
    try:
        write_counterexample_design(design, state, output)
    except OSError as exc:
        raise InputError(f"cannot write {output}: {exc.strerror or exc}") from None
    return output


def _removed_stale(output: str) -> bool:
    """Remove the regular file ``output`` (a counterexample of an earlier run that would be
    taken for this run's); whether there was one."""
    import os

    try:
        if not os.path.isfile(output) or os.path.islink(output):
            return False
        os.unlink(output)
    except OSError:
        return False
    return True


def _json(data: dict[str, Any]) -> str:
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"


def _end_progress() -> None:
    if sys.stderr.isatty():
        sys.stderr.write("\n")
