"""Start-up cost of the command line, measured side by side with ``import sympy`` (not a timed test).

Run: ``python benchmarks/bench_startup.py [--runs 7] [--json] [--modules] [--check]``.

Each row is the median wall time of a whole process (one untimed warm-up first), all rows
interleaved run by run so that load changes hit every row alike. The ratio is against
``python -c "import sympy"`` in the same run. Beside it, the median CPU time (user + system) of
the process and its ratio: on a loaded machine wall times wait for a core, CPU times much less
(the target is the wall ratio; the CPU ratio says what a quiet machine would show). Target
(docs/performance.md, "Start-up"): ``check --no-simulate`` of a small design and ``import
ppc_verify`` at most 0.5x ``import sympy``. The reference rows (a bare interpreter, ``import
numpy``, ``import pydantic.main``, the package with its Design validator built) show the floor
each dependency sets.
The modules each command loads are listed with ``--modules``; ``--check`` exits with status 1
when a targeted row is above the target ratio (the developers' pre-commit hook,
``.pre-commit-config.yaml``).

Every process runs with bytecode caching on (``PYTHONDONTWRITEBYTECODE`` removed from its
environment, the warm-up run writes ``__pycache__``), as an installed package has it: without it
each run would compile the package's ~22k lines from source, which ``import sympy`` never pays.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
TARGET = 0.5
TARGETED = ("import ppc_verify", "check --no-simulate (exponential funnels)")
ENV = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}


def _small_design(folder: Path) -> Path:
    """The compatible example with both funnels of the exponential family (no expression)."""
    data = json.loads(EXAMPLE.read_text())
    data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
    path = folder / "small.json"
    path.write_text(json.dumps(data))
    return path


def commands(folder: Path) -> dict[str, list[str]]:
    py = sys.executable
    small = str(_small_design(folder))
    return {
        "import sympy": [py, "-c", "import sympy"],
        "python -c pass (reference)": [py, "-c", "pass"],
        "import numpy (reference)": [py, "-c", "import numpy"],
        "import pydantic (reference)": [py, "-c", "import pydantic.main"],
        "import ppc_verify": [py, "-c", "import ppc_verify"],
        "import ppc_verify, Design built (reference)": [
            py, "-c", "import ppc_verify; ppc_verify.Design.model_rebuild()"],
        "ppc-verify --version": [py, "-m", "ppc_verify", "--version"],
        "check --no-simulate (exponential funnels)": [py, "-m", "ppc_verify", "check", "--no-simulate", small],
        "check --no-simulate (compatible example)": [py, "-m", "ppc_verify", "check", "--no-simulate", str(EXAMPLE)],
    }


def _cpu() -> float:
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    return used.ru_utime + used.ru_stime


def measure(cmds: dict[str, list[str]], runs: int) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) seconds of each command."""
    times: dict[str, list[float]] = {name: [] for name in cmds}
    cpus: dict[str, list[float]] = {name: [] for name in cmds}
    for cmd in cmds.values():
        subprocess.run(cmd, capture_output=True, cwd=ROOT, env=ENV, check=False)
    for _ in range(runs):
        for name, cmd in cmds.items():
            start, cpu = time.perf_counter(), _cpu()
            subprocess.run(cmd, capture_output=True, cwd=ROOT, env=ENV, check=False)
            times[name].append(time.perf_counter() - start)
            cpus[name].append(_cpu() - cpu)
    return {name: (statistics.median(times[name]), statistics.median(cpus[name])) for name in cmds}


HEAVY = {"numpy", "scipy", "sympy", "pydantic", "cvxpy", "flint", "mpmath", "matplotlib", "numba"}


def loaded_modules(cmd: list[str]) -> list[str]:
    """Top-level packages a command has imported when it exits (``-X importtime`` on stderr)."""
    run = subprocess.run([cmd[0], "-X", "importtime", *cmd[1:]], capture_output=True, text=True, cwd=ROOT, env=ENV)
    names = set()
    for line in run.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip().split(".")[0])
    return sorted(names)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--modules", action="store_true", help="list the heavy packages each command loads")
    parser.add_argument("--check", action="store_true", help=f"exit 1 when a targeted row is above {TARGET}x")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cmds = commands(Path(tmp))
        medians = measure(cmds, args.runs)
        heavy = {name: [m for m in loaded_modules(cmd) if m in HEAVY] if args.modules else []
                 for name, cmd in cmds.items()}
    base, cpu_base = medians["import sympy"]
    rows = [{"command": name, "seconds": round(t, 4), "ratio": round(t / base, 3),
             "cpu_seconds": round(c, 4), "cpu_ratio": round(c / cpu_base, 3), "loads": heavy[name]}
            for name, (t, c) in medians.items()]
    over = [row["command"] for row in rows if row["command"] in TARGETED and row["ratio"] > TARGET]
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        loads = "  heavy packages loaded" if args.modules else ""
        print(f"{'command':44s} {'median s':>9s} {'ratio':>7s} {'CPU s':>7s} {'ratio':>7s}{loads}")
        for row in rows:
            shown = f"  {', '.join(row['loads']) or '-'}" if args.modules else ""
            print(f"{row['command']:44s} {row['seconds']:9.3f} {row['ratio']:7.2f} "
                  f"{row['cpu_seconds']:7.3f} {row['cpu_ratio']:7.2f}{shown}")
        print(f"(runs {args.runs}, load average {os.getloadavg()[0]:.1f}; target: ratio <= {TARGET} for "
              f"{' and '.join(TARGETED)})")
    if args.check and over:
        print(f"start-up above {TARGET}x import sympy: {', '.join(over)}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
