"""The prover's certified peak |u| (docs/proof.md, "Control input"): above the simulator's peak,
close to it, the input limit certified only when the bound is at most ``limits.u_max`` (never a
failure), reported in the JSON (valid against the proof schema) and in the text."""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import jsonschema

import ppc_verify as pv
from ppc_verify.design import design_from_data
from ppc_verify.proof import PROOF_SCHEMA, prove
from ppc_verify.report import render_proof

ROOT = Path(__file__).resolve().parents[1]
COMPATIBLE = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())
PAPER = json.loads((ROOT / "examples" / "hou-cheng-2024.json").read_text())


def _design(data: dict[str, Any]) -> Any:
    return design_from_data(copy.deepcopy(data))


def test_certified_peak_is_above_and_close_to_the_simulated_peak() -> None:
    design = _design(COMPATIBLE)
    result = prove(design, horizon="1")
    sim = pv.simulate(design, horizon=1.0)
    assert result.status == "proven" and result.control is not None and sim.control is not None
    bound, peak = result.control["peak_upper"], sim.control.peak
    # measured: 13.5252 against 13.2764 (factor 1.019) at the switch t = 0.2, agent 1
    assert peak <= bound <= 1.05 * peak
    assert result.control["agent"] == sim.control.agent
    lo, hi = result.control["t"]
    assert lo <= hi and 0 <= lo <= 1
    assert result.control["u_max"] is None and result.control["u_max_certified"] is None
    jsonschema.validate(result.to_json(), PROOF_SCHEMA)


def test_u_max_is_certified_only_below_the_bound_and_never_fails_the_proof() -> None:
    base = prove(_design(COMPATIBLE), horizon="3/10")
    assert base.control is not None
    bound = Fraction(base.control["peak_upper"])
    for limit, certified in ((bound + Fraction(1, 10**6), True), (bound * 2, True), (bound - Fraction(1, 10**6), False),
                             (Fraction(1), False)):
        data = copy.deepcopy(COMPATIBLE)
        data["limits"] = {"u_max": f"{limit.numerator}/{limit.denominator}"}
        result = prove(_design(data), horizon="3/10")
        assert result.status == "proven"  # an upper bound above the limit is not a violation
        assert result.control is not None and result.control["peak_upper"] == base.control["peak_upper"]
        assert result.control["u_max_certified"] is certified
        text = render_proof(result)
        assert ("u_max = " + result.control["u_max"] + ": " + ("certified" if certified else "not certified")) in text
        jsonschema.validate(result.to_json(), PROOF_SCHEMA)


def test_a_refuted_proof_certifies_no_peak_over_the_horizon() -> None:
    data = copy.deepcopy(PAPER)
    data["initial_state"] = {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}  # check --counterexample's start
    result = prove(_design(data), horizon="1/20")
    assert result.status == "refuted" and result.control is None
    piece = result.pieces[0].control
    assert piece is not None and Fraction(piece["until_exact"]) < Fraction(1, 20)
    assert "control:" not in render_proof(result)
    jsonschema.validate(result.to_json(), PROOF_SCHEMA)


def test_a_box_takes_the_largest_bound_of_its_pieces() -> None:
    point = prove(_design(COMPATIBLE), horizon="1/10")
    box = prove(_design(COMPATIBLE), horizon="1/10", radius="1/100")
    assert point.control is not None and box.control is not None
    assert box.control["peak_upper"] >= point.control["peak_upper"]
    assert box.control["peak_upper"] == max(p.control["peak_upper"] for p in box.pieces if p.control is not None)
