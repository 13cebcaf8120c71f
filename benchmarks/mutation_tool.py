"""Mutation testing with a maintained tool (mutmut 3) over the verdict-carrying modules.

    python benchmarks/mutation_tool.py [TARGET ...] [--list] [--max-children N] [--keep DIR]

Not part of CI (it takes minutes per module). Each *target* is a few source files and a fast test
selection that should kill their mutants (see ``TARGETS``). For each target the script copies the
working tree (tracked and untracked files, no ``.git`` or caches) into a scratch directory,
appends a ``[tool.mutmut]`` section naming the files to mutate and the test selection to that
copy's ``pyproject.toml``, and runs ``mutmut run`` there; the working tree is never touched.
It prints, per target, the mutants killed, survived, timed out and not covered, and the kill
rate (killed + timeout) / (all but skipped and not checked); ``mutmut show NAME`` in the kept scratch directory
(``--keep``) gives a survivor's diff. Survivors judged equivalent or not worth a test are listed
with a reason in benchmarks/mutation-survivors.md. Needs ``pip install mutmut==3.10.0``.
See benchmarks/README.md ('The mutation tool run').
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_SKIP_DIRS = {".git", "__pycache__", ".mypy_cache", ".ruff_cache", ".hypothesis", ".pytest_cache",
              "build", "dist", "mutants", ".venv", ".venv-ci"}


@dataclass(frozen=True)
class Target:
    """Source files to mutate (repository paths) and the tests that should kill their mutants."""

    sources: tuple[str, ...]
    tests: tuple[str, ...]


TARGETS: dict[str, Target] = {
    "atomic": Target(("ppc_verify/_atomic.py",), ("tests/test_pins_atomic.py",)),
    "numbers": Target(("ppc_verify/design/_numbers.py",), ("tests/test_pins_numbers.py", "tests/test_numbers.py")),
    "sarif": Target(("ppc_verify/report/_sarif.py",), ("tests/test_pins_sarif.py", "tests/test_sarif.py")),
    "assumption3": Target(("ppc_verify/theorem/_assumption3.py",),
                          ("tests/test_pins_theorem.py", "tests/test_pins_theorem_a3.py",
                           "tests/test_pins_simulation.py", "tests/test_pins_a3_zero.py")),
    "breach": Target(("ppc_verify/simulation/_step_checks.py", "ppc_verify/simulation/_events.py"),
                     ("tests/test_pins_simulation.py", "tests/test_simulation_near_miss.py",
                      "tests/test_pins_breach.py", "tests/test_pins_breach_more.py",
                      "tests/test_pins_breach_whitebox.py")),
    "theorem": Target(
        ("ppc_verify/theorem/_conditions.py", "ppc_verify/theorem/_theorem1.py", "ppc_verify/theorem/_topology.py",
         "ppc_verify/theorem/_transformation.py", "ppc_verify/theorem/_alpha_bars.py"),
        ("tests/test_conditions.py", "tests/test_theorem1.py", "tests/test_topology.py",
         "tests/test_pins_theorem_conditions.py", "tests/test_pins_theorem_bars.py",
         "tests/test_pins_theorem_suggestions.py", "tests/test_pins_theorem_topology.py",
         "tests/test_pins_theorem_transformation.py", "tests/test_pins_theorem_undecided.py",
         "tests/test_pins_theorem_zero_slopes.py",
         "tests/test_transformations.py",
         # the simulations of non-log transformations take seconds each: the qualification tests stay
         "--deselect=tests/test_transformations.py::test_a_non_log_simulation_matches_an_independent_integrator",
         "--deselect=tests/test_transformations.py::test_the_batch_integrates_a_non_log_transformation_in_numpy",
         "--deselect=tests/test_transformations.py::test_the_example_with_a_non_log_transformation_passes_check",
         "--deselect=tests/test_transformations.py::test_the_counterexample_holds_whatever_the_transformation")),
    "compatibility": Target(
        ("ppc_verify/theorem/_compatibility.py", "ppc_verify/theorem/_counterexample.py"),
        ("tests/test_pins_theorem.py", "tests/test_pins_theorem_f1.py", "tests/test_compatibility.py",
         "tests/test_counterexample.py", "tests/test_pins_compat_intervals.py",
         "tests/test_pins_compat_closed.py", "tests/test_pins_compat_whitebox.py",
         "tests/test_pins_compat_counterexample.py", "tests/test_pins_compat_report.py",
         # the slow ones (simulations, a long branch-and-bound) are left out: seconds per mutant
         "--deselect=tests/test_compatibility.py::test_closed_form_agrees_with_branch_and_bound",
         "--deselect=tests/test_counterexample.py::test_paper_counterexample_breaches_and_an_independent_integrator_agrees",
         "--deselect=tests/test_counterexample.py::test_counterexample_file_round_trip",
         "--deselect=tests/test_counterexample.py::test_undecided_f1_fails_closed_or_is_a_warning_with_its_reason",
         "--deselect=tests/test_counterexample.py::test_check_no_simulate_on_the_paper_loads_neither_sympy_nor_scipy")),
    # the CLI case suite and the falsifier's search runs take minutes per mutant on a loaded machine:
    # these selections are the pins and the fast unit tests
    "verdict": Target(("ppc_verify/verdict/*.py",),
                      ("tests/test_pins_verdict.py", "tests/test_verdict_paths.py",
                       "tests/test_pins_verdict_check.py", "tests/test_pins_verdict_inputs.py",
                       "tests/test_pins_verdict_more.py", "tests/test_pins_verdict_globs.py",
                       "tests/test_pins_verdict_batch.py", "tests/test_pins_verdict_lines.py",
                       "tests/test_pins_verdict_sim.py", "tests/test_pins_verdict_name.py")),
    "falsification": Target(("ppc_verify/falsification/*.py",),
                            ("tests/test_pins_falsify.py", "tests/test_pins_falsify_search.py",
                             "tests/test_pins_falsify_objectives.py", "tests/test_pins_falsify_region.py",
                             "tests/test_pins_falsify_optimizer.py", "tests/test_pins_falsify_found.py",
                             "tests/test_pins_falsify_executors.py", "tests/test_pins_falsify_budgets.py",
                             "tests/test_pins_falsify_confirm.py",
                             "tests/test_falsify.py::test_tree_coordinates_are_the_normalized_errors",
                             "tests/test_falsify.py::test_a_cycle_in_the_first_graph_is_scaled_inside",
                             "tests/test_falsify.py::test_robustness_of_each_kind",
                             "tests/test_falsify.py::test_bad_options_are_input_errors")),
}


def _copy_tree(dest: Path) -> None:
    """The working tree (tracked and untracked, not ignored) into ``dest``."""
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, check=True,
                            capture_output=True).stdout.decode().split("\0")
    for name in filter(None, listed):
        if set(Path(name).parts) & _SKIP_DIRS:
            continue
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def _config(target: Target) -> str:
    def toml_list(items: tuple[str, ...] | list[str]) -> str:
        return "[" + ", ".join(f'"{i}"' for i in items) + "]"

    also = [p for p in ("examples", "docs", "benchmarks", "README.md", "action.yml") if (ROOT / p).exists()]
    return (
        "\n[tool.mutmut]\n"
        'source_paths = ["ppc_verify"]\n'
        f"only_mutate = {toml_list(target.sources)}\n"
        f"also_copy = {toml_list(also)}\n"
        f"pytest_add_cli_args_test_selection = {toml_list(target.tests)}\n"
        'pytest_add_cli_args = ["-p", "no:cacheprovider"]\n'
    )


_COUNTS = re.compile(r"(\d+)\s*([^\d\s]+)")


def run_target(name: str, target: Target, max_children: int, keep: Path | None) -> dict[str, int]:
    """Run mutmut on one target; the mutant counts by status."""
    scratch = Path(tempfile.mkdtemp(prefix=f"ppc-mutmut-{name}-")) if keep is None else keep / name
    scratch.mkdir(parents=True, exist_ok=True)
    try:
        _copy_tree(scratch)
        with open(scratch / "pyproject.toml", "a", encoding="utf-8") as handle:
            handle.write(_config(target))
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        env["PYTHONPATH"] = str(scratch / "mutants")  # the mutated copy, not the editable install
        (scratch / "mutants").mkdir(exist_ok=True)  # a missing sys.path entry would be cached as absent
        mutmut = [sys.executable, "-m", "mutmut"]
        subprocess.run([*mutmut, "run", "--max-children", str(max_children)], cwd=scratch, env=env,
                       stdout=subprocess.DEVNULL, check=False)
        out = subprocess.run([*mutmut, "results", "--all", "true"], cwd=scratch, env=env, capture_output=True,
                             text=True, check=False).stdout
        counts: dict[str, int] = {}
        survivors: list[str] = []
        for line in out.splitlines():
            if ":" not in line:
                continue
            mutant, status = (s.strip() for s in line.rsplit(":", 1))
            counts[status] = counts.get(status, 0) + 1
            if status == "survived":
                survivors.append(mutant)
        for mutant in survivors:
            print(f"  survived: {mutant}")
        return counts
    finally:
        if keep is None:
            shutil.rmtree(scratch, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("targets", nargs="*", help=f"targets (default: all): {', '.join(TARGETS)}")
    parser.add_argument("--list", action="store_true", help="print the targets and their test selections")
    parser.add_argument("--max-children", type=int, default=2, help="parallel mutant runs (default 2)")
    parser.add_argument("--keep", type=Path, help="keep each target's scratch copy under this directory")
    args = parser.parse_args(argv)
    unknown = [t for t in args.targets if t not in TARGETS]
    if unknown:
        parser.error(f"unknown target(s): {', '.join(unknown)}")
    if args.list:
        for name, target in TARGETS.items():
            print(f"{name}: {' '.join(target.sources)}  <-  {' '.join(target.tests)}")
        return 0
    total = {"killed": 0, "counted": 0}
    for name in args.targets or list(TARGETS):
        counts = run_target(name, TARGETS[name], args.max_children, args.keep)
        killed = counts.get("killed", 0) + counts.get("timeout", 0)
        # "not checked": the run did not reach the mutant (e.g. the clean test run failed): no score
        counted = sum(v for k, v in counts.items() if k not in ("skipped", "not checked"))
        total["killed"] += killed
        total["counted"] += counted
        rate = f"{100 * killed / counted:.0f} %" if counted else "-"
        shown = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
        print(f"{name}: {shown or 'no mutants'}; kill rate {rate}", flush=True)
    if total["counted"]:
        print(f"all: {total['killed']} of {total['counted']} killed "
              f"({100 * total['killed'] / total['counted']:.0f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
