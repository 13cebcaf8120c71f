"""``prove`` on a box too wide to be proven as one piece: halving it proves it, and the pieces
cover the box exactly (checked in Fractions, not from the tool's own bookkeeping)."""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from itertools import combinations
from pathlib import Path
from typing import Any

from ppc_verify.design import design_from_data
from ppc_verify.proof import prove

ROOT = Path(__file__).resolve().parents[1]
COMPATIBLE = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())


def _path3() -> Any:
    """Three agents on a path 1 – 2 – 3 (one graph), the compatible example's gains and funnels."""
    data = copy.deepcopy(COMPATIBLE)
    data.update(name="path-3", agents=3, graphs={"P": [[1, 2], [2, 3]]},
                switching={"sequence": ["P"], "dwell_time": 1, "repeat": False},
                initial_state={"x": [0.2, 0, -0.1], "v": [0.1, 0, 0.05]})
    data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
    return design_from_data(data)


# agent 1's position and velocity ± 4/5, the others fixed: |ŷ|, |ẑ| of edge [1, 2] up to ≈ 0.2 at t = 0
BOX = {"lower": {"x": ["-3/5", 0, "-1/10"], "v": ["-7/10", 0, "1/20"]},
       "upper": {"x": [1, 0, "-1/10"], "v": ["9/10", 0, "1/20"]}}
LOWER = [Fraction(-3, 5), Fraction(0), Fraction(-1, 10), Fraction(-7, 10), Fraction(0), Fraction(1, 20)]
UPPER = [Fraction(1), Fraction(0), Fraction(-1, 10), Fraction(9, 10), Fraction(0), Fraction(1, 20)]


def _volume(lower: list[Fraction], upper: list[Fraction]) -> Fraction:
    """The volume over the coordinates of positive width in the whole box."""
    out = Fraction(1)
    for lo, hi, a, b in zip(lower, upper, LOWER, UPPER, strict=True):
        if b > a:
            out *= hi - lo
    return out


def test_a_box_undecided_whole_is_proven_after_splitting_and_the_pieces_tile_it() -> None:
    design = _path3()
    whole = prove(design, horizon="3/40", box=BOX, max_pieces=1, budget=120)
    assert whole.status == "undecided" and len(whole.pieces) == 1
    assert whole.pieces[0].t_reached < 3 / 40  # not the budget: the enclosure could not be continued
    assert (whole.pieces[0].where or {}).get("why") != "budget"

    split = prove(design, horizon="3/40", box=BOX, max_pieces=8, budget=240)
    assert split.status == "proven" and 1 < len(split.pieces) <= 8
    assert all(p.status == "proven" for p in split.pieces)
    assert split.margins["y"] is not None and split.margins["y"] > 0
    # the pieces tile the box: each inside it, zero-width coordinates kept, interiors pairwise
    # disjoint, and their volumes add up to the box's (exactly, in Fractions)
    for p in split.pieces:
        for lo, hi, a, b in zip(p.lower, p.upper, LOWER, UPPER, strict=True):
            assert a <= lo <= hi <= b
            assert (lo == a and hi == b) if a == b else lo < hi
    for p, q in combinations(split.pieces, 2):
        assert any(min(ph, qh) <= max(pl, ql) for pl, ph, ql, qh in zip(p.lower, p.upper, q.lower, q.upper,
                                                                      strict=True) if ph > pl)
    assert sum(_volume(p.lower, p.upper) for p in split.pieces) == _volume(LOWER, UPPER)
    # each piece is a box of halvings: its share is its volume's fraction of the box's
    for p in split.pieces:
        assert Fraction(p.share) == _volume(p.lower, p.upper) / _volume(LOWER, UPPER)
    assert sum(p.share for p in split.pieces) == 1


def test_a_box_whose_series_divide_by_zero_is_undecided_not_an_error() -> None:
    # ± 2/5 in every coordinate: the Picard series of the a priori candidate box divide by a
    # series whose leading ball contains 0 (1 − ẑ² reaching 0); that is a failed step, and the
    # piece ends undecided with the enclosure's reason (it used to raise ValueError)
    result = prove(_path3(), horizon=1, radius="2/5", max_pieces=1, budget=120)
    assert result.status == "undecided" and len(result.pieces) == 1
    where = result.pieces[0].where or {}
    assert where.get("why") != "budget" and where.get("t") is not None and where["t"] < 1
