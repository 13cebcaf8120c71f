"""White-box: soundness of the prover's new set and of the hull its series start from (docs/proof.md, "One
step", 4), where the end-to-end pins cannot see it: a box of starts carried by the generators
``Q r`` (not by ``C r₀``), so that what ``mid([V])`` leaves out of ``[V] Q r`` is as large as the
nonlinearity over the box, checked at every corner against the 30-digit solution of
tests/test_prove_pins.py; and a set whose only point of the solutions' subspace is far from its
centre, for the hull's widening by ``[0, 1] (I − Π) c``."""

from __future__ import annotations

import itertools
from fractions import Fraction

from flint import arb, arb_mat

from ppc_verify.design import design_from_data
from ppc_verify.proof import ProofSystem, ProverSettings
from ppc_verify.proof._bounds_adapter import fraction_to_arb
from ppc_verify.proof._lohner import Doubleton, center_series, initial_doubleton, step
from tests.test_prove_pins import TWO, _contains, _solution, _start


def _hstack(a: arb_mat, b: arb_mat) -> arb_mat:
    return arb_mat([ra + rb for ra, rb in zip(a.tolist(), b.tolist(), strict=True)])


def _identity(n: int) -> arb_mat:
    return arb_mat([[arb(1) if i == j else arb(0) for j in range(n)] for i in range(n)])


def test_a_box_carried_by_the_generators_stays_enclosed_at_every_corner() -> None:
    # x0 ± 1/100 as {c + [P | I] [r₀; r]}: the box is in Q r, so the new set's box part is
    # mid([V] P) r₀ and the rest, ([V] P − mid([V] P)) r₀ — of the size of the nonlinearity over the
    # box (second order in its radius) — must be enclosed in the fresh coefficients: without it
    # the set is the linearization at mid([V]) and the corners' solutions fall outside it
    system = ProofSystem(design_from_data(TWO))
    g = system.graph_at(Fraction(0))
    radius = Fraction(1, 100)
    x0 = _start()
    lower, upper = [q - radius for q in x0], [q + radius for q in x0]
    box = initial_doubleton(lower, upper, system.into, system.back, system.projector)
    assert box.C is not None and box.r0 is not None
    n = system.size
    r = arb_mat([[v] for v in [box.r0[j, 0] for j in range(box.r0.nrows())] + [box.r[i, 0] for i in range(n)]])
    s = Doubleton(box.c, None, None, _hstack(box.C, _identity(n)), r, box.back, box.project)
    order = ProverSettings().order
    t, h = Fraction(0), Fraction(1, 40)
    ends: list[tuple[Fraction, Doubleton]] = []
    for _ in range(3):
        result = step(system, g, t, h, s, order, center_series(system, g, t, s.c, order))
        s, t = result.state, t + h
        ends.append((t, s))
    corners = [[q + sign * radius for q, sign in zip(x0, signs, strict=True)]
               for signs in itertools.product((1, -1), repeat=4)]
    for corner in corners:
        state = _solution(corner)
        for t_end, s_end in ends:
            values = state(t_end)
            for ball, value in zip(s_end.states(), values, strict=True):
                assert _contains(ball, value), (corner, float(t_end), ball, value)


def test_the_hull_holds_the_centre_and_the_sets_point_of_the_subspace_far_from_it() -> None:
    # c off the subspace L by 1e-6 (a deviation coordinate moved), and one generator q = −(I − Π) c
    # with r ∈ [0, 1]: the set is the segment from c to Π c, whose only point of L is Π c. The
    # hull must hold c (the centre's solution, its Lagrange remainder) and Π c (a solution) and the
    # segment between them (the mean-value form); Π c + Π q [0, 1] alone is Π c, and c + Π q [0, 1]
    # is c: neither holds both (4 agents, so Π and (I − Π) c are exact dyadics)
    agents, dimension = 4, 1
    data = {**TWO, "agents": agents, "graphs": {"A": [[1, 2], [3, 4]]},
            "initial_state": {"x": [0.5, 0, 0.25, -0.75], "v": [0.25, -0.25, 0.5, 0.125]}}
    system = ProofSystem(design_from_data(data))
    x = [Fraction(str(v)) for v in data["initial_state"]["x"] + data["initial_state"]["v"]]
    point = initial_doubleton(x, x, system.into, system.back, system.projector)
    n = system.size
    exact = [sum((q * v for q, v in zip(row, x, strict=True)), Fraction(0)) for row in system.into]
    moved = list(exact)
    moved[dimension + 1] += Fraction(1, 2**20)  # e_1 (position deviations start after the mean)
    c = [arb(float(v)) for v in moved]
    assert [Fraction(float(v)) for v in moved] == moved  # exact floats
    half = (agents + 1) * dimension
    mean_e = sum(moved[dimension:half], Fraction(0)) / agents  # (I − Π) c: the deviations' mean
    off = [Fraction(0)] * n
    for i in range(dimension, half):
        off[i] = mean_e
    on_l = [m - o for m, o in zip(moved, off, strict=True)]  # Π c, exactly
    q = arb_mat([[arb(float(-o))] for o in off])
    r = arb_mat([[arb(0).union(arb(1))]])
    s = Doubleton(c, None, None, q, r, point.back, system.projector)
    hull = s.hull()
    for share in (Fraction(0), Fraction(1, 3), Fraction(1)):
        seg = [cv + share * (lv - cv) for cv, lv in zip(moved, on_l, strict=True)]
        for i, (ball, value) in enumerate(zip(hull, seg, strict=True)):
            assert ball.contains(fraction_to_arb(value)), (
                float(share), i, ball, value)
    # and the hull is tight: no wider than the segment (plus roundings)
    assert max(float(b.rad()) for b in hull) < 2**-20
