"""The constructive counterexample when F1 fails at t = 0: construction, proven breach bound,
simulation, an independent integration from the paper's equations, and the CLI around it.

White-box test: it shrinks the box budget of `theorem._compatibility` and turns off a route
of `theorem._counterexample`.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ppc_verify as pv
from ppc_verify.cli import main
from ppc_verify.design import signal_of
from ppc_verify.theorem import compatibility, construct

from .conftest import COMPATIBLE, EXAMPLE

BREACH = 1 - 1e-6  # the tool's breach margin: |ŝ| ≥ 1 − 10⁻⁶ is a breach


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def radau_breach(x0: list[float], v0: list[float], edges: list[tuple[int, int]], t_end: float = 0.1) -> float | None:
    """First time some |ŷ| or |ẑ| reaches ``BREACH`` under protocol (u1) with the printed J,
    ρ_y = 4.9 e^{−1.5t} + 0.1, ρ_z = 4.9 e^{−0.8t} + 0.1, φ = 1, graph fixed to ``edges``."""
    n = len(x0)
    b = np.zeros((n, len(edges)))
    for k, (i, j) in enumerate(edges):
        b[i - 1, k], b[j - 1, k] = 1.0, -1.0

    def normalized(t: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        y, z = b.T @ s[:n], b.T @ s[n:]
        return y / (4.9 * math.exp(-1.5 * t) + 0.1), z / (4.9 * math.exp(-0.8 * t) + 0.1)

    def force(sh: np.ndarray) -> np.ndarray:  # J(ŝ) ε(ŝ), J = 2/(1 − ŝ²), ε = ln((1+ŝ)/(1−ŝ))
        sh = np.clip(sh, -1 + 1e-13, 1 - 1e-13)
        return 2.0 / (1.0 - sh**2) * np.log((1.0 + sh) / (1.0 - sh))

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        yh, zh = normalized(t, s)
        return np.concatenate([s[n:], -b @ (force(yh) + force(zh))])

    def event(t: float, s: np.ndarray) -> float:
        yh, zh = normalized(t, s)
        return BREACH - float(max(np.abs(yh).max(), np.abs(zh).max()))

    event.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0.0, t_end), np.array(x0 + v0, dtype=float), method="Radau",
                    rtol=1e-11, atol=1e-13, events=event)
    return float(sol.t_events[0][0]) if sol.t_events[0].size else None


def test_construction_for_the_paper() -> None:
    design = pv.load_design(EXAMPLE)
    signal = signal_of(design)
    built = construct(design, compatibility(design, signal=signal), signal)
    assert built is not None
    assert built.edge == [1, 2] and built.delta == Fraction(1, 100) and built.horizon == Fraction(1, 10)
    state = built.design.initial_state
    assert state is not None
    assert state.x == [Fraction(99, 20), 0, 0, 0, 0] and state.v == [0, 0, 0, 0, 0]
    # proven bound vs the hand-derived first-order estimate: -m decreases from 2.35, so the integral
    # of -m reaches delta * rho_y(0) = 0.05 no earlier than 0.05 / 2.35, and the dwell time is 0.1
    assert built.t_bound is not None and Fraction(5, 235) <= built.t_bound < Fraction(1, 10)
    # rigorous re-check of the bound with mpmath: integral_0^t_bound (-m) >= 0.05
    import mpmath as mp

    mp.mp.dps = 50

    def minus_m(s: Any) -> Any:
        return mp.mpf("7.35") * mp.exp(-mp.mpf("1.5") * s) - mp.mpf("4.9") * mp.exp(-mp.mpf("0.8") * s) - mp.mpf("0.1")

    tb = mp.mpf(built.t_bound.numerator) / built.t_bound.denominator
    assert mp.quad(minus_m, [0, tb]) >= mp.mpf("0.05")


def test_paper_counterexample_breaches_and_an_independent_integrator_agrees() -> None:
    report = pv.check(pv.load_design(EXAMPLE))
    assert report.compatibility is not None
    found = report.compatibility.counterexample
    assert found is not None and found.status == "funnel-breach" and found.which == "y"
    assert found.t_event is not None and found.t_bound is not None and found.t_event <= found.t_bound
    radau = radau_breach([4.95, 0, 0, 0, 0], [0] * 5, [(1, 2), (3, 4)])
    assert radau is not None and radau == pytest.approx(found.t_event, rel=1e-5)
    assert report.verdict == "fail" and report.failures[-1].startswith(
        "F1 fails: the conditions of Theorem 1 hold, its conclusion does not"
    )


def test_known_answer_both_edges_of_the_first_graph() -> None:
    """x = (4.95, 0, 4.95, 0, 0), v = 0: edge (1, 2) leaves its y funnel at t ≈ 0.018 s."""
    data = json.loads(EXAMPLE.read_text())
    data["initial_state"] = {"x": [4.95, 0, 4.95, 0, 0], "v": [0, 0, 0, 0, 0]}
    result = pv.simulate(pv.Design.model_validate(data), horizon=Fraction(1, 10))
    assert result.status == "funnel-breach" and result.edge == [1, 2] and result.which == "y"
    assert result.t_event == pytest.approx(0.018, abs=0.001)
    radau = radau_breach([4.95, 0, 4.95, 0, 0], [0] * 5, [(1, 2), (3, 4)])
    assert radau == pytest.approx(result.t_event, rel=1e-5)


def test_counterexample_file_round_trip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cx.json"
    code, text, err = run(["check", str(EXAMPLE), "--counterexample", str(out)], capsys)
    assert code == 1 and "the conditions of Theorem 1 hold, its conclusion does not" in text
    assert f"wrote the counterexample design to {out}" in err
    written = json.loads(out.read_text())
    original = json.loads(EXAMPLE.read_text())
    assert written["initial_state"] == {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    assert {k: v for k, v in written.items() if k != "initial_state"} == {
        k: v for k, v in original.items() if k != "initial_state"
    }
    code, report, _ = run(["check", "--format", "json", str(out)], capsys)
    data = json.loads(report)
    assert code == 1 and data["simulation"]["status"] == "funnel-breach"
    assert data["simulation"]["edge"] == [1, 2] and data["simulation"]["which"] == "y"
    assert data["assumptions"]["A3_initial"]["holds"] is True  # it starts inside both funnels


def test_counterexample_option_misuse(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cx.json"
    code, _, err = run(["check", str(EXAMPLE), str(COMPATIBLE), "--counterexample", str(out)], capsys)
    assert code == 2 and "exactly one design file" in err and not out.exists()
    code, _, err = run(["check", str(EXAMPLE), "--counterexample", str(tmp_path / "no" / "cx.json")], capsys)
    assert code == 2 and "does not exist" in err
    code, _, err = run(["check", "--no-simulate", str(COMPATIBLE), "--counterexample", str(out)], capsys)
    assert code == 0 and "no counterexample" in err and not out.exists()


LATE = {"family": "exponential", "rho0": 9.9, "rho_inf": 0.1, "rate": 0.5}


def late_design(tmp_path: Path) -> Path:
    data = json.loads(COMPATIBLE.read_text())
    data["performance"]["y"] = LATE
    path = tmp_path / "late.json"
    path.write_text(json.dumps(data))
    return path


def test_late_window_is_a_warning_in_every_format(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """With --allow-f1-warning (the default fails closed: tests/test_fail_closed.py)."""
    path = late_design(tmp_path)
    code, out, _ = run(["check", "--no-simulate", "--allow-f1-warning", "--format", "json", str(path)], capsys)
    report = json.loads(out)
    assert code == 0 and report["verdict"] == "pass" and report["failures"] == []
    assert report["compatibility"]["holds"] is False and report["compatibility"]["counterexample"] is None
    (warning,) = report["warnings"]
    assert "F1" in warning and "[0.0712505, 7.56546]" in warning
    code, out, _ = run(["check", "--no-simulate", "--allow-f1-warning", str(path)], capsys)
    assert code == 0 and "warning: F1" in out and "PASS" in out
    code, out, _ = run(["check", "--no-simulate", "--allow-f1-warning", "--format", "github", str(path)], capsys)
    assert code == 0 and out.startswith("::warning file=") and "::error" not in out
    code, out, _ = run(["check", "--no-simulate", "--allow-f1-warning", "--format", "junit", str(path)], capsys)
    import xml.etree.ElementTree as ET

    case = ET.fromstring(out).find("testcase")
    assert case is not None and case.find("failure") is None
    props = case.find("properties")
    assert props is not None and [p.get("name") for p in props] == ["warning", "assurance"]
    assert "F1" in (case.findtext("system-out") or "")


def test_strict_turns_the_warning_into_a_failure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = late_design(tmp_path)
    code, out, _ = run(["check", "--no-simulate", "--strict", "--format", "json", str(path)], capsys)
    report = json.loads(out)
    assert code == 1 and report["verdict"] == "fail" and report["strict"] is True
    assert report["warnings"] == [] and any(line.startswith("F1 (funnel compatibility") for line in report["failures"])
    code, _, _ = run(["check", "--no-simulate", "--strict", str(COMPATIBLE)], capsys)
    assert code == 0


def test_counterexample_in_two_dimensions_moves_the_first_coordinate() -> None:
    data = json.loads(EXAMPLE.read_text())
    data["dimension"] = 2
    data["initial_state"] = {"x": [[v, 0] for v in data["initial_state"]["x"]],
                             "v": [[v, 0] for v in data["initial_state"]["v"]]}
    report = pv.check(pv.Design.model_validate(data), simulate=False)
    assert report.compatibility is not None and report.compatibility.counterexample is not None
    assert report.compatibility.counterexample.initial_state == {
        "x": [[4.95, 0], [0, 0], [0, 0], [0, 0], [0, 0]], "v": [[0, 0]] * 5
    }
    assert report.verdict == "fail"


def test_undecided_f1_fails_closed_or_is_a_warning_with_its_reason(monkeypatch: pytest.MonkeyPatch) -> None:
    # a Piecewise rho_y goes to the branch-and-bound; allowed a single box it cannot decide
    import ppc_verify.theorem._compatibility as bounds

    monkeypatch.setattr(bounds, "MAX_BOXES", 1)
    monkeypatch.setattr(bounds, "decide_by_extremum", lambda m, deadline: None)  # undecided there
    data = json.loads(COMPATIBLE.read_text())
    data["performance"]["y"] = {"expr": "Piecewise((2 - 0.5*t**2, t < 1), (0.1 + 1.4*exp(-5*(t - 1)/7), True))"}
    design = pv.Design.model_validate(data)
    closed = pv.check(design, simulate=False)  # by default an undecided F1 fails closed
    assert closed.verdict == "fail" and [(f.id, f.rule) for f in closed.failure_records] == [("F1", "F1-UNPROVEN")]
    assert closed.failures[0].startswith("F1 (funnel compatibility, not part of the paper) could not be decided (")
    assert closed.warnings == []
    report = pv.check(design, simulate=False, allow_f1_warning=True)
    assert report.compatibility is not None and report.compatibility.holds is None
    assert report.compatibility.reason and "could not be shown positive" in report.compatibility.reason
    (warning,) = report.warnings
    assert warning.startswith("F1 (funnel compatibility, not part of the paper) could not be decided")
    assert report.verdict == "pass" and not report.failures
    strict = pv.check(design, simulate=False, strict=True)
    assert strict.verdict == "fail" and any(line.startswith("F1") for line in strict.failures)


def test_closed_form_and_sympy_routes_build_the_same_counterexample(monkeypatch: pytest.MonkeyPatch) -> None:
    """The paper's margin in closed form (arb, no sympy) and through sympy + ArbFunction: one answer."""
    import ppc_verify.theorem._counterexample as cx

    design = pv.load_design(EXAMPLE)
    signal = signal_of(design)
    comp = compatibility(design, signal=signal)
    closed = construct(design, comp, signal)
    monkeypatch.setattr(cx, "_closed_edge_data", lambda *_args: None)
    general = construct(design, comp, signal)
    assert closed is not None and general is not None and closed.t_bound is not None
    assert (closed.edge, closed.delta, closed.t_bound, closed.horizon) == (
        general.edge, general.delta, general.t_bound, general.horizon)
    assert closed.design.initial_state == general.design.initial_state


def test_counterexample_for_a_margin_outside_the_closed_form() -> None:
    """rho_y = 4.9/(1 + t)^2 + 0.1: m(0) = 5 - 9.8 < 0, built through sympy; the bound re-checked
    with mpmath: the integral of -m over [0, t_bound] covers delta * rho_y(0)."""
    import mpmath as mp

    data = json.loads(EXAMPLE.read_text())
    data["performance"]["y"] = {"expr": "4.9/(1 + t)**2 + 0.1"}
    design = pv.Design.model_validate(data)
    signal = signal_of(design)
    built = construct(design, compatibility(design, signal=signal), signal)
    assert built is not None and built.t_bound is not None and built.edge == [1, 2]
    assert built.delta == Fraction(1, 100)
    mp.mp.dps = 50

    def minus_m(s: Any) -> Any:
        return mp.mpf("9.8") / (1 + s) ** 3 - mp.mpf("4.9") * mp.exp(-mp.mpf("0.8") * s) - mp.mpf("0.1")

    tb = mp.mpf(built.t_bound.numerator) / built.t_bound.denominator
    assert mp.quad(minus_m, [0, tb]) >= mp.mpf("0.05")  # delta * rho_y(0) = 0.01 * 5


def test_check_no_simulate_on_the_paper_loads_neither_sympy_nor_scipy() -> None:
    """The paper's example fails F1 with a proven bound; the whole run stays in arb and Fraction
    (numpy is loaded with the design model, which keeps edges as arrays)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from ppc_verify.cli import main\n"
        f"exit_code = main(['check', '--no-simulate', {str(EXAMPLE)!r}])\n"
        "loaded = [m for m in ('sympy', 'scipy') if m in sys.modules]\n"
        "assert exit_code == 1 and not loaded, (exit_code, loaded)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert "simulation skipped (proven before t = 0.02626)" in result.stdout
