"""``ppc-verify prove`` beside ``simulate`` (docs/proof.md): the compatible example at T = 5 from its
initial state and with radius 1e-5, 1e-4 and 1e-3, the paper's counterexample, and rings of N agents.

    python benchmarks/bench_prove.py                  # everything (minutes on a shared machine)
    python benchmarks/bench_prove.py --only compatible ring --ring 5 10 --ring-horizon 1

Each line: the status, certified margins, enclosure width at the end, steps, and the wall time
of the proof against ``pv.simulate`` of the same design measured side by side (CPU time too,
since a shared machine inflates wall times).
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path
from typing import Any

import ppc_verify as pv
from ppc_verify.design._model import design_from_data

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn: Any) -> tuple[Any, float, float]:
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def _line(label: str, result: Any, wall: float, cpu: float, sim_wall: float | None, sim_cpu: float | None) -> str:
    m = result.margins
    margins = f"m_y={m['y']:.9f} m_z={m['z']:.9f}" if m["y"] is not None else "margins —"
    breach = f" breach t∈[{result.breach['t'][0]:.6g}, {result.breach['t'][1]:.6g}]" if result.breach else ""
    ratio = f" ({wall / sim_wall:.1f}× simulate wall, {cpu / sim_cpu:.1f}× CPU)" if sim_wall and sim_cpu else ""
    steps = sum(p.steps for p in result.pieces)
    return (f"{label:<34} {result.status:<9} {margins}{breach} width={result.width:.2e} steps={steps} "
            f"prove {wall:.2f} s wall / {cpu:.2f} s CPU{ratio}")


def compatible(horizon: str, max_pieces: int) -> None:
    design = pv.load_design(ROOT / "examples" / "hou-cheng-2024-compatible.json")
    pv.simulate(design, horizon=0.1)  # imports and caches outside the clock
    pv.prove(design, horizon="1/10")
    sim, sim_wall, sim_cpu = _timed(lambda: pv.simulate(design, horizon=float(horizon)))
    print(f"{'simulate compatible T=' + horizon:<34} {sim.status:<9} max|ŷ|={sim.max_abs_yhat:.9f} "
          f"max|ẑ|={sim.max_abs_zhat:.9f} {sim_wall:.2f} s wall / {sim_cpu:.2f} s CPU")
    result, wall, cpu = _timed(lambda: pv.prove(design, horizon=horizon, budget=3600))
    print(_line(f"compatible T={horizon}", result, wall, cpu, sim_wall, sim_cpu))
    for radius, label in (("1/100000", "1e-5"), ("1/10000", "1e-4"), ("1/1000", "1e-3")):
        boxed, wall, cpu = _timed(lambda r=radius: pv.prove(design, horizon=horizon, radius=r, budget=3600,
                                                             max_pieces=max_pieces))
        reached = min(p.t_reached for p in boxed.pieces)
        print(_line(f"compatible T={horizon} radius {label}", boxed, wall, cpu, sim_wall, sim_cpu)
              + f" pieces={len(boxed.pieces)} reached t={reached:.4g}", flush=True)


def counterexample() -> None:
    data = json.loads((ROOT / "examples" / "hou-cheng-2024.json").read_text())
    data["initial_state"] = {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}  # check --counterexample's start
    design = design_from_data(data)
    sim, sim_wall, sim_cpu = _timed(lambda: pv.simulate(design))
    print(f"{'simulate counterexample':<34} {sim.status:<9} t_event={sim.t_event} {sim_wall:.2f} s wall")
    result, wall, cpu = _timed(lambda: pv.prove(design, horizon="1/20", budget=3600))
    print(_line("paper's counterexample T=1/20", result, wall, cpu, sim_wall, sim_cpu))


def _ring(n: int) -> Any:
    data = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())
    data = copy.deepcopy(data)
    data["name"] = f"ring-{n}"
    data["agents"] = n
    data["graphs"] = {"R": [[i, i % n + 1] for i in range(1, n + 1)]}
    data["switching"] = {"sequence": ["R"], "dwell_time": 1, "repeat": False}
    data["initial_state"] = {"x": [round(0.3 * ((i * 7) % 5 - 2), 3) for i in range(n)],
                             "v": [round(0.2 * ((i * 3) % 5 - 2), 3) for i in range(n)]}
    return design_from_data(data)


def rings(sizes: list[int], horizon: str) -> None:
    for n in sizes:
        design = _ring(n)
        sim, sim_wall, sim_cpu = _timed(lambda design=design: pv.simulate(design, horizon=float(horizon)))
        result, wall, cpu = _timed(lambda design=design: pv.prove(design, horizon=horizon, budget=3600))
        print(_line(f"ring N={n} T={horizon}", result, wall, cpu, sim_wall, sim_cpu))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", nargs="+", choices=["compatible", "counterexample", "ring"],
                        default=["compatible", "counterexample", "ring"])
    parser.add_argument("--horizon", default="5")
    parser.add_argument("--ring", nargs="+", type=int, default=[5, 10, 20, 40])
    parser.add_argument("--ring-horizon", default="1")
    parser.add_argument("--max-pieces", type=int, default=1, help="pieces of the radius-1e-3 box (default: whole)")
    args = parser.parse_args()
    if "compatible" in args.only:
        compatible(args.horizon, args.max_pieces)
    if "counterexample" in args.only:
        counterexample()
    if "ring" in args.only:
        rings(args.ring, args.ring_horizon)


if __name__ == "__main__":
    main()
