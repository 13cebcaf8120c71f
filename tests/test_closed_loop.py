"""The one definition of protocol (u1): hand-derived values, 50-digit references, and the law that
an arb enclosure contains the float evaluation (ppc_verify.closed_loop)."""

from __future__ import annotations

import math
import random

import mpmath
import pytest
from flint import arb

from ppc_verify.closed_loop import ARB, FLOAT, LOG, ClosedLoop, edge_force, edge_force_slope


def _mp_force(s: mpmath.mpf) -> mpmath.mpf:
    return 2 / (1 - s**2) * mpmath.log((1 + s) / (1 - s))


@pytest.mark.parametrize("s", ["0", "0.5", "-0.5", "0.999", "-0.25", "1e-9"])
def test_force_is_j_times_epsilon_at_50_digits(s: str) -> None:
    mpmath.mp.dps = 50
    exact = _mp_force(mpmath.mpf(s))
    assert LOG.force(FLOAT, float(s)) == pytest.approx(float(exact), rel=1e-14, abs=1e-300)
    ball = LOG.force(ARB, arb(s))
    assert ball.contains(arb(mpmath.nstr(exact, 45)))


def test_hand_values() -> None:
    # F(1/2) = J(1/2) ε(1/2) = (2 / (3/4)) ln 3 = 8/3 ln 3
    assert LOG.force(FLOAT, 0.5) == pytest.approx(8 / 3 * math.log(3), rel=1e-15)
    assert LOG.epsilon(FLOAT, 0.5) == pytest.approx(math.log(3), rel=1e-15)
    assert LOG.jacobian(FLOAT, 0.5) == pytest.approx(8 / 3, rel=1e-15)
    # F'(0) = 4, and F is odd
    assert LOG.force_slope(FLOAT, 0.0) == 4.0
    assert LOG.force(FLOAT, -0.3) == -LOG.force(FLOAT, 0.3)


def test_slope_is_the_derivative_of_the_force() -> None:
    mpmath.mp.dps = 50
    for s in ("0.1", "-0.7", "0.95"):
        numeric = mpmath.diff(_mp_force, mpmath.mpf(s))
        assert LOG.force_slope(FLOAT, float(s)) == pytest.approx(float(numeric), rel=1e-12)


def test_force_outside_the_region_is_not_a_number_in_arb() -> None:
    assert not LOG.force(ARB, arb(1)).is_finite()
    assert not LOG.force(ARB, arb("0.5 +/- 0.6")).is_finite()


def test_chain_rule_divides_by_rho() -> None:
    paper = edge_force(FLOAT, 0.2, -0.1, 2.0, 4.0, 3.0, False)
    chain = edge_force(FLOAT, 0.2, -0.1, 2.0, 4.0, 3.0, True)
    assert paper == pytest.approx(LOG.force(FLOAT, 0.2) + 3 * LOG.force(FLOAT, -0.1))
    assert chain == pytest.approx(LOG.force(FLOAT, 0.2) / 2 + 3 * LOG.force(FLOAT, -0.1) / 4)
    wy, wz = edge_force_slope(FLOAT, 0.2, -0.1, 2.0, 4.0, 3.0, True)
    assert wy == pytest.approx(LOG.force_slope(FLOAT, 0.2) / 4)
    assert wz == pytest.approx(3 * LOG.force_slope(FLOAT, -0.1) / 16)


def test_two_agents_by_hand() -> None:
    # one edge (1, 2): the tail loses f, the head gains it; velocities are the positions' rates
    loop = ClosedLoop(agents=2, dimension=1, tail=[0], head=[1], phi=2.0)
    x1, x2, v1, v2 = 0.3, -0.1, 0.2, 0.0
    f = LOG.force(FLOAT, (x1 - x2) / 1.0) + 2.0 * LOG.force(FLOAT, (v1 - v2) / 2.0)
    assert loop.vector_field(FLOAT, [x1, x2, v1, v2], [1.0], [2.0]) == [v1, v2, -f, f]


def test_momentum_is_conserved_and_the_jacobian_is_the_derivative() -> None:
    rng = random.Random(7)
    loop = ClosedLoop(agents=4, dimension=2, tail=[0, 1, 2, 0], head=[1, 2, 3, 2], phi=1.5, chain=True)
    for _ in range(20):
        state = [rng.uniform(-0.2, 0.2) for _ in range(16)]
        ry = [rng.uniform(0.8, 2.0) for _ in range(4)]
        rz = [rng.uniform(0.8, 2.0) for _ in range(4)]
        out = loop.vector_field(FLOAT, state, ry, rz)
        for k in range(2):  # Σ_i u_i = 0 per coordinate
            assert abs(sum(out[8 + 2 * i + k] for i in range(4))) < 1e-12
        jac = loop.jacobian(FLOAT, state, ry, rz)
        h = 1e-6
        for col in range(16):
            up = list(state)
            dn = list(state)
            up[col] += h
            dn[col] -= h
            fu, fd = loop.vector_field(FLOAT, up, ry, rz), loop.vector_field(FLOAT, dn, ry, rz)
            for row in range(16):
                assert jac[row][col] == pytest.approx((fu[row] - fd[row]) / (2 * h), rel=1e-6, abs=1e-7)


def test_arb_encloses_the_float_evaluation() -> None:
    rng = random.Random(3)
    loop = ClosedLoop(agents=3, dimension=1, tail=[0, 1], head=[1, 2], phi=2.0)
    for _ in range(50):
        state = [rng.uniform(-0.4, 0.4) for _ in range(6)]
        floats = loop.vector_field(FLOAT, state, [1.0, 1.0], [1.0, 1.0])
        balls = loop.vector_field(ARB, [arb(s) for s in state], [arb(1)] * 2, [arb(1)] * 2)
        for value, ball in zip(floats, balls, strict=True):
            assert (ball - arb(value)).abs_upper() < 1e-13
