"""White-box: the prover's set after a step (docs/proof.md, "One step", 4) — the error part ``Q r``
with many generators, its order reduction, the projector onto the solutions' subspace and the
hull the step's series start from. Laws on random data, checked in exact rationals where the
claim is exact: a reduced set contains every point of the original, ``Π`` is the projector onto
the image of ``P``, and the hull contains the set's points of that image and the mean-value
form's segments from the centre to them."""

from __future__ import annotations

import json
import random
from fractions import Fraction
from pathlib import Path

import pytest
from flint import arb, arb_mat

from ppc_verify.bounds import arb_to_fraction
from ppc_verify.design import design_from_data
from ppc_verify.proof import ProofSystem
from ppc_verify.proof._lohner import (
    GENERATORS,
    MAX_GENERATORS,
    POINT_GENERATORS,
    Doubleton,
    generator_limit,
    initial_doubleton,
    reduce_generators,
)
from ppc_verify.proof._system import coordinate_change, physical_projector

ROOT = Path(__file__).resolve().parent.parent
COMPATIBLE = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())


def _in_ball(value: Fraction, ball: arb) -> bool:
    """``value`` inside ``ball``, decided exactly (the ball's ends are dyadic)."""
    lo, hi = ball.lower(), ball.upper()
    return arb_to_fraction(lo) <= value <= arb_to_fraction(hi)


def _random_case(rng: random.Random, n: int, k: int) -> tuple[arb_mat, arb_mat]:
    q = arb_mat(n, k)
    r = arb_mat(k, 1)
    for j in range(k):
        scale = 10.0 ** rng.uniform(-9, -3)
        for i in range(n):
            if rng.random() < 0.7:
                q[i, j] = arb(rng.uniform(-1, 1))
        r[j, 0] = arb(rng.uniform(-0.1, 0.1) * scale, scale).union(arb(0))
    return q, r


@pytest.mark.parametrize("seed", range(6))
def test_a_reduced_error_part_contains_every_point_of_the_original(seed: int) -> None:
    rng = random.Random(seed)
    n, k = 6, 40
    q, r = _random_case(rng, n, k)
    most = 3 * n
    q2, r2 = reduce_generators(q, r, most)
    assert q2.ncols() == most and r2.nrows() == most
    assert all(r2[j, 0].contains(arb(0)) for j in range(most))
    # the kept columns are copied as they are, in their order; the last n are the identity's
    originals = [[q[i, j] for i in range(n)] for j in range(k)]
    kept: list[int] = []
    for j in range(most - n):
        column = [q2[i, j] for i in range(n)]
        kept.append(next(c for c in range(k) if c not in kept and originals[c] == column
                         and r2[j, 0].contains(r[c, 0])))
    for m in range(n):
        assert [q2[i, most - n + m] for i in range(n)] == [arb(1) if i == m else arb(0) for i in range(n)]
    dropped = [j for j in range(k) if j not in kept]
    assert len(dropped) == k - (most - n)
    for _ in range(50):  # a point of the original: the kept coefficients stay, the dropped sum lies in the box
        ends = {j: (arb_to_fraction(r[j, 0].lower()), arb_to_fraction(r[j, 0].upper())) for j in range(k)}
        choice = {j: lo + Fraction(rng.random()) * (hi - lo) for j, (lo, hi) in ends.items()}
        for i in range(n):
            rest = sum((arb_to_fraction(q[i, j]) * choice[j] for j in dropped), Fraction(0))
            assert _in_ball(rest, r2[most - n + i, 0])


def test_the_reduction_keeps_the_columns_that_boxing_would_widen_most() -> None:
    # columns (1,0,0), (1,1,0), (0,1,0), (1,−1,1), (0,0,1); with the coefficients' sizes 1, 1, 1e-6, 1, 1e-3
    # the costs ‖g‖₁ − ‖g‖∞ are 0, 1, 0, 2, 0
    q = arb_mat([[1, 1, 0, 1, 0], [0, 1, 1, -1, 0], [0, 0, 0, 1, 1]])
    r = arb_mat([[arb(0, 1)], [arb(0, 1)], [arb(0, 1e-6)], [arb(0, 1)], [arb(0, 1e-3)]])
    q2, r2 = reduce_generators(q, r, 5)  # 5 columns fit: nothing changes
    assert q2 == q
    q2, r2 = reduce_generators(q, r, 4)  # keeps 4 − 3 = 1 column: the fourth, the costliest to box
    assert [q2[i, 0] for i in range(3)] == [1, -1, 1] and r2[0, 0].contains(arb(0, 1))
    box = [r2[1 + i, 0] for i in range(3)]  # the others summed: (r₁ + r₂, r₂ + r₃, r₅)
    assert box[0].contains(arb(0, 2)) and box[1].contains(arb(0, 1 + 1e-6)) and box[2].contains(arb(0, 1e-3))
    assert float(box[0].rad()) < 2 + 1e-7 and float(box[1].rad()) < 1 + 1e-5 and float(box[2].rad()) < 2e-3  # no more
    q3, _ = reduce_generators(q, r, 5 - 1 + 1)
    assert q3.ncols() == 5


def test_nothing_is_reduced_within_the_limit() -> None:
    q, r = _random_case(random.Random(7), 4, 8)
    q2, r2 = reduce_generators(q, r, 8)
    assert q2 == q and all(r2[j, 0].contains(r[j, 0]) and r2[j, 0].contains(arb(0)) for j in range(8))


def test_the_generator_limit() -> None:
    assert generator_limit(12) == min(GENERATORS * 12, MAX_GENERATORS)
    assert generator_limit(82) == max(2 * 82, min(GENERATORS * 82, MAX_GENERATORS))
    assert generator_limit(12, point=True) == POINT_GENERATORS * 12 < generator_limit(12)
    assert all(generator_limit(n, point) > n for n in range(1, 300) for point in (False, True))


@pytest.mark.parametrize(("agents", "dimension"), [(1, 1), (3, 1), (5, 1), (4, 2), (2, 3)])
def test_the_projector_is_the_orthogonal_projector_onto_the_image_of_p(agents: int, dimension: int) -> None:
    proj = physical_projector(agents, dimension)
    into, _ = coordinate_change(agents, dimension)
    n = len(into)
    exact = [[Fraction(0)] * n for _ in range(n)]
    d, half = dimension, (agents + 1) * dimension
    for start in (0, half):
        for k in range(d):
            exact[start + k][start + k] = Fraction(1)
            for i in range(agents):
                for j in range(agents):
                    exact[start + d + i * d + k][start + d + j * d + k] = (1 if i == j else 0) - Fraction(1, agents)
    for i in range(n):
        for j in range(n):
            assert _in_ball(exact[i][j], proj[i, j])
            assert exact[i][j] == exact[j][i]
            assert sum(exact[i][m] * exact[m][j] for m in range(n)) == exact[i][j]  # Π² = Π
    for col in range(len(into[0])):  # Π P = P: the image of P is fixed
        for i in range(n):
            assert sum(exact[i][m] * into[m][col] for m in range(n)) == into[i][col]
    rank = sum(exact[i][i] for i in range(n))  # the trace of a projector is its rank: 2 N d
    assert rank == 2 * agents * dimension


def test_the_hull_holds_the_sets_points_on_the_image_and_the_segments_from_the_centre() -> None:
    system = ProofSystem(design_from_data(COMPATIBLE))
    rng = random.Random(3)
    x = [Fraction(str(v)) for v in COMPATIBLE["initial_state"]["x"] + COMPATIBLE["initial_state"]["v"]]
    radius = Fraction(1, 1000)
    s = initial_doubleton([v - radius for v in x], [v + radius for v in x], system.into, system.back,
                          system.projector)
    n = system.size
    # a set of the prover's shape, off the image: rotate C, add generators, and push c off by 1e-12
    mix = arb_mat([[arb(rng.uniform(-1, 1) * (0.3 if i != j else 1)) for j in range(n)] for i in range(n)])
    assert s.C is not None and s.r0 is not None
    c_mat = (mix * s.C).mid()
    q = arb_mat([[arb(rng.uniform(-1, 1)) for _ in range(2 * n)] for _ in range(n)])
    r = arb_mat([[arb(0, 1e-6)] for _ in range(2 * n)])
    c = [v + arb(1e-12 * rng.uniform(-1, 1)) for v in s.c]
    c = [arb(float(v.mid())) for v in c]
    t = Doubleton(c, c_mat, s.r0, q, r, s.back, system.projector)
    hull = t.hull()
    proj = system.projector
    for _ in range(40):
        r0 = [arb(rng.uniform(-1, 1) * float(s.r0[j, 0].rad())) for j in range(s.r0.nrows())]
        rr = [arb(rng.uniform(-1e-6, 1e-6)) for _ in range(2 * n)]
        point = [c[i] + sum((c_mat[i, j] * r0[j] for j in range(len(r0))), arb(0))
                 + sum((q[i, j] * rr[j] for j in range(2 * n)), arb(0)) for i in range(n)]
        on_image = [sum((proj[i, m] * point[m] for m in range(n)), arb(0)) for i in range(n)]
        # the solutions are the points of the image; the segment from c to one of them too
        for sv in (0.0, 0.3, 1.0):
            seg = [ci + arb(sv) * (pi - ci) for ci, pi in zip(c, on_image, strict=True)]
            assert all(h.contains(v) for h, v in zip(hull, seg, strict=True))
    # without the projector the hull is the set's own box, which holds every point of the set
    own = Doubleton(c, c_mat, s.r0, q, r, s.back, None).hull()
    assert all(o.contains(ci) for o, ci in zip(own, c, strict=True))


def test_the_offsets_on_the_subspace_hold_every_solution_and_drop_the_components_across_it() -> None:
    # x₀ a point of L (Π x₀ = x₀), the set's centre c off L; with Q = [G | I] and the last
    # coefficients chosen so that c + C r₀ + Q r = x₀ exactly, `on_solutions` must give
    # (Π C) r₀ + (Π Q) r − (I − Π) c ∋ x₀ − c (checked in Fractions); and a generator across L
    # (all position deviations moved together) must vanish from Π Q
    system = ProofSystem(design_from_data(COMPATIBLE))
    rng = random.Random(11)
    n, k = system.size, 4
    exact_proj = [[arb_to_fraction(system.projector[i, j].mid()) for j in range(n)] for i in range(n)]
    into, _ = coordinate_change(COMPATIBLE["agents"], 1)
    for _ in range(20):
        x = [Fraction(rng.randint(-1000, 1000), 256) for _ in range(len(into[0]))]
        x0 = [sum((q * v for q, v in zip(row, x, strict=True)), Fraction(0)) for row in into]  # in L
        c = [Fraction(float(v + Fraction(rng.randint(-1000, 1000), 2**30))) for v in x0]  # off L
        c_cols = [[Fraction(rng.uniform(-1, 1)) for _ in range(n)] for _ in range(n)]
        g_cols = [[Fraction(rng.uniform(-1, 1)) for _ in range(k)] for _ in range(n)]
        g_cols[1] = [Fraction(1)] * k  # e_1 .. e_5 all move with the first generators: across L
        for i in range(2, 6):
            g_cols[i] = [Fraction(1)] * k
        r0 = [Fraction(rng.uniform(-1e-3, 1e-3)) for _ in range(n)]
        rg = [Fraction(rng.uniform(-1e-3, 1e-3)) for _ in range(k)]
        rest = [x0[i] - c[i] - sum((c_cols[i][j] * r0[j] for j in range(n)), Fraction(0))
                - sum((g_cols[i][j] * rg[j] for j in range(k)), Fraction(0)) for i in range(n)]
        q = arb_mat([[arb(float(v)) for v in g_cols[i]] + [arb(1) if i == m else arb(0) for m in range(n)]
                     for i in range(n)])
        boxes = [*rg, *rest]
        r = arb_mat([[arb(float(v), abs(float(v)) * 1e-15 + 1e-300)] for v in boxes])
        assert all(_in_ball(v, r[j, 0]) for j, v in enumerate(boxes))
        c_mat = arb_mat([[arb(float(v)) for v in row] for row in c_cols])
        r0_ball = arb_mat([[arb(float(v))] for v in r0])
        s = Doubleton([arb(float(v)) for v in c], c_mat, r0_ball, q, r, arb_mat(1, n), system.projector)
        c_on, q_on, off = s.on_solutions()
        assert c_on is not None and off is not None
        offsets = (c_on * r0_ball + q_on * r - off).tolist()
        for i in range(n):
            assert _in_ball(x0[i] - c[i], offsets[i][0]), i
            assert _in_ball(sum((exact_proj[i][m] * c[m] for m in range(n)), Fraction(0)) - c[i], -off[i, 0])
        for j in range(k):  # G's columns are 1 on every position deviation plus a part in L
            assert all(abs(q_on[i, j]) < 1e-12 for i in range(1, 6))  # Π removes their common part
    # without the projector: the set's own offsets
    plain = Doubleton(s.c, s.C, s.r0, s.Q, s.r, s.back, None).on_solutions()
    assert plain[0] is s.C and plain[1] is s.Q and plain[2] is None
