"""benchmarks/mutation.py: a stale snippet is reported, never applied; the table's kill rate."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from .conftest import ROOT


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("mutation", ROOT / "benchmarks" / "mutation.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["mutation"] = module  # dataclasses resolve annotations through sys.modules
    spec.loader.exec_module(module)
    return module


def test_stale_and_ambiguous_snippets_are_reported_not_applied(tmp_path: Path) -> None:
    m = _script()
    (tmp_path / "mod.py").write_text("x = 1\nx = 1\ny = 2\n")
    for original, found in (("z = 3", 0), ("x = 1", 2)):
        outcome = m.apply_and_run(tmp_path, m.Mutant("t", "mod.py", original, "q", ("none",)), 5.0)
        assert outcome.result == "stale" and f"found {found} times" in outcome.detail
    missing = m.apply_and_run(tmp_path, m.Mutant("t", "gone.py", "a", "b", ("none",)), 5.0)
    assert missing.result == "stale"
    assert (tmp_path / "mod.py").read_text() == "x = 1\nx = 1\ny = 2\n"


def test_kill_rate_counts_only_decided_mutants() -> None:
    m = _script()
    mutant = m.Mutant("a", "f.py", "o", "r", ("t",))
    outcomes = [m.Outcome(mutant, r, 1.0) for r in ("killed", "killed (timeout)", "survived", "stale", "error")]
    text = m.table(outcomes)
    assert "kill rate 2/3 = 66.7%  (stale 1, error 1, 5 mutants)" in text


def test_every_mutant_names_existing_tests_and_files() -> None:
    m = _script()
    names = [mutant.name for mutant in m.MUTANTS]
    assert len(names) == len(set(names)) and len(names) >= 40
    for mutant in m.MUTANTS:
        assert (ROOT / mutant.file).is_file() and mutant.original != mutant.replacement
        assert all((ROOT / t.split("::")[0]).is_file() for t in mutant.tests)
