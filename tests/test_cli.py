"""The command line: exit codes, formats, help, and the installed console script."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from ppc_verify import __version__
from ppc_verify.cli import main

from .conftest import COMPATIBLE, EXAMPLE


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_reference_json_report(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["check", "--no-simulate", "--format", "json", str(EXAMPLE)], capsys)
    assert code == 1  # C0-C5 hold; F1 fails at t = 0 and the counterexample is proven
    report = json.loads(out)
    assert report["verdict"] == "fail"
    assert len(report["failures"]) == 1 and report["failures"][0].startswith(
        "F1 fails: the conditions of Theorem 1 hold, its conclusion does not"
    )
    compat = report["compatibility"]
    assert compat["holds"] is False and compat["window"][0][0] == 0
    assert compat["worst"] == {"t": 0.0, "margin": "-47/20", "margin_value": -2.35}
    # edge [1, 2] starts at y^ = 0.99: x1 = 0.99 * rho_y(0) = 4.95, everyone else at rest at 0
    found = compat["counterexample"]
    assert found["initial_state"] == {"x": [4.95, 0, 0, 0, 0], "v": [0, 0, 0, 0, 0]}
    assert found["edge"] == [1, 2] and found["delta"] == "0.01" and found["status"] == "skipped"
    # the breach comes no earlier than delta rho_y(0) / (-rho_y'(0) - rho_z(0)) = 0.05 / 2.35
    assert 0.05 / 2.35 <= found["t_bound"] < 0.1
    assert report["alpha_bar"]["y"]["sup"] == "147/100"
    assert report["alpha_bar"]["z"]["sup"] == "98/125"
    assert report["alpha_bar"]["y"]["claim_ok"] and report["alpha_bar"]["z"]["claim_ok"]
    assert report["alpha_bar"]["y"]["claimed"] == "3/2"
    conditions = {c["id"]: c for c in report["conditions"]}
    assert list(conditions) == ["C0", "C1", "C2", "C3", "C4", "C5"]
    assert all(c["holds"] for c in conditions.values())
    assert conditions["C1"]["slack"] == "35"
    assert report["assumptions"]["A2"] == {
        "holds": True, "nu": "3/10", "nu_shortest": "1/5", "dwell_time": "1/10",
        "periodic": True, "reason": None, "unused_graphs": [],
    }
    a3 = report["assumptions"]["A3_initial"]
    assert a3["holds"] is True
    # |y| on G1 at t = 0: |x1 - x2| = 1.5, |x3 - x4| = 1 over rho_y(0) = 5
    assert a3["max_abs_yhat"] == pytest.approx(0.3)
    assert a3["max_abs_zhat"] == pytest.approx(0.4)   # |v1 - v2| = 2 over 5
    assert report["simulation"]["status"] == "skipped"
    assert report["file"] == str(EXAMPLE) and report["name"] == "hou-cheng-2024"


def test_text_report_reads_at_a_glance(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["check", "--no-simulate", str(EXAMPLE)], capsys)
    assert code == 1
    lines = out.splitlines()
    assert any(line.strip().startswith("✓ C1") and "slack 35" in line for line in lines)
    assert any(line.strip().startswith("✗ F1") and "[0, 0.535187]" in line for line in lines)
    assert "the conditions of Theorem 1 hold, its conclusion does not" in out
    assert "147/100" in out and "FAIL" in out
    code, out, _ = run(["check", "--no-simulate", "--ascii", str(EXAMPLE)], capsys)
    assert out.isascii()
    code, out, _ = run(["check", "--no-simulate", str(COMPATIBLE)], capsys)
    assert code == 0 and "PASS" in out and "✓ F1" in out


def test_several_files_give_an_array_and_the_worst_exit(
    tmp_path: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.json"  # type: ignore[operator]
    bad.write_text("{}")
    code, out, _ = run(["check", "--no-simulate", "--format", "json", str(COMPATIBLE), str(bad)], capsys)
    assert code == 2
    data = json.loads(out)
    assert [r["verdict"] for r in data] == ["pass", "error"]
    code, out, _ = run(["check", "--no-simulate", str(COMPATIBLE), str(EXAMPLE), str(bad)], capsys)
    assert "3 designs: 1 pass, 1 fail, 1 invalid" in out


def test_missing_file_is_invalid_input(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["check", "--no-simulate", "/nonexistent/design.json"], capsys)
    assert code == 2 and "cannot read" in out


def test_alpha_command(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["alpha", "--format", "json", "(5 - 0.1)*exp(-1.5*t) + 0.1"], capsys)
    assert code == 0
    data = json.loads(out)
    assert set(data) >= {"expr", "sup", "value", "upper_bound", "method", "argmax"}
    assert data["sup"] == "147/100" and data["upper_bound"] == "147/100"
    assert data["argmax"] == 0
    code, out, _ = run(["alpha", "5*exp(-t)"], capsys)
    assert code == 1 and "not available" in out
    code, out, err = run(["alpha", "__import__('os')"], capsys)
    assert code == 2 and "not allowed" in err and not out


def test_schema_command(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["schema", "design"], capsys)
    schema = json.loads(out)
    assert code == 0 and schema["additionalProperties"] is False
    code, out, _ = run(["schema", "report"], capsys)
    assert code == 0 and "verdict" in json.loads(out)["properties"]


def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["check"], ["frobnicate"], ["check", "--format", "xml", str(EXAMPLE)], []):
        with pytest.raises(SystemExit) as info:
            code = main(argv)
            raise SystemExit(code)
        assert info.value.code == 2
        capsys.readouterr()


def test_help_and_version(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["--help"], ["check", "--help"], ["alpha", "--help"], ["schema", "--help"]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 0
        assert "usage" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--version"])
    assert __version__ in capsys.readouterr().out


@pytest.mark.skipif(shutil.which("ppc-verify") is None, reason="console script not installed")
def test_console_script_end_to_end() -> None:
    result = subprocess.run(
        ["ppc-verify", "check", "--no-simulate", "--format", "json", str(COMPATIBLE)],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["verdict"] == "pass"


def test_python_dash_m() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "ppc_verify", "check", "--no-simulate", str(COMPATIBLE)],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr


def test_synthesize_writes_a_design_that_check_passes(
    tmp_path, capsys: pytest.CaptureFixture[str]  # noqa: ANN001
) -> None:
    data = json.loads(EXAMPLE.read_text())  # the paper's funnels: gains cannot repair F1
    del data["gains"]
    source = tmp_path / "nogains.json"
    source.write_text(json.dumps(data))
    out = tmp_path / "out.json"
    # the paper's funnels are incompatible (F1): C0-C5 are certified, the guarantee is not (exit 1)
    code, text, _ = run(["synthesize", str(source), "-o", str(out), "--fix", "phi=1", "--no-simulate"], capsys)
    assert code == 1, text
    assert "certified" in text and f"wrote {out}" in text and "F1 fails" in text
    written = json.loads(out.read_text())
    assert written["gains"]["phi"] == 1 and written["certificate"]["compatibility"] == "fails"
    code, report, _ = run(["check", "--no-simulate", "--format", "json", str(out)], capsys)
    failures = json.loads(report)["failures"]
    assert code == 1 and failures and all(f.startswith("F1") for f in failures)
    # --funnel-rates chooses rho_y's rate as well: the design passes check, F1 included
    code, text, _ = run(["synthesize", str(source), "-o", str(out), "--fix", "phi=1", "--funnel-rates",
                         "--no-simulate"], capsys)
    assert code == 0, text
    written = json.loads(out.read_text())
    assert written["certificate"]["compatibility"] == "holds"
    assert written["certificate"]["funnel_rates"] == {"performance.y": "101/100"}
    code, report, _ = run(["check", "--no-simulate", "--format", "json", str(out)], capsys)
    assert code == 0 and json.loads(report)["verdict"] == "pass"


def test_synthesize_infeasible_and_bad_input(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:  # noqa: ANN001
    data = json.loads(EXAMPLE.read_text())
    del data["gains"]
    source = tmp_path / "nogains.json"
    source.write_text(json.dumps(data))
    code, text, _ = run(["synthesize", str(source), "--fix", "h5=1", "--fix", "h4=2"], capsys)
    assert code == 1 and "C5 cannot hold: h5 = 1 and h4 = 2 are both fixed" in text
    code, _, err = run(["synthesize", str(source), "--fix", "h9=1"], capsys)
    assert code == 2 and "--fix" in err
    code, _, err = run(["synthesize", str(source), "--margin", "lots"], capsys)
    assert code == 2 and "--margin" in err
    code, out, _ = run(["synthesize", "--format", "json", str(source), "--fix", "phi=1"], capsys)
    data = json.loads(out)
    assert code == 1 and data["feasible"] is True and data["compatibility"] == "fails"
    assert data["guarantee"] is False
    code, _, err = run(["synthesize", str(source), "--bound", "rate_y=1:2"], capsys)
    assert code == 2 and "only with --funnel-rates" in err
