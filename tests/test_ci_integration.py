"""The CI gate: many files per run, JUnit and GitHub output, ``--output``, ``--jobs``,
globs; the published JSON Schemas; the recipes of docs/ci.md; the pre-commit hook.

The pre-commit tests install the hook the way a user's pre-commit does, from a git repository:
a snapshot of this working tree (tracked files plus untracked files that are not ignored,
committed into a fresh repository under ``tmp_path``), so they test the code as it is, committed
or not. ``pre-commit`` then builds an isolated environment and pip-installs ppc-verify and its
dependencies into it (about a minute each), hence ``slow``.
"""

from __future__ import annotations

import contextlib
import copy
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from ppc_verify.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
"""A passing design: the paper's example with compatible funnels (the paper's own fails F1)."""
PAPER = ROOT / "examples" / "hou-cheng-2024.json"
CASES = ROOT / "tests" / "cases"
SCHEMAS = ROOT / "schemas"
CI_DOC = ROOT / "docs" / "ci.md"


def example_data() -> dict[str, Any]:
    return json.loads(EXAMPLE.read_text(encoding="utf-8"))


def variant(name: str, **gains: Any) -> dict[str, Any]:
    """The passing design under another name, with some gains changed."""
    data = example_data()
    data["name"] = name
    data["gains"].update(gains)
    return data


@dataclass
class Tree:
    """A folder of design files in nested subdirectories, with the verdict each should get."""

    root: Path
    verdicts: dict[str, str] = field(default_factory=dict)   # path as the CLI prints it -> verdict

    def add(self, relative: str, content: dict[str, Any] | str, verdict: str) -> Path:
        path = self.root / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        text = content if isinstance(content, str) else json.dumps(content, indent=1)
        path.write_text(text, encoding="utf-8")
        self.verdicts[str(path)] = verdict
        return path

    def with_verdict(self, verdict: str) -> list[str]:
        return sorted(p for p, v in self.verdicts.items() if v == verdict)


@pytest.fixture
def tree(tmp_path: Path) -> Tree:
    """Six designs: three pass, two fail C2 (one by slack exactly 0), one is not JSON."""
    t = Tree(tmp_path / "designs")
    t.add("a-paper.json", example_data(), "pass")
    t.add("nested/b-c2-fails.json", variant("b-c2-fails", h3=4), "fail")
    t.add("nested/deeper/c-rationals.json", variant("c-rationals", h5="8/5", a2="1/10"), "pass")
    # h3 - h2 = 2 h5 alpha_y = 392/125 exactly: slack 0, and a strict inequality fails
    t.add("nested/deeper/d-c2-zero-slack.json", variant("d-c2-zero-slack", h3="517/125"), "fail")
    t.add("other/e-broken.json", '{"schema_version": 1, "agents": ', "error")
    expr = variant("f-expression")
    expr["performance"]["y"] = {"expr": "(5 - 0.1)*exp(-t) + 0.1"}
    t.add("other/f-expression.json", expr, "pass")
    return t


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def run_process(argv: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``python -m ppc_verify ARGV`` in a fresh process (as CI runs it), importing this tree."""
    path = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    env = dict(os.environ, PYTHONPATH=path)
    return subprocess.run(
        [sys.executable, "-m", "ppc_verify", *argv], cwd=cwd, env=env, capture_output=True,
        text=True, timeout=timeout, check=False,
    )


# ------------------------------------------------------------------------- (a) many files


def test_junit_has_one_testcase_per_file_and_failures_exactly_for_failing_designs(
    tree: Tree, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(["check", str(tree.root), "--no-simulate", "--format", "junit"], capsys)
    assert code == 2                                    # an invalid input wins over a failure
    suite = ET.fromstring(out)
    assert suite.tag == "testsuite"
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("6", "2", "1")
    cases = suite.findall("testcase")
    assert [c.get("name") for c in cases] == sorted(tree.verdicts)       # input order: sorted paths
    for case in cases:
        verdict = tree.verdicts[case.get("name", "")]
        failures, errors = case.findall("failure"), case.findall("error")
        assert (len(failures), len(errors)) == {"pass": (0, 0), "fail": (1, 0), "error": (0, 1)}[verdict]
        if failures:
            assert "C2" in (failures[0].get("message") or "")
            assert "C2 fails" in (failures[0].text or "") and "slack" in (failures[0].text or "")
        if errors:
            assert "not valid JSON" in (errors[0].text or "")


def test_github_format_emits_one_error_per_non_passing_design(
    tree: Tree, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(["check", str(tree.root), "--no-simulate", "--format", "github"], capsys)
    assert code == 2
    commands = [line for line in out.splitlines() if line.startswith("::")]
    assert len(commands) == 3 and all(line.startswith("::error file=") for line in commands)
    named = [re.match(r"::error file=([^,]+),title=([^:]+)::", line) for line in commands]
    assert all(named)
    files = [m.group(1) for m in named if m]
    assert files == [p for p in sorted(tree.verdicts) if tree.verdicts[p] != "pass"]   # in input order
    titles = {m.group(1): m.group(2) for m in named if m}
    for path in tree.with_verdict("fail"):
        assert titles[path] == "ppc-verify C2"
    assert titles[tree.with_verdict("error")[0]] == "ppc-verify invalid input"
    # the text report follows, with the summary
    assert out.rstrip().splitlines()[-1] == "6 designs: 3 pass, 2 fail, 1 invalid"


def test_summary_line_and_exit_code_of_the_worst_input(
    tree: Tree, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(["check", str(tree.root), "--no-simulate"], capsys)
    assert code == 2 and out.rstrip().splitlines()[-1] == "6 designs: 3 pass, 2 fail, 1 invalid"
    files = [*tree.with_verdict("pass"), *tree.with_verdict("fail")]
    code, out, _ = run(["check", "--no-simulate", *files], capsys)
    assert code == 1 and out.rstrip().splitlines()[-1] == "5 designs: 3 pass, 2 fail, 0 invalid"
    code, out, _ = run(["check", "--no-simulate", *tree.with_verdict("pass")], capsys)
    assert code == 0 and out.rstrip().splitlines()[-1] == "3 designs: 3 pass, 0 fail, 0 invalid"


@pytest.mark.parametrize("fmt", ["junit", "json", "github"])
def test_output_file_gets_the_format_and_the_terminal_the_text_report(
    fmt: str, tree: Tree, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / f"report.{fmt}"
    code, out, _ = run(
        ["check", str(tree.root), "--no-simulate", "--format", fmt, "--output", str(target)], capsys
    )
    assert code == 2
    written = target.read_text(encoding="utf-8")
    if fmt == "junit":
        assert ET.fromstring(written).get("tests") == "6"
    elif fmt == "json":
        assert [r["file"] for r in json.loads(written)] == sorted(tree.verdicts)
    else:
        assert sum(line.startswith("::error ") for line in written.splitlines()) == 3
    expected_text = run(["check", str(tree.root), "--no-simulate"], capsys)[1]
    assert out == expected_text
    assert "::error" not in out and "<?xml" not in out


def test_jobs_gives_the_same_reports_in_the_same_order(tree: Tree, tmp_path: Path) -> None:
    reports = []
    for jobs in ("1", "2"):
        argv = ["check", str(tree.root), "--no-simulate", "--format", "json", "--jobs", jobs]
        result = run_process(argv, tmp_path)
        assert result.returncode == 2, result.stderr
        assert "Traceback" not in result.stderr
        reports.append(json.loads(result.stdout))
    assert reports[0] == reports[1]
    assert [r["file"] for r in reports[1]] == sorted(tree.verdicts)
    assert [r["verdict"] for r in reports[1]] == [tree.verdicts[p] for p in sorted(tree.verdicts)]


def test_globs_expand_recursively_and_sorted(tree: Tree, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["check", f"{tree.root}/**/*.json", "--no-simulate", "--format", "json"], capsys)
    assert code == 2 and [r["file"] for r in json.loads(out)] == sorted(tree.verdicts)
    nested = f"{tree.root}/nested/**/*.json"
    code, out, _ = run(["check", nested, "--no-simulate", "--format", "json"], capsys)
    files = [r["file"] for r in json.loads(out)]
    assert code == 1 and files == sorted(p for p in tree.verdicts if "/nested/" in p) and len(files) == 3
    # a file named twice (directly and through a glob) is checked once, in its first place
    first = tree.with_verdict("pass")[0]
    code, out, _ = run(["check", first, f"{tree.root}/*.json", "--no-simulate", "--format", "json"], capsys)
    assert code == 0 and json.loads(out)["file"] == first


def test_one_invocation_over_every_case_agrees_with_each_expectation(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """All of tests/cases in one run: JUnit and GitHub output say what each case's expect.json says."""
    expects = {str(path): json.loads((path.parent / "expect.json").read_text(encoding="utf-8"))
               for path in sorted(CASES.glob("*/design.json"))}
    # a case run with its own "args" (--allow-f1-warning) gives "exit_without_args" here
    expected = {path: e.get("exit_without_args", e["exit"]) for path, e in expects.items()}
    pattern = str(CASES / "*" / "design.json")
    code, out, _ = run(["check", "--no-simulate", "--format", "junit", pattern], capsys)
    assert code == max(expected.values())
    suite = ET.fromstring(out)
    got = {}
    for case in suite.findall("testcase"):
        kinds = [child.tag for child in case if child.tag in ("failure", "error")]  # not the warnings
        got[case.get("name")] = {(): 0, ("failure",): 1, ("error",): 2}[tuple(kinds)]
    assert got == expected
    assert int(suite.get("failures", "-1")) == sum(v == 1 for v in expected.values())
    assert int(suite.get("errors", "-1")) == sum(v == 2 for v in expected.values())
    code, out, _ = run(["check", "--no-simulate", "--format", "github", pattern], capsys)
    commands = [line for line in out.splitlines() if line.startswith("::")]
    annotated = [re.match(r"::error file=([^,]+),", line) for line in commands]
    assert [m.group(1) for m in annotated if m] == [p for p, v in expected.items() if v != 0]


def test_empty_directory_and_unmatched_glob_are_invalid(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    empty = tmp_path / "empty"
    (empty / "sub").mkdir(parents=True)
    (empty / "sub" / "notes.txt").write_text("not a design")
    code, out, _ = run(["check", str(empty)], capsys)
    assert code == 2 and "no design file matches" in out
    code, out, _ = run(["check", "--format", "junit", f"{tmp_path}/nothing-*.json"], capsys)
    suite = ET.fromstring(out)
    assert code == 2 and suite.get("errors") == "1" and suite.get("tests") == "1"


# ------------------------------------------------------------------------- (b) schemas


@pytest.mark.parametrize("which", ["design", "report", "certificate"])
def test_committed_schema_matches_the_models(which: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["schema", which], capsys)
    committed = (SCHEMAS / f"{which}.schema.json").read_text(encoding="utf-8")
    assert code == 0
    assert out == committed, (
        f"schemas/{which}.schema.json drifted from the models: "
        f"regenerate it with `ppc-verify schema {which} > schemas/{which}.schema.json`"
    )


def _validator(which: str) -> Any:
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((SCHEMAS / f"{which}.schema.json").read_text(encoding="utf-8"))
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


VALID_DESIGNS = [EXAMPLE, *sorted(CASES.glob("pass-*/design.json")),
                 *sorted(CASES.glob("fail-*/design.json"))]
VALID_IDS = [p.parent.name if p.name == "design.json" else p.stem for p in VALID_DESIGNS]


@pytest.mark.parametrize("path", VALID_DESIGNS, ids=VALID_IDS)
def test_design_schema_accepts_every_valid_design(path: Path) -> None:
    validator = _validator("design")
    errors = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in validator.iter_errors(
        json.loads(path.read_text(encoding="utf-8")))]
    assert not errors


def _set(data: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    data = copy.deepcopy(data)
    *parents, key = dotted.split(".")
    target = data
    for name in parents:
        target = target[name]
    target[key] = value
    return data


@pytest.mark.parametrize("dotted", ["gainz", "gains.h7", "performance.y.rho00", "performance.z.exprr",
                                    "switching.dwel_time", "initial_state.w", "simulation.horizn"])
def test_design_schema_rejects_unknown_keys(
    dotted: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = _set(example_data(), dotted, 1)     # the valid key stays: only the unknown one is wrong
    validator = _validator("design")
    assert validator.is_valid(example_data())
    assert not validator.is_valid(data), f"the schema accepts an unknown key {dotted}"
    # the tool agrees: exit 2, naming the key
    path = tmp_path / "typo.json"
    path.write_text(json.dumps(data))
    code, out, _ = run(["check", "--no-simulate", str(path)], capsys)
    assert code == 2 and dotted.rsplit(".", 1)[-1] in out


def test_report_schema_validates_what_check_prints(tree: Tree, capsys: pytest.CaptureFixture[str]) -> None:
    validator = _validator("report")
    _, out, _ = run(["check", str(tree.root), "--no-simulate", "--format", "json"], capsys)
    for report in json.loads(out):
        assert not [e.message for e in validator.iter_errors(report)], report["file"]
    code, out, _ = run(["check", str(EXAMPLE), "--format", "json"], capsys)      # with the simulation
    assert code == 0 and validator.is_valid(json.loads(out))
    code, out, _ = run(["check", str(PAPER), "--format", "json"], capsys)        # with its counterexample
    report = json.loads(out)
    assert code == 1 and report["compatibility"]["counterexample"]["status"] == "funnel-breach"
    assert not [e.message for e in validator.iter_errors(report)]


def test_certificate_schema_validates_what_synthesize_writes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "certified.json"
    code, _, err = run(["synthesize", str(ROOT / "examples" / "hou-cheng-2024-no-gains.json"),
                        "--fix", "phi=1", "--no-simulate", "--funnel-rates", "-o", str(target)], capsys)
    assert code == 0, err
    written = json.loads(target.read_text(encoding="utf-8"))
    assert _validator("design").is_valid(written)
    assert not [e.message for e in _validator("certificate").iter_errors(written["certificate"])]


# ------------------------------------------------------------------------- (d) docs/ci.md recipes


def ci_snippets() -> dict[str, str]:
    """The YAML blocks of docs/ci.md, by the file name in their first-line comment."""
    from .test_docs import fenced_blocks

    snippets: dict[str, str] = {}
    for block in fenced_blocks(CI_DOC):
        if block.language in ("yaml", "yml") and block.lines and block.lines[0].startswith("# "):
            name = block.lines[0][2:].strip()
            key = name if name not in snippets else f"{name} (override)"
            snippets[key] = "\n".join(block.lines) + "\n"
    return snippets


def sample_repository(path: Path, *, bad: bool) -> Path:
    """A project with ``designs/``: a good design, and (``bad``) one whose C2 fails."""
    (path / "designs").mkdir(parents=True)
    shutil.copy(EXAMPLE, path / "designs" / "good.ppc.json")
    if bad:
        (path / "designs" / "bad.ppc.json").write_text(json.dumps(variant("bad", h3=4), indent=1))
    return path


def _ppc_commands(lines: list[str]) -> list[list[str]]:
    import shlex

    return [shlex.split(line)[1:] for line in lines if line.strip().startswith("ppc-verify ")]


@pytest.mark.parametrize("bad", [False, True], ids=["passing", "failing"])
def test_github_actions_recipe_runs_as_written(bad: bool, tmp_path: Path) -> None:
    yaml = pytest.importorskip("yaml")
    workflow = yaml.safe_load(ci_snippets()[".github/workflows/ppc-verify.yml"])
    triggers = workflow.get("on", workflow.get(True))          # YAML 1.1 reads a bare `on` as True
    assert "pull_request" in triggers
    assert "ppc-verify @ git+" in workflow["env"]["PPC_VERIFY"]
    steps = workflow["jobs"]["designs"]["steps"]
    runs = [s for s in steps if "run" in s]
    gate, junit = [s for s in runs if s["run"].startswith("ppc-verify ")]
    assert "--format github" in gate["run"] and junit.get("if") == "always()"
    upload = next(s for s in steps if s.get("uses", "").startswith("actions/upload-artifact@"))
    assert upload.get("if") == "always()" and upload["with"]["path"] == "report.xml"

    project = sample_repository(tmp_path / "project", bad=bad)
    result = run_process(_ppc_commands([gate["run"]])[0], project)
    assert result.returncode == (1 if bad else 0), result.stdout + result.stderr
    annotations = [line.split("::")[1] for line in result.stdout.splitlines() if line.startswith("::")]
    assert annotations == (["error file=designs/bad.ppc.json,title=ppc-verify C2"] if bad else [])
    result = run_process(_ppc_commands([junit["run"]])[0], project)
    assert result.returncode == (1 if bad else 0)
    suite = ET.parse(project / upload["with"]["path"]).getroot()
    assert (suite.get("tests"), suite.get("failures")) == (("2", "1") if bad else ("1", "0"))


def test_gitlab_ci_recipe_runs_as_written(tmp_path: Path) -> None:
    yaml = pytest.importorskip("yaml")
    job = yaml.safe_load(ci_snippets()[".gitlab-ci.yml"])["ppc-verify"]
    assert job["artifacts"]["when"] == "always"
    report = job["artifacts"]["reports"]["junit"]
    assert "ppc-verify @ git+" in job["variables"]["PPC_VERIFY"]
    assert any("$PPC_VERIFY" in line for line in job["before_script"])
    (command,) = _ppc_commands(job["script"])
    project = sample_repository(tmp_path / "project", bad=True)
    result = run_process(command, project)
    assert result.returncode == 1
    assert "2 designs: 1 pass, 1 fail, 0 invalid" in result.stdout and "<?xml" not in result.stdout
    cases = ET.parse(project / report).getroot().findall("testcase")
    assert {c.get("name"): bool(c.findall("failure")) for c in cases} == {
        "designs/bad.ppc.json": True, "designs/good.ppc.json": False,
    }


def test_pre_commit_snippets_match_the_hook() -> None:
    yaml = pytest.importorskip("yaml")
    (hook,) = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text(encoding="utf-8"))
    assert hook["id"] == "ppc-verify" and hook["entry"] == "ppc-verify check"
    assert hook["files"] == r"\.ppc\.json$" and hook["language"] == "python"
    snippets = ci_snippets()
    default = yaml.safe_load(snippets[".pre-commit-config.yaml"])["repos"][0]
    override = yaml.safe_load(snippets[".pre-commit-config.yaml (override)"])["repos"][0]
    assert default["hooks"] == [{"id": "ppc-verify"}]
    assert override["hooks"][0]["id"] == "ppc-verify"
    pattern = re.compile(override["hooks"][0]["files"])
    assert pattern.search("designs/sub/x.json") and not pattern.search("other/x.json")
    assert re.search(hook["files"], "designs/good.ppc.json")
    assert not re.search(hook["files"], "designs/x.json")


# ------------------------------------------------------------------------- (c) pre-commit


def _clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("GIT_", "PRE_COMMIT"))}
    env.update(extra)
    return env


def _git(*args: str, cwd: Path) -> str:
    result = subprocess.run(
        ["git", "-c", "user.name=ppc-verify tests", "-c", "user.email=tests@example.invalid",
         "-c", "commit.gpgsign=false", "-c", "init.defaultBranch=main", *args],
        cwd=cwd, env=_clean_env(), capture_output=True, text=True, check=True, timeout=120,
    )
    return result.stdout


def _working_tree_files() -> list[str]:
    """Files of this working tree: tracked ones and untracked ones that git does not ignore."""
    if (ROOT / ".git").exists() and shutil.which("git"):
        listed = _git("ls-files", "-z", "--cached", "--others", "--exclude-standard", cwd=ROOT).split("\0")
    else:
        listed = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file()]
    skip = (".git", ".venv", "venv", "build", "dist", ".pytest_cache", ".mypy_cache", ".ruff_cache",
            ".hypothesis")
    return [
        name for name in listed
        if name and (ROOT / name).is_file()
        and not any(part.startswith(skip) or part == "__pycache__" or part.endswith(".egg-info")
                    for part in Path(name).parts)
    ]


def snapshot_repository(destination: Path) -> str:
    """Commit a copy of the working tree into a new git repository; return its HEAD commit."""
    for name in _working_tree_files():
        target = destination / name
        target.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(FileNotFoundError):     # a file deleted since it was listed
            shutil.copy2(ROOT / name, target)
    _git("init", "-q", cwd=destination)
    _git("add", "-A", cwd=destination)
    _git("commit", "-q", "--no-verify", "-m", "snapshot of the working tree", cwd=destination)
    return _git("rev-parse", "HEAD", cwd=destination).strip()


def _pre_commit(args: list[str], cwd: Path, home: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pre_commit", *args], cwd=cwd,
        env=_clean_env(PRE_COMMIT_HOME=str(home), PRE_COMMIT_COLOR="never"),
        capture_output=True, text=True, timeout=900, check=False,
    )


requires_pre_commit = pytest.mark.skipif(
    importlib.util.find_spec("pre_commit") is None or shutil.which("git") is None,
    reason="pre-commit (pip install pre-commit) and git are needed to test the hook",
)


@pytest.fixture
def hook_repository(tmp_path: Path) -> tuple[Path, str]:
    snapshot = tmp_path / "ppc-verify"
    return snapshot, snapshot_repository(snapshot)


@pytest.fixture
def project(tmp_path: Path) -> Path:
    """A user's repository with a good design, a bad design and a JSON file that is no design."""
    path = sample_repository(tmp_path / "project", bad=True)
    (path / "designs" / "notes.json").write_text("{not a design")
    _git("init", "-q", cwd=path)
    _git("add", "-A", cwd=path)
    return path


@pytest.mark.slow
@requires_pre_commit
def test_pre_commit_try_repo_passes_a_good_design_and_blocks_a_bad_one(
    hook_repository: tuple[Path, str], project: Path, tmp_path: Path
) -> None:
    snapshot, _ = hook_repository
    good = _pre_commit(["try-repo", str(snapshot), "ppc-verify", "--files", "designs/good.ppc.json"],
                       project, tmp_path / "home")
    assert good.returncode == 0, good.stdout + good.stderr
    assert re.search(r"ppc-verify check\.+Passed", good.stdout)
    bad = _pre_commit(["try-repo", str(snapshot), "ppc-verify", "--files", "designs/bad.ppc.json"],
                      project, tmp_path / "home")
    assert bad.returncode == 1, bad.stdout + bad.stderr
    assert re.search(r"ppc-verify check\.+Failed", bad.stdout)
    assert "designs/bad.ppc.json" in bad.stdout and "✗ C2" in bad.stdout and "FAIL" in bad.stdout


@pytest.mark.slow
@requires_pre_commit
def test_pre_commit_configs_of_the_docs_work(
    hook_repository: tuple[Path, str], project: Path, tmp_path: Path
) -> None:
    yaml = pytest.importorskip("yaml")
    snapshot, commit = hook_repository
    home = tmp_path / "home"                # one store: the environment is built once for both configs
    configs = {}
    for key, text in ci_snippets().items():
        if key.startswith(".pre-commit-config.yaml"):
            config = yaml.safe_load(text)
            config["repos"][0].update(repo=str(snapshot), rev=commit)   # the one line to adapt
            path = tmp_path / ("override.yaml" if "override" in key else "default.yaml")
            path.write_text(yaml.safe_dump(config))
            configs["override" if "override" in key else "default"] = path
    try:
        every = _pre_commit(["run", "-c", str(configs["default"]), "--all-files"], project, home)
        # the default pattern picks the two *.ppc.json files; notes.json is not a design file
        assert every.returncode == 1, every.stdout + every.stderr
        assert "2 designs: 1 pass, 1 fail, 0 invalid" in every.stdout and "notes.json" not in every.stdout
        default, override = str(configs["default"]), str(configs["override"])
        good = _pre_commit(["run", "-c", default, "--files", "designs/good.ppc.json"], project, home)
        assert good.returncode == 0, good.stdout + good.stderr
        skipped = _pre_commit(["run", "-c", default, "--files", "designs/notes.json"], project, home)
        assert skipped.returncode == 0 and "no files to check" in skipped.stdout
        # the override matches every JSON file under designs/ and skips the simulation
        notes = _pre_commit(["run", "-c", override, "--files", "designs/notes.json"], project, home)
        assert notes.returncode == 1, notes.stdout + notes.stderr     # pre-commit: any hook failure is 1
        assert "not valid JSON" in notes.stdout and "exit code: 2" in notes.stdout
        verbose = ["run", "-c", override, "--verbose", "--files", "designs/good.ppc.json"]
        fast = _pre_commit(verbose, project, home)
        assert fast.returncode == 0 and "simulation skipped" in fast.stdout
    finally:
        shutil.rmtree(home, ignore_errors=True)      # the hook environment is large
