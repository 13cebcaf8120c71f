"""The prover's coordinates (docs/proof.md, "Coordinates"): the closed loop in the agents' mean and
deviations from it is the design's closed loop, exactly — laws checked on random rational states.

With ``ξ = P x``: ``ξ̇ = P f(x)`` (the vector field), ``(∂ξ̇/∂ξ) P = P (∂f/∂x)`` (the Jacobian on
the image of ``P``), ``P⁻¹`` maps ξ back to x, every Jacobian entry outside the declared pattern is
exactly zero, and the edges' differences read off ξ are those of x.
"""

from __future__ import annotations

import copy
import json
import random
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from flint import arb

from ppc_verify.closed_loop import ARB
from ppc_verify.design import design_from_data
from ppc_verify.proof import ProofSystem

ROOT = Path(__file__).resolve().parent.parent
COMPATIBLE = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())
PLANAR = json.loads((ROOT / "tests" / "cases" / "pass-dimension-2" / "design.json").read_text())


def _chain(data: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(data)
    out["jacobian"] = "chain-rule"
    out["transformation"] = {"y": "rational", "z": "tan"}
    return out


DESIGNS = {"compatible": COMPATIBLE, "planar": PLANAR, "compatible-chain": _chain(COMPATIBLE)}


def _ball(q: Fraction) -> arb:
    return arb(q.numerator) / q.denominator


def _close(a: arb, b: arb) -> bool:
    return bool(a.overlaps(b)) and float(abs(a - b).upper()) < 1e-9 * (1 + float(abs(b).upper()))


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_the_closed_loop_in_the_provers_coordinates_is_the_designs(name: str) -> None:
    system = ProofSystem(design_from_data(DESIGNS[name]))
    rng = random.Random(7)
    n = 2 * system.agents * system.dimension
    assert system.size == 2 * (system.agents + 1) * system.dimension
    p = system.into
    for g in system.graphs.values():
        loop = g.loop_arb
        rho_y = [_ball(Fraction(rng.randint(20, 60), 10)) for _ in g.index]
        rho_z = [_ball(Fraction(rng.randint(20, 60), 10)) for _ in g.index]
        for _ in range(3):
            x = [Fraction(rng.randint(-9, 9), rng.randint(10, 19)) for _ in range(n)]  # |ŝ| < 1: |x_i − x_j| < 2 ≤ ρ
            xi = [sum((q * v for q, v in zip(row, x, strict=True)), Fraction(0)) for row in p]
            xb, xib = [_ball(v) for v in x], [_ball(v) for v in xi]
            # x = P⁻¹ ξ
            back = system.back
            for i in range(n):
                acc = sum((back[i, j] * xib[j] for j in range(system.size)), arb(0))
                assert _close(acc, xb[i])
            # the edges' differences
            assert all(_close(a, b) for a, b in zip(loop.normalized(xib, rho_y, rho_z)[0],
                                                      loop.loop.normalized(xb, rho_y, rho_z)[0], strict=True))
            # ξ̇ = P f(x)
            f = loop.loop.vector_field(ARB, xb, rho_y, rho_z)
            f_xi = loop.vector_field(ARB, xib, rho_y, rho_z)
            for row, value in zip(p, f_xi, strict=True):
                expected = sum((_ball(q) * fv for q, fv in zip(row, f, strict=True) if q), arb(0))
                assert _close(value, expected), (name, value, expected)
            # (∂ξ̇/∂ξ) P = P (∂f/∂x), and zero outside the pattern
            jac = loop.loop.jacobian(ARB, xb, rho_y, rho_z)
            jac_xi = loop.jacobian(ARB, xib, rho_y, rho_z)
            pattern = loop.pattern()
            for r in range(system.size):
                allowed = set(pattern[r])
                for c in range(system.size):
                    if c not in allowed:
                        assert jac_xi[r][c] == 0, (name, r, c)
                for c in range(n):
                    left = sum((jac_xi[r][k] * _ball(p[k][c]) for k in range(system.size) if p[k][c]), arb(0))
                    right = sum((_ball(p[r][k]) * jac[k][c] for k in range(n) if p[r][k]), arb(0))
                    assert _close(left, right), (name, r, c, left, right)
            # u is the design's
            assert all(_close(a, b) for a, b in zip(loop.control(ARB, xib, rho_y, rho_z),
                                                      loop.loop.control(ARB, xb, rho_y, rho_z), strict=True))


def test_a_wrong_mean_rate_breaks_the_law() -> None:
    # the law's test can fail: ξ̇ with the mean's acceleration set to u_0 instead of 0 differs from P f(x)
    system = ProofSystem(design_from_data(COMPATIBLE))
    g = system.graph_at(Fraction(0))
    n = 2 * system.agents * system.dimension
    x = [Fraction(k - 3, 4) for k in range(n)]
    xb = [_ball(v) for v in x]
    rho = [arb(3)] * len(g.index)
    f = g.loop_arb.loop.vector_field(ARB, xb, rho, rho)
    u0 = f[system.agents * system.dimension]
    mean_row = system.into[(system.agents + 1) * system.dimension]  # v̄'s row of P
    expected = sum((_ball(q) * fv for q, fv in zip(mean_row, f, strict=True) if q), arb(0))
    assert _close(expected, arb(0)) and not _close(u0, arb(0))


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_off_the_image_the_jacobian_is_the_derivative_of_the_vector_field(name: str) -> None:
    # the hull of a set holds states off the image of P (Σ e ≠ 0): there the integrated field is
    # (v̄, w, 0, u(e, w)) and its Jacobian must still be its derivative (central differences)
    system = ProofSystem(design_from_data(DESIGNS[name]))
    rng = random.Random(11)
    g = system.graph_at(Fraction(0))
    loop = g.loop_arb
    rho = [arb(3)] * len(g.index)
    xi = [arb(rng.uniform(-0.3, 0.3)) for _ in range(system.size)]
    jac = loop.jacobian(ARB, xi, rho, rho)
    step = 1e-6
    for c in range(system.size):
        up = [v + (step if k == c else 0) for k, v in enumerate(xi)]
        down = [v - (step if k == c else 0) for k, v in enumerate(xi)]
        f_up, f_down = loop.vector_field(ARB, up, rho, rho), loop.vector_field(ARB, down, rho, rho)
        for r in range(system.size):
            slope = float(((f_up[r] - f_down[r]) / (2 * step)).mid())
            assert abs(slope - float(jac[r][c].mid())) < 1e-5 * (1 + abs(slope)), (name, r, c)
