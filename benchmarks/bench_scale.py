"""Scale benchmark: ``ppc-verify simulate`` against a hand-written scipy.sparse + RK45 script, and
preparation, simulation and check from 10³ to 10⁶ agents.

    python benchmarks/bench_scale.py [--repeat 3] [--sizes 1000 10000 100000 1000000]
                                     [--skip-million]

Designs: a ring of N agents whose edges are dealt round-robin into three graphs switched every
0.1 s (50 dwell segments over the 5 s horizon; ``.npy`` edge files), the paper's funnels and
gains, small relative errors along the ring in ``.npy`` files that both the design and the
baseline (benchmarks/baseline_rk45.py, same rtol 1e-8 and atol 1e-10, restarted at every switch)
read; and, for ``check`` with its validation simulation, two compact files of 10⁶ agents with one
sampled initial state: benchmarks/designs/ring-million.json (a single ring) and
benchmarks/designs/switching-million.json (a ring and a path switching every 0.25 s, 20 dwell
segments). Every figure is a whole
process (interpreter start, imports, loading) measured with ``os.wait4``: wall time, CPU time
(user + system) and peak resident memory; the median of ``--repeat`` runs. The machine may be
shared: the load average is printed, and the ratios compare runs made side by side, alternating.

Tables printed:

1. simulate vs baseline at 10⁴ agents (ratio of medians, wall and CPU);
2. preparation per size (inside one process: load, Assumption 2, sampling, Assumption 3 at 0);
3. simulate per size (10⁵ and up), time and peak memory;
4. one right-hand side at 10⁶ agents (the ring): time, bytes moved, achieved bandwidth as a
   fraction of a numpy copy's on this machine;
5. check (with its validation simulation) and simulate of the two compact 10⁶-agent designs.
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
    """The switching ring: edges [k, k+1] dealt round-robin into G1, G2, G3 (``.npy`` edge files),
    dwell 0.1 s, small relative errors (≤ 0.01) along the ring in x.npy / v.npy."""
    import numpy as np

    folder.mkdir(parents=True, exist_ok=True)
    k = np.arange(1, n + 1)
    ring = np.stack([k, k % n + 1], axis=1)
    for r in range(3):
        np.save(folder / f"G{r + 1}.npy", ring[r::3])
    rng = np.random.default_rng(0)
    for name in ("x", "v"):
        steps = rng.uniform(-0.01, 0.01, size=n)
        values = np.cumsum(steps - steps.mean())
        np.save(folder / f"{name}.npy", values - values.mean())
    data: dict[str, Any] = {
        "schema_version": 1, "name": f"switching-ring-{n}", "agents": n,
        "graphs": {f"G{r + 1}": {"file": f"G{r + 1}.npy"} for r in range(3)},
        "switching": {"sequence": ["G1", "G2", "G3"], "dwell_time": 0.1, "repeat": True},
        "performance": {"y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
                        "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}},
        "gains": GAINS, "initial_state": {"x": {"file": "x.npy"}, "v": {"file": "v.npy"}},
    }
    path = folder / "design.json"
    path.write_text(json.dumps(data))
    return path


def run(args: list[str], cwd: Path) -> dict[str, float]:
    """One whole process: wall, CPU (user + system) seconds, peak RSS MiB and exit code."""
    # one BLAS thread for both (ppc-verify limits it itself; the baseline would not)
    threads = {k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env = {**os.environ, "PYTHONPATH": str(ROOT), **threads}
    with tempfile.TemporaryFile() as out_file, tempfile.TemporaryFile() as err_file:
        start = time.perf_counter()
        proc = subprocess.Popen(args, cwd=cwd, env=env, stdout=out_file, stderr=err_file)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        out_file.seek(0)
        err_file.seek(0)
        out, err = out_file.read().decode(), err_file.read().decode()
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
    print(f"\n1. simulate vs hand-written scipy.sparse + RK45, switching ring of {n} agents, 5 s "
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
from ppc_verify.design._model import load_design
from ppc_verify.theorem._topology import joint_connectivity
from ppc_verify.verdict._check import assumption3_initial
from ppc_verify.design._sampling import sample_initial_states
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


def scale(sizes: list[int], folders: dict[int, Path], repeat: int) -> None:
    print(f"\n3. simulate, whole process per size (median of {repeat})")
    print("| agents | wall s | CPU s | peak RSS MiB | status | steps | evaluations |")
    print("|---|---|---|---|---|---|---|")
    for n in sizes:
        design = str(folders[n] / "design.json")
        sims = [run([PYTHON, "-m", "ppc_verify", "simulate", design, "--format", "json"], folders[n])
                for _ in range(repeat)]
        result = json.loads(str(sims[0]["out"]))
        print(f"| {n:,} | {median(sims, 'wall'):.1f} | {median(sims, 'cpu'):.1f} | {median(sims, 'rss'):.0f} | "
              f"{result['status']} | {result['stats']['steps']} | {result['stats']['nfev']} |")


def check_million() -> None:
    print("\n5. the compact 10⁶-agent designs, whole process, one run each")
    print("| design | command | wall s | CPU s | peak RSS MiB | outcome |")
    print("|---|---|---|---|---|---|")
    for name in ("ring-million.json", "switching-million.json"):
        design = ROOT / "benchmarks" / "designs" / name
        label = f"{name} ({design.stat().st_size} bytes)"
        chk = run([PYTHON, "-m", "ppc_verify", "check", str(design), "--format", "json"], design.parent)
        report = json.loads(str(chk["out"]))
        sim = run([PYTHON, "-m", "ppc_verify", "simulate", str(design), "--format", "json"], design.parent)
        result = json.loads(str(sim["out"]))
        stats = result["stats"]
        print(f"| {label} | check (with its validation simulation) | {chk['wall']:.1f} | {chk['cpu']:.1f} | "
              f"{chk['rss']:.0f} | {report['verdict']}, simulation {report['simulation']['status']} |")
        print(f"| {label} | simulate | {sim['wall']:.1f} | {sim['cpu']:.1f} | {sim['rss']:.0f} | "
              f"{result['status']}: {stats['method']}, {stats['steps']} steps, {stats['nfev']} evaluations |")


BANDWIDTH = r"""
import json, sys, time
import numpy as np
from ppc_verify.design._model import load_design
from ppc_verify.simulation._model import _Model
d = load_design(sys.argv[1])
values = d.initial_values()
state = np.concatenate([values.x.ravel(), values.v.ravel()])
out = {}
for compiled in (True, False):
    model = _Model(d, compiled=compiled)
    g = model.graphs[next(iter(model.graphs))]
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
# the least a right-hand side must move: read the state and both index arrays, write the output
out["rhs_bytes"] = 2 * state.nbytes + g.tail.nbytes + g.head.nbytes
print(json.dumps(out))
"""


def bandwidth() -> None:
    design = ROOT / "benchmarks" / "designs" / "ring-million.json"
    r = json.loads(str(run([PYTHON, "-c", BANDWIDTH, str(design)], design.parent)["out"]))
    n = 1_000_000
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
    parser.add_argument("--skip-million", action="store_true", help="no tables 4 and 5 (the compact 10⁶-agent designs)")
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} CPUs)")
    with tempfile.TemporaryDirectory() as tmp:
        folders = {n: Path(tmp) / f"ring-{n}" for n in sorted({*args.sizes, args.compare})}
        for n, folder in folders.items():
            ring_design(n, folder)
        compare(args.compare, folders[args.compare], args.repeat)
        prepare(args.sizes, folders, args.repeat)
        scale([n for n in args.sizes if n >= 100_000] or args.sizes, folders, args.repeat)
    if not args.skip_million:
        bandwidth()
        check_million()
    print(f"\nload average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
