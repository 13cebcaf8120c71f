"""Scale benchmark: ``ppc-verify simulate`` against a hand-written scipy.sparse + RK45 script, and
preparation, simulation and check from 10³ to 10⁶ agents.

    python benchmarks/bench_scale.py [--repeat 3] [--sizes 1000 10000 100000 1000000]
                                     [--skip-check]

Designs: a ring of N agents written compactly (``{"ring": N}``), the paper's funnels and gains,
horizon 5 s, the initial state drawn by the validation sampler (seed 0) and stored in ``.npy``
files that both the design and the baseline (benchmarks/baseline_rk45.py, same rtol 1e-8 and
atol 1e-10) read. Every figure is a whole process (interpreter start, imports, loading)
measured with ``os.wait4``: wall time, CPU time (user + system) and peak resident memory; the
median of ``--repeat`` runs. The machine may be shared: the load average is printed, and the
ratios compare runs made side by side, alternating.

Tables printed:

1. simulate vs baseline at 10⁴ agents (ratio of medians, wall and CPU);
2. preparation per size (inside one process: load, Assumption 2, sampling, Assumption 3 at 0);
3. simulate (and check, with its validation simulation) per size, time and peak memory;
4. one right-hand side at the largest size: time, bytes moved, achieved bandwidth as a fraction
   of a numpy copy's on this machine.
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
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PYTHON = sys.executable
GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}


def ring_design(n: int, folder: Path) -> Path:
    """A compact ring design with its sampled initial state in x.npy / v.npy."""
    import numpy as np

    sys.path.insert(0, str(ROOT))
    from ppc_verify._design import design_from_data
    from ppc_verify._sampling import sample_initial_states

    folder.mkdir(parents=True, exist_ok=True)
    data: dict[str, Any] = {
        "schema_version": 1, "name": f"ring-{n}", "agents": n, "graphs": {"G": {"ring": n}},
        "switching": {"sequence": ["G"], "dwell_time": 1, "repeat": True},
        "performance": {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
                        "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}},
        "gains": GAINS, "simulation": {"samples": 1},
    }
    (x, v), = sample_initial_states(design_from_data(data), 1, 0)
    np.save(folder / "x.npy", x)
    np.save(folder / "v.npy", v)
    data["initial_state"] = {"x": {"file": "x.npy"}, "v": {"file": "v.npy"}}
    path = folder / "design.json"
    path.write_text(json.dumps(data))
    return path


def run(args: list[str], cwd: Path) -> dict[str, float]:
    """One whole process: wall, CPU (user + system) seconds, peak RSS MiB and exit code."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    proc = subprocess.Popen(args, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    out = proc.stdout.read().decode() if proc.stdout else ""
    err = proc.stderr.read().decode() if proc.stderr else ""
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{args} exited {proc.returncode}: {err[-2000:]}")
    return {"wall": wall, "cpu": usage.ru_utime + usage.ru_stime, "rss": usage.ru_maxrss / 1024,
            "exit": proc.returncode, "out": out}  # type: ignore[dict-item]


def median(runs: list[dict[str, float]], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def compare(n: int, folder: Path, repeat: int) -> None:
    design = ring_design(n, folder)
    ours, base = [], []
    for _ in range(repeat):  # alternate, so a change of load hits both
        ours.append(run([PYTHON, "-m", "ppc_verify", "simulate", str(design), "--format", "json"], folder))
        base.append(run([PYTHON, str(ROOT / "benchmarks" / "baseline_rk45.py"), str(n), "x.npy", "v.npy"], folder))
    stats = json.loads(str(ours[0]["out"]))["stats"]
    print(f"\n1. simulate vs hand-written scipy.sparse + RK45, ring of {n} agents, 5 s "
          f"(median of {repeat}; ppc-verify: {stats['method']}, {stats['steps']} steps, {stats['nfev']} "
          f"evaluations; baseline: {str(base[0]['out']).strip()})")
    print("| measurement | ppc-verify simulate | baseline | ratio |")
    print("|---|---|---|---|")
    for key, label in (("wall", "wall time, s"), ("cpu", "CPU time, s")):
        a, b = median(ours, key), median(base, key)
        print(f"| {label} | {a:.2f} | {b:.2f} | {a / b:.2f} |")
    print(f"| peak RSS, MiB | {median(ours, 'rss'):.0f} | {median(base, 'rss'):.0f} | |")


PREPARE = r"""
import json, sys, time
from ppc_verify._design import load_design
from ppc_verify._topology import joint_connectivity
from ppc_verify._check import assumption3_initial
from ppc_verify._sampling import sample_initial_states
out = {}
t = time.perf_counter(); d = load_design(sys.argv[1]); out["load"] = time.perf_counter() - t
t = time.perf_counter(); assert joint_connectivity(d).holds; out["A2"] = time.perf_counter() - t
t = time.perf_counter(); sample_initial_states(d, 1, 0); out["sample"] = time.perf_counter() - t
t = time.perf_counter(); assert assumption3_initial(d).holds; out["A3"] = time.perf_counter() - t
print(json.dumps(out))
"""


def prepare(sizes: list[int], folders: dict[int, Path], repeat: int) -> None:
    print(f"\n2. preparation inside one process, seconds (median of {repeat})")
    print("| agents | load + validate | A2 (connectivity) | sampler | A3 at t = 0 (exact) | total |")
    print("|---|---|---|---|---|---|")
    for n in sizes:
        runs = [json.loads(str(run([PYTHON, "-c", PREPARE, str(folders[n] / "design.json")], folders[n])["out"]))
                for _ in range(repeat)]
        cells = [statistics.median(r[k] for r in runs) for k in ("load", "A2", "sample", "A3")]
        print(f"| {n:,} | " + " | ".join(f"{c:.3f}" for c in cells) + f" | {sum(cells):.3f} |")


def scale(sizes: list[int], folders: dict[int, Path], repeat: int, with_check: bool) -> None:
    print(f"\n3. whole process per size (simulate: median of {repeat}; check: one run)")
    print("| agents | simulate wall s | CPU s | peak RSS MiB | status | steps "
          "| check wall s | check RSS MiB | verdict |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        design = str(folders[n] / "design.json")
        sims = [run([PYTHON, "-m", "ppc_verify", "simulate", design, "--format", "json"], folders[n])
                for _ in range(repeat)]
        result = json.loads(str(sims[0]["out"]))
        cells = f"| {n:,} | {median(sims, 'wall'):.1f} | {median(sims, 'cpu'):.1f} | {median(sims, 'rss'):.0f} | "
        cells += f"{result['status']} | {result['stats']['steps']} | "
        if with_check:
            chk = run([PYTHON, "-m", "ppc_verify", "check", design, "--format", "json"], folders[n])
            report = json.loads(str(chk["out"]))
            cells += f"{chk['wall']:.1f} | {chk['rss']:.0f} | {report['verdict']} |"
        else:
            cells += "| | |"
        print(cells)


BANDWIDTH = r"""
import json, sys, time
import numpy as np
from ppc_verify._design import load_design
from ppc_verify._simulation import _Model
d = load_design(sys.argv[1])
values = d.initial_values()
state = np.concatenate([values.x.ravel(), values.v.ravel()])
out = {}
for compiled in (True, False):
    model = _Model(d, compiled=compiled)
    g = model.graphs["G"]
    model.rhs(g, 0.1, state)
    times = []
    for k in range(15):
        t = time.perf_counter(); model.rhs(g, 0.1 + k * 1e-3, state); times.append(time.perf_counter() - t)
    out["numba" if compiled else "numpy"] = float(np.median(times))
src = np.random.default_rng(0).random(state.size * 4)
dst = np.empty_like(src)
times = []
for _ in range(15):
    t = time.perf_counter(); np.copyto(dst, src); times.append(time.perf_counter() - t)
out["copy_bytes"] = 2 * src.nbytes
out["copy"] = float(np.median(times))
g = model.graphs["G"]
# the least a right-hand side must move: read the state and both index arrays, write the output
out["rhs_bytes"] = 2 * state.nbytes + g.tail.nbytes + g.head.nbytes
print(json.dumps(out))
"""


def bandwidth(n: int, folder: Path) -> None:
    r = json.loads(str(run([PYTHON, "-c", BANDWIDTH, str(folder / "design.json")], folder)["out"]))
    copy_bw = r["copy_bytes"] / r["copy"] / 1e9
    print(f"\n4. one right-hand side at {n:,} agents (median of 15; numpy copy of "
          f"{r['copy_bytes'] / 2**20:.0f} MiB: {copy_bw:.1f} GB/s)")
    print("| kernel | time ms | bytes moved (minimum) | achieved GB/s | fraction of copy bandwidth |")
    print("|---|---|---|---|---|")
    for kernel in ("numba", "numpy"):
        achieved = r["rhs_bytes"] / r[kernel] / 1e9
        print(f"| {kernel} | {r[kernel] * 1e3:.1f} | {r['rhs_bytes'] / 2**20:.0f} MiB | {achieved:.1f} | "
              f"{achieved / copy_bw:.0%} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000, 1_000_000])
    parser.add_argument("--compare", type=int, default=10_000, help="agents of the side-by-side comparison")
    parser.add_argument("--skip-check", action="store_true", help="no check runs in table 3")
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} CPUs)")
    with tempfile.TemporaryDirectory() as tmp:
        folders = {n: Path(tmp) / f"ring-{n}" for n in sorted({*args.sizes, args.compare})}
        for n, folder in folders.items():
            ring_design(n, folder)
        compare(args.compare, folders[args.compare], args.repeat)
        prepare(args.sizes, folders, args.repeat)
        scale([n for n in args.sizes if n >= 100_000] or args.sizes, folders, args.repeat, not args.skip_check)
        bandwidth(max(args.sizes), folders[max(args.sizes)])
    print(f"\nload average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
