"""The GitHub Action (``action.yml``), run step by step in a temporary repository.

Each ``run`` step is executed the way the runner does (``bash --noprofile --norc -eo pipefail``,
``${{ ... }}`` filled from the inputs, ``GITHUB_OUTPUT`` read back into step outputs, ``if:``
evaluated); ``uses`` steps (code-scanning upload, artifact) cannot run outside GitHub, so their
inputs are checked. ``python`` is a stand-in interpreter that records the ``pip install`` the
install step asks for (installing for real needs the network) and every other command line, and
runs those with this interpreter and this source tree.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
SARIF_SCHEMA = json.loads((ROOT / "tests" / "data" / "sarif-schema-2.1.0.json").read_text(encoding="utf-8"))
ACTION = yaml.safe_load((ROOT / "action.yml").read_text(encoding="utf-8"))
_EXPR = re.compile(r"\$\{\{\s*([^}]+?)\s*\}\}")
_CONDITION = re.compile(r"^inputs\.([\w-]+) (==|!=) '([^']*)'$")


def evaluate(condition: str | None, inputs: dict[str, str]) -> bool:
    """The ``if:`` conditions the action uses: ``inputs.NAME == 'x'`` / ``!= 'x'`` joined by ``&&``."""
    if condition is None:
        return True
    results = []
    for part in condition.split("&&"):
        match = _CONDITION.match(part.strip())
        assert match, f"condition the test does not understand: {part!r}"
        name, op, value = match.groups()
        results.append((inputs[name] == value) == (op == "=="))
    return all(results)


def substitute(text: str, context: dict[str, Any]) -> str:
    def value(match: re.Match[str]) -> str:
        scope, _, name = match.group(1).partition(".")
        if scope == "steps":
            step, _, output = name.partition(".outputs.")
            return str(context["steps"].get(step, {}).get(output, ""))
        return str(context[scope][name])

    return _EXPR.sub(value, text)


def fake_python(directory: Path, log: Path) -> Path:
    """An interpreter that logs pip installs, and the other command lines it runs with
    ppc_verify from this source tree (in ``log`` + ``.runs``)."""
    path = directory / "python"
    path.write_text(
        "#!/usr/bin/env bash\n"
        f'if [ "$1 $2" = "-m pip" ]; then printf "%s\\n" "$*" >> {log}; exit 0; fi\n'
        f'printf "%s\\n" "$*" >> {log}.runs\n'
        f'PYTHONPATH={ROOT} exec {sys.executable} "$@"\n',
        encoding="utf-8",
    )
    path.chmod(0o755)
    return path


def run_action(repo: Path, given: dict[str, str], tmp_path: Path) -> dict[str, Any]:
    """Run the action's steps in ``repo``; returns inputs, step outputs, results and logs."""
    log = tmp_path / "pip.log"
    inputs = {name: str(spec.get("default", "")) for name, spec in ACTION["inputs"].items()}
    inputs.update(python=str(fake_python(tmp_path, log)), **given)
    context: dict[str, Any] = {"inputs": inputs, "github": {"action_path": str(ROOT)}, "steps": {}}
    ran: list[dict[str, Any]] = []
    for step in ACTION["runs"]["steps"]:
        if not evaluate(step.get("if"), inputs):
            continue
        if "uses" in step:
            ran.append({"name": step["name"], "uses": step["uses"],
                        "with": {k: substitute(str(v), context) for k, v in step["with"].items()}})
            continue
        assert step["shell"] == "bash"
        output = tmp_path / f"output-{len(ran)}"
        output.touch()
        env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "FORCE_COLOR")}
        env.update({k: substitute(str(v), context) for k, v in step.get("env", {}).items()})
        env.update(GITHUB_OUTPUT=str(output), CI="true", GITHUB_ACTIONS="true")
        script = tmp_path / "step.sh"
        script.write_text(step["run"], encoding="utf-8")
        done = subprocess.run(["bash", "--noprofile", "--norc", "-eo", "pipefail", str(script)], cwd=repo,
                              env=env, capture_output=True, text=True, timeout=600)
        outputs = dict(line.split("=", 1) for line in output.read_text(encoding="utf-8").splitlines() if "=" in line)
        if "id" in step:
            context["steps"][step["id"]] = outputs
        ran.append({"name": step["name"], "code": done.returncode, "stdout": done.stdout, "stderr": done.stderr})
        if done.returncode != 0:
            break
    runs = Path(f"{log}.runs")
    return {"inputs": inputs, "steps": ran, "outputs": context["steps"],
            "pip": log.read_text(encoding="utf-8").splitlines() if log.exists() else [],
            "runs": runs.read_text(encoding="utf-8").splitlines() if runs.exists() else []}


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    """A repository with designs/good.ppc.json, designs/bad.ppc.json (C2 fails: h3 = 3), designs/bad.yaml."""
    root = tmp_path / "repo"
    (root / "designs").mkdir(parents=True)
    shutil.copy(EXAMPLE, root / "designs" / "good.ppc.json")
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["name"], data["gains"]["h3"] = "bad", 3
    (root / "designs" / "bad.ppc.json").write_text(json.dumps(data, indent=1), encoding="utf-8")
    subprocess.run(["git", "init", "-q", str(root)], check=True)
    return root


def test_inputs_are_documented() -> None:
    assert ACTION["runs"]["using"] == "composite"
    for name, spec in ACTION["inputs"].items():
        assert spec.get("description"), name
    text = (ROOT / "docs" / "ci.md").read_text(encoding="utf-8")
    for name in ACTION["inputs"]:
        assert f"`{name}`" in text, f"docs/ci.md does not document the input {name}"


@pytest.mark.slow
def test_failing_design_annotates_writes_reports_and_fails(repo: Path, tmp_path: Path) -> None:
    run = run_action(repo, {"paths": "designs/", "args": "--no-simulate", "upload-sarif": "true",
                            "upload-artifact": "true", "html": "report.html"}, tmp_path)
    names = [s["name"] for s in run["steps"]]
    assert names == ["Install ppc-verify", "Check the designs", "Upload SARIF to code scanning",
                     "Attach the reports", "Gate on the verdict"]
    # one check run writes every report, with the action's args (no second validation for the HTML)
    assert run["runs"] == ["-m ppc_verify check --format github --write junit=ppc-verify-junit.xml "
                           "--write sarif=ppc-verify.sarif --write html=report.html --no-simulate designs/"]
    # the yaml extra: a YAML design in a checked folder must be read, not refused for want of PyYAML
    assert run["pip"] == [f"-m pip install --disable-pip-version-check --quiet {ROOT}[yaml]"]
    check = run["steps"][1]
    assert check["code"] == 0                                   # the gate, not this step, fails the job
    annotations = [line for line in check["stdout"].splitlines() if line.startswith("::error")]
    assert annotations == [line for line in annotations if "file=designs/bad.ppc.json,title=ppc-verify C2" in line]
    assert len(annotations) == 1
    assert run["outputs"]["check"] == {"exit-code": "1", "junit": "ppc-verify-junit.xml", "sarif": "ppc-verify.sarif",
                                       "html": "report.html"}
    suite = ET.parse(repo / "ppc-verify-junit.xml").getroot()
    assert (suite.get("tests"), suite.get("failures")) == ("2", "1")
    log = json.loads((repo / "ppc-verify.sarif").read_text(encoding="utf-8"))
    jsonschema.Draft4Validator(SARIF_SCHEMA).validate(log)
    assert [(r["ruleId"], r["locations"][0]["physicalLocation"]["artifactLocation"]["uri"])
            for r in log["runs"][0]["results"]] == [("C2", "designs/bad.ppc.json")]
    page = (repo / "report.html").read_text(encoding="utf-8")
    assert '<p id="summary">2 designs: 1 pass, 1 fail, 0 invalid</p>' in page
    assert page.count('data-verdict="fail"') == 1 and page.count('data-verdict="pass"') == 1
    upload, artifact = run["steps"][2], run["steps"][3]
    assert upload["uses"].startswith("github/codeql-action/upload-sarif@")
    assert upload["with"] == {"sarif_file": "ppc-verify.sarif", "category": "ppc-verify"}
    assert artifact["uses"].startswith("actions/upload-artifact@")
    assert artifact["with"]["path"].split() == ["ppc-verify-junit.xml", "ppc-verify.sarif", "report.html"]
    assert run["steps"][-1]["code"] == 1


def test_passing_designs_from_the_configuration(repo: Path, tmp_path: Path) -> None:
    (repo / "designs" / "bad.ppc.json").unlink()
    (repo / "pyproject.toml").write_text('[tool.ppc-verify]\npaths = ["designs"]\nno-simulate = true\n',
                                         encoding="utf-8")
    run = run_action(repo, {"install": "false", "junit": "", "sarif": "out/results.sarif"}, tmp_path)
    assert run["pip"] == []
    assert [s["name"] for s in run["steps"]] == ["Check the designs", "Gate on the verdict"]
    # the folder out/ does not exist: check refuses before the work, and the gate says invalid
    assert run["outputs"]["check"]["exit-code"] == "2" and run["steps"][-1]["code"] == 2
    (repo / "out").mkdir()
    run = run_action(repo, {"install": "false", "junit": "", "sarif": "out/results.sarif"}, tmp_path)
    assert run["outputs"]["check"] == {"exit-code": "0", "junit": "", "sarif": "out/results.sarif", "html": ""}
    assert run["steps"][-1]["code"] == 0
    assert json.loads((repo / "out" / "results.sarif").read_text(encoding="utf-8"))["runs"][0]["results"] == []


def test_paths_with_globs_and_newlines(repo: Path, tmp_path: Path) -> None:
    run = run_action(repo, {"install": "false", "paths": "designs/good*.json\n  designs/bad.ppc.json",
                            "args": "--no-simulate --jobs 2"}, tmp_path)
    assert run["outputs"]["check"]["exit-code"] == "1"
    out = run["steps"][0]["stdout"]
    assert "2 designs: 1 pass, 1 fail, 0 invalid" in out


def _workflow_snippets(text: str) -> list[str]:
    """The YAML blocks of ``text`` that use this action (``uses: your-org/ppc-verify@``)."""
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    return [b for b in blocks if "uses: your-org/ppc-verify@" in b]


@pytest.mark.parametrize("doc", ["README.md", "docs/ci.md"])
def test_documented_uses_snippets_set_up_python_first(doc: str) -> None:
    """ubuntu-24.04's system Python refuses pip installs (PEP 668) and ubuntu-22.04's is 3.10:
    every documented use of the action sets up a Python 3.11+ before it."""
    snippets = _workflow_snippets((ROOT / doc).read_text(encoding="utf-8"))
    assert snippets, f"{doc} shows no use of the action"
    for snippet in snippets:
        setup = snippet.find("uses: actions/setup-python@")
        assert 0 <= setup < snippet.find("uses: your-org/ppc-verify@"), snippet
        version = re.search(r'python-version: "3\.(\d+)"', snippet[setup:])
        assert version is not None and int(version.group(1)) >= 11, snippet


def test_html_output_and_install_are_documented() -> None:
    text = (ROOT / "docs" / "ci.md").read_text(encoding="utf-8")
    assert set(ACTION["outputs"]) == {"exit-code", "junit", "sarif", "html"}
    for name in ACTION["outputs"]:
        assert f"`{name}`" in text.split("Outputs:", 1)[1].split("\n\n", 1)[0], name
