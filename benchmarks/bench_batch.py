"""Benchmark of batch checking: many design files in ONE ``check`` invocation.

Run: ``python benchmarks/bench_batch.py [--designs 200] [--runs 3] [--jobs 2] [--json]``.

It writes ``--designs`` design files into a temporary directory — a mix of the paper's
exponential family and of expression funnels, every design with its own numbers so that nothing
is shared between them — and times, as whole processes, the median of ``--runs`` runs of

- ``python -m ppc_verify check --no-simulate DIR`` (the batch), also with ``--jobs N``;
- the same command on one file (one with an exponential-family funnel, one with expressions):
  the start-up — interpreter, imports, first use of sympy — that the batch pays only once.

The time per design after start-up is ``(batch − one file) / (designs − 1)``. Beside it, the
in-process time of ``check_file`` per kind of funnel (after a warm-up) shows where the time goes.
Target: under 50 ms per design after start-up.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
TARGET_MS = 50.0

KINDS = ("exponential", "expression-exp", "expression-two-exp", "expression-piecewise")
MIX = ("exponential", "expression-exp", "exponential", "expression-exp", "exponential",
       "expression-exp", "exponential", "expression-two-exp", "exponential", "expression-piecewise")
"""Half exponential family, 30 % paper-like exponentials written as expressions, 10 % a sum of two
exponentials, 10 % a finite-time (Piecewise) funnel."""


def _number(x: float) -> str:
    return f"{x:.4f}".rstrip("0").rstrip(".")


def design(k: int, kind: str) -> dict[str, Any]:
    """Design ``k``: the paper's example with funnels of the given kind and numbers of its own.

    The numbers keep ᾱ_y < 1.5 and ᾱ_z < 0.95, so the paper's gains satisfy Theorem 1 for all.
    """
    data: dict[str, Any] = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["name"] = f"batch-{k:04d}-{kind}"
    data.pop("alpha_bar", None)
    u = ((k * 7919) % 997) / 997                      # a deterministic spread in [0, 1)
    rho0, rho_inf = 4 + 2 * u, 0.05 + 0.15 * u
    rate_y, rate_z = 1.0 + 0.45 * u, 0.5 + 0.4 * (1 - u)
    family_y = {"family": "exponential", "rho0": _number(rho0), "rho_inf": _number(rho_inf),
                "rate": _number(rate_y)}
    # rho_z at twice rho_y's numbers: the same alpha_z (alpha is scale-free), and funnel
    # compatibility (rho_z + d/dt rho_y > 0) holds at t = 0
    family_z = {"family": "exponential", "rho0": _number(2 * rho0), "rho_inf": _number(2 * rho_inf),
                "rate": _number(rate_z)}
    a, c = _number(rho0 - rho_inf), _number(rho_inf)
    if kind == "exponential":
        y, z = family_y, family_z
    elif kind == "expression-exp":
        y = family_y
        z0, z_inf = _number(2 * rho0), _number(2 * rho_inf)
        z = {"expr": f"({z0} - {z_inf})*exp(-{_number(rate_z)}*t) + {z_inf}"}
    elif kind == "expression-two-exp":
        y = {"expr": f"{a}*exp(-{_number(rate_y * 0.9)}*t) + 0.05*exp(-3*t) + {c}"}
        z = family_z
    elif kind == "expression-piecewise":
        # rho = A (1 - t/T)^2 + c until T, then c: C1, and sup alpha = sqrt(A/c)/T < 1.5
        big_a, small_c = 4.9, 0.1
        end = _number(5 + u)
        y = {"expr": f"Piecewise(({big_a}*(1 - t/{end})**2 + {small_c}, t < {end}), ({small_c}, True))"}
        z = family_z
    else:
        raise ValueError(f"unknown kind {kind!r}")
    data["performance"] = {"y": y, "z": z}
    return data


def write_designs(directory: Path, count: int) -> dict[str, list[Path]]:
    """``count`` design files in ``directory``, by kind."""
    by_kind: dict[str, list[Path]] = {kind: [] for kind in KINDS}
    for k in range(count):
        kind = MIX[k % len(MIX)]
        path = directory / f"design-{k:04d}.json"
        path.write_text(json.dumps(design(k, kind), indent=1), encoding="utf-8")
        by_kind[kind].append(path)
    return by_kind


def _env() -> dict[str, str]:
    path = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    return dict(os.environ, PYTHONPATH=path)


def wall(argv: list[str], runs: int, *, expect: int = 0) -> float:
    """Median wall time in seconds of ``python -m ppc_verify ARGV`` as a whole process."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        result = subprocess.run([sys.executable, "-m", "ppc_verify", *argv], env=_env(), cwd=ROOT,
                                capture_output=True, text=True, check=False)
        times.append(time.perf_counter() - started)
        if result.returncode != expect:
            raise SystemExit(f"ppc-verify {' '.join(argv)} exited {result.returncode}:\n"
                             f"{result.stdout[-2000:]}{result.stderr[-2000:]}")
    return statistics.median(times)


def in_process_ms(by_kind: dict[str, list[Path]], per_kind: int = 10) -> dict[str, float]:
    """Median in-process time of ``check_file`` (no simulation) per kind, after a warm-up."""
    sys.path.insert(0, str(ROOT))
    from ppc_verify.verdict import check_file

    result: dict[str, float] = {}
    for kind, paths in by_kind.items():
        if not paths:
            continue
        check_file(paths[0], simulate=False)          # warm-up: imports, first parse
        times = []
        for path in paths[1: per_kind + 1] or paths[:1]:
            started = time.perf_counter()
            report = check_file(path, simulate=False)
            times.append((time.perf_counter() - started) * 1e3)
            if report.verdict != "pass":
                raise SystemExit(f"{path}: {report.verdict}: {report.failures or report.errors}")
        result[kind] = statistics.median(times)
    return result


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {"cpus": os.cpu_count(), "load_average": [round(x, 2) for x in load],
            "python": platform.python_version(), "platform": platform.platform()}


def measure(count: int = 200, runs: int = 3, jobs: int = 2) -> dict[str, Any]:
    """Run the benchmark; every time in seconds except the ``*_ms`` entries."""
    with tempfile.TemporaryDirectory(prefix="ppc-batch-") as tmp:
        directory = Path(tmp)
        by_kind = write_designs(directory, count)
        before = machine()
        one_exponential = wall(["check", "--no-simulate", str(by_kind["exponential"][0])], runs)
        expression_file = next(paths[0] for kind, paths in by_kind.items() if kind != "exponential" and paths)
        one_expression = wall(["check", "--no-simulate", str(expression_file)], runs)
        batch = wall(["check", "--no-simulate", str(directory)], runs)
        parallel = None
        if jobs > 1:
            parallel = wall(["check", "--no-simulate", "--jobs", str(jobs), str(directory)], runs)
        kinds = in_process_ms(by_kind)
    startup = max(one_exponential, one_expression)
    per_design_ms = (batch - startup) / (count - 1) * 1e3
    return {
        "designs": count, "runs": runs, "mix": {k: len(v) for k, v in by_kind.items()},
        "batch_s": batch, "one_file_exponential_s": one_exponential, "one_file_expression_s": one_expression,
        "startup_share": startup / batch, "per_design_ms": per_design_ms,
        "per_design_with_startup_ms": batch / count * 1e3,
        "jobs": jobs, "batch_parallel_s": parallel,
        "per_design_parallel_ms": None if parallel is None else (parallel - startup) / (count - 1) * 1e3,
        "in_process_ms": kinds, "target_ms": TARGET_MS, "machine_before": before, "machine_after": machine(),
    }


def _rows(result: dict[str, Any]) -> Iterator[tuple[str, str]]:
    n = result["designs"]
    yield (f"batch: check --no-simulate DIR, {n} designs", f"{result['batch_s']:.2f} s")
    yield ("one file, exponential family (start-up + 1 design)", f"{result['one_file_exponential_s']:.2f} s")
    yield ("one file, expression funnel (start-up + sympy + 1 design)",
           f"{result['one_file_expression_s']:.2f} s")
    yield ("start-up share of the batch", f"{result['startup_share'] * 100:.0f} %")
    yield ("per design after start-up", f"{result['per_design_ms']:.1f} ms (target < {TARGET_MS:.0f} ms)")
    yield ("per design including start-up", f"{result['per_design_with_startup_ms']:.1f} ms")
    if result["batch_parallel_s"] is not None:
        yield (f"batch with --jobs {result['jobs']}", f"{result['batch_parallel_s']:.2f} s "
               f"({result['per_design_parallel_ms']:.1f} ms per design after start-up)")
    for kind, ms in result["in_process_ms"].items():
        yield (f"in-process check_file, {kind} ({result['mix'][kind]} designs)", f"{ms:.1f} ms")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--designs", type=int, default=200, help="design files in the batch (default 200)")
    parser.add_argument("--runs", type=int, default=3, help="runs per timing; the median is reported")
    parser.add_argument("--jobs", type=int, default=2, help="also time the batch with --jobs N (1: skip)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    args = parser.parse_args(argv)
    if args.designs < 2 or args.runs < 1:
        parser.error("--designs must be >= 2 and --runs >= 1")
    result = measure(args.designs, args.runs, args.jobs)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    rows = list(_rows(result))
    width = max(len(label) for label, _ in rows)
    for label, value in rows:
        print(f"{label:<{width}}  {value}")
    m = result["machine_before"]
    print(f"\nmachine: {m['cpus']} CPUs, load average {m['load_average']} before and "
          f"{result['machine_after']['load_average']} after, Python {m['python']}, {m['platform']}; "
          f"median of {result['runs']} runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
