"""Benchmark of the bounds engine on the funnel catalogue (not a timed test).

Run: ``python benchmarks/bench_funnels.py [--runs 3] [--json] [--whole-process]``.

1. Per catalogue entry (``tests/funnels/catalogue.py``): the in-process time of ``alpha_bar``
   (median of ``--runs``, sympy's cache cleared before each, after one warm-up call of the
   engine on another function) and the route it took; for every F1 pair the time of
   ``f1_infimum``. Target: <= 2 s per entry.
2. Whole process, side by side in one run: ``check --no-simulate`` on the paper's example and on
   its compatible variant (both write rho_z as an expression) and ``python -c "import sympy"``,
   median of ``--runs`` after one warm-up each. Target: ratio <= 1.0. ``--whole-process``: this
   part only.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.run import EXAMPLE, wall  # noqa: E402  (one whole-process timer for all benchmarks)

COMPATIBLE = EXAMPLE.with_name("hou-cheng-2024-compatible.json")

ENTRY_TARGET = 2.0
RATIO_TARGET = 1.0


def route(method: str) -> str:
    """A short name of the route from the method text."""
    if method.startswith("symbolic"):
        return "symbolic + proof"
    for key, name in (
        ("closed form", "closed form"),
        ("exact (rational", "exact rational"),
        ("interval proof", "monotone (interval proof)"),
        ("branch-and-bound", "branch-and-bound + tail"),
    ):
        if key in method:
            return name
    return method[:30]


def timed(fn, runs: int) -> tuple[float, object]:  # type: ignore[no-untyped-def]
    """Median time of fn() with sympy's cache cleared before each run (no warm repeats)."""
    times, result = [], None
    for _ in range(runs):
        if "sympy" in sys.modules:
            from sympy.core.cache import clear_cache

            clear_cache()
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--whole-process", action="store_true",
                        help="only the whole-process comparison with the sympy import")
    args = parser.parse_args()
    rows = [] if args.whole_process else catalogue_rows(args.runs)
    summary = whole_process(args.runs)
    if rows:
        summary |= {
            "entries": len(rows),
            "decided": sum(r["decided"] for r in rows),
            "max_seconds": max(r["seconds"] for r in rows),
            "over_target": [r["id"] for r in rows if r["seconds"] > ENTRY_TARGET],
        }
    if args.json:
        print(json.dumps({"rows": rows, "summary": summary}, indent=1))
        return
    print_table(rows, summary)


def catalogue_rows(runs: int) -> list[dict[str, Any]]:
    """Per catalogue entry: time and route of ``alpha_bar``, then of ``f1_infimum`` per F1 pair."""
    from ppc_verify.bounds import alpha_bar, f1_infimum
    from tests.funnels.catalogue import CATALOGUE, F1_PAIRS

    alpha_bar("2 + exp(-t**2)")  # warm-up: imports, first compilation
    rows = []
    for f in CATALOGUE:
        seconds, bar = timed(lambda f=f: alpha_bar(f.expr, budget_seconds=10), runs)
        ok = bar.valid and bar.tail_proven  # type: ignore[attr-defined]
        rows.append({"id": f.id, "kind": "alpha", "seconds": seconds,
                     "route": route(bar.method) if ok else "could not prove",  # type: ignore[attr-defined]
                     "decided": ok})
    for pid, y, z, _ in F1_PAIRS:
        seconds, res = timed(lambda y=y, z=z: f1_infimum(y, z), runs)
        ok = res.valid  # type: ignore[attr-defined]
        rows.append({"id": pid, "kind": "F1", "seconds": seconds,
                     "route": route(res.method) if ok else "could not prove",  # type: ignore[attr-defined]
                     "decided": ok})
    return rows


def whole_process(runs: int) -> dict[str, Any]:
    """``check --no-simulate`` on both examples beside ``import sympy``, interleaved in one run."""
    check = [sys.executable, "-m", "ppc_verify", "check", "--no-simulate", str(EXAMPLE)]
    compatible = [*check[:-1], str(COMPATIBLE)]
    sympy_import = [sys.executable, "-c", "import sympy"]
    triples = [
        (wall(check, runs), wall(compatible, runs), wall(sympy_import, runs))
        for _ in range(2)
    ]
    load = os.getloadavg()[0]
    t_check = statistics.median(p[0] for p in triples)
    t_compatible = statistics.median(p[1] for p in triples)
    t_sympy = statistics.median(p[2] for p in triples)
    return {
        "check_no_simulate_s": t_check, "import_sympy_s": t_sympy, "ratio": t_check / t_sympy,
        "check_compatible_s": t_compatible, "ratio_compatible": t_compatible / t_sympy,
        "load_average": load,
    }


def print_table(rows: list[dict[str, Any]], summary: dict[str, Any]) -> None:
    """The text output: the catalogue table (when measured), then the whole-process lines."""
    if rows:
        print(f"{'entry':16} {'kind':5} {'seconds':>8}  route")
        for r in rows:
            print(f"{r['id']:16} {r['kind']:5} {r['seconds']:8.3f}  {r['route']}")
        print()
        print(f"decided {summary['decided']}/{summary['entries']}; slowest {summary['max_seconds']:.2f} s "
              f"(target <= {ENTRY_TARGET:g} s; over: {', '.join(summary['over_target']) or 'none'})")
    print(f"import sympy: {summary['import_sympy_s']:.3f} s; load average {summary['load_average']:.1f}")
    print(f"check --no-simulate, the paper's example: {summary['check_no_simulate_s']:.3f} s, "
          f"ratio {summary['ratio']:.2f} (target <= {RATIO_TARGET:g}; it fails F1 with a proven counterexample)")
    print(f"check --no-simulate, the compatible variant (same rho_z expression): "
          f"{summary['check_compatible_s']:.3f} s, ratio {summary['ratio_compatible']:.2f}")

if __name__ == "__main__":
    main()
