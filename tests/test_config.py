"""``[tool.ppc-verify]`` in ``pyproject.toml``: found upwards from the working directory (the
nearest file that has the table), changes what ``check`` does, loses to command-line flags,
``--no-config`` ignores it, and a bad key or value is an error naming it (exit 2)."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from ppc_verify.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
FAIL_C4 = ROOT / "tests" / "cases" / "fail-c4" / "design.json"


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """designs/good.json, designs/bad.json, designs/old/broken.json; cwd = project/sub."""
    (tmp_path / "designs" / "old").mkdir(parents=True)
    shutil.copy(EXAMPLE, tmp_path / "designs" / "good.json")
    shutil.copy(FAIL_C4, tmp_path / "designs" / "bad.json")
    (tmp_path / "designs" / "old" / "broken.json").write_text("{not json", encoding="utf-8")
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path / "sub")
    monkeypatch.delenv("FORCE_COLOR", raising=False)
    return tmp_path


def write_config(root: Path, body: str) -> None:
    (root / "pyproject.toml").write_text('[project]\nname = "x"\n\n[tool.ppc-verify]\n' + body, encoding="utf-8")


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_config_gives_paths_exclude_and_format(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_config(project, 'paths = ["designs"]\nexclude = ["designs/old"]\nformat = "junit"\nno-simulate = true\n')
    code, out, _ = run(["check"], capsys)
    suite = ET.fromstring(out)
    names = [case.get("name") for case in suite]
    assert code == 1
    assert names == ["../designs/bad.json", "../designs/good.json"]      # old/ excluded, paths from the config dir
    assert suite.get("failures") == "1" and suite.get("errors") == "0"


def test_flags_win_and_no_config_ignores(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_config(project, 'paths = ["designs"]\nexclude = ["designs/old/*"]\nformat = "junit"\nno-simulate = true\n')
    code, out, _ = run(["check", "--format", "json", "../designs/good.json"], capsys)
    assert code == 0 and json.loads(out)["simulation"]["status"] == "skipped"    # format from the flag
    code, _, err = run(["check", "--no-config"], capsys)
    assert code == 2 and "no FILE given" in err
    code, out, _ = run(["check", "--no-config", "--no-simulate", "../designs"], capsys)
    assert code == 2 and "broken.json" in out                                    # nothing excluded


def test_a_list_on_the_command_line_replaces_the_configured_list(
    project: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_config(project, 'write = ["json=from-config.json"]\nno-simulate = true\n')
    sub = project / "sub"
    code, _, _ = run(["check", "--write", "junit=a.xml", "--write", "json=b.json", "../designs/good.json"], capsys)
    assert code == 0 and (sub / "a.xml").is_file() and (sub / "b.json").is_file()
    assert not (sub / "from-config.json").exists()                  # the flags replaced the list
    code, _, _ = run(["check", "../designs/good.json"], capsys)
    assert code == 0 and json.loads((sub / "from-config.json").read_text())["verdict"] == "pass"


def test_nearest_pyproject_with_the_table_is_used(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_config(project, 'paths = ["designs/good.json"]\nno-simulate = true\n')
    (project / "sub" / "pyproject.toml").write_text('[project]\nname = "inner"\n', encoding="utf-8")
    code, out, err = run(["check", "-v"], capsys)
    assert code == 0 and "PASS" in out
    assert f"configuration: {project / 'pyproject.toml'}" in err
    write_config(project / "sub", 'paths = ["../designs/bad.json"]\nno-simulate = true\n')
    code, out, _ = run(["check"], capsys)
    assert code == 1 and "fail-c4" in out


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("jobz = 2\n", "tool.ppc-verify.jobz: unknown key"),
        ('jobs = "many"\n', "tool.ppc-verify.jobs: 'many' is not a valid value for --jobs"),
        ('format = "pdf"\n', "tool.ppc-verify.format: 'pdf' is not one of"),
        ('no-simulate = "yes"\n', "tool.ppc-verify.no-simulate: expected true or false"),
        ("paths = 3\n", "tool.ppc-verify.paths: expected a list of strings"),
        ("[tool.ppc-verify.simulat]\nhorizon = 1\n", "tool.ppc-verify.simulat: unknown table"),
        ("jobs = [\n", "not valid TOML"),
    ],
)
def test_bad_configuration_exits_2(
    body: str, message: str, project: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_config(project, body)
    code, _, err = run(["check", "../designs/good.json"], capsys)
    assert code == 2 and message in err, err


def test_command_tables(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_config(project, '[tool.ppc-verify.simulate]\nhorizon = "1/2"\nformat = "json"\n')
    code, out, _ = run(["simulate", "../designs/good.json"], capsys)
    assert code == 0 and json.loads(out)["horizon"] == 0.5
    code, out, _ = run(["simulate", "../designs/good.json", "--horizon", "1", "--format", "text"], capsys)
    assert code == 0 and "horizon 1 s" in out


def test_report_inherits_paths(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_config(project, 'paths = ["designs"]\nexclude = ["designs/old"]\n'
                 '[tool.ppc-verify.report]\nno-plots = true\nno-simulate = true\n')
    code, out, _ = run(["report", "-o", "page.html"], capsys)
    assert code == 1 and out == "wrote page.html: 2 designs: 1 pass, 1 fail, 0 invalid\n"
    assert "<svg" not in (project / "sub" / "page.html").read_text(encoding="utf-8")


def test_everything_excluded_is_an_error(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_config(project, 'paths = ["designs"]\nexclude = ["*.json"]\n')
    code, out, _ = run(["check"], capsys)
    assert code == 2 and "no design file matches" in out


def test_a_broken_pyproject_without_the_table_is_passed_over(
    project: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_config(project, 'paths = ["designs/good.json"]\nno-simulate = true\n')
    (project / "sub" / "pyproject.toml").write_text("[project\nname = 'broken'\n", encoding="utf-8")
    code, out, _ = run(["check"], capsys)
    assert code == 0 and "PASS" in out
    (project / "sub" / "pyproject.toml").write_text("[tool.ppc-verify\njobs = 2\n", encoding="utf-8")
    code, _, err = run(["check"], capsys)
    assert code == 2 and "not valid TOML" in err
