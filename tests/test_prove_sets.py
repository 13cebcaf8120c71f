"""``prove`` on sets: the falsifier's admissible region scaled by c (``--region``), the largest c
proven (``--find-region``), and the proof drawn (``--plot``, the HTML page of ``check --prove``)."""

from __future__ import annotations

import copy
import json
import sys
from fractions import Fraction
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest

import ppc_verify as pv
from ppc_verify.cli import main
from ppc_verify.design import design_from_data
from ppc_verify.falsification import SearchSpace
from ppc_verify.proof import admissible_region, prove
from ppc_verify.report import check_report_html, schema_of

ROOT = Path(__file__).resolve().parents[1]
COMPATIBLE = json.loads((ROOT / "examples" / "hou-cheng-2024-compatible.json").read_text())


def _compatible_exact() -> Any:
    """The compatible example with ρ_z in the exponential family too (ρ_y(0) = ρ_z(0) = 5 exactly)."""
    data = copy.deepcopy(COMPATIBLE)
    data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
    return design_from_data(data)


def _path3_data() -> dict[str, Any]:
    """Three agents on a path 1 – 2 – 3 (one graph), the compatible example's gains and funnels."""
    data = copy.deepcopy(COMPATIBLE)
    data.update(name="path-3", agents=3, graphs={"P": [[1, 2], [2, 3]]},
                switching={"sequence": ["P"], "dwell_time": 1, "repeat": False},
                initial_state={"x": [0.2, 0, -0.1], "v": [0.1, 0, 0.05]})
    data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
    return data


# ----------------------------------------------------------------------------- the region's box

def test_region_hull_for_c_one_half_by_hand() -> None:
    # First graph G1 = {[1, 2], [3, 4]}: components {1, 2} (root 1, pinned at 0), {3, 4} (root 3) and
    # {5} (root 5); free roots lie in ±ρ̄ with ρ̄ = max(1, ρ(0)) = 5; along an edge |Δ| ≤ c ρ(0) = 5/2.
    # x1 = 0, x2 ∈ ±5/2, x3 ∈ ±5, x4 ∈ ±(5 + 5/2), x5 ∈ ±5; the same for v (ρ_z(0) = 5).
    region = admissible_region(_compatible_exact(), "1/2")
    lower, upper = region.hull()
    half = [Fraction(0), Fraction(5, 2), Fraction(5), Fraction(15, 2), Fraction(5)]
    assert upper == half + half
    assert lower == [-q for q in half + half]
    # the hull's corner x3 = 5, x4 = −15/2 is in the hull but not in the region (|x3 − x4| = 25/2 > 5/2)
    corner_lo, corner_hi = list(lower), list(upper)
    corner_lo[2] = corner_hi[2] = Fraction(5)
    corner_lo[3] = corner_hi[3] = Fraction(-15, 2)
    assert region.misses(corner_lo, corner_hi) and not region.meets(corner_lo, corner_hi)
    # x2 ∈ [3, 4] with x1 = 0 misses |x1 − x2| ≤ 5/2; x2 ∈ [2, 3] meets it
    far_lo, far_hi = list(lower), list(upper)
    far_lo[1], far_hi[1] = Fraction(3), Fraction(4)
    assert region.misses(far_lo, far_hi)
    far_lo[1], far_hi[1] = Fraction(2), Fraction(3)
    assert region.meets(far_lo, far_hi)
    assert region.meets(lower, upper)


def test_region_is_the_image_of_the_falsifiers_search_space() -> None:
    # a second implementation: the falsifier's map from its cube [−1, 1]^D to initial states
    design = _compatible_exact()
    space = SearchSpace(design, region=0.5)
    region = admissible_region(design, "1/2")
    lower, upper = region.hull()
    rng = np.random.default_rng(3)
    assert space.dimension == 8  # per x and v: 2 spanning-forest edges and 2 free components
    vertices = np.array(np.meshgrid(*[[-1.0, 1.0]] * space.dimension)).reshape(space.dimension, -1).T
    points = np.vstack([rng.uniform(-0.95, 0.95, (40, space.dimension)), vertices])
    reached_hi = np.full(len(upper), -np.inf)
    reached_lo = np.full(len(upper), np.inf)
    for x, v in space.states(points):
        state = [*x.ravel(), *v.ravel()]
        reached_hi = np.maximum(reached_hi, state)
        reached_lo = np.minimum(reached_lo, state)
        # every state of the search space is in the region (a tiny box around the float state meets it)
        eps = Fraction(1, 10**9)
        lo = [Fraction(float(s)) - eps for s in state]
        hi = [Fraction(float(s)) + eps for s in state]
        assert region.meets(lo, hi)
    # and the cube's vertices reach the hull's corners: the hull is tight
    assert np.allclose(reached_hi, [float(q) for q in upper])
    assert np.allclose(reached_lo, [float(q) for q in lower])


def test_region_proof_is_proven_and_follows_the_schema() -> None:
    design = design_from_data(_path3_data())
    result = prove(design, horizon="1/100", region="1/50", budget=120, max_pieces=8)
    assert result.status == "proven", result.reason
    assert result.region == {"scale": "1/50", "scale_float": 0.02}
    assert result.initial_set["kind"] == "region" and result.initial_set["scale"] == "1/50"
    # the hull by hand: root 1 at 0, x2 ∈ ±c ρ = ±1/10, x3 ∈ ±2/10 (same for v)
    assert result.initial_set["upper"] == ["0", "1/10", "1/5", "0", "1/10", "1/5"]
    lower = [Fraction(q) for q in result.initial_set["lower"]]
    upper = [Fraction(q) for q in result.initial_set["upper"]]
    for piece in result.pieces:  # the pieces cover (a padded copy of) the hull
        pad = Fraction(result.initial_set.get("pad", "0"))
        assert all(lo - pad <= p for lo, p in zip(lower, piece.lower, strict=True))
        assert all(p <= hi + pad for hi, p in zip(upper, piece.upper, strict=True))
    payload = result.to_json()
    jsonschema.validate(payload, schema_of("proof"))
    assert payload["find_region"] is None and payload["bands"] is None


def test_find_region_bisects_over_proofs_and_answers_a_proven_c() -> None:
    design = design_from_data(_path3_data())
    seen: list[tuple[str, str]] = []
    result = prove(design, horizon="1/100", find_region=True, region="1/5", region_steps=2, budget=240,
                   max_pieces=4, progress=lambda p: seen.append((p.scale, p.outcome)) if p.scale else None)
    summary = result.find_region
    assert summary is not None
    tried = summary["tried"]
    assert [(t["scale"], t["status"]) for t in tried] == seen  # the progress callback saw every c
    # the bisection law: start at the top; next c = midpoint of the last proven c (or 0) and the
    # last c not proven
    lo, hi = Fraction(0), Fraction(1, 5)
    assert Fraction(tried[0]["scale"]) == hi
    for before, after in zip(tried, tried[1:], strict=False):
        c = Fraction(before["scale"])
        lo, hi = (c, hi) if before["status"] == "proven" else (lo, c)
        assert Fraction(after["scale"]) == (lo + hi) / 2
    proven = [Fraction(t["scale"]) for t in tried if t["status"] == "proven"]
    assert proven, "some c of [1/5, 1/10, 1/20] is expected to be proven on [0, 1/100]"
    assert summary["largest_proven"] == str(max(proven))
    assert result.status == "proven" and result.initial_set["scale"] == summary["largest_proven"]
    jsonschema.validate(result.to_json(), schema_of("proof"))


def test_region_with_a_radius_or_a_box_is_an_input_error() -> None:
    design = design_from_data(_path3_data())
    with pytest.raises(pv.InputError, match="--region cannot be combined with --radius"):
        prove(design, horizon="1/100", region="1/2", radius="1/10")
    with pytest.raises(pv.InputError, match="--find-region cannot be combined with --box"):
        prove(design, horizon="1/100", find_region=True, box={"lower": {}, "upper": {}})
    with pytest.raises(pv.InputError, match="--region must be in"):
        prove(design, horizon="1/100", region="1")


# ----------------------------------------------------------------------------- the CLI

def _write(tmp_path: Path, data: dict[str, Any]) -> str:
    path = tmp_path / "design.json"
    path.write_text(json.dumps(data))
    return str(path)


def test_cli_errors_name_the_offending_flag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, _path3_data())
    assert main(["prove", path, "--find-region", "--radius", "1/10"]) == 2
    err = capsys.readouterr().err
    assert "--find-region" in err and "--radius" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(SystemExit) as stop:
        main(["prove", path, "--region", "1/2", "--box", "box.json"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "--region" in err and "--box" in err
    assert main(["prove", path, "--region", "3/2"]) == 2
    assert "--region must be in (0, 1)" in capsys.readouterr().err


def test_cli_plot_without_matplotlib_is_one_clear_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib raises ImportError
    out = tmp_path / "bands.png"
    assert main(["prove", _write(tmp_path, _path3_data()), "--horizon", "1/100", "--plot", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "matplotlib" in err[0] and "pip install" in err[0]
    assert not out.exists()


def test_cli_plot_draws_bands_that_enclose_the_simulation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = _path3_data()
    out, js = tmp_path / "bands.png", tmp_path / "proof.json"
    code = main(["prove", _write(tmp_path, data), "--horizon", "1/20", "--plot", str(out), "-o", str(js)])
    assert code == 0
    assert "wrote plot to" in capsys.readouterr().out
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = json.loads(js.read_text())
    jsonschema.validate(result, schema_of("proof"))
    bands = result["bands"]
    assert {(b["which"], tuple(b["edge"])) for b in bands} == {(w, e) for w in "yz" for e in ((1, 2), (2, 3))}
    # a second implementation: the simulator's trajectory from the same (point) initial state lies
    # in every band (ŷ = (x_a − x_b)/ρ_y(t), ρ_y = 4.9 e^{−t} + 0.1), up to the simulator's accuracy
    sim = pv.simulate(design_from_data(data), horizon=0.05, keep_trajectories=True, rtol=1e-12, atol=1e-12)
    assert sim.trajectories is not None
    times, x = sim.trajectories.times, sim.trajectories.x
    checked = 0
    for band in (b for b in bands if b["which"] == "y"):
        a, b = band["edge"]
        for (t0, t1), lo, hi in zip(band["t"], band["lo"], band["hi"], strict=True):
            inside = (times >= t0) & (times <= t1)
            yhat = (x[inside, a - 1, 0] - x[inside, b - 1, 0]) / (4.9 * np.exp(-times[inside]) + 0.1)
            assert np.all(yhat >= lo - 1e-8) and np.all(yhat <= hi + 1e-8)
            checked += int(inside.sum())
    assert checked > 50


# ----------------------------------------------------------------------------- the HTML page

def test_html_page_of_check_prove_shows_the_proof_and_its_bands() -> None:
    data = _path3_data()
    data["simulation"] = {"horizon": 0.05}
    report = pv.check(design_from_data(data), prove=True)
    assert report.proof is not None and report.proof["status"] == "proven"
    html = check_report_html(report)
    assert 'id="proof-0"' in html and 'data-status="proven"' in html
    assert f">{report.proof['margins']['y']}<" in html
    figure = html[html.index('id="proof-bands-0"'):]
    assert figure.index("<svg") < figure.index("</svg>")
    no_proof = check_report_html(pv.check(design_from_data(data)))
    assert 'id="proof-0"' not in no_proof
