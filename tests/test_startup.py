"""The import discipline of start-up (docs/performance.md, "Start-up"): a command imports only what
it uses. Not timed — each test asserts which modules a fresh interpreter has loaded
(``sys.modules``), so it cannot flake under load; ``benchmarks/bench_startup.py`` measures the time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"

# packages that no start-up path below may load (each is loaded where it is used): python-flint
# (and mpmath) neither, as F1's closed form of these designs is decided exactly, without arb
# (tests/test_f1_exact_peak.py); multiprocessing only for check --jobs over several files
NEVER_AT_START = ("sympy", "scipy", "cvxpy", "matplotlib", "numba", "flint", "mpmath", "multiprocessing")


def _loaded_after(code: str) -> dict[str, object]:
    """Run ``code`` in a fresh interpreter of this tree; it leaves a JSON dict in ``out``, printed."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    program = f"import json, sys\n{code}\nprint(json.dumps(out))\n"
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, cwd=ROOT,
                          env=env, timeout=300, check=True)
    result: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def _small_design(folder: Path) -> Path:
    """The compatible example with both funnels of the exponential family (as bench_startup.py)."""
    data = json.loads(EXAMPLE.read_text())
    data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
    path = folder / "small.json"
    path.write_text(json.dumps(data))
    return path


def test_import_ppc_verify_loads_no_numeric_package_and_builds_no_model() -> None:
    out = _loaded_after(
        "import ppc_verify\n"
        "out = {'modules': sorted(m for m in sys.modules if m.split('.')[0] in "
        "('numpy', 'sympy', 'flint', 'mpmath', 'scipy', 'cvxpy', 'matplotlib', 'numba')),\n"
        "       'ppc': sorted(m for m in sys.modules if m.startswith('ppc_verify.')),\n"
        "       'design_built': ppc_verify.Design.__pydantic_complete__}"
    )
    assert out["modules"] == []
    assert out["design_built"] is False   # the Design model is built when a design is first validated
    loaded = out["ppc"]
    assert isinstance(loaded, list)
    for family in ("ppc_verify.report", "ppc_verify.cli", "ppc_verify.verdict", "ppc_verify.theorem",
                   "ppc_verify.simulation", "ppc_verify.synthesis", "ppc_verify.falsification"):
        assert not [m for m in loaded if m == family or m.startswith(family + ".")], family


def test_a_loaded_design_equals_itself_and_builds_its_arrays_on_the_way() -> None:
    # loading builds the edge arrays (numpy) and the model, once; the design is usable afterwards
    out = _loaded_after(
        "import ppc_verify as pv\n"
        f"d = pv.load_design({str(EXAMPLE)!r})\n"
        "out = {'built': pv.Design.__pydantic_complete__, 'edges': d.graph_edges('G1').tolist(),"
        " 'equal': d == pv.load_design(" + repr(str(EXAMPLE)) + ")}"
    )
    assert out == {"built": True, "edges": [[1, 2], [3, 4]], "equal": True}


@pytest.mark.parametrize("which", ["exponential funnels", "compatible example"])
def test_check_no_simulate_of_a_small_design_loads_only_what_it_uses(which: str, tmp_path: Path) -> None:
    design = _small_design(tmp_path) if which == "exponential funnels" else EXAMPLE
    out = _loaded_after(
        "import contextlib, io\n"
        "from ppc_verify.cli._main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    code = main(['check', '--no-simulate', '--no-config', {str(design)!r}])\n"
        "out = {'code': code, 'modules': sorted(m for m in sys.modules if m.split('.')[0] in "
        f"{NEVER_AT_START!r}),\n"
        "       'other_commands': sorted(m for m in sys.modules if m in ('ppc_verify.cli._synthesize', "
        "'ppc_verify.cli._simulate', 'ppc_verify.cli._falsify', 'ppc_verify.cli._alpha', "
        "'ppc_verify.cli._schema') or m.startswith(('ppc_verify.synthesis.', 'ppc_verify.report._html')))}"
    )
    assert out == {"code": 0, "modules": [], "other_commands": []}


def test_version_imports_no_command() -> None:
    out = _loaded_after(
        "import contextlib, io\n"
        "from ppc_verify.cli._main import main\n"
        "text = io.StringIO()\n"
        "with contextlib.redirect_stdout(text):\n"
        "    try:\n"
        "        main(['--version'])\n"
        "    except SystemExit as exc:\n"
        "        code = exc.code\n"
        "out = {'code': code, 'text': text.getvalue(), 'commands': sorted(m for m in sys.modules if "
        "m.startswith('ppc_verify.cli.') and m not in ('ppc_verify.cli._main', 'ppc_verify.cli._streams')), "
        "'numpy': 'numpy' in sys.modules}"
    )
    from ppc_verify import __version__

    assert out == {"code": 0, "text": f"ppc-verify {__version__}\n", "commands": [], "numpy": False}


def test_the_parser_of_one_command_is_the_parser_of_the_whole_line() -> None:
    # a named command builds only its own sub-parser: its help, and the list of command names
    # (read by the configuration), are those of the full parser
    import argparse

    from ppc_verify.cli import COMMANDS, build_parser

    def subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
        action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        return dict(action.choices)

    full = subparsers(build_parser())
    assert list(full) == list(COMMANDS)
    for name in COMMANDS:
        lazy = subparsers(build_parser(name))
        assert list(lazy) == list(full)
        assert lazy[name].format_help() == full[name].format_help(), name
