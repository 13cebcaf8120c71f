"""A fast slice of benchmarks/adversarial_prove.py: ``prove`` against a second implementation.

The reference closed loop of protocol (u1) lives in the benchmark, written from the paper's
equations (it imports no ppc_verify module); it is itself checked here against an mpmath Taylor
integration of the two-agent relative dynamics ``ẏ = z, ż = −2 f(ŷ, ẑ)``.  The designs are the
benchmark's generated ones at fixed seeds; the expected answers come from the reference, never
from the prover.  Faces only.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Any

import mpmath as mp
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _harness() -> Any:
    spec = importlib.util.spec_from_file_location("adversarial_prove", ROOT / "benchmarks" / "adversarial_prove.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["adversarial_prove"] = mod
    spec.loader.exec_module(mod)
    return mod


A = _harness()

TWO = {"schema_version": 1, "name": "two", "agents": 2, "graphs": {"G1": [[1, 2]], "G2": [[2, 1]]},
       "switching": {"sequence": ["G1", "G2"], "dwell_time": "1/20", "repeat": True},
       "performance": {"y": {"family": "exponential", "rho0": "2", "rho_inf": "1/10", "rate": "3/2"},
                       "z": {"family": "exponential", "rho0": "3", "rho_inf": "1/10", "rate": "1/2"}},
       "jacobian": "chain-rule", "gains": {"phi": "3/2"}, "initial_state": {"x": ["1", "-1/4"], "v": ["-1/2", "1"]}}


@pytest.mark.slow
def test_reference_matches_an_mpmath_taylor_integration() -> None:
    """Two agents: the reference's y, z agree with mpmath's Taylor method to 1e-10 (30 digits)."""
    mp.mp.dps = 30
    sysm = A.RefSystem.from_data(TWO)
    ref = A.reference(sysm, A.state_of(TWO), 0.1)

    def rho(r0: Any, ri: Any, lam: Any, t: Any) -> Any:
        return (r0 - ri) * mp.exp(-lam * t) + ri

    def f(t: Any, w: list[Any]) -> list[Any]:
        y, z = w
        ry, rz = rho(2, mp.mpf(1) / 10, mp.mpf(3) / 2, t), rho(3, mp.mpf(1) / 10, mp.mpf(1) / 2, t)
        yh, zh = y / ry, z / rz
        force = (2 / (ry * (1 - yh**2)) * mp.log((1 + yh) / (1 - yh))
                 + mp.mpf(3) / 2 * 2 / (rz * (1 - zh**2)) * mp.log((1 + zh) / (1 - zh)))
        return [z, -2 * force]

    sol = mp.odefun(f, 0, [mp.mpf(5) / 4, mp.mpf(-3) / 2])
    for t in (0.05, 0.1):
        w = sol(t)
        seg = [d for d in ref._dense if d[0] <= t <= d[1]][-1]
        x = seg[3](t)
        assert abs(float(w[0]) - (x[0] - x[1])) < 1e-10
        assert abs(float(w[1]) - (x[2] - x[3])) < 1e-10


def test_reference_switching_segments_by_hand() -> None:
    """Sequence G1, G2 with dwell 1/20, repeated: the segments on [0, 0.125] by hand."""
    segs = A.RefSystem.from_data(TWO).segments(0.125)
    assert [(round(a, 12), round(b, 12), g) for a, b, g in segs] == [
        (0.0, 0.05, "G1"), (0.05, 0.1, "G2"), (0.1, 0.125, "G1")]


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "seed"), [("inside", 1), ("inside", 2), ("hair-out", 0), ("hair-in", 2)])
def test_prove_agrees_with_the_reference(kind: str, seed: int, tmp_path: Path) -> None:
    """No wrong proven / refuted on fixed-seed unseen designs; a hair-out start is never proven."""
    data, call = A.generate(seed, kind)
    verdict = A.run_one(data, call, kind, 20.0, tmp_path)
    assert verdict.wrong == []
    if kind == "hair-out":
        assert verdict.status in ("refuted", "refused")


CRASH = ROOT / "tests" / "prove_cases" / "crash-series-division" / "design.json"


@pytest.mark.slow
def test_prove_never_raises_on_a_valid_box() -> None:
    """A valid design and box: the answer is a ProofResult, never an exception.  Before the merge of
    t-prove-speed (at 19c4109) this raised ValueError('leading term in denominator is not nonzero')
    from python-flint's arb_series division in closed_loop log_force_slope (the remainder series'
    1 − ŝ² ball containing 0) in the third generation of pieces, and the CLI exited 1 (the code of
    'refuted'); found by benchmarks/adversarial_prove.py (kind box, seed 0)."""
    import ppc_verify as pv
    from ppc_verify.design import load_design

    result = pv.prove(load_design(CRASH), horizon="1/20", radius="1/100", budget=25, max_pieces=16)
    assert result.status in ("proven", "refuted", "undecided")
