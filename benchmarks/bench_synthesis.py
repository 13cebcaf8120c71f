"""Benchmark of gain synthesis: in-process time per synthesis, and the CLI's whole process.

Run: ``python benchmarks/bench_synthesis.py [--runs N]``. Target: <= 50 ms per synthesis after
warm-up. The input is the paper's example (docs/paper-example.md) with its gains removed and ``phi = 1`` fixed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ppc_verify.design import Gains, load_design  # noqa: E402
from ppc_verify.synthesis import synthesize  # noqa: E402

EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
TARGET_MS = 50.0


def _median_ms(work: Callable[[], object], runs: int) -> tuple[float, float, float]:
    work()                                   # warm-up: imports cvxpy, compiles the GP
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        work()
        times.append((time.perf_counter() - started) * 1e3)
    return statistics.median(times), min(times), max(times)


def in_process(runs: int) -> None:
    design = load_design(EXAMPLE)
    bare = design.model_copy(update={"gains": Gains()})
    broken = design.model_copy(update={"gains": design.gains.model_copy(update={"h5": Fraction(7, 5)})})
    from ppc_verify.theorem import design_alpha_bars

    alpha = design_alpha_bars(bare)
    print(f"input: {EXAMPLE.name} without gains; alpha from the design; median of {runs} runs after warm-up")
    cases: list[tuple[str, Callable[[], object]]] = [
        ("max-margin, phi = 1 fixed, alpha precomputed",
         lambda: synthesize(bare, fixed={"phi": 1}, alpha=alpha, objective="max-margin")),
        ("balanced (default), phi = 1 fixed, alpha precomputed",
         lambda: synthesize(bare, fixed={"phi": 1}, alpha=alpha)),
        ("min-phi, alpha precomputed", lambda: synthesize(bare, objective="min-phi", alpha=alpha)),
        ("repair of h5 = 1.4, alpha precomputed",
         lambda: synthesize(broken, objective="repair", alpha=alpha)),
    ]
    cases.append(("max-margin, phi = 1 fixed, alpha from the design",
                  lambda: synthesize(bare, fixed={"phi": 1}, objective="max-margin")))
    cert = synthesize(bare, fixed={"phi": 1}, alpha=alpha)
    print(f"  (certificate: {cert.outcome}, margin {float(cert.margin or 0):.6g}, solver {cert.solver})")
    for label, work in cases:
        median, low, high = _median_ms(work, runs)
        verdict = "ok" if median <= TARGET_MS else "over target"
        print(f"  {label:<50} median {median:7.2f} ms  (min {low:.2f}, max {high:.2f})  [{verdict}]")
    imports, first = _first_call_ms()
    print(f"  first call in a fresh process: import cvxpy {imports:.0f} ms, then the synthesis "
          f"(compiling the GP) {first:.0f} ms")


def _first_call_ms() -> tuple[float, float]:
    code = f"""
import sys, time
sys.path[:0] = [{str(ROOT)!r}, {str(Path(__file__).parent)!r}]
from fractions import Fraction
from ppc_verify.design._model import load_design
from ppc_verify.design._settings import Gains
from ppc_verify.synthesis._synthesis import synthesize
from ppc_verify.bounds import AlphaBar
d = load_design({str(EXAMPLE)!r}); bare = d.model_copy(update={{'gains': Gains()}})
a = {{'y': AlphaBar.from_rational(Fraction(147, 100)), 'z': AlphaBar.from_rational(Fraction(98, 125))}}
t0 = time.perf_counter(); import cvxpy; t1 = time.perf_counter()
synthesize(bare, fixed={{'phi': 1}}, alpha=a); t2 = time.perf_counter()
print((t1 - t0) * 1e3, (t2 - t1) * 1e3)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    imports, first = out.stdout.strip().splitlines()[-1].split()
    return float(imports), float(first)


def whole_process(runs: int) -> None:
    """Wall time of ``python -m ppc_verify synthesize`` (skipped until the CLI has the subcommand)."""
    data = json.loads(EXAMPLE.read_text())
    data.pop("gains", None)
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "bare.json"
        source.write_text(json.dumps(data))
        out = Path(tmp) / "out.json"
        command = [sys.executable, "-m", "ppc_verify", "synthesize", str(source), "-o", str(out),
                   "--fix", "phi=1"]
        times = []
        for k in range(max(3, runs // 4)):
            started = time.perf_counter()
            done = subprocess.run(command, capture_output=True, text=True, env=env)
            elapsed = (time.perf_counter() - started) * 1e3
            if done.returncode == 2 and ("invalid choice" in done.stderr or "usage" in done.stderr.lower()):
                print("whole process: skipped (the CLI has no 'synthesize' subcommand yet):",
                      done.stderr.strip().splitlines()[-1])
                return
            if done.returncode not in (0, 1):
                print(f"whole process: the CLI exited with {done.returncode}: {done.stderr.strip()[:300]}")
                return
            if k:                                 # the first run warms the file cache
                times.append(elapsed)
        print(f"whole process: {' '.join(command[1:4])} ... median {statistics.median(times):.0f} ms "
              f"over {len(times)} runs (includes importing cvxpy and compiling the GP)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=30, help="timed runs per case (default 30, at least 20)")
    args = parser.parse_args()
    runs = max(20, args.runs)
    in_process(runs)
    whole_process(runs)


if __name__ == "__main__":
    main()
