"""The layers of the package: the import-linter contract in pyproject.toml holds (counting imports
inside functions and under TYPE_CHECKING), it catches an upward import, and docs/architecture.md
states the same layer order, in its picture and in its copy of the contract.

White-box test: it names modules of the import graph.
"""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import grimp
import pytest
from importlinter import cli as importlinter_cli

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = ROOT / "pyproject.toml"
ARCHITECTURE = ROOT / "docs" / "architecture.md"


def _contract() -> dict[str, object]:
    config = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["tool"]["importlinter"]
    assert config["exclude_type_checking_imports"] is False
    (contract,) = [c for c in config["contracts"] if c["id"] == "layers"]
    return dict(contract)


def _layers() -> list[str]:
    layers = _contract()["layers"]
    assert isinstance(layers, list)
    return [" ".join(str(layer).split()) for layer in layers]


def _names(layer: str) -> list[str]:
    return [name.strip() for name in re.split(r"[|:]", layer)]


def test_the_layers_contract_holds(capsys: pytest.CaptureFixture[str]) -> None:
    status = importlinter_cli.lint_imports(config_filename=str(PYPROJECT), no_cache=True)
    out = capsys.readouterr().out
    assert status == importlinter_cli.EXIT_STATUS_SUCCESS, out
    assert "ppc_verify layers KEPT" in out


def test_every_module_of_the_package_is_in_a_layer() -> None:
    """The contract is exhaustive; this says the same without import-linter's wording: every
    top-level module and subpackage of ppc_verify is named in exactly one layer."""
    package = ROOT / "ppc_verify"
    children = {p.stem for p in package.glob("*.py") if p.stem != "__init__"}
    children |= {p.name for p in package.iterdir() if (p / "__init__.py").exists()}
    named = [name for layer in _layers() for name in _names(layer)]
    assert sorted(named) == sorted(children)
    assert _contract()["exhaustive"] is True


def test_deferred_imports_count() -> None:
    """The graph the contract checks contains an import made inside a function body (verdict's
    deferred import of the falsifier) and one made only under TYPE_CHECKING (verdict's
    `Construction`): a deferred upward import would break the contract."""
    graph = grimp.build_graph("ppc_verify", cache_dir=None)
    deferred = graph.get_import_details(importer="ppc_verify.verdict._check", imported="ppc_verify.falsification")
    assert deferred, "the deferred import of the falsifier is not in the graph"
    typing_only = graph.get_import_details(importer="ppc_verify.verdict._check", imported="ppc_verify.theorem")
    assert any("Construction" in d["line_contents"] for d in typing_only)


def test_an_upward_import_breaks_the_contract(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The contract as written catches an upward import made inside a function: a copy of the
    package in which a design module imports the simulation in a function body fails it."""
    import shutil
    import sys

    shutil.copytree(ROOT / "ppc_verify", tmp_path / "ppc_verify", ignore=shutil.ignore_patterns("__pycache__"))
    with (tmp_path / "ppc_verify" / "design" / "_signal.py").open("a", encoding="utf-8") as f:
        f.write("\n\ndef _upward() -> None:\n    from ..simulation import simulate  # noqa: F401\n")
    shutil.copy(PYPROJECT, tmp_path / "pyproject.toml")
    monkeypatch.chdir(tmp_path)  # import-linter puts the working directory first on sys.path
    monkeypatch.setattr(sys, "path", list(sys.path))
    saved = {name: module for name, module in sys.modules.items() if name.split(".")[0] == "ppc_verify"}
    for name in saved:
        monkeypatch.delitem(sys.modules, name)
    try:
        status = importlinter_cli.lint_imports(config_filename=str(tmp_path / "pyproject.toml"), no_cache=True)
    finally:
        for name in [n for n in sys.modules if n.split(".")[0] == "ppc_verify" and n not in saved]:
            del sys.modules[name]
    out = capsys.readouterr().out
    assert status == importlinter_cli.EXIT_STATUS_ERROR, out
    assert "ppc_verify.design is not allowed to import ppc_verify.simulation" in out
    assert "ppc_verify.design._signal -> ppc_verify.simulation" in out


def _picture_layers(text: str) -> list[str]:
    """The layers of the picture in docs/architecture.md, "Layers": one box row each, the
    name first (``│ falsification | synthesis   │ what it holds``)."""
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    picture = section.split("```text", 1)[1].split("```", 1)[0]
    rows = re.findall(r"^\s*│ ([^│]+?)\s*│", picture, flags=re.M)
    return [" ".join(row.split()) for row in rows]


def _documented_contract(text: str) -> list[str]:
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    block = section.split("```toml", 1)[1].split("```", 1)[0]
    layers = tomllib.loads(block)["tool"]["importlinter"]["contracts"][0]["layers"]
    return [" ".join(str(layer).split()) for layer in layers]


def test_docs_state_the_contract() -> None:
    text = ARCHITECTURE.read_text(encoding="utf-8")
    assert _picture_layers(text) == _layers()
    assert _documented_contract(text) == _layers()


HEAVY = {"numpy", "scipy", "sympy", "cvxpy", "pydantic", "flint", "matplotlib", "numba"}
"""The third-party packages whose import costs time (python-flint is imported as ``flint``)."""


def _documented_import_cost() -> tuple[set[str], set[str]]:
    """What docs/api.md says ``import ppc_verify`` loads, and what it says it does not."""
    text = " ".join((ROOT / "docs" / "api.md").read_text(encoding="utf-8").split())
    found = re.search(r"`import ppc_verify` loads (.+?) \([^)]*\) and none of (.+?); ", text)
    assert found, "docs/api.md no longer says what `import ppc_verify` loads"

    def names(words: str) -> set[str]:
        listed = re.split(r",\s*|\s+or\s+|\s+and\s+", words)
        return {"flint" if w.strip() == "python-flint" else w.strip() for w in listed if w.strip()}

    return names(found.group(1)), names(found.group(2))


def test_import_cost_is_what_the_api_page_says() -> None:
    import subprocess
    import sys

    loads, not_loaded = _documented_import_cost()
    assert loads | not_loaded == HEAVY and not loads & not_loaded
    code = f"import sys, ppc_verify; print(sorted(m for m in {sorted(HEAVY)!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert set(ast.literal_eval(out.stdout)) == loads


def test_readme_lists_every_module_of_every_layer() -> None:
    """README's "What is where": one row per subpackage (and one for the bottom modules), naming
    exactly the modules that exist, in the contract's order from top to bottom."""
    rows = {}
    for line in (ROOT / "README.md").read_text(encoding="utf-8").splitlines():
        if found := re.match(r"\| (?:`(\w+)/`|(bottom)) \|", line):
            rows[found.group(1) or found.group(2)] = set(re.findall(r"`(_[a-z0-9_]+)`", line.split("|")[3]))
    package = ROOT / "ppc_verify"
    subpackages = [n for layer in _layers() for n in _names(layer) if (package / n / "__init__.py").exists()]
    assert [name for name in rows if name != "bottom"] == subpackages
    for name in subpackages:
        assert rows[name] == {p.stem for p in (package / name).glob("_*.py") if p.stem != "__init__"}, name
    assert rows["bottom"] == {p.stem for p in package.glob("_*.py") if p.stem not in ("__init__", "__main__")}


def test_callers_outside_a_subpackage_import_its_face() -> None:
    """An import from one subpackage into another names the other's face (``ppc_verify.design``),
    never one of its private modules; the root package registers the notebook renderers."""
    graph = grimp.build_graph("ppc_verify", cache_dir=None)
    allowed = {("ppc_verify", "ppc_verify.report._notebook")}
    crossing = []
    for importer in graph.modules:
        for imported in graph.find_modules_directly_imported_by(importer):
            a, b = importer.split("."), imported.split(".")
            if len(b) > 2 and (len(a) < 2 or a[1] != b[1]) and (importer, imported) not in allowed:
                crossing.append(f"{importer} -> {imported}")
    assert crossing == []


def test_importing_every_face_loads_nothing_heavy() -> None:
    """The faces are lazy: importing all of them loads no more third-party packages than
    ``import ppc_verify`` does; every name a face lists then loads."""
    import subprocess
    import sys

    faces = [p.parent.name for p in sorted((ROOT / "ppc_verify").glob("*/__init__.py"))]
    code = (
        "import importlib, sys, ppc_verify\n"
        f"before = {{m for m in {sorted(HEAVY)!r} if m in sys.modules}}\n"
        f"faces = [importlib.import_module('ppc_verify.' + f) for f in {faces!r}]\n"
        f"after = {{m for m in {sorted(HEAVY)!r} if m in sys.modules}}\n"
        "assert after == before, sorted(after - before)\n"
        "for face in faces:\n"
        "    for name in face.__all__:\n"
        "        getattr(face, name)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


PRIVATE_TEST_SHARE = 0.25
"""At most this share of the test modules may import a private module of ppc_verify (the rest go
through the faces, so a private module can be reorganized without touching them)."""


def _is_private_module(dotted: str) -> bool:
    """A module path with a component ``_x`` other than ``__main__``."""
    return any(part.startswith("_") and part != "__main__" for part in dotted.split("."))


def _is_private_name(name: str) -> bool:
    """A name ``_x`` (a dunder such as ``__version__`` is public)."""
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_imports(source: str) -> list[str]:
    """The private ``ppc_verify`` modules and names a test module's source imports, anywhere in it
    (at the top, inside functions, under ``if``): ``import ppc_verify.x._y``, ``from ppc_verify.x._y
    import z`` and ``from ppc_verify.x import _y`` (a private name, or module, of a face)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "ppc_verify" and _is_private_module(a.name)]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] != "ppc_verify":
                continue
            if _is_private_module(node.module):
                found.append(node.module)
            else:
                found += [f"{node.module}.{a.name}" for a in node.names if _is_private_name(a.name)]
    return found


def test_private_imports_are_found() -> None:
    """The counter on hand-written sources: every spelling of a private import, and none of a face's."""
    assert private_imports("import ppc_verify.design._model as m\n") == ["ppc_verify.design._model"]
    assert private_imports("from ppc_verify._numbers import parse_exact\n") == ["ppc_verify._numbers"]
    assert private_imports("from ppc_verify.simulation import simulate, _batch\n") == ["ppc_verify.simulation._batch"]
    assert private_imports("def f():\n    if True:\n        from ppc_verify.cli._main import main\n") == [
        "ppc_verify.cli._main"]
    faces = (
        "import ppc_verify\nimport ppc_verify as pv\nfrom ppc_verify import __version__, check\n"
        "from ppc_verify.design import Design\nfrom ppc_verify.__main__ import main\nfrom . import _helpers\n"
        "from _pytest import monkeypatch\n"
    )
    assert private_imports(faces) == []


def test_most_test_modules_import_only_faces() -> None:
    """At most a quarter of the test modules (tests/**/test_*.py) import a private module of the
    package; the rest use the faces. A white-box test says so in its docstring."""
    modules = sorted((ROOT / "tests").rglob("test_*.py"))
    offenders = {}
    for path in modules:
        found = private_imports(path.read_text(encoding="utf-8"))
        if found:
            offenders[str(path.relative_to(ROOT))] = sorted(set(found))
    listing = "\n".join(f"  {name}: {', '.join(found)}" for name, found in sorted(offenders.items()))
    assert len(offenders) <= PRIVATE_TEST_SHARE * len(modules), (
        f"{len(offenders)} of {len(modules)} test modules import private ppc_verify modules "
        f"(at most {PRIVATE_TEST_SHARE:.0%}):\n{listing}"
    )
    undeclared = [
        name for name in offenders
        if "white-box" not in (ast.get_docstring(ast.parse((ROOT / name).read_text(encoding="utf-8"))) or "").lower()
    ]
    assert undeclared == [], f"test modules importing private modules without saying they are white-box: {undeclared}"
