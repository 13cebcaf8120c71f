"""Falsification throughput: simulations per second on the paper's example (5 agents, 5 s),
batched (`simulate_batch`) against one `simulate` at a time, side by side in one run.

Run: ``python benchmarks/bench_falsify.py [--states 64] [--repeat 3] [--workers 2] [--cold] [--json]``.

Two workloads of ``--states`` initial states each:

- ``search``: the falsifier's own start population (a scrambled Halton sequence over the search
  space, region 0.999) — most runs end early, at a breach or an assumption-3 violation;
- ``sampled``: the validation sampler's states (``|ŝ| < 0.9`` on the first graph) — most runs
  cover the whole 5 s horizon.

For each: one `simulate` at a time; `simulate_batch` (the compiled kernel when numba is
installed) in units of 16, 64 (when fewer than the states) and all states in this process; the
numpy path (``compiled=False``) in units of all states; and the falsifier's path (its default
units through a process pool of ``--workers``).
The first compiled call of the process (numba compiling the kernel, or loading it from its disk
cache) is timed apart and not part of any rate; ``--cold`` points numba at an empty cache
directory first, so that it measures the compilation.
Every mode runs ``--repeat`` times, the modes interleaved round by round (so a change of the
machine's load hits all of them alike), and the table shows each mode's median. Every batched
result is compared with the one-at-a-time result (status; event time within 1e-6), and the
column ``alone`` counts the copies a batch handed to `simulate` (stiff on the numpy path, or
failed). The load average is read at the start and at the end (the machine is shared).
Targets: ≥ 30 × the one-at-a-time rate and ≥ 100 simulations per second on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import ppc_verify as pv  # noqa: E402
from ppc_verify.design import sample_initial_states  # noqa: E402
from ppc_verify.falsification import (  # noqa: E402
    DEFAULT_BATCH,  # noqa: E402
    SearchSpace,  # noqa: E402
    design_payload,
    evaluate_population,
    open_executor,
)

EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
TARGET_RATIO, TARGET_RATE = 30.0, 100.0


def workloads(design: pv.Design, count: int) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    from scipy.stats import qmc

    space = SearchSpace(design)
    points = 2.0 * qmc.Halton(d=space.dimension, scramble=True, rng=0).random(count) - 1.0
    return {"search": space.states(points), "sampled": sample_initial_states(design, count, 0)}


def _timed(fn: Any) -> tuple[float, Any]:
    started = time.perf_counter()
    out = fn()
    return time.perf_counter() - started, out


def _agree(batch: list[pv.SimulationResult], alone: list[pv.SimulationResult]) -> bool:
    return all(b.status == a.status and (a.t_event is None or abs(b.t_event - a.t_event) <= 1e-6)  # type: ignore[operator]
               for b, a in zip(batch, alone, strict=True))


def _modes(design: pv.Design, states: list[Any], executor: Any, engine: str) -> dict[str, Any]:
    """Each mode of one workload: a function returning its results (None: not compared)."""
    payload = design_payload(design)
    modes: dict[str, Any] = {
        "one simulate at a time": lambda: [pv.simulate(design, initial_state=s) for s in states]}
    for unit in sorted({u for u in (DEFAULT_BATCH, 64) if u < len(states)} | {len(states)}):
        modes[f"simulate_batch, units of {unit}"] = lambda unit=unit: [
            r for k in range(0, len(states), unit) for r in pv.simulate_batch(design, states[k:k + unit])]
    modes[f"numpy path, units of {len(states)}"] = lambda: pv.simulate_batch(design, states, compiled=False)
    modes[f"falsifier: units of {DEFAULT_BATCH}, {engine}"] = lambda: evaluate_population(
        executor, payload, states, DEFAULT_BATCH, 600.0) and None
    return modes


def measure(count: int = 64, workers: int = 2, repeat: int = 3) -> dict[str, Any]:
    design = pv.load_design(EXAMPLE)
    pv.simulate_batch(design, sample_initial_states(design, 2, 1), compiled=False)  # imports, first lambdify
    first_call, _ = _timed(lambda: pv.simulate_batch(design, sample_initial_states(design, 2, 1)))
    load_start = os.getloadavg()
    rows: list[dict[str, Any]] = []
    with open_executor(workers) as (executor, engine):
        evaluate_population(executor, design_payload(design), sample_initial_states(design, workers, 1), 1,
                            120.0)  # start the workers
        for name, states in workloads(design, count).items():
            modes = _modes(design, states, executor, engine)
            times: dict[str, list[float]] = {mode: [] for mode in modes}
            agree: dict[str, bool | None] = {}
            by_simulate: dict[str, int | None] = {}
            for _ in range(repeat):
                alone = None
                for mode, run in modes.items():
                    seconds, out = _timed(run)
                    times[mode].append(seconds)
                    by_simulate[mode] = None if out is None or alone is None else sum(
                        not r.stats.method.startswith("DOP5") for r in out)
                    alone = out if alone is None else alone
                    agree[mode] = None if out is None else (agree.get(mode, True) and _agree(out, alone))
            base = statistics.median(times["one simulate at a time"])
            for mode, values in times.items():
                median = statistics.median(values)
                rows.append({"workload": name, "mode": mode, "seconds": median, "runs": values,
                             "agree": agree[mode], "rate": count / median, "ratio": base / median,
                             "finished_alone": by_simulate[mode]})
    return {"states": count, "workers": workers, "repeat": repeat, "rows": rows, "first_compiled_call": first_call,
            "numba_cache": os.environ.get("NUMBA_CACHE_DIR", "in-tree __pycache__"),
            "load_average_start": [round(x, 2) for x in load_start],
            "load_average_end": [round(x, 2) for x in os.getloadavg()],
            "cpus": os.cpu_count(), "python": platform.python_version()}


def _lines(result: dict[str, Any]) -> Iterator[str]:
    yield f"{'workload':<8}  {'mode':<48}  {'median s':>8}  {'sims/s':>7}  {'ratio':>6}  agrees  alone"
    for row in result["rows"]:
        agree = "-" if row["agree"] is None else ("yes" if row["agree"] else "NO")
        alone = "-" if row["finished_alone"] is None else str(row["finished_alone"])
        yield (f"{row['workload']:<8}  {row['mode']:<48}  {row['seconds']:8.2f}  {row['rate']:7.1f}  "
               f"{row['ratio']:5.1f}x  {agree:<6}  {alone}")
    best = max(result["rows"], key=lambda r: r["rate"])
    yield ""
    yield (f"best: {best['rate']:.1f} sims/s, {best['ratio']:.1f}x one at a time ({best['workload']}, {best['mode']}); "
           f"targets {TARGET_RATE:.0f} sims/s: {'met' if best['rate'] >= TARGET_RATE else 'NOT met'}, "
           f"{TARGET_RATIO:.0f}x: {'met' if best['ratio'] >= TARGET_RATIO else 'NOT met'}")
    yield (f"first compiled call (compile, or load from the cache at {result['numba_cache']}): "
           f"{result['first_compiled_call']:.2f} s, not in the rates")
    yield (f"{result['states']} states per workload, median of {result['repeat']} runs, {result['cpus']} CPUs, "
           f"load average {result['load_average_start']} at the start, {result['load_average_end']} at the end, "
           f"Python {result['python']}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--states", type=int, default=64, help="initial states per workload (default 64)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of every mode; the median is shown (default 3)")
    parser.add_argument("--workers", type=int, default=2, help="process pool of the falsifier path (default 2)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--cold", action="store_true", help="compile the kernel into an empty numba cache first")
    args = parser.parse_args(argv)
    if args.states < 2 or args.workers < 1 or args.repeat < 1:
        parser.error("--states must be >= 2, --workers and --repeat >= 1")
    if args.cold:
        # read by numba when the kernel is first compiled (and inherited by the pool's workers)
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="ppc-verify-numba-")
        if "numba" in sys.modules:
            sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
    result = measure(args.states, args.workers, args.repeat)
    print(json.dumps(result, indent=2) if args.json else "\n".join(_lines(result)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
