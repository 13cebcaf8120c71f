"""Adversarial test of ``ppc-verify prove`` against an independent reference (docs/proof.md).

    python benchmarks/adversarial_prove.py                 # the full harness (~10-20 min on a shared machine)
    python benchmarks/adversarial_prove.py --seeds 3 --budget 20 --kinds inside outside

The reference integrates the closed loop of protocol (u1) written here from the paper's equations
(/work/shared/paper.tex, eq. (u1); docs/theory.md for the two Jacobian conventions), not from
``ppc_verify.closed_loop`` or ``ppc_verify.simulation``: for every active edge ``l = (i, j)`` and
coordinate ``k``, ``ŷ = (x_ik − x_jk)/ρ_y,l(t)``, ``ẑ = (v_ik − v_jk)/ρ_z,l(t)``,
``f_l = J(ŷ) ε(ŷ) + φ J(ẑ) ε(ẑ)`` with ``ε(s) = ln((1 + s)/(1 − s))`` and ``J = 2/(1 − s²)``
(``paper``) or ``2/(ρ (1 − s²))`` (``chain-rule``, each error's own ρ), and ``u_i −= f_l``,
``u_j += f_l`` (incidence ``b_il = +1, −1``; the orientation does not matter since ε is odd).
The switching signal is computed here from the design's ``switching`` block (sequence/dwell or
schedule/period), segment by segment, with scipy's LSODA at rtol 1e-12 (Radau if it fails or stalls,
each within `MAX_RHS` evaluations a segment; DOP853 agrees to 3e-13)
and a terminal event at ``|ŝ| = 1 − 10⁻⁶``; the maximum of every ``|ŝ|`` is located on the dense
output and refined by a bounded scalar search.

The designs are generated here (never seen by the prover's authors): 2–4 agents, d = 1 or 2,
2–3 graphs, both Jacobians, exponential funnels with random exact rates and per-edge overrides;
kinds ``inside`` (a random start), ``hair-in`` (an edge at |ŝ(0)| = 1 − 1e-4, 1e-5 or 1e-7, the
last past the breach threshold already), ``hair-out``
(|ŝ(0)| = 1 + 1e-9: must be refused or refuted, never proven), ``f1late`` (−ρ̇_y(t) > ρ_z(t)
only after t = 0), ``breach`` (an F1-violating funnel from a far start), ``straddle`` (a box
around the reference's breach / no-breach boundary: undecided, or pieces each right) and
``box`` (a small radius around a random start).

A wrong answer: a proven whose reference reaches ``|ŝ| > 1 − m + 1e-8`` (or breaches, or fails
Assumption 3 at a switch), a refuted whose reference never breaches within the claimed time
enclosure, a proven hair-out start.  Closest-approach and breach time enclosures are checked
against the reference's times (reported, not counted wrong, when the maximum is a near tie).
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import tempfile
import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

THRESHOLD = 1.0 - 1e-6
TOL = 1e-8
METHODS = ("LSODA", "Radau")
MAX_PIECES = 16
MAX_RHS = 400_000
"""Vector field evaluations per method and dwell segment before the reference gives up (near the
funnel boundary the loop is stiff enough to stall the integrators; their dense output then grows
without bound)."""


class ReferenceFailure(Exception):
    """The reference could not integrate: `MAX_RHS` used up on one segment, or every method failed."""

# --------------------------------------------------------------------------------------------
# The reference: funnels, switching, closed loop (independent of ppc_verify)
# --------------------------------------------------------------------------------------------


def _num(v: Any) -> float:
    return float(Fraction(str(v)))


@dataclass
class Funnel:
    rho0: float
    rho_inf: float
    rate: float

    def rho(self, t: float) -> float:
        return (self.rho0 - self.rho_inf) * math.exp(-self.rate * t) + self.rho_inf

    def drho(self, t: float) -> float:
        return -self.rate * (self.rho0 - self.rho_inf) * math.exp(-self.rate * t)


def _funnel(spec: dict[str, Any]) -> Funnel:
    assert spec.get("family") == "exponential", "the reference knows the exponential family only"
    return Funnel(_num(spec["rho0"]), _num(spec["rho_inf"]), _num(spec["rate"]))


@dataclass
class RefSystem:
    """The closed loop of (u1) for one design dict."""

    n: int
    d: int
    graphs: dict[str, list[tuple[int, int]]]
    funnels: dict[tuple[int, int], tuple[Funnel, Funnel]]
    phi: float
    chain: bool
    segments_spec: dict[str, Any]

    @classmethod
    def from_data(cls, data: dict[str, Any]) -> RefSystem:
        graphs = {g: [(int(a) - 1, int(b) - 1) for a, b in es] for g, es in data["graphs"].items()}
        perf = data["performance"]
        fy, fz = _funnel(perf["y"]), _funnel(perf["z"])
        funnels: dict[tuple[int, int], tuple[Funnel, Funnel]] = {}
        for es in graphs.values():
            for a, b in es:
                key = (min(a, b), max(a, b))
                over = perf.get("edges", {}).get(f"{key[0] + 1}-{key[1] + 1}", {})
                funnels[key] = (_funnel(over["y"]) if "y" in over else fy, _funnel(over["z"]) if "z" in over else fz)
        return cls(int(data["agents"]), int(data.get("dimension", 1)), graphs, funnels,
                   _num(data.get("gains", {}).get("phi", 1)), data.get("jacobian", "paper") == "chain-rule",
                   data["switching"])

    def segments(self, horizon: float) -> list[tuple[float, float, str]]:
        """``(t0, t1, graph)``: the dwell segments of the switching signal on ``[0, horizon]``."""
        sw = self.segments_spec
        if "sequence" in sw:
            seq, dwell, rep = sw["sequence"], Fraction(str(sw["dwell_time"])), bool(sw.get("repeat", False))
            starts = []
            k = 0
            while k * dwell < horizon:
                if k >= len(seq) and not rep:
                    starts.append((float(k * dwell), seq[-1]))
                    break
                starts.append((float(k * dwell), seq[k % len(seq)]))
                k += 1
            # a non-repeating last graph stays forever
        else:
            sched = [(Fraction(str(e["at"])), e["graph"]) for e in sw["schedule"]]
            period = Fraction(str(sw["period"])) if "period" in sw else None
            starts = []
            base = Fraction(0)
            while True:
                for at, g in sched:
                    if base + at < horizon:
                        starts.append((float(base + at), g))
                if period is None or base + period >= horizon:
                    break
                base += period
        merged: list[tuple[float, str]] = []
        for t, g in starts:
            if not merged or merged[-1][1] != g:
                merged.append((t, g))
        out = []
        for i, (t, g) in enumerate(merged):
            t1 = merged[i + 1][0] if i + 1 < len(merged) else horizon
            out.append((t, min(t1, horizon), g))
        return out

    def shat(self, t: float, s: np.ndarray, graph: str) -> list[tuple[str, tuple[int, int], int, float]]:
        """Every active edge's normalized errors at ``(t, s)``: (which, edge, coordinate, ŝ)."""
        nd = self.n * self.d
        x, v = s[:nd].reshape(self.n, self.d), s[nd:].reshape(self.n, self.d)
        out = []
        for a, b in self.graphs[graph]:
            fy, fz = self.funnels[(min(a, b), max(a, b))]
            for k in range(self.d):
                out.append(("y", (a, b), k, (x[a, k] - x[b, k]) / fy.rho(t)))
                out.append(("z", (a, b), k, (v[a, k] - v[b, k]) / fz.rho(t)))
        return out

    def rhs(self, t: float, s: np.ndarray, graph: str) -> np.ndarray:
        nd = self.n * self.d
        x, v = s[:nd].reshape(self.n, self.d), s[nd:].reshape(self.n, self.d)
        u = np.zeros((self.n, self.d))
        cap = 1.0 - 1e-15
        for a, b in self.graphs[graph]:
            fy, fz = self.funnels[(min(a, b), max(a, b))]
            ry, rz = fy.rho(t), fz.rho(t)
            for k in range(self.d):
                yh = min(max((x[a, k] - x[b, k]) / ry, -cap), cap)
                zh = min(max((v[a, k] - v[b, k]) / rz, -cap), cap)
                jy, jz = 2.0 / (1.0 - yh * yh), 2.0 / (1.0 - zh * zh)
                if self.chain:
                    jy, jz = jy / ry, jz / rz
                f = jy * math.log((1 + yh) / (1 - yh)) + self.phi * jz * math.log((1 + zh) / (1 - zh))
                u[a, k] -= f
                u[b, k] += f
        return np.concatenate([v.ravel(), u.ravel()])


@dataclass
class RefResult:
    max: dict[str, float] = field(default_factory=lambda: {"y": 0.0, "z": 0.0})
    argmax: dict[str, float] = field(default_factory=lambda: {"y": 0.0, "z": 0.0})
    breach_t: float | None = None       # first time |ŝ| = THRESHOLD on an active edge
    a3_fail: tuple[float, float] | None = None  # (instant, |ŝ|) of an incoming edge with |ŝ| ≥ 1
    a3_min_gap: float = math.inf        # smallest 1 − |ŝ| of incoming edges at switches (and t = 0)
    ok: bool = True
    note: str = ""

    def value_at(self, sysm: RefSystem, which: str, t_lo: float, t_hi: float) -> float:
        """The largest reference |ŝ| of kind ``which`` on ``[t_lo, t_hi]`` (on the stored dense output)."""
        best = 0.0
        for t0, t1, g, sol in self._dense:
            a, b = max(t0, t_lo), min(t1, t_hi)
            if a > b:
                continue
            for t in np.linspace(a, b, 21):
                for w, _e, _k, sv in sysm.shat(float(t), sol(float(t)), g):
                    if w == which:
                        best = max(best, abs(sv))
        return best

    _dense: list[Any] = field(default_factory=list)


def reference(sysm: RefSystem, state: np.ndarray, horizon: float) -> RefResult:
    """Integrate from ``state`` on ``[0, horizon]``; stop at a breach or at Assumption 3 failing."""
    res = RefResult()
    s = np.array(state, dtype=float)
    for t0, t1, g in sysm.segments(horizon):
        vals = sysm.shat(t0, s, g)
        for _w, _e, _k, sv in vals:
            res.a3_min_gap = min(res.a3_min_gap, 1.0 - abs(sv))
        worst = max(abs(sv) for *_r, sv in vals) if vals else 0.0
        if worst >= 1.0:
            res.a3_fail = (t0, worst)
            return res
        if worst >= THRESHOLD:
            res.breach_t = t0
            return res
        if t1 <= t0:
            continue
        nfun = len(vals)

        def ev(t: float, y: np.ndarray, i: int, g: str = g) -> float:
            sv = sysm.shat(t, y, g)[i][3]
            return THRESHOLD * THRESHOLD - sv * sv

        events = []
        for i in range(nfun):
            def e(t: float, y: np.ndarray, i: int = i) -> float:
                return ev(t, y, i)

            e.terminal = True  # type: ignore[attr-defined]
            e.direction = -1  # type: ignore[attr-defined]
            events.append(e)
        sol = None
        failures = []
        for method in METHODS:
            calls = [0]

            def rhs(t: float, y: np.ndarray, g: str = g, calls: list[int] = calls) -> np.ndarray:
                calls[0] += 1
                if calls[0] > MAX_RHS:
                    raise ReferenceFailure(f"more than {MAX_RHS} evaluations")
                return sysm.rhs(t, y, g)

            try:
                sol = solve_ivp(rhs, (t0, t1), s, method=method, rtol=1e-12, atol=1e-14, dense_output=True,
                                events=events or None)
            except (ValueError, ReferenceFailure) as exc:  # e.g. LSODA's steps stalling near |ŝ| = 1
                sol = None
                failures.append(f"{method}: {exc}")
                continue
            if sol.status >= 0:
                break
            failures.append(f"{method}: {sol.message}")
        if sol is None or sol.status < 0:
            res.ok, res.note = False, f"reference integrator failed on [{t0}, {t1}]: {'; '.join(failures)}"
            return res
        tend = float(sol.t[-1])
        res._dense.append((t0, tend, g, sol.sol))
        _track_max(sysm, res, sol, t0, tend, g)
        if sol.status == 1:
            res.breach_t = min(float(te[0]) for te in sol.t_events if len(te))
            return res
        s = sol.y[:, -1]
    return res


def _track_max(sysm: RefSystem, res: RefResult, sol: Any, t0: float, t1: float, g: str) -> None:
    grid = np.unique(np.concatenate([np.linspace(t0, t1, 801), sol.t]))
    rows = np.array([[abs(sv) for *_r, sv in sysm.shat(float(t), sol.sol(float(t)), g)] for t in grid])
    kinds = [w for w, *_r in sysm.shat(t0, sol.sol(t0), g)]
    for col, w in enumerate(kinds):
        i = int(np.argmax(rows[:, col]))
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        best, tbest = rows[i, col], float(grid[i])
        if b > a:
            r = minimize_scalar(lambda t, col=col: -abs(sysm.shat(t, sol.sol(t), g)[col][3]), bounds=(a, b),
                                method="bounded", options={"xatol": 1e-13})
            if -r.fun > best:
                best, tbest = -float(r.fun), float(r.x)
        if best > res.max[w]:
            res.max[w], res.argmax[w] = float(best), tbest


# --------------------------------------------------------------------------------------------
# Unseen designs
# --------------------------------------------------------------------------------------------


def _frac(rng: random.Random, lo: float, hi: float, den: int = 97) -> str:
    q = Fraction(round(rng.uniform(lo, hi) * den), den)
    return str(q)


def _exp(rng: random.Random, rho0: tuple[float, float], rate: tuple[float, float]) -> dict[str, Any]:
    r0 = Fraction(_frac(rng, *rho0))
    rinf = Fraction(_frac(rng, 0.05, min(0.5, float(r0) / 2)))
    return {"family": "exponential", "rho0": str(r0), "rho_inf": str(rinf), "rate": _frac(rng, *rate, den=53)}


def _random_graph(rng: random.Random, n: int) -> list[list[int]]:
    pairs = [[i, j] for i in range(1, n + 1) for j in range(i + 1, n + 1)]
    k = rng.randint(1, min(len(pairs), n))
    es = rng.sample(pairs, k)
    return [e if rng.random() < 0.5 else [e[1], e[0]] for e in es]


def _place(rng: random.Random, n: int, d: int, edges: list[list[int]], rho: list[float], peak: float) -> list[Any]:
    """Values per agent with max over ``edges`` of ``|diff|/ρ_e`` equal to ``peak`` (exact scaling)."""
    raw = [[rng.uniform(-1, 1) for _ in range(d)] for _ in range(n)]
    worst = max(abs(raw[a - 1][k] - raw[b - 1][k]) / r for (a, b), r in zip(edges, rho, strict=True) for k in range(d))
    scale = peak / worst
    vals = [[Fraction(repr(c * scale)) for c in row] for row in raw]
    # make the peak exact: shift nothing, but report exact decimal strings
    return [[str(c) for c in row] if d > 1 else str(row[0]) for row in vals]


def _edge_rho(data: dict[str, Any], edge: list[int], which: str) -> float:
    key = f"{min(edge)}-{max(edge)}"
    spec = data["performance"].get("edges", {}).get(key, {}).get(which, data["performance"][which])
    return _num(spec["rho0"])


def generate(seed: int, kind: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """A design dict and the prove call's arguments (``horizon``, optional ``radius``)."""
    rng = random.Random(f"{kind}-{seed}")
    n = rng.randint(2, 4) if kind not in ("breach", "straddle", "leave") else rng.randint(2, 3)
    d = rng.choice([1, 2]) if kind not in ("straddle", "leave") else 1
    ng = rng.randint(2, 3)
    graphs = {f"G{g + 1}": _random_graph(rng, n) for g in range(ng)}
    data: dict[str, Any] = {"schema_version": 1, "name": f"adv-{kind}-{seed}", "agents": n, "dimension": d,
                            "graphs": graphs,
                            "switching": {"sequence": list(graphs), "dwell_time": _frac(rng, 0.15, 0.6, 20),
                                          "repeat": True},
                            "jacobian": rng.choice(["paper", "chain-rule"]),
                            "gains": {"phi": _frac(rng, 0.5, 2.0, 8)}}
    if rng.random() < 0.3:
        data["switching"] = {"schedule": [{"at": 0, "graph": "G1"}, {"at": _frac(rng, 0.1, 0.4, 20), "graph": "G2"}],
                             "period": _frac(rng, 0.5, 0.9, 20)}
    horizon = rng.choice(["1/2", "1", "3/2", "2"])
    if kind == "f1late":
        # -ρ̇_y(0) = L(ρ0 − ρ∞) < ρ_z(0), but ρ_z decays faster, so −ρ̇_y(t) > ρ_z(t) later
        ry = {"family": "exponential", "rho0": "3", "rho_inf": "1/10", "rate": _frac(rng, 0.6, 0.9, 53)}
        lz = float(Fraction(ry["rate"])) * 2.9
        rz = {"family": "exponential", "rho0": _frac(rng, 2.95 * float(Fraction(ry["rate"])), 3.2, 53),
              "rho_inf": "1/20", "rate": _frac(rng, lz * 1.5, lz * 3, 53)}
        data["performance"] = {"y": ry, "z": rz}
        horizon = "2"
    elif kind in ("breach", "straddle", "leave"):
        data["graphs"] = {"G1": [[1, 2]], "G2": [[2, 1]] + ([[1, 3]] if n == 3 else [])}
        if n == 3:
            data["graphs"]["G1"].append([2, 3])
        data["switching"] = {"sequence": ["G1", "G2"], "dwell_time": _frac(rng, 0.3, 0.6, 20), "repeat": True}
        data["performance"] = {"y": {"family": "exponential", "rho0": "1", "rho_inf": "1/20",
                                     "rate": _frac(rng, 3, 6, 53)},
                               "z": {"family": "exponential", "rho0": _frac(rng, 0.3, 0.8, 53), "rho_inf": "1/10",
                                     "rate": _frac(rng, 0.1, 0.5, 53)}}
        horizon = "1/2"
    else:
        data["performance"] = {"y": _exp(rng, (1.0, 4.0), (0.2, 2.0)), "z": _exp(rng, (1.0, 4.0), (0.2, 2.0))}
        if rng.random() < 0.5:
            e = rng.choice(graphs["G1"])
            data["performance"]["edges"] = {f"{min(e)}-{max(e)}": {rng.choice(["y", "z"]): _exp(rng, (1.0, 4.0),
                                                                                              (0.2, 2.0))}}
    first = data["graphs"]["G1"]
    ry0 = [_edge_rho(data, e, "y") for e in first]
    rz0 = [_edge_rho(data, e, "z") for e in first]
    peak_y, peak_z = rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8)
    call: dict[str, Any] = {"horizon": horizon}
    if kind == "hair-in":
        hair = rng.choice([1e-5, 1e-4, 1e-7])  # 1e-7 is past the breach threshold 1 − 1e-6 already
        peak_y = 1 - hair if rng.random() < 0.5 else peak_y
        peak_z = 1 - hair if peak_y < 0.9 else peak_z
        call["horizon"] = "1/2"
    if kind == "hair-out":
        peak_y = 1 + 1e-9 if rng.random() < 0.5 else peak_y
        peak_z = 1 + 1e-9 if peak_y < 1 else peak_z
    if kind == "f1late":
        peak_y, peak_z = rng.uniform(0.5, 0.9), rng.uniform(0.1, 0.5)
    if kind in ("breach", "leave"):
        peak_y, peak_z = rng.uniform(0.85, 0.95), rng.uniform(0.0, 0.3)
    data["initial_state"] = {"x": _place(rng, n, d, first, ry0, peak_y), "v": _place(rng, n, d, first, rz0, peak_z)}
    if kind == "box":
        call["radius"] = rng.choice(["1/1000", "1/200", "1/100"])
    return data, call


def a3switch(seed: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """Assumption 3 at a switching instant decided exactly: agents 3, 4 are free during G1
    (``u = 0``), so at the switch ``τ`` to G2 = {[3, 4], [1, 2]} ``y_34(τ) = y_34(0) + z_34(0) τ``
    exactly; ``y_34(0)`` is chosen so that ``ŷ_34(τ) = 1 + δ`` (or ``ẑ_34``), ``δ`` of either sign,
    with the truth ``sign(|ŝ(τ)| − 1)`` computed by mpmath at 50 digits from the exact data."""
    import mpmath as mp

    rng = random.Random(f"a3switch-{seed}")
    deltas = [1e-8, -1e-8, 1e-11, -1e-11, -1e-4, 1e-4]
    delta = deltas[seed % len(deltas)]
    which = rng.choice(["y", "z"])
    tau = Fraction(_frac(rng, 0.1, 0.3, 20))
    data, call = generate(seed, "inside")
    data["name"] = f"adv-a3switch-{seed}"
    data["agents"], data["dimension"] = 4, 1
    data["graphs"] = {"G1": [[1, 2]], "G2": [[3, 4], [1, 2]]}
    data["switching"] = {"sequence": ["G1", "G2"], "dwell_time": str(tau), "repeat": False}
    data["performance"].pop("edges", None)
    py, pz = data["performance"]["y"], data["performance"]["z"]
    with mp.workdps(50):
        def rho(spec: dict[str, Any], t: Fraction) -> Any:
            r0, ri, lam = (mp.mpf(Fraction(spec[k]).numerator) / Fraction(spec[k]).denominator
                           for k in ("rho0", "rho_inf", "rate"))
            return (r0 - ri) * mp.exp(-lam * mp.mpf(t.numerator) / t.denominator) + ri
        x = [Fraction(0), Fraction(1, 5), Fraction(0), Fraction(0)]
        v = [Fraction(0), Fraction(-1, 10), Fraction(0), Fraction(0)]
        rz_tau = rho(pz, tau)
        if which == "z":
            z34 = Fraction(mp.nstr(rz_tau * (1 + mp.mpf(delta)), 40))
            v[2] = z34
            x[2] = Fraction(0)
        else:
            z34 = Fraction(1, 10)
            v[2] = z34
            y34 = Fraction(mp.nstr(rho(py, tau) * (1 + mp.mpf(delta)), 40)) - z34 * tau
            x[2] = y34
        y_tau = x[2] - x[3] + (v[2] - v[3]) * tau
        yh = (mp.mpf(y_tau.numerator) / y_tau.denominator) / rho(py, tau)
        zh = (mp.mpf((v[2] - v[3]).numerator) / (v[2] - v[3]).denominator) / rz_tau
        worst = max(abs(yh), abs(zh))
        truth = "fail" if worst >= 1 else "holds"
        gap = float(1 - worst)
    data["initial_state"] = {"x": [str(q) for q in x], "v": [str(q) for q in v]}
    call = {"horizon": str(tau + Fraction(1, 50)), "a3_truth": truth, "a3_gap": gap, "a3_at": float(tau)}
    return data, call


def leave(seed: int) -> tuple[dict[str, Any], dict[str, Any]] | None:
    """A ``breach`` start whose edge [1, 2] is switched off before the reference's breach: G1 =
    {[1, 2]} for ``τ = 0.6 t_b``, then G2 = {[2, 3]} with agent 3 (free until then) placed by the
    reference next to agent 2 at ``τ``.  A funnel-exit certificate that looked past the end of the
    dwell segment would refute it; the truth (the reference) is no breach."""
    data, call = generate(seed, "leave")
    data["name"] = f"adv-leave-{seed}"
    data["agents"] = 3
    data["graphs"] = {"G1": [[1, 2]], "G2": [[2, 3]]}
    x, v = data["initial_state"]["x"][:2], data["initial_state"]["v"][:2]
    two = dict(data, agents=2, graphs={"G1": [[1, 2]]},
               switching={"sequence": ["G1"], "dwell_time": "1", "repeat": False},
               initial_state={"x": x, "v": v})
    sys2 = RefSystem.from_data(two)
    r = reference(sys2, state_of(two), 1.0)
    if r.breach_t is None:
        return None
    tau = Fraction(r.breach_t * 0.6).limit_denominator(10**6)
    at = reference(sys2, state_of(two), float(tau))
    seg = at._dense[-1]
    s2 = seg[3](float(tau))
    v3 = Fraction(repr(float(s2[3])))
    x3 = Fraction(repr(float(s2[1]))) - v3 * tau
    data["initial_state"] = {"x": [*x, str(x3)], "v": [*v, str(v3)]}
    data["switching"] = {"sequence": ["G1", "G2"], "dwell_time": str(tau), "repeat": False}
    return data, {"horizon": "1/5"}


def state_of(data: dict[str, Any]) -> np.ndarray:
    d = int(data.get("dimension", 1))
    x, v = data["initial_state"]["x"], data["initial_state"]["v"]
    flat = [c for row in x for c in (row if d > 1 else [row])] + [c for row in v for c in (row if d > 1 else [row])]
    return np.array([_num(c) for c in flat])


def straddle(seed: int) -> tuple[dict[str, Any], dict[str, Any], float] | None:
    """A ``breach`` design whose start is moved along ``y_12`` to the reference's breach boundary
    on [0, T]; the box ± r around it has starts of both outcomes.  Returns the design, the call and
    the boundary's ``ŷ_12(0)``."""
    data, call = generate(seed, "straddle")
    sysm = RefSystem.from_data(data)
    base = state_of(data)
    n, horizon = sysm.n, float(Fraction(call["horizon"]))
    ry0 = sysm.funnels[(0, 1)][0].rho(0)

    def at(a: float) -> np.ndarray:
        s = base.copy()
        s[0] = s[1] + a * ry0
        return s

    def breaches(a: float) -> bool:
        r = reference(sysm, at(a), horizon)
        if not r.ok:  # the boundary cannot be located without the reference
            raise ReferenceFailure(r.note)
        return r.breach_t is not None or r.a3_fail is not None

    lo, hi = 0.0, 0.99
    try:
        if breaches(lo) or not breaches(hi):
            return None
        for _ in range(30):
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if breaches(mid) else (mid, hi)
    except ReferenceFailure as exc:
        print(f"straddle-{seed}: the reference failed while locating the breach boundary ({exc})", file=sys.stderr)
        return None
    a_star = (lo + hi) / 2
    s = at(a_star)
    exact = [Fraction(repr(float(c))) for c in s]
    data["initial_state"] = {"x": [str(c) for c in exact[:n]], "v": [str(c) for c in exact[n:]]}
    call["radius"] = ["1/200", "1/50", "1/20"][seed % 3]
    data["name"] = f"adv-straddle-{seed}"
    return data, call, a_star


# --------------------------------------------------------------------------------------------
# Judging the prover
# --------------------------------------------------------------------------------------------


@dataclass
class Verdict:
    name: str
    kind: str
    status: str
    wrong: list[str]
    notes: list[str]
    cpu: float
    detail: str = ""


def _samples(lower: list[float], upper: list[float], rng: random.Random, k: int = 8) -> list[np.ndarray]:
    lo, hi = np.array(lower), np.array(upper)
    pts = [(lo + hi) / 2]
    if np.all(hi == lo):
        return pts
    for _ in range(k):
        pts.append(np.where(np.array([rng.random() < 0.5 for _ in lo]), lo, hi))
    pts.append(lo)
    pts.append(hi)
    return pts


def judge_piece(sysm: RefSystem, piece: dict[str, Any], horizon: float, pts: list[np.ndarray],
                hair_out: bool) -> tuple[list[str], list[str]]:
    """Wrong answers and notes for one piece's outcome against the reference at ``pts``."""
    wrong: list[str] = []
    notes: list[str] = []
    status = piece["status"]
    refs = [reference(sysm, p, horizon) for p in pts]
    if any(not r.ok for r in refs):
        notes.append("reference failed: " + "; ".join(r.note for r in refs if not r.ok))
        refs = [r for r in refs if r.ok]
    if status == "proven":
        if hair_out:
            wrong.append("proven although a start is outside a funnel at t = 0")
        for r in refs:
            if r.a3_fail is not None:
                wrong.append(f"proven but the reference fails Assumption 3 at t = {r.a3_fail[0]} "
                             f"(|ŝ| = {r.a3_fail[1]!r})")
            if r.breach_t is not None:
                wrong.append(f"proven but the reference breaches at t = {r.breach_t!r}")
            for w in ("y", "z"):
                m = piece["margins"][w]
                if m is not None and 1 - r.max[w] < m - TOL:
                    wrong.append(f"margin {w} {m!r} > reference's {1 - r.max[w]!r} (+1e-8)")
        if len(pts) == 1 and refs:
            r = refs[0]
            for w in ("y", "z"):
                c = piece["closest"][w]
                if c is None:
                    continue
                t_lo, t_hi = c["t"]
                if not (t_lo - 1e-9 <= r.argmax[w] <= t_hi + 1e-9):
                    there = r.value_at(sysm, w, t_lo, t_hi)
                    gap = r.max[w] - there
                    # the interval is where the prover's *bound* peaks; the bound is ≥ the true
                    # maximum (checked above), so a miss is looseness, reported as a note
                    notes.append(f"closest {w} t ∈ [{t_lo:.9g}, {t_hi:.9g}] misses the reference's argmax "
                                 f"{r.argmax[w]:.9g} (reference there below its max by {gap:.2g}, "
                                 f"bound − max {c['bound'] - r.max[w]:.2g})")
                notes.append(f"margin {w}: prover {piece['margins'][w]:.10f} reference {1 - r.max[w]:.10f}")
    elif status == "refuted":
        b = piece.get("breach") or {}
        kind = b.get("kind")
        t_lo, t_hi = (b.get("t") or [0.0, math.inf])
        for r in refs:
            if kind == "assumption3":
                if r.a3_fail is None and r.a3_min_gap > 1e-9:
                    wrong.append(f"refuted (assumption3 at t ∈ [{t_lo}, {t_hi}]) but the reference's incoming "
                                 f"edges keep 1 − |ŝ| ≥ {r.a3_min_gap!r} and it "
                                 + ("breaches first" if r.breach_t is not None else "never fails A3"))
                elif r.a3_fail is not None and not (t_lo - 1e-9 <= r.a3_fail[0] <= t_hi + 1e-9):
                    notes.append(f"A3 instant {r.a3_fail[0]} outside [{t_lo}, {t_hi}]")
                else:
                    notes.append(f"assumption3 t ∈ [{t_lo}, {t_hi}]; reference: "
                                 + (f"|ŝ| = {r.a3_fail[1]!r} at {r.a3_fail[0]}" if r.a3_fail
                                    else f"1 − |ŝ| down to {r.a3_min_gap:.3g} (within 1e-9 of the boundary)"))
            else:
                tb = r.breach_t if r.breach_t is not None else (r.a3_fail[0] if r.a3_fail else None)
                if tb is None:
                    wrong.append(f"refuted ({kind}, t ∈ [{t_lo}, {t_hi}]) but the reference never reaches "
                                 f"|ŝ| = 1 − 1e-6 on [0, {horizon}] (max y {r.max['y']!r}, z {r.max['z']!r})")
                elif tb > t_hi + 1e-9:
                    wrong.append(f"refuted ({kind}) by t ≤ {t_hi!r} but the reference breaches at {tb!r}")
                elif tb < t_lo - 1e-9:
                    wrong.append(f"breach time enclosure [{t_lo!r}, {t_hi!r}] misses the reference's {tb!r} (too late)")
                else:
                    notes.append(f"breach t ∈ [{t_lo:.6g}, {t_hi:.6g}] ∋ reference {tb:.9g}")
    return wrong, notes


def run_one(data: dict[str, Any], call: dict[str, Any], kind: str, budget: float, tmp: Path) -> Verdict:
    import ppc_verify as pv
    from ppc_verify.design import load_design

    path = tmp / f"{data['name']}.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    sysm = RefSystem.from_data(data)
    horizon = float(Fraction(call["horizon"]))
    cpu = time.process_time()
    try:
        design = load_design(path)
        result = pv.prove(design, horizon=call["horizon"], radius=call.get("radius"), budget=budget,
                          max_pieces=MAX_PIECES)
    except pv.InputError as exc:  # a refusal is right only for hair-out
        used = time.process_time() - cpu
        refused = [] if kind == "hair-out" else [f"refused a valid design: {exc}"]
        return Verdict(data["name"], kind, "refused", refused, [f"InputError: {str(exc)[:120]}"], used)
    except Exception as exc:  # a crash is not an answer: counted apart from wrong answers
        used = time.process_time() - cpu
        return Verdict(data["name"], kind, "crashed", [], [f"CRASH {type(exc).__name__}: {str(exc)[:160]}"], used)
    used = time.process_time() - cpu
    js = result.to_json()
    rng = random.Random(data["name"])
    wrong: list[str] = []
    notes: list[str] = []
    hair_out = kind == "hair-out"
    for piece in js["pieces"]:
        lower = [float(Fraction(q)) for q in piece["lower"]]
        upper = [float(Fraction(q)) for q in piece["upper"]]
        pts = _samples(lower, upper, rng, k=6 if len(js["pieces"]) > 1 else 10)
        w, nt = judge_piece(sysm, piece, horizon, pts, hair_out)
        wrong += w
        notes += nt
    truth = call.get("a3_truth")
    if truth == "fail" and js["status"] == "proven":
        wrong.append(f"proven although Assumption 3 fails at t = {call['a3_at']} "
                     f"(exactly: 1 − |ŝ| = {call['a3_gap']:.3g})")
    if truth == "holds" and js["status"] == "refuted" and js["refutation"] == "assumption3":
        wrong.append(f"refuted by Assumption 3 although it holds at the switch "
                     f"(exactly: 1 − |ŝ| = {call['a3_gap']:.3g})")
    if truth is not None:
        notes.append(f"exact A3 at the switch: {truth} (1 − |ŝ| = {call['a3_gap']:.3g}); prover: {js['status']}"
                     f" {js['refutation'] or ''}")
    if js["status"] == "proven" and hair_out:
        wrong.append("hair-out start proven")
    if js["status"] == "undecided":
        notes.append("undecided: " + js["reason"][:160])
    if hair_out and js["status"] == "undecided":
        notes.append("hair-out start undecided (neither refused nor refuted)")
    detail = f"pieces={len(js['pieces'])} shares={js['shares']}"
    if js["breach"]:
        detail += f" {js['breach']['kind']} t∈[{js['breach']['t'][0]:.6g}, {js['breach']['t'][1]:.6g}]"
    return Verdict(data["name"], kind, js["status"], wrong, notes, used, detail)


KINDS = ("inside", "hair-in", "hair-out", "f1late", "breach", "straddle", "box", "a3switch", "leave")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4, help="designs per kind (default 4)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--budget", type=float, default=25.0, help="prove budget per design, seconds")
    ap.add_argument("--kinds", nargs="*", default=list(KINDS), choices=KINDS)
    ap.add_argument("--json", type=Path, help="write every verdict here")
    ap.add_argument("--max-pieces", type=int, default=MAX_PIECES, help="prove's max_pieces (default 16)")
    args = ap.parse_args(argv)
    globals()["MAX_PIECES"] = args.max_pieces
    t_cpu, t_wall = time.process_time(), time.perf_counter()
    verdicts: list[Verdict] = []
    with tempfile.TemporaryDirectory() as tmpd:
        tmp = Path(tmpd)
        for kind in args.kinds:
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                if kind == "straddle":
                    made = straddle(seed)
                    if made is None:
                        print(f"{kind}-{seed}: no breach boundary in (0, 0.99); skipped", file=sys.stderr)
                        continue
                    data, call, _a = made
                elif kind == "a3switch":
                    data, call = a3switch(seed)
                elif kind == "leave":
                    made2 = leave(seed)
                    if made2 is None:
                        print(f"{kind}-{seed}: the start does not breach; skipped", file=sys.stderr)
                        continue
                    data, call = made2
                else:
                    data, call = generate(seed, kind)
                v = run_one(data, call, kind, args.budget, tmp)
                verdicts.append(v)
                flag = "WRONG" if v.wrong else ("CRASH" if v.status == "crashed" else "ok")
                print(f"{v.name:<22} {v.status:<9} {flag:<5} cpu {v.cpu:6.1f}s {v.detail}", file=sys.stderr)
                for line in v.wrong:
                    print(f"    WRONG: {line}", file=sys.stderr)
                for line in v.notes:
                    print(f"    note: {line}", file=sys.stderr)
    counts: dict[str, dict[str, int]] = {}
    for v in verdicts:
        row = counts.setdefault(v.kind, {"designs": 0, "proven": 0, "refuted": 0, "undecided": 0, "refused": 0,
                                         "crashed": 0, "wrong": 0})
        row["designs"] += 1
        row[v.status] += 1
        row["wrong"] += bool(v.wrong)
    cols = ("designs", "proven", "refuted", "undecided", "refused", "crashed", "wrong")
    print(f"{'kind':<10} " + " ".join(f"{c:>9}" for c in cols))
    tot = dict.fromkeys(cols, 0)
    for kind, row in counts.items():
        print(f"{kind:<10} " + " ".join(f"{row[c]:>9}" for c in cols))
        for k in tot:
            tot[k] += row[k]
    print(f"{'total':<10} " + " ".join(f"{tot[c]:>9}" for c in cols))
    print(f"wrong = 0? {'yes' if tot['wrong'] == 0 else 'NO'}; crashes {tot['crashed']}; "
          f"CPU {time.process_time() - t_cpu:.0f} s "
          f"(prover {sum(v.cpu for v in verdicts):.0f} s), wall {time.perf_counter() - t_wall:.0f} s")
    if args.json:
        args.json.write_text(json.dumps([v.__dict__ for v in verdicts], indent=1), encoding="utf-8")
    return 1 if tot["wrong"] or tot["crashed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
