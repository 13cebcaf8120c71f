"""What the wheel ships: ``py.typed`` and the JSON Schemas (package data) with stable ``$id``s,
byte for byte what ``ppc-verify schema`` prints."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ppc_verify.cli import main
from ppc_verify.report import SCHEMA_IDS, shipped_schema_text

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("which", ["design", "report", "certificate"])
def test_schema_command_prints_the_shipped_file(which: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema", which]) == 0
    printed = capsys.readouterr().out
    assert printed == shipped_schema_text(which)
    schema = json.loads(printed)
    assert schema["$id"] == SCHEMA_IDS[which] == f"urn:ppc-verify:schema:{which}:1"


def test_root_schemas_folder_is_the_package_data() -> None:
    assert (ROOT / "schemas").resolve() == (ROOT / "ppc_verify" / "schemas").resolve()


def test_build_ships_py_typed_and_schemas(tmp_path: Path) -> None:
    """setuptools' ``build_py`` (the step that fills the wheel) from a copy of the source tree
    with the symlinked ``schemas`` folder resolved nowhere but in the package."""
    source = tmp_path / "src"
    shutil.copytree(ROOT, source, symlinks=True, ignore=shutil.ignore_patterns(
        ".git", ".venv*", "tests", "build", "*.egg-info", "__pycache__", "benchmarks", "docs"))
    out = tmp_path / "lib"
    subprocess.run(
        [sys.executable, "-c", "import setuptools; setuptools.setup()", "-q", "build_py", "--build-lib", str(out)],
        cwd=source, check=True, capture_output=True, timeout=300,
    )
    assert (out / "ppc_verify" / "py.typed").is_file()
    for which in SCHEMA_IDS:
        shipped = out / "ppc_verify" / "schemas" / f"{which}.schema.json"
        assert shipped.read_text(encoding="utf-8") == shipped_schema_text(which)
