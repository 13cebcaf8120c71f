"""``ppc-verify falsify``: the command line of the falsifier (parses, calls the core, prints).

Exit codes: 1 a counterexample was found (``-o`` writes the design with it as
``initial_state``), 0 none was found (evidence, not a proof), 2 invalid input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from ._output import EXIT_FAIL, EXIT_INVALID, EXIT_PASS

__all__ = ["add_parser", "run"]


def add_parser(commands: Any) -> None:
    """Register ``falsify`` on the CLI's sub-command parsers."""
    from ..falsification._defaults import DEFAULT_BATCH, DEFAULT_BUDGET, DEFAULT_POPULATION, DEFAULT_REGION

    p = commands.add_parser(
        "falsify", help="search admissible initial states for a counterexample",
        description="Search initial states inside the funnels (on the first graph at t = 0) for one "
        "from which the closed loop leaves a funnel: a space-filling start, then CMA-ES on the "
        "robustness, populations simulated in batches. Exit 1 when a counterexample is found, "
        "0 when none was found within the budget (evidence, not a proof), 2 on invalid input.",
    )
    p.add_argument("file", metavar="FILE", help="design file")
    p.add_argument("--budget", type=float, default=DEFAULT_BUDGET, metavar="S",
                   help=f"seconds of search (default: {DEFAULT_BUDGET:g})")
    p.add_argument("--max-sims", type=int, metavar="N", help="stop after N simulations")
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
    p.add_argument("--find-region", action="store_true",
                   help="bisect the largest region c without a violation (the empirical safe region)")


def _progress(p: Any) -> None:
    best = "—" if not math.isfinite(p.best_robustness) else f"{p.best_robustness:.4g}"
    line = (f"falsify: {p.simulations} simulations, best robustness {best}, "
            f"{p.rate:.1f} simulations/s ({p.phase})")
    line = f"falsify: {p.note}" if p.note else line
    if sys.stderr.isatty():
        sys.stderr.write("\r" + line.ljust(78))
    else:
        sys.stderr.write(line + "\n")
    sys.stderr.flush()


def _options(args: argparse.Namespace) -> dict[str, Any]:
    return {"max_sims": args.max_sims, "seed": args.seed, "population": args.population,
            "batch": args.batch, "workers": args.workers, "dask_scheduler": args.dask_scheduler,
            "progress": _progress}


def run(args: argparse.Namespace, write: Any) -> int:
    """Run ``falsify`` for parsed ``args``; ``write`` prints to stdout. Returns the exit code."""
    from .._atomic import check_writable
    from .._errors import InputError, PPCVerifyError
    from ..design._model import load_design
    from ..falsification._search import falsify, find_region

    try:
        if args.output and (problem := check_writable(args.output)):
            raise InputError(f"-o: {problem}")
        design = load_design(args.file)
        if args.find_region:
            region = find_region(design, budget=args.budget, region=args.region, **_options(args))
            _end_progress()
            data = region.to_json()
            write(json.dumps(data, indent=2, ensure_ascii=False) + "\n" if args.format == "json"
                  else _region_text(data))
            return EXIT_PASS
        result = falsify(design, budget=args.budget, region=args.region, all_violations=args.all,
                         **_options(args))
        _end_progress()
        if args.output and result.counterexamples:
            _write_counterexample(design, result, args.output)
    except PPCVerifyError as exc:
        _end_progress()
        sys.stderr.write(f"ppc-verify falsify: {exc}\n")
        return EXIT_INVALID
    data = result.to_json()
    if args.format == "json":
        write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    else:
        text = _text(args.file, data)
        if args.output and result.counterexamples:
            text += f"  wrote {args.output} (check fails on it)\n"
        write(text)
    return EXIT_FAIL if result.status == "counterexample" else EXIT_PASS


def _end_progress() -> None:
    if sys.stderr.isatty():
        sys.stderr.write("\n")


def _write_counterexample(design: Any, result: Any, output: str) -> None:
    """The design (exact numbers as written) with the counterexample's ``initial_state``, atomically."""
    from .._atomic import write_text_atomic
    from .._errors import InputError

    data = design.model_dump(mode="json", by_alias=True, exclude_unset=True)
    data["initial_state"] = result.counterexamples[0].initial_state(result.dimension)
    try:
        write_text_atomic(output, json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    except OSError as exc:
        raise InputError(f"cannot write {output}: {exc.strerror or exc}") from None


def _text(file: str, data: dict[str, Any]) -> str:
    lines = [f"falsify {file}: {data['status']} after {data['simulations']} simulations "
             f"({data['seconds']:.3g} s, stopped: {data['stopped']})", f"  {data['message']}"]
    state = data["initial_state"]
    if state is not None:
        label = "least robust initial state" if data["status"] == "none-found" else "initial state"
        lines.append(f"  {label}: x = {state['x']}, v = {state['v']}")
    if data["t_event"] is not None:
        kind = "leaves" if data["status"] == "counterexample" else "switches in outside"
        lines.append(f"  edge {data['edge']} {kind} its {data['which']} funnel at t = {data['t_event']:.9g}")
    if data["min_robustness"] is not None:
        lines.append(f"  min robustness {data['min_robustness']:.6g}")
    counts = data["counts"]
    lines.append(f"  runs: {counts.get('ok', 0)} inside, {counts.get('counterexample', 0)} counterexamples, "
                 f"{counts.get('assumption3-violation', 0)} assumption-3 violations, "
                 f"{counts.get('error', 0)} not completed")
    search = data["search"]
    lines.append(f"  search: {search['space']}; seed {search['seed']}, population {search['population']}, "
                 f"{search['engine']}")
    return "\n".join(lines) + "\n"


def _region_text(data: dict[str, Any]) -> str:
    safe = data["safe_region"]
    lines = [f"empirical safe region: c = {safe:.6g}" if safe is not None
             else "empirical safe region: none found (a violation at every probed c)",
             f"  {data['message']}"]
    lines += [f"  c = {p['region']:.6g}: {p['status']} ({p['simulations']} simulations)" for p in data["probes"]]
    return "\n".join(lines) + "\n"
