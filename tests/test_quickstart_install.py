"""What the README's first install gives a new user: the compiled kernels
(numba) and everything the Quickstart runs, with every extra the docs name defined."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def _name(requirement: str) -> str:
    return re.split(r"[\s\[<>=!~;]", requirement, maxsplit=1)[0].lower()


def _quickstart_extras() -> set[str]:
    quickstart = (ROOT / "README.md").read_text(encoding="utf-8").split("## Quickstart", 1)[1]
    first = re.search(r"```sh\n(.*?)\n```", quickstart, re.S)
    assert first is not None
    installed = re.search(r"pip install (?:-e )?'?\.(?:\[([^\]]*)\])?'?", first.group(1))
    assert installed is not None
    return set((installed.group(1) or "").split(",")) - {""}


def test_the_quickstart_install_has_the_compiled_kernels() -> None:
    extras = PROJECT["optional-dependencies"]
    installed = {_name(r) for r in PROJECT["dependencies"]}
    for extra in _quickstart_extras():
        installed |= {_name(r) for r in extras[extra]}
    assert {"numba", "cma", "numpy", "scipy"} <= installed
    assert "numba" in {_name(r) for r in PROJECT["dependencies"]}   # also for `pip install ppc-verify`


def test_every_extra_the_docs_name_exists() -> None:
    extras = set(PROJECT["optional-dependencies"])
    named: set[str] = set()
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for group in re.findall(r"ppc-verify\[([a-z,]+)\]|\.\[([a-z,]+)\]", doc.read_text(encoding="utf-8")):
            named |= {e for part in group for e in part.split(",") if e}
    assert named and named <= extras, named - extras
