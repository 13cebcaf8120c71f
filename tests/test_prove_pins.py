"""Pins of the prover (ppc_verify.proof) on designs small enough to solve independently: the
enclosures of a point and of a box of starts on one edge of two agents against a 30-digit mpmath
solution of the edge's own two-dimensional equation, and Assumption 3 decided at a switching
instant on a start whose trajectory is constant by hand. Fast, for the mutation run
(benchmarks/mutation.py)."""

from __future__ import annotations

import itertools
import time
from fractions import Fraction
from typing import Any

import mpmath
import pytest
from flint import arb, arb_mat, ctx

from ppc_verify.design import design_from_data
from ppc_verify.proof import ProofSystem, ProverSettings, prove, prove_piece

GAINS = {"h1": 10, "h2": 1, "h3": 6, "h4": 1.5, "h5": 1.6, "h6": 1.5, "a2": 0.1, "a3": 0.5, "a4": 0.1, "phi": 1}
RHO_Y = (3, Fraction(1, 5), 1)  # ρ0, ρ∞, rate
RHO_Z = (4, Fraction(1, 2), Fraction(1, 2))


def _exp(spec: tuple[Any, Any, Any]) -> dict[str, Any]:
    return {"family": "exponential", "rho0": str(spec[0]), "rho_inf": str(spec[1]), "rate": str(spec[2])}


def _data(x: list[Any], v: list[Any], graphs: dict[str, Any], sequence: list[str]) -> dict[str, Any]:
    return {
        "schema_version": 1, "name": "pin", "agents": len(x), "dimension": 1, "graphs": graphs,
        "switching": {"sequence": sequence, "dwell_time": 0.1, "repeat": True},
        "performance": {"y": _exp(RHO_Y), "z": _exp(RHO_Z)}, "jacobian": "paper", "gains": dict(GAINS),
        "initial_state": {"x": x, "v": v},
    }


TWO = _data([0.5, 0], [0.25, -0.25], {"A": [[1, 2]]}, ["A"])


# ----------------------------------------------------------------------------- the reference
# One edge of two agents (paper convention): u1 = −f, u2 = +f with f = F(ŷ) + φ F(ẑ),
# F(s) = 2/(1 − s²) ln((1 + s)/(1 − s)), so y = x1 − x2, z = v1 − v2 solve y' = z, z' = −2 f,
# and the means move freely: x1 + x2 = X0 + t (v1 + v2), v1 + v2 constant (φ = 1).

def _rho(spec: tuple[Any, Any, Any], t: Any) -> Any:
    r0, ri, g = (mpmath.mpf(Fraction(q).numerator) / Fraction(q).denominator for q in spec)
    return (r0 - ri) * mpmath.exp(-g * t) + ri


def _force(s: Any) -> Any:
    return 2 / (1 - s**2) * mpmath.log((1 + s) / (1 - s))


def _solution(x0: list[Fraction]) -> Any:
    """``t ↦ (x1, x2, v1, v2)`` at 30 digits from the exact start ``x0``."""
    mpmath.mp.dps = 30
    x1, x2, v1, v2 = (mpmath.mpf(q.numerator) / q.denominator for q in x0)

    def rhs(t: Any, w: list[Any]) -> list[Any]:
        f = _force(w[0] / _rho(RHO_Y, t)) + _force(w[1] / _rho(RHO_Z, t))
        return [w[1], -2 * f]

    sol = mpmath.odefun(rhs, 0, [x1 - x2, v1 - v2], tol=mpmath.mpf(10) ** -22)

    def state(t: Fraction) -> list[Any]:
        tm = mpmath.mpf(t.numerator) / t.denominator
        y, z = sol(tm)
        mean_x, mean_v = (x1 + x2 + tm * (v1 + v2)) / 2, (v1 + v2) / 2
        return [mean_x + y / 2, mean_x - y / 2, mean_v + z / 2, mean_v - z / 2]

    return state


def _contains(ball: arb, value: Any) -> bool:
    """Whether ``ball`` contains the 30-digit ``value`` (converted at 300 bits)."""
    old = ctx.prec
    ctx.prec = 300
    try:
        return bool(ball.contains(arb(mpmath.nstr(value, 40))))
    finally:
        ctx.prec = old


def _start() -> list[Fraction]:
    return [Fraction(1, 2), Fraction(0), Fraction(1, 4), Fraction(-1, 4)]


def _steps(lower: list[Fraction], upper: list[Fraction], horizon: Fraction,
           settings: ProverSettings | None = None) -> tuple[Any, list[Any]]:
    system = ProofSystem(design_from_data(TWO))
    steps: list[Any] = []
    outcome = prove_piece(system, lower, upper, horizon, time.time() + 120, settings or ProverSettings(),
                          observer=lambda t, g, r: steps.append((t, g, r)))
    return outcome, steps


def _in_doubleton_coordinates(s: Any, values: list[Any]) -> None:
    """A point ``ξ = P x = c + C r₀ + Q r`` of the set (``P``, the prover's coordinates: the mean
    and the deviations from it, so ``C`` is a tall matrix) has ``L (ξ − c) = L C r₀ + L Q r`` for a left
    inverse ``L = (CᵀC)⁻¹Cᵀ`` of ``C`` (balls), so ``L (ξ − c)`` lies in
    ``(L C) [r₀] + (L Q) [r]`` (interval arithmetic, ``L C ≈ I``): a sign error in ``V`` maps a corner there to
    ``≈ (I + 2hA) r₀``, outside, while the interval hull (symmetric in r₀) cannot see it."""
    old = ctx.prec
    ctx.prec = 300
    try:
        c_t = s.C.transpose()
        c_inv = (c_t * s.C).inv() * c_t
        into = ProofSystem(design_from_data(TWO)).into
        xi = [mpmath.fsum(mpmath.mpf(q.numerator) / q.denominator * v for q, v in zip(row, values, strict=True))
              for row in into]
        offset = arb_mat([[arb(mpmath.nstr(v, 40)) - c] for v, c in zip(xi, s.c, strict=True)])
        lhs = c_inv * offset
        rhs = (c_inv * s.C) * s.r0 + (c_inv * s.Q) * s.r
        for i in range(lhs.nrows()):
            assert rhs[i, 0].contains(lhs[i, 0]), (i, lhs[i, 0], rhs[i, 0])
    finally:
        ctx.prec = old


def _check_entries(steps: list[Any], state: Any, times: int = 3) -> int:
    """Every active edge's ``ŝ`` of the solution ``state`` inside ``q(τ) ± spread`` inside each step."""
    checked = 0
    for t0, g, r in steps:
        for k in range(1, times + 1):
            tau = r.h * k / (times + 1)
            t = t0 + tau
            values = state(t)
            tm = mpmath.mpf(t.numerator) / t.denominator
            for e in r.entries:
                tail, head = g.loop_arb.tail[e.edge], g.loop_arb.head[e.edge]
                off, spec = (0, RHO_Y) if e.which == "y" else (2, RHO_Z)
                value = (values[off + tail] - values[off + head]) / _rho(spec, tm)
                acc = e.coefficients[-1]
                tau_ball = arb(tau.numerator) / tau.denominator
                for c in reversed(e.coefficients[:-1]):
                    acc = acc * tau_ball + c
                assert _contains(acc + (-e.spread).union(e.spread), value), (float(t), e.which, acc, value)
                checked += 1
    return checked


@pytest.mark.parametrize("settings", [ProverSettings(), ProverSettings(order=4, tolerance=1e-8)])
def test_point_enclosures_contain_the_independent_solution(settings: ProverSettings) -> None:
    # a low order with a loose tolerance makes the truncation (the order-p term, the Lagrange
    # remainder) far larger than the balls' rounding: dropping either leaves the solution outside
    horizon = Fraction(3, 20)
    x0 = _start()
    outcome, steps = _steps(x0, x0, horizon, settings)
    assert outcome.status == "proven", outcome.reason
    state = _solution(x0)
    for t0, _, r in steps:
        for ball, value in zip(r.state.states(), state(t0 + r.h), strict=True):
            assert _contains(ball, value), (float(t0 + r.h), ball, value)
    assert _check_entries(steps, state) >= 6 * len(steps)
    # the enclosure is tight: a point start keeps a set far below the box test's radius
    assert outcome.width < 1e-6


def test_box_enclosures_contain_the_solutions_from_its_corners() -> None:
    # every corner of the box x0 ± 1/1000 is a start of the set: its solution lies in the set at
    # every step's end (the mean-value form and the variational equation carry the box)
    horizon = Fraction(3, 20)
    r = Fraction(1, 1000)
    x0 = _start()
    outcome, steps = _steps([q - r for q in x0], [q + r for q in x0], horizon)
    assert outcome.status == "proven", outcome.reason
    corners = [[q + s * r for q, s in zip(x0, signs, strict=True)]
               for signs in itertools.product((1, -1), repeat=4) if signs[0] == -signs[1] or signs[2] == -signs[3]]
    for corner in corners[::3]:
        state = _solution(corner)
        for t0, _, res in steps:
            values = state(t0 + res.h)
            for ball, value in zip(res.state.states(), values, strict=True):
                assert _contains(ball, value), (corner, float(t0 + res.h), ball, value)
            _in_doubleton_coordinates(res.state, values)
        _check_entries(steps, state, times=1)
    # the set spreads along y = x1 − x2 through z: at the end it is wider than the start's 2/1000
    assert outcome.width > 2 * float(r)


def test_assumption3_is_decided_at_the_switching_instant() -> None:
    # on [0, 1/10] graph A = {[1, 2]} with x1 = x2 = 0, v = 0: ŷ = ẑ = 0 so F = 0 and agents 1, 2
    # rest at 0; agent 3 has no edge (u3 = 0) and rests at 10. At the switch t = 1/10 graph B's edge
    # [1, 3] has |y| = 10 > 3 ≥ ρ_y(1/10): Assumption 3 fails there for every state, not at t = 0
    data = _data([0, 0, 10], [0, 0, 0], {"A": [[1, 2]], "B": [[1, 3]]}, ["A", "B"])
    result = prove(design_from_data(data), horizon="3/20")
    assert result.status == "refuted" and result.refutation == "assumption3", result.reason
    assert result.breach is not None and result.breach["kind"] == "assumption3"
    assert result.breach["t"] == [0.1, 0.1] and sorted(result.breach["edge"]) == [1, 3]
    # |ŷ| = 10/ρ_y(1/10) with ρ_y(1/10) = (3 − 1/5) e^{−1/10} + 1/5 ≈ 2.7335
    expected = 10 / float(_rho(RHO_Y, mpmath.mpf(1) / 10))
    assert result.breach["abs_lower"] <= expected <= result.breach["abs_upper"]
    assert result.breach["abs_upper"] - result.breach["abs_lower"] < 1e-9


def test_breach_threshold_is_the_simulators() -> None:
    # docs/proof.md: a breach is |ŝ| crossing the simulator's threshold 1 − 10⁻⁶ (its breach_margin)
    import inspect

    import ppc_verify as pv
    from ppc_verify.proof import BREACH_THRESHOLD

    margin = inspect.signature(pv.simulate).parameters["breach_margin"].default
    assert BREACH_THRESHOLD == 1 - Fraction(str(margin)) == 1 - Fraction(1, 10**6)


def test_a_start_past_the_breach_threshold_is_refuted_at_a_time_not_below_zero() -> None:
    """ŷ(0) = 1 − 5·10⁻⁷ (inside the funnel, past the threshold 1 − 10⁻⁶): refuted at once, and the
    breach time's enclosure lies in [0, T] (was [−5e−324, …])."""
    y0 = Fraction(3) * (1 - Fraction(1, 2 * 10**6))  # ρ_y(0) = 3
    data = _data([y0, 0], [0, 0], {"A": [[1, 2]]}, ["A"])
    result = prove(design_from_data(data), horizon=Fraction(1, 100), budget=60)
    assert result.status == "refuted" and result.breach is not None
    lo, hi = result.breach["t"]
    assert 0.0 <= lo <= hi <= 0.01
