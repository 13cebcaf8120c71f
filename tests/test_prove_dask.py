"""``prove`` on a real Dask cluster (a scheduler and two workers as processes on 127.0.0.1): a box
that splits into several pieces gives the same pieces and outcomes as the local process pool and
as a single process."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

import ppc_verify as pv
from ppc_verify.design import design_from_data
from tests.test_dask import cluster  # noqa: F401 - the fixture

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_dask_pieces_equal_the_pool_and_one_process(cluster: str) -> None:  # noqa: F811
    # the paper's design with x1 ∈ [4.9, 5.1] (ρ_y(0) = 5): the box straddles the funnel at t = 0,
    # so it is split; the upper pieces are refuted (Assumption 3), the lower proven
    data = copy.deepcopy(json.loads((ROOT / "examples" / "hou-cheng-2024.json").read_text()))
    data["initial_state"] = {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    box = {"lower": {"x": [4.9, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]},
           "upper": {"x": [5.1, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}}
    design = design_from_data(data)
    options = {"horizon": "1/1000", "box": box, "max_pieces": 8, "budget": 600}
    single = pv.prove(design, **options)  # type: ignore[arg-type]
    pooled = pv.prove(design, workers=2, **options)  # type: ignore[arg-type]
    remote = pv.prove(design, dask_scheduler=cluster, **options)  # type: ignore[arg-type]
    assert remote.engine == f"dask scheduler {cluster}"
    assert len(single.pieces) > 2
    assert {p.status for p in single.pieces} >= {"proven", "refuted"}

    def pieces(result: pv.ProofResult) -> list[tuple[object, ...]]:
        return [(p.lower, p.upper, p.depth, p.status, p.refutation, p.steps) for p in result.pieces]

    assert pieces(remote) == pieces(pooled) == pieces(single)
    assert remote.status == pooled.status == single.status == "refuted"
    assert remote.shares == pooled.shares == single.shares
