"""Benchmark of the closed-loop simulation: time and peak memory against the number of agents.

    python benchmarks/bench_simulation.py [--sizes 100 1000 10000 100000] [--horizon 5]
                                          [--method auto] [--blas-threads 1]

Design: a ring of N agents whose edges are dealt round-robin into three graphs G1, G2, G3
(each a matching, disconnected; their union is the ring), switched G1 → G2 → G3 → … with dwell time
0.1 s, the paper's funnels ρ_y = 4.9 e^{−1.5t} + 0.1, ρ_z = 4.9 e^{−0.8t} + 0.1 and gains (docs/paper-example.md).
Initial state: small random relative errors along the ring (|y|, |z| ≤ 0.01, i.e. |ŝ| ≤ 0.002 at
t = 0 and ≤ 0.1 at the final width ρ∞ = 0.1), so that every run integrates all 50 dwell segments.
With larger errors a long ring violates Assumption 3 at some later switch (an inactive edge's
relative velocity grows while ρ_z shrinks: already |ŝ| ≤ 0.01 at t = 0 fails at t = 4.2 for
N = 1000), which would end the run early and time less work.

Each size runs in a fresh subprocess, which reports the time of `simulate` alone, the time of
building the model and state, and the peak resident memory (``ru_maxrss``) above the
interpreter's baseline after imports. The last column is the growth of the simulate time per
decade of N.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def ring_design(n: int, horizon: float) -> Any:
    from ppc_verify.design import Design

    edges = [[i, i % n + 1] for i in range(1, n + 1)] if n > 2 else [[1, 2]]
    return Design.model_validate({
        "schema_version": 1, "name": f"ring-{n}", "agents": n,
        "graphs": {f"G{k + 1}": edges[k::3] for k in range(3)},
        "switching": {"sequence": ["G1", "G2", "G3"], "dwell_time": 0.1, "repeat": True},
        "performance": {
            "y": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 1.5},
            "z": {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8},
        },
        "gains": {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5,
                  "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1},
        "simulation": {"horizon": horizon, "wall_time": 3600, "max_steps": 10**7},
    })


def child(n: int, horizon: float, method: str) -> dict[str, Any]:
    """Run one size (inside the subprocess) and return its measurements."""
    import resource

    import numpy as np

    from ppc_verify.simulation import simulate

    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    design = ring_design(n, horizon)
    rng = np.random.default_rng(0)
    # relative errors ≤ 0.01 along the ring; the closing edge gets minus their sum, kept small by
    # removing the mean
    dy = rng.uniform(-0.01, 0.01, size=n)
    dz = rng.uniform(-0.01, 0.01, size=n)
    x = np.cumsum(dy - dy.mean())
    v = np.cumsum(dz - dz.mean())
    x -= x.mean()
    v -= v.mean()
    setup = time.perf_counter() - t0
    t1 = time.perf_counter()
    result = simulate(design, initial_state=(x, v), method=None if method == "auto" else method)
    elapsed = time.perf_counter() - t1
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "n": n, "status": result.status, "t_final": result.t_final, "seconds": elapsed, "setup": setup,
        "peak_mib": peak / 1024, "delta_mib": (peak - base) / 1024, "steps": result.stats.steps,
        "nfev": result.stats.nfev, "method": result.stats.method,
        "max_abs_yhat": result.max_abs_yhat, "max_abs_zhat": result.max_abs_zhat,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10_000, 100_000])
    parser.add_argument("--horizon", type=float, default=5.0)
    parser.add_argument("--method", default="auto")
    parser.add_argument("--blas-threads", type=int, default=1,
                        help="OPENBLAS/OMP/MKL threads in each run (default 1: the scipy solvers do "
                             "many small vector operations, which extra BLAS threads only slow down)")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child is not None:
        print(json.dumps(child(args.child, args.horizon, args.method)))
        return 0
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = str(args.blas_threads)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH", "")]))
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python "
          f"{platform.python_version()}, BLAS threads {args.blas_threads}, horizon {args.horizon:g} s")
    print(f"{'N':>8} {'status':>22} {'method':>9} {'steps':>6} {'nfev':>7} {'simulate s':>11} "
          f"{'setup s':>8} {'peak MiB':>9} {'+MiB':>8} {'growth':>7}")
    previous: dict[str, Any] | None = None
    for n in args.sizes:
        cmd = [sys.executable, __file__, "--child", str(n), "--horizon", str(args.horizon),
               "--method", args.method]
        done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
        if done.returncode != 0:
            print(f"{n:>8} failed: {done.stderr.strip().splitlines()[-1:]}")
            continue
        row = json.loads(done.stdout.strip().splitlines()[-1])
        growth = ""
        if previous is not None and previous["seconds"] > 0:
            import math

            decades = math.log10(row["n"] / previous["n"])
            growth = f"{(row['seconds'] / previous['seconds']) ** (1 / decades):.2f}x"
        print(f"{row['n']:>8} {row['status']:>22} {row['method']:>9} {row['steps']:>6} {row['nfev']:>7} "
              f"{row['seconds']:>11.2f} {row['setup']:>8.2f} {row['peak_mib']:>9.0f} "
              f"{row['delta_mib']:>8.0f} {growth:>7}")
        previous = row
    print("# growth: factor of the simulate time per tenfold N (10x = linear)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
