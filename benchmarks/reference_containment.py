"""Every validated step of ``prove`` against an independent reference, start by start (docs/proof.md).

    python benchmarks/reference_containment.py                       # the compatible example ± 1e-3 on [0, 5]
    python benchmarks/reference_containment.py --radius 1/100 --horizon 1
    python benchmarks/reference_containment.py --generated box --seeds 8801 8806 --radius 1/100

The reference is `adversarial_prove.RefSystem` (protocol (u1) written from the paper, not from
``ppc_verify``), vectorized here over many starts (checked against ``RefSystem.rhs`` first) and
integrated with DOP853 at rtol 1e-12 from the corners of the initial box (all of them up to 2^12,
else a random sample) and random interior points. Checked:

- every step's set at its end (``StepResult.state.states()``, the design's coordinates) holds every
  reference state at that time, and the step's a priori box ``X`` (``StepResult.box``, in the
  prover's coordinates ``ξ = P x``) holds them at 5 times of the step — for every accepted step,
  whatever the proof's outcome;
- when the box is proven as one piece: the reference's largest ``|ŷ|``, ``|ẑ|`` (on a grid of every
  dwell segment, the switching instants included) stay at most ``1 − margin`` (the piece's, and for
  the compatible example also ``pv.prove``'s).

The compatible example's z funnel is written as an expression; the reference knows the exponential
family only, so it gets the same function as ``rho0 5, rho_inf 0.1, rate 0.8``. Exit 1 on a
violation.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import math
import sys
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from adversarial_prove import RefSystem, generate  # noqa: E402

import ppc_verify as pv  # noqa: E402
from ppc_verify.design import design_from_data  # noqa: E402
from ppc_verify.proof import ProofSystem, ProverSettings, prove_piece  # noqa: E402

COMPATIBLE = Path(__file__).resolve().parent.parent / "examples" / "hou-cheng-2024-compatible.json"
MAX_CORNERS = 4096


def _flat(data: dict[str, Any], d: int) -> list[Fraction]:
    def rows(xs: list[Any]) -> list[Any]:
        return [c for row in xs for c in (row if d > 1 else [row])]
    st = data["initial_state"]
    return [Fraction(str(c)) for c in rows(st["x"]) + rows(st["v"])]


def _vector_field(sysm: RefSystem) -> Any:
    nd, d = sysm.n * sysm.d, sysm.d

    def rhs(t: float, s: np.ndarray, graph: str) -> np.ndarray:
        x, v = s[:, :nd], s[:, nd:]
        u = np.zeros_like(x)
        cap = 1.0 - 1e-15
        for a, b in sysm.graphs[graph]:
            fy, fz = sysm.funnels[(min(a, b), max(a, b))]
            ry, rz = fy.rho(t), fz.rho(t)
            for k in range(d):
                yh = np.clip((x[:, a * d + k] - x[:, b * d + k]) / ry, -cap, cap)
                zh = np.clip((v[:, a * d + k] - v[:, b * d + k]) / rz, -cap, cap)
                jy, jz = 2.0 / (1.0 - yh * yh), 2.0 / (1.0 - zh * zh)
                if sysm.chain:
                    jy, jz = jy / ry, jz / rz
                f = jy * np.log((1 + yh) / (1 - yh)) + sysm.phi * jz * np.log((1 + zh) / (1 - zh))
                u[:, a * d + k] -= f
                u[:, b * d + k] += f
        return np.hstack([v, u])

    rng = np.random.default_rng(0)
    for g in sysm.graphs:  # the vectorized field is RefSystem's
        for _ in range(5):
            s = rng.uniform(-1, 1, size=2 * nd)
            if not np.allclose(sysm.rhs(0.3, s, g), rhs(0.3, s[None, :], g)[0], rtol=1e-13, atol=1e-13):
                raise AssertionError("the vectorized reference differs from RefSystem.rhs")
    return rhs


def _starts(x0: np.ndarray, radius: float, interior: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    dim = len(x0)
    if 2 ** dim <= MAX_CORNERS:
        corners = np.array(list(itertools.product([-1.0, 1.0], repeat=dim)))
    else:
        corners = rng.choice([-1.0, 1.0], size=(MAX_CORNERS // 4, dim))
    return x0 + radius * np.vstack([corners, rng.uniform(-1, 1, size=(interior, dim)), np.zeros((1, dim))])


def _integrate(sysm: RefSystem, starts: np.ndarray, horizon: float) -> tuple[list[Any], dict[str, float]]:
    """Dense output per dwell segment, and the largest |ŷ|, |ẑ| on a grid of every segment."""
    rhs = _vector_field(sysm)
    k, dim = starts.shape
    nd, d = sysm.n * sysm.d, sysm.d
    s = starts.copy()
    dense: list[Any] = []
    worst = {"y": 0.0, "z": 0.0}
    for t0, t1, g in sysm.segments(horizon):
        if t1 <= t0:
            continue
        sol = solve_ivp(lambda t, y, g=g: rhs(t, y.reshape(k, dim), g).ravel(), (t0, t1), s.ravel(),
                        method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
        if sol.status != 0:
            raise RuntimeError(f"the reference failed on [{t0}, {t1}]: {sol.message}")
        dense.append((t0, t1, sol.sol))
        for t in np.unique(np.concatenate([np.linspace(t0, t1, 401), sol.t])):
            st = sol.sol(t).reshape(k, dim)
            for a, b in sysm.graphs[g]:
                fy, fz = sysm.funnels[(min(a, b), max(a, b))]
                for c in range(d):
                    worst["y"] = max(worst["y"], float(np.max(np.abs(st[:, a * d + c] - st[:, b * d + c]))) / fy.rho(t))
                    worst["z"] = max(worst["z"], float(np.max(np.abs(st[:, nd + a * d + c] - st[:, nd + b * d + c])))
                                     / fz.rho(t))
        s = sol.y[:, -1].reshape(k, dim)
    return dense, worst


def _at(dense: list[Any], t: float, k: int, dim: int) -> np.ndarray:
    for t0, t1, f in dense:
        if t0 - 1e-15 <= t <= t1 + 1e-15:
            return np.asarray(f(min(max(t, t0), t1))).reshape(k, dim)
    raise ValueError(f"no reference at t = {t}")


def check(data: dict[str, Any], ref_data: dict[str, Any], radius: Fraction, horizon: Fraction, interior: int,
          budget: float, with_margins: bool) -> dict[str, Any]:
    """Run the prover on the box ± ``radius`` and check it against the reference (module docstring)."""
    sysm = RefSystem.from_data(ref_data)
    d = sysm.d
    x = _flat(data, d)
    design = design_from_data(data)
    system = ProofSystem(design)
    steps: list[tuple[Fraction, Fraction, list[tuple[float, float]], list[tuple[float, float]]]] = []

    def observer(t: Fraction, g: Any, result: Any) -> None:
        steps.append((t, result.h, [(float(v.lower()), float(v.upper())) for v in result.state.states()],
                      [(float(v.lower()), float(v.upper())) for v in result.box]))

    out = prove_piece(system, [v - radius for v in x], [v + radius for v in x], horizon, time.time() + budget,
                      ProverSettings(), observer=observer)
    report: dict[str, Any] = {"design": data.get("name"), "radius": str(radius), "status": out.status,
                              "steps": len(steps), "violations": []}
    if not steps:
        return report
    t_end = float(steps[-1][0] + steps[-1][1])
    starts = _starts(np.array([float(v) for v in x]), float(radius), interior, len(x))
    k, dim = starts.shape
    dense, worst = _integrate(sysm, starts, t_end)
    into = np.array([[float(q) for q in row] for row in system.into])
    end_in = box_in = 0
    slack = math.inf
    for t0, h, states, box in steps:
        at = _at(dense, float(t0 + h), k, dim)
        lo, hi = np.array([a for a, _ in states]), np.array([b for _, b in states])
        ok = np.all((at >= lo) & (at <= hi), axis=1)
        end_in += int(ok.sum())
        slack = min(slack, float(np.min(np.minimum(at - lo, hi - at) / np.maximum(hi - lo, 1e-300))))
        if not ok.all():
            report["violations"].append(f"t = {float(t0 + h):.9g}: start {int(np.argmin(ok))} outside states()")
        blo, bhi = np.array([a for a, _ in box]), np.array([b for _, b in box])
        for tau in np.linspace(float(t0), float(t0 + h), 5):
            xi = _at(dense, float(tau), k, dim) @ into.T
            okb = np.all((xi >= blo) & (xi <= bhi), axis=1)
            box_in += int(okb.sum())
            if not okb.all():
                report["violations"].append(f"t = {tau:.9g}: start {int(np.argmin(okb))} outside the a priori box")
    report.update(starts=k, t_reached=t_end, step_ends_inside=end_in, step_ends=k * len(steps),
                  box_samples_inside=box_in, box_samples=5 * k * len(steps), min_relative_slack=slack,
                  reference_max=worst)
    if out.status == "proven":  # the piece's certified margins (the whole box as one piece)
        report["piece_bounds"] = {w: 1 - out.margins[w] for w in ("y", "z")}
        for w in ("y", "z"):
            if worst[w] > 1 - out.margins[w]:
                report["violations"].append(f"max |{w}̂| = {worst[w]:.12g} > 1 − the piece's margin")
    if with_margins and out.status == "proven":
        res = pv.prove(design, horizon=str(horizon), radius=str(radius), budget=budget)
        report["prove_status"] = res.to_json()["status"]
        if report["prove_status"] == "proven":
            margins = res.to_json()["margins"]
            report["bounds"] = {w: 1 - margins[w] for w in ("y", "z")}
            for w in ("y", "z"):
                if worst[w] > 1 - margins[w]:
                    report["violations"].append(f"max |{w}̂| = {worst[w]:.12g} > 1 − margin = {1 - margins[w]:.12g}")
    return report


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--radius", default="1/1000")
    ap.add_argument("--horizon", default="5", help="for the compatible example")
    ap.add_argument("--interior", type=int, default=200, help="random interior starts besides the corners")
    ap.add_argument("--budget", type=float, default=300.0)
    ap.add_argument("--generated", metavar="KIND", help="adversarial_prove.generate(seed, KIND) designs instead")
    ap.add_argument("--seeds", type=int, nargs="*", default=[8801])
    args = ap.parse_args()
    radius = Fraction(args.radius)
    bad = 0
    if args.generated is None:
        data = json.loads(COMPATIBLE.read_text())
        ref = copy.deepcopy(data)
        ref["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": "0.1", "rate": "0.8"}
        reports = [check(data, ref, radius, Fraction(args.horizon), args.interior, args.budget, True)]
    else:
        reports = []
        for seed in args.seeds:
            data, call = generate(seed, args.generated)
            reports.append(check(data, data, radius, Fraction(call["horizon"]), args.interior // 4, args.budget,
                                 False))
    for r in reports:
        print(json.dumps(r), flush=True)
        bad += len(r["violations"])
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
