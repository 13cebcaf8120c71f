"""`ppc-verify prove`: soundness against independent truth (a 50-digit mpmath solution of a second,
hand-written implementation of protocol (u1)), the tool's own simulation inside the enclosures,
a known breach refuted (never proven), a known safe start proven (never refuted), both Jacobian
conventions, dimension 2, per-edge and expression funnels, and box pieces (ppc_verify.proof)."""

from __future__ import annotations

import copy
import json
import math
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import mpmath
import numpy as np
import pytest
from flint import arb, arb_series, ctx

import ppc_verify as pv
from ppc_verify.design import design_from_data
from ppc_verify.proof import (
    EXACT,
    SERIES,
    ProofSystem,
    ProverSettings,
    SeriesFunction,
    prove,
    prove_piece,
    series_length,
)

ROOT = Path(__file__).resolve().parents[1]
COMPATIBLE = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())
PAPER = json.loads((ROOT / "examples" / "hou-cheng-2024.json").read_text())


def _design(data: dict[str, Any]) -> Any:
    return design_from_data(copy.deepcopy(data))


# ----------------------------------------------------------------------------- the reference
# A second implementation, written from the paper: u_i = −Σ_l b_il [F(ŷ_l)/c_y + φ F(ẑ_l)/c_z],
# F(s) = 2/(1 − s²) · ln((1 + s)/(1 − s)), c = ρ under the chain rule, in mpmath at 50 digits.

def _rho(spec: dict[str, Any], t: Any) -> Any:
    if "expr" in spec:
        assert spec["expr"] == "(5 - 0.1)*exp(-0.8*t) + 0.1"
        return (5 - mpmath.mpf("0.1")) * mpmath.exp(-mpmath.mpf("0.8") * t) + mpmath.mpf("0.1")
    r0, ri, g = (mpmath.mpf(str(spec[k])) for k in ("rho0", "rho_inf", "rate"))
    return (r0 - ri) * mpmath.exp(-g * t) + ri


def _force(s: Any) -> Any:
    return 2 / (1 - s**2) * mpmath.log((1 + s) / (1 - s))


# the other transformations' F = J ε, J = dε/ds derived by hand: rational ε = s/(1 − s²),
# J = (1 + s²)/(1 − s²)²; tan ε = tan(πs/2), J = (π/2)/cos²(πs/2)
REFERENCE_FORCES: dict[str, Any] = {
    "log": _force,
    "rational": lambda s: (1 + s**2) / (1 - s**2) ** 2 * (s / (1 - s**2)),
    "tan": lambda s: mpmath.pi / 2 / mpmath.cos(mpmath.pi * s / 2) ** 2 * mpmath.tan(mpmath.pi * s / 2),
}
REFERENCE_EXPRESSIONS = {"s/(1 - s**2)": "rational", "tan(pi*s/2)": "tan"}


def _reference_force(spec: Any) -> Any:
    """The reference F of a design's ``transformation.y`` / ``.z`` (a name or ``{"expr": ...}``)."""
    name = REFERENCE_EXPRESSIONS[spec["expr"]] if isinstance(spec, dict) else spec
    return REFERENCE_FORCES[name]


class Reference:
    """The closed loop of ``data`` at 50 digits, integrated by mpmath's Taylor method segment by segment."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data
        self.n, self.d = data["agents"], data.get("dimension", 1)
        self.phi = mpmath.mpf(str(data["gains"]["phi"]))
        self.chain = data.get("jacobian") == "chain-rule"
        self.dwell = mpmath.mpf(str(data["switching"]["dwell_time"]))
        self.sequence = data["switching"]["sequence"]
        eps = data.get("transformation", {})
        self.force_y, self.force_z = (_reference_force(eps.get(w, "log")) for w in ("y", "z"))

    def edge_spec(self, edge: list[int], which: str) -> dict[str, Any]:
        over = self.data["performance"].get("edges", {})
        for key, value in over.items():
            a, b = (int(p) for p in key.split("-"))
            if {a, b} == set(edge) and which in value:
                return value[which]  # type: ignore[no-any-return]
        return self.data["performance"][which]  # type: ignore[no-any-return]

    def graph(self, t: Any) -> str:
        return self.sequence[int(mpmath.floor(t / self.dwell)) % len(self.sequence)]  # type: ignore[no-any-return]

    def rhs(self, graph: str, t: Any, state: list[Any]) -> list[Any]:
        nd = self.n * self.d
        return list(state[nd:]) + self.control(graph, t, state)

    def control(self, graph: str, t: Any, state: list[Any]) -> list[Any]:
        """``u`` of every agent and coordinate."""
        n, d = self.n, self.d
        nd = n * d
        acc = [mpmath.mpf(0)] * nd
        for i, j in self.data["graphs"][graph]:
            ry, rz = _rho(self.edge_spec([i, j], "y"), t), _rho(self.edge_spec([i, j], "z"), t)
            for k in range(d):
                p, q = (i - 1) * d + k, (j - 1) * d + k
                fy = self.force_y((state[p] - state[q]) / ry)
                fz = self.force_z((state[nd + p] - state[nd + q]) / rz)
                f = (fy / ry + self.phi * fz / rz) if self.chain else (fy + self.phi * fz)
                acc[p] -= f
                acc[q] += f
        return acc

    def solve(self, x0: list[Fraction], times: list[Fraction]) -> dict[Fraction, list[Any]]:
        """The state at each of ``times`` (sorted), at 50 digits."""
        mpmath.mp.dps = 50
        out: dict[Fraction, list[Any]] = {}
        state = [mpmath.mpf(q.numerator) / q.denominator for q in x0]
        start = Fraction(0)
        dwell = Fraction(str(self.data["switching"]["dwell_time"]))
        pending = list(times)
        while pending:
            end = start + dwell
            graph = self.graph(mpmath.mpf(start.numerator) / start.denominator + self.dwell / 2)
            t0 = mpmath.mpf(start.numerator) / start.denominator
            sol = mpmath.odefun(lambda t, y, g=graph: self.rhs(g, t, y), t0, state, tol=mpmath.mpf(10) ** -25)
            while pending and pending[0] <= end:
                t = pending.pop(0)
                out[t] = list(sol(mpmath.mpf(t.numerator) / t.denominator))
            if not pending:
                break  # the rest of the segment is not needed (its tail costs as much as the rest)
            state = list(sol(mpmath.mpf(end.numerator) / end.denominator))
            start = end
        return out


def _start(data: dict[str, Any]) -> list[Fraction]:
    d = data.get("dimension", 1)
    xs, vs = data["initial_state"]["x"], data["initial_state"]["v"]

    def flat(rows: list[Any]) -> list[Fraction]:
        return [Fraction(str(v)) for row in rows for v in (row if d > 1 else [row])]

    return flat(xs) + flat(vs)


def _pm(x: arb) -> arb:
    """The ball [−x, x]."""
    return (-x).union(x)


def _contains(ball: arb, value: Any) -> bool:
    """Whether ``ball`` contains the 50-digit ``value`` (converted at 300 bits: a 53-bit conversion
    would be a ball one ulp wide, not the value)."""
    old = ctx.prec
    ctx.prec = 300
    try:
        return bool(ball.contains(arb(mpmath.nstr(value, 60))))
    finally:
        ctx.prec = old


def _run_with_steps(data: dict[str, Any], horizon: Fraction, radius: Fraction = Fraction(0)) -> tuple[Any, list[Any]]:
    system = ProofSystem(_design(data))
    x0 = _start(data)
    steps: list[Any] = []
    outcome = prove_piece(system, [q - radius for q in x0], [q + radius for q in x0], horizon, time.time() + 300,
                          observer=lambda t, g, r: steps.append((t, g, r)))
    return outcome, steps


def _sample_times(steps: list[Any], per_step: int) -> list[tuple[Fraction, Any, Any, Fraction]]:
    """(t, step, graph, τ) at ``per_step`` points inside every step (exact rationals)."""
    out = []
    for t0, g, r in steps:
        for k in range(1, per_step + 1):
            tau = r.h * k / (per_step + 1)
            out.append((t0 + tau, r, g, tau))
    return out


def _check_reference(data: dict[str, Any], horizon: Fraction, per_step: int = 3) -> tuple[Any, int]:
    outcome, steps = _run_with_steps(data, horizon)
    assert outcome.status == "proven", outcome.reason
    samples = _sample_times(steps, per_step)
    ends = [t0 + r.h for t0, _, r in steps]
    ref = Reference(data)
    truth = ref.solve(_start(data), sorted(set(ends) | {s[0] for s in samples}))
    checked = 0
    # the set at every step's end contains the true state
    for (_, _, r), t_end in zip(steps, ends, strict=True):
        for ball, value in zip(r.state.states(), truth[t_end], strict=True):
            assert _contains(ball, value), (float(t_end), ball.mid().str(30, radius=False), ball.rad(), value)
        checked += 1
    # the active edges' normalized errors inside each step lie in the polynomial enclosures
    d = ref.d
    for t, r, g, tau in samples:
        state = truth[t]
        tm = mpmath.mpf(t.numerator) / t.denominator
        tau_ball = arb(tau.numerator) / tau.denominator
        for e in r.entries:
            i, j = g.written[e.edge]
            spec = ref.edge_spec([i, j], e.which)
            # the enclosures are of the simulator's union orientation: tail − head
            tail, head = g.loop_arb.tail[e.edge], g.loop_arb.head[e.edge]
            off = 0 if e.which == "y" else ref.n * d
            p, q = off + tail * d + e.coordinate, off + head * d + e.coordinate
            value = (state[p] - state[q]) / _rho(spec, tm)
            acc = e.coefficients[-1]
            for c in reversed(e.coefficients[:-1]):
                acc = acc * tau_ball + c
            assert _contains(acc + _pm(e.spread), value), (float(t), e.which, acc, value)
            checked += 1
    return outcome, checked


# ----------------------------------------------------------------------------- soundness


@pytest.mark.slow
def test_true_solution_lies_in_every_enclosure_compatible_example() -> None:
    # two switches (0.1, 0.2), an exponential y funnel and an expression z funnel
    outcome, checked = _check_reference(COMPATIBLE, Fraction(3, 20), per_step=8)  # one switch, at 0.1
    assert checked >= 150
    assert outcome.width < 1e-10


def test_true_solution_lies_in_every_enclosure_chain_rule() -> None:
    data = copy.deepcopy(COMPATIBLE)
    data["jacobian"] = "chain-rule"
    outcome, checked = _check_reference(data, Fraction(1, 10), per_step=16)
    assert checked >= 100


DIM2: dict[str, Any] = {
    "schema_version": 1, "name": "dim2", "agents": 3, "dimension": 2,
    "graphs": {"A": [[1, 2]], "B": [[2, 3], [1, 3]]},
    "switching": {"sequence": ["A", "B"], "dwell_time": 0.1, "repeat": True},
    "performance": {
        "y": {"family": "exponential", "rho0": 3, "rho_inf": "1/5", "rate": 1},
        "z": {"family": "exponential", "rho0": 4, "rho_inf": "1/2", "rate": "1/2"},
        "edges": {"2-3": {"y": {"family": "exponential", "rho0": 4, "rho_inf": "3/10", "rate": 2}}},
    },
    "jacobian": "paper",
    "gains": {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1,
              "phi": 1},
    "initial_state": {"x": [[0.5, -0.25], [0, 0.5], [-0.5, 1]], "v": [[0.25, 0], [-0.5, 0.25], [0, -0.75]]},
}


@pytest.mark.slow
def test_true_solution_lies_in_every_enclosure_dimension_two_per_edge_funnels() -> None:
    outcome, checked = _check_reference(DIM2, Fraction(3, 25), per_step=6)  # one switch, at 0.1
    assert checked >= 100
    assert outcome.margins["y"] is not None and 0 < outcome.margins["y"] < 1


# ----------------------------------------------------------------------------- every transformation ε

THREE: dict[str, Any] = {
    "schema_version": 1, "name": "three", "agents": 3, "dimension": 1,
    "graphs": {"A": [[1, 2], [2, 3]], "B": [[1, 3]]},
    "switching": {"sequence": ["A", "B"], "dwell_time": 0.1, "repeat": True},
    "performance": {
        "y": {"family": "exponential", "rho0": 3, "rho_inf": "1/5", "rate": 1},
        "z": {"family": "exponential", "rho0": 4, "rho_inf": "1/2", "rate": "1/2"},
    },
    "jacobian": "paper",
    "gains": {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1,
              "phi": 1},
    "initial_state": {"x": [1, 0, -1], "v": [0.5, -1, 1]},
}


def _with_eps(data: dict[str, Any], y: Any, z: Any = None) -> dict[str, Any]:
    out = copy.deepcopy(data)
    out["transformation"] = {"y": y, "z": y if z is None else z}
    return out


@pytest.mark.slow
@pytest.mark.parametrize("eps", [("rational", None), ("tan", None), ({"expr": "s/(1 - s**2)"}, None),
                                 ({"expr": "tan(pi*s/2)"}, "rational")])
def test_true_solution_lies_in_every_enclosure_for_other_transformations(eps: tuple[Any, Any]) -> None:
    # a switch at 0.1; the reference's F = J ε is hand-derived per transformation (REFERENCE_FORCES)
    outcome, checked = _check_reference(_with_eps(THREE, *eps), Fraction(3, 25), per_step=2)
    assert checked >= 60
    assert outcome.margins["y"] is not None and 0 < outcome.margins["y"] < 1


@pytest.mark.slow
def test_true_peak_control_lies_below_the_certified_bound() -> None:
    data = _with_eps(THREE, "rational", "log")
    outcome, steps = _run_with_steps(data, Fraction(3, 25))
    assert outcome.status == "proven" and outcome.control is not None
    ref = Reference(data)
    times = sorted({t for t, _, _, _ in _sample_times(steps, 2)} | {t0 for t0, _, _ in steps})
    truth = ref.solve(_start(data), times)
    peak = max(abs(u) for t in times
               for u in ref.control(ref.graph(mpmath.mpf(t.numerator) / t.denominator), mpmath.mpf(t.numerator)
                                    / t.denominator, truth[t]))
    bound = outcome.control["peak_upper"]
    assert peak <= bound < 1.2 * peak, (peak, bound)


def test_an_expression_equal_to_rational_gives_the_same_enclosures() -> None:
    named = ProofSystem(_design(_with_eps(THREE, "rational")))
    written = ProofSystem(_design(_with_eps(THREE, {"expr": "s/(1 - s**2)"})))
    # the closed loop in series arithmetic (its Taylor coefficients) and in balls, on the same arguments
    gn, gw = named.graph_at(Fraction(0)), written.graph_at(Fraction(0))
    values = (0.5, -0.25, 0.75, 0.5, -0.25, 0.25)  # |ŷ|, |ẑ| < 1 on both edges of graph A
    state = [arb_series([arb(v, 1e-9), arb(v) / 3, arb(1) / 7], prec=EXACT) for v in values]
    rho = [arb_series([arb(2), arb(-1), arb(1) / 2], prec=EXACT)] * len(gn.index)
    with series_length(3):
        fn, fw = (g.loop_series.loop.vector_field(SERIES, state, rho, rho) for g in (gn, gw))
        jn, jw = (g.loop_series.loop.jacobian(SERIES, state, rho, rho) for g in (gn, gw))
    for a, b in [*zip(fn, fw, strict=True), *zip((x for r in jn for x in r), (x for r in jw for x in r),
                                                  strict=True)]:
        for p, q in zip(a.coeffs(), b.coeffs(), strict=True):
            assert p.overlaps(q) and float(abs(p - q).upper()) < 1e-6 * (1 + float(abs(p).upper()))
    # the whole proof: the same outcome, margins and final set (within the balls' rounding)
    horizon = Fraction(3, 20)
    x0 = _start(THREE)
    a = prove_piece(named, x0, x0, horizon, time.time() + 120)
    b = prove_piece(written, x0, x0, horizon, time.time() + 120)
    assert a.status == b.status == "proven"
    for w in ("y", "z"):
        assert a.margins[w] is not None and b.margins[w] is not None
        assert abs(a.margins[w] - b.margins[w]) < 1e-9


def test_series_function_matches_mpmath_taylor_coefficients() -> None:
    import sympy

    from ppc_verify.expressions import S, parse_expression

    text = ("atan(s) + sinh(s)*cosh(s) + tanh(s) + exp(s)*sqrt(2 + s) + log(3 + s) + sin(s)*cos(s) + tan(s)"
            " + (2 + s)**(1/3) + (1 + s**2)**-2 + (2 + s)**s + 1/sqrt(3 - s)")
    expr = parse_expression(text, variable="s")
    f = SeriesFunction(expr, S)
    ref = sympy.lambdify([S], expr, modules="mpmath")
    mpmath.mp.dps = 50
    for x0 in ("0.3", "-0.6"):
        with series_length(6):
            got = list(f(arb_series([arb(x0), 1], prec=EXACT)).coeffs())
        want = mpmath.taylor(ref, mpmath.mpf(x0), 5)
        assert len(got) == 6
        for g, w in zip(got, want, strict=True):
            assert _contains(g, w) and float(g.rad()) < 1e-12, (x0, g, w)
    # outside the domain the coefficients are NaN (never a finite wrong ball): the step then fails
    with series_length(4):
        out = SeriesFunction(parse_expression("log(s)", variable="s"), S)(arb_series([arb(0, 0.1), 1], prec=EXACT))
    assert not any(c.is_finite() for c in out.coeffs())


def test_a_transformation_without_a_series_form_is_refused_before_integrating() -> None:
    # sympy writes sqrt(s**2) as Abs(s): no rigorous Taylor series at 0, so the prover refuses (fails closed)
    data = _with_eps(THREE, "log", {"expr": "s/(1 - s**2) + s*sqrt(s**2)"})
    with pytest.raises(pv.InputError) as err:
        prove(_design(data), horizon="1/10")
    assert "Abs" in str(err.value) and "transformation.z" in str(err.value)


@pytest.mark.parametrize("eps", [pytest.param("rational", marks=pytest.mark.slow), "tan",
                                 pytest.param({"expr": "tan(pi*s/2)"}, marks=pytest.mark.slow)])
def test_known_breach_is_never_proven_for_other_transformations(eps: Any) -> None:
    # the F1 counterexample leaves its funnel whatever ε: ρ_y shrinks faster than ∫ρ_z can follow
    data = _with_eps(_counterexample(), eps)
    result = prove(_design(data), horizon="1/20", budget=120)
    assert result.status == "refuted" and result.breach is not None, result.reason
    sim = pv.simulate(_design(data), horizon=0.05)
    assert not sim.ok and sim.t_event is not None
    lo, hi = result.breach["t"]
    assert lo <= sim.t_event <= hi
    assert result.control is None  # a refuted proof certifies no peak |u| over [0, T]


@pytest.mark.slow
def test_certified_margins_are_below_and_close_to_the_reference_margins() -> None:
    horizon = Fraction(3, 10)
    outcome, steps = _run_with_steps(COMPATIBLE, horizon)
    assert outcome.status == "proven"
    # the true sup of |ẑ| near the certified closest approach, at 50 digits (golden-section search)
    ref = Reference(COMPATIBLE)
    closest = outcome.closest["z"]
    a, b = (Fraction(v) for v in closest["t"])
    lo, hi = max(Fraction(0), a - Fraction(1, 100)), b + Fraction(1, 100)
    grid = sorted({lo + (hi - lo) * k / 20 for k in range(21)} | {a, b, (a + b) / 2, Fraction(1, 5)})
    truth = ref.solve(_start(COMPATIBLE), grid)
    best = Fraction(0)
    graph_edges = COMPATIBLE["graphs"]
    for t in grid:
        tm = mpmath.mpf(t.numerator) / t.denominator
        graph = ref.graph(tm)
        for i, j in graph_edges[graph]:
            value = abs((truth[t][5 + i - 1] - truth[t][5 + j - 1]) / _rho(COMPATIBLE["performance"]["z"], tm))
            best = max(best, Fraction(str(mpmath.nstr(value, 30))))
    reference_margin = 1 - best  # ≥ the true margin (a sampled max is a lower bound of the sup)
    certified = Fraction(outcome.margins["z"])
    assert certified <= reference_margin
    assert reference_margin - certified < Fraction(1, 10**4)  # the grid's resolution, not the prover's


def test_enclosures_contain_the_tools_own_simulation() -> None:
    design = _design(COMPATIBLE)
    sim = pv.simulate(design, horizon=Fraction(1, 2), keep_trajectories=True, rtol=1e-11, atol=1e-13)
    assert sim.status == "ok" and sim.trajectories is not None
    outcome, steps = _run_with_steps(COMPATIBLE, Fraction(1, 2), radius=Fraction(1, 10**5))
    assert outcome.status == "proven"
    tr = sim.trajectories
    checked = 0
    for t, x, v in zip(tr.times, tr.x, tr.v, strict=True):
        for t0, g, r in steps:
            tau = float(t) - float(t0)
            if not 0 < tau < float(r.h):
                continue
            for e in r.entries:
                i, j = g.loop_arb.tail[e.edge] + 1, g.loop_arb.head[e.edge] + 1  # the union orientation
                arr = x if e.which == "y" else v
                funnel = (COMPATIBLE["performance"]["y"] if e.which == "y" else COMPATIBLE["performance"]["z"])
                value = (arr[i - 1, 0] - arr[j - 1, 0]) / float(_rho(funnel, mpmath.mpf(t)))
                tb = arb(tau)
                acc = e.coefficients[-1]
                for c in reversed(e.coefficients[:-1]):
                    acc = acc * tb + c
                box = acc + _pm(e.spread)
                assert box.contains(arb(value)), (t, e.which, box, value)
                checked += 1
    assert checked >= 100


# ----------------------------------------------------------------------------- outcomes


def _counterexample() -> dict[str, Any]:
    # check --counterexample's start for the paper's design: edge [1, 2] at ŷ = 1 − 0.01, ẑ = 0
    data = copy.deepcopy(PAPER)
    data["initial_state"] = {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    return data


def test_known_breach_is_refuted_with_its_time_enclosed() -> None:
    result = prove(_design(_counterexample()), horizon="1/20", budget=120)
    assert result.status == "refuted" and result.refutation == "breach"
    assert result.breach is not None and result.breach["edge"] == [1, 2]
    lo, hi = result.breach["t"]
    assert lo <= 0.0175823 <= hi  # the simulator's breach (|ŷ| ≥ 1 − 1e-6 at t = 0.0175823523)
    assert hi < 0.02626  # tighter than the closed-form bound check reports
    assert result.margins == {"y": None, "z": None}


def test_known_safe_start_is_proven_with_margins() -> None:
    result = prove(_design(COMPATIBLE), horizon="1/2")
    assert result.status == "proven"
    assert result.margins["y"] is not None and result.margins["z"] is not None
    sim = pv.simulate(_design(COMPATIBLE), horizon=0.5)
    # the certified margins are below the simulated ones (a simulation samples the sup from below)
    assert result.margins["y"] <= 1 - sim.max_abs_yhat + 1e-9
    assert result.margins["z"] <= 1 - sim.max_abs_zhat + 1e-9
    assert 1 - sim.max_abs_zhat - result.margins["z"] < 1e-6
    payload = result.to_json()
    assert payload["status"] == "proven" and payload["breach"] is None and len(payload["pieces"]) == 1


def test_assumption3_failing_at_t0_is_refuted_as_assumption3() -> None:
    data = copy.deepcopy(COMPATIBLE)
    data["initial_state"]["x"][0] = 7  # |x1 − x2| = 6 > ρ_y(0) = 5 on edge [1, 2] of G1
    result = prove(_design(data), horizon="1/10")
    assert result.status == "refuted" and result.refutation == "assumption3"
    assert result.breach is not None and result.breach["kind"] == "assumption3" and result.breach["t"] == [0.0, 0.0]


def test_a_box_straddling_the_funnel_is_split_into_pieces() -> None:
    # x1 ∈ [4.9, 5.1] with ρ_y(0) = 5: the upper half starts outside (Assumption 3 fails), the lower
    # part inside; a short horizon keeps the proof cheap
    data = copy.deepcopy(_counterexample())
    lower = {"x": [4.9, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    upper = {"x": [5.1, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    result = prove(_design(data), horizon="1/1000", box={"lower": lower, "upper": upper}, max_pieces=8)
    assert result.status == "refuted"
    shares = result.shares
    assert math.isclose(sum(shares.values()), 1.0)
    # the pieces next to x1 = 5 (|ŷ| = 1 at t = 0) stay undecided: ρ_y(0) is a ball there
    assert shares["refuted"] > 0.25 and shares["proven"] > 0
    for piece in result.pieces:
        if piece.status == "refuted":
            assert piece.lower[0] >= 5  # only starts outside the funnel are refuted
        if piece.status == "proven":
            assert piece.upper[0] < 5
    # the same pieces on a process pool
    pooled = prove(_design(data), horizon="1/1000", box={"lower": lower, "upper": upper}, max_pieces=8, workers=2)
    assert [(p.lower, p.upper, p.status) for p in pooled.pieces] == [
        (p.lower, p.upper, p.status) for p in result.pieces]


def test_radius_box_is_proven_whole() -> None:
    result = prove(_design(COMPATIBLE), horizon="3/10", radius="1/1000")
    assert result.status == "proven", result.reason
    assert len(result.pieces) == 1 and result.initial_set == {"kind": "radius", "radius": "1/1000"}
    point = prove(_design(COMPATIBLE), horizon="3/10")
    assert result.margins["z"] is not None and point.margins["z"] is not None
    assert result.margins["z"] < point.margins["z"]  # a larger set has the smaller certified margin
    assert result.width > 1e-3


def test_budget_gives_undecided_never_a_guess() -> None:
    result = prove(_design(COMPATIBLE), horizon="5", budget=0.5)
    assert result.status == "undecided"
    assert "budget" in result.reason
    assert result.margins == {"y": None, "z": None}


def test_prover_settings_do_not_change_the_outcome() -> None:
    design = _design(COMPATIBLE)
    a = prove(design, horizon="1/4", settings=ProverSettings(order=8, tolerance=1e-11))
    b = prove(design, horizon="1/4", settings=ProverSettings(order=14, tolerance=1e-13))
    assert a.status == b.status == "proven"
    assert a.margins["z"] is not None and b.margins["z"] is not None
    assert abs(a.margins["z"] - b.margins["z"]) < 1e-8


def test_no_initial_state_is_an_input_error() -> None:
    data = copy.deepcopy(COMPATIBLE)
    del data["initial_state"]
    with pytest.raises(pv.InputError):
        prove(_design(data), horizon="1")
    with pytest.raises(pv.InputError):
        prove(_design(COMPATIBLE), radius="1/10", box={"lower": {}, "upper": {}})


def test_html_and_lazy_name() -> None:
    result = pv.prove(_design(COMPATIBLE), horizon="1/10")
    assert isinstance(result, pv.ProofResult)
    html = result._repr_html_()
    assert "proven" in html and "<table>" in html
    assert np.isfinite(result.wall_time)
