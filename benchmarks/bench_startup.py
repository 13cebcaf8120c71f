"""Start-up cost of the command line, measured side by side with ``import sympy`` (not a timed test).

Run: ``python benchmarks/bench_startup.py [--runs 7] [--json]``.

Each row is the median wall time of a whole process (one untimed warm-up first), all rows
interleaved run by run so that load changes hit every row alike. The ratio is against
``python -c "import sympy"`` in the same run. Target (docs/performance.md, "Start-up"):
``check --no-simulate`` of a small design and ``import ppc_verify`` at most 0.5x ``import sympy``.
The modules each command loads are listed with ``--modules``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
TARGET = 0.5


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
        "import ppc_verify": [py, "-c", "import ppc_verify"],
        "ppc-verify --version": [py, "-m", "ppc_verify", "--version"],
        "check --no-simulate (exponential funnels)": [py, "-m", "ppc_verify", "check", "--no-simulate", small],
        "check --no-simulate (compatible example)": [py, "-m", "ppc_verify", "check", "--no-simulate", str(EXAMPLE)],
    }


def measure(cmds: dict[str, list[str]], runs: int) -> dict[str, float]:
    times: dict[str, list[float]] = {name: [] for name in cmds}
    for cmd in cmds.values():
        subprocess.run(cmd, capture_output=True, cwd=ROOT, check=False)
    for _ in range(runs):
        for name, cmd in cmds.items():
            start = time.perf_counter()
            subprocess.run(cmd, capture_output=True, cwd=ROOT, check=False)
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in times.items()}


def loaded_modules(cmd: list[str]) -> list[str]:
    """Top-level packages a command has imported when it exits (``-X importtime`` on stderr)."""
    run = subprocess.run([cmd[0], "-X", "importtime", *cmd[1:]], capture_output=True, text=True, cwd=ROOT)
    names = set()
    for line in run.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip().split(".")[0])
    return sorted(names)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--modules", action="store_true", help="list the packages each command loads")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cmds = commands(Path(tmp))
        medians = measure(cmds, args.runs)
        heavy = {name: [m for m in loaded_modules(cmd) if m in {"numpy", "scipy", "sympy", "pydantic", "cvxpy", "flint",
                                                                   "mpmath", "matplotlib", "numba"}]
                 for name, cmd in cmds.items()}
    base = medians["import sympy"]
    rows = [{"command": name, "seconds": round(t, 4), "ratio": round(t / base, 3), "loads": heavy[name]}
            for name, t in medians.items()]
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"{'command':44s} {'median s':>9s} {'ratio':>7s}  heavy packages loaded")
    for row in rows:
        print(f"{row['command']:44s} {row['seconds']:9.3f} {row['ratio']:7.2f}  {', '.join(row['loads']) or '-'}")
    print(f"(runs {args.runs}; target: ratio <= {TARGET} for import ppc_verify and check --no-simulate)")


if __name__ == "__main__":
    main()
