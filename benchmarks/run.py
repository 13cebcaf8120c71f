"""The benchmark suite of ppc-verify: one table, each figure the median of several runs.

    python benchmarks/run.py [--runs 5] [--sizes 100 1000 10000 100000] [--quick]

Rows: whole-process latency of ``check --no-simulate`` on an exponential-only design and on the
example, of ``check`` (with the validation simulation) on the example, beside the bare
``python -c "import sympy"``; the per-design time of a 200-file batch after start-up; synthesis
in-process after warm-up; simulation time and peak memory for N agents (subprocess per size).
Targets are printed beside the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"  # a passing design
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
       "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def wall(cmd: list[str], runs: int) -> float:
    """Median wall time of a command, in seconds (one untimed warm-up run for the disk cache)."""
    subprocess.run(cmd, capture_output=True, env=ENV, check=False)
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(cmd, capture_output=True, env=ENV, check=False)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def exponential_design(directory: Path) -> Path:
    data = json.loads(EXAMPLE.read_text())
    data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
    path = directory / "exponential.json"
    path.write_text(json.dumps(data))
    return path


def batch(directory: Path, count: int) -> Path:
    """``count`` designs, half exponential-only, half with expression funnels, some failing."""
    folder = directory / "batch"
    folder.mkdir()
    base = json.loads(EXAMPLE.read_text())
    for k in range(count):
        data = json.loads(json.dumps(base))
        data["name"] = f"design-{k:03d}"
        rate = f"{1 + (k % 7) / 10}"
        if k % 2:
            data["performance"]["y"] = {"expr": f"(5 - 0.1)*exp(-{rate}*t) + 0.1"}
        else:
            data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
        data["gains"]["h3"] = 6 if k % 5 else 4   # every fifth design fails C2
        (folder / f"d{k:03d}.json").write_text(json.dumps(data))
    return folder


def synthesis_ms(runs: int) -> float:
    import ppc_verify as pv
    from ppc_verify.theorem import design_alpha_bars

    data = json.loads(EXAMPLE.read_text())
    del data["gains"]
    design = pv.Design.model_validate(data)
    bars = design_alpha_bars(design)
    pv.synthesize(design, fixed={"phi": 1}, alpha=bars)  # warm-up: cvxpy import and compile
    times = []
    for _ in range(max(runs, 20)):
        start = time.perf_counter()
        pv.synthesize(design, fixed={"phi": 1}, alpha=bars)
        times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def simulation_rows(sizes: list[int], runs: int) -> list[dict[str, float]]:
    rows = []
    script = str(ROOT / "benchmarks" / "bench_simulation.py")
    for n in sizes:
        samples = []
        for _ in range(runs if n <= 10_000 else 1):
            done = subprocess.run([sys.executable, script, "--child", str(n)], capture_output=True,
                                  text=True, env=ENV, check=False)
            if done.returncode != 0:
                break
            samples.append(json.loads(done.stdout.strip().splitlines()[-1]))
        if samples:
            rows.append({"n": n, "seconds": statistics.median(s["seconds"] for s in samples),
                         "peak_mib": statistics.median(s["peak_mib"] for s in samples),
                         "delta_mib": statistics.median(s["delta_mib"] for s in samples),
                         "status": samples[0]["status"]})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per figure (median); default 5")
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10_000, 100_000])
    parser.add_argument("--batch", type=int, default=200, help="designs in the batch (default 200)")
    args = parser.parse_args(argv)
    py = sys.executable
    cli = [py, "-m", "ppc_verify"]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"# {platform.machine()}, {os.cpu_count()} CPUs, load {load:.1f}, Python "
          f"{platform.python_version()}, median of {args.runs} runs")
    rows: list[tuple[str, str, str]] = []
    tmp = Path(tempfile.mkdtemp(prefix="ppc-bench-"))
    try:
        sympy_s = wall([py, "-c", "import sympy"], args.runs)
        exp_s = wall(cli + ["check", "--no-simulate", str(exponential_design(tmp))], args.runs)
        ex_s = wall(cli + ["check", "--no-simulate", str(EXAMPLE)], args.runs)
        full_s = wall(cli + ["check", str(EXAMPLE)], args.runs)
        rows += [
            ("python -c 'import sympy'", f"{sympy_s * 1000:.0f} ms", "reference"),
            ("check --no-simulate, exponential family only", f"{exp_s * 1000:.0f} ms",
             f"< 1.5 x sympy import = {1.5 * sympy_s * 1000:.0f} ms: "
             f"{'met' if exp_s < 1.5 * sympy_s else 'MISSED'} ({exp_s / sympy_s:.2f} x)"),
            ("check --no-simulate, the example (an expression funnel)", f"{ex_s * 1000:.0f} ms", ""),
            ("check, the example, with validation simulation", f"{full_s * 1000:.0f} ms", ""),
        ]
        folder = batch(tmp, args.batch)
        one = wall(cli + ["check", "--no-simulate", str(folder / "d000.json")], args.runs)
        many = wall(cli + ["check", "--no-simulate", str(folder)], max(1, args.runs // 2))
        per = (many - one) / (args.batch - 1)
        rows.append((f"batch of {args.batch} designs, per design after start-up", f"{per * 1000:.1f} ms",
                     f"< 50 ms: {'met' if per < 0.05 else 'MISSED'} (total {many:.1f} s, "
                     f"start-up {one:.2f} s = {100 * one / many:.0f}%)"))
        synth = synthesis_ms(args.runs)
        rows.append(("synthesize (max-margin, phi fixed) in-process", f"{synth:.1f} ms",
                     f"< 50 ms: {'met' if synth < 50 else 'MISSED'}"))
        previous = None
        for row in simulation_rows(args.sizes, args.runs):
            growth = ""
            if previous is not None:
                import math

                factor = (row["seconds"] / previous["seconds"]) ** (1 / math.log10(row["n"] / previous["n"]))
                growth = f"x{factor:.1f} per 10x N ({'linear or better' if factor <= 10.5 else 'SUPERLINEAR'})"
            memory = f"peak RSS {row['peak_mib']:.0f} MiB (+{row['delta_mib']:.0f})"
            rows.append((f"simulate N = {row['n']:,} agents, 5 s ({row['status']})",
                         f"{row['seconds']:.2f} s, {memory}", growth))
            previous = row
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    width = max(len(r[0]) for r in rows)
    value_width = max(len(r[1]) for r in rows)
    print(f"| {'measurement':<{width}} | {'median':<{value_width}} | target |")
    print(f"|{'-' * (width + 2)}|{'-' * (value_width + 2)}|--------|")
    for name, value, target in rows:
        print(f"| {name:<{width}} | {value:<{value_width}} | {target} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
