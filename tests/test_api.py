"""The Python API (docs/api.md): names, types, and what the core does not import."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from fractions import Fraction

import pytest

import ppc_verify as pv

from .conftest import COMPATIBLE, EXAMPLE


def test_api_names() -> None:
    design = pv.load_design(COMPATIBLE)
    assert isinstance(design, pv.Design)
    report = pv.check(design, simulate=False)
    assert isinstance(report, pv.CheckReport)
    assert report.verdict == "pass" and report.passed
    dumped = report.model_dump()
    assert dumped["alpha_bar"]["y"]["sup"] == "49/50"
    assert dumped["compatibility"]["holds"] is True
    paper = pv.check(pv.load_design(EXAMPLE), simulate=False)  # C0-C5 hold, F1 fails at t = 0
    assert paper.verdict == "fail" and all(c.holds for c in paper.conditions)
    assert paper.alpha_bar is not None and paper.alpha_bar["y"].sup == "147/100"
    bound = pv.alpha_bar("4.9*exp(-1.5*t) + 0.1")
    assert isinstance(bound, pv.AlphaBar)
    assert bound.sup == "147/100" and bound.upper_bound == Fraction(147, 100)
    # every name of __all__ resolves (the docs import only these)
    assert all(getattr(pv, name) is not None for name in pv.__all__)
    assert {"plot_simulation", "nonpositive_set"} <= set(pv.__all__)


def test_model_validate_reads_decimals_exactly() -> None:
    data = json.loads(EXAMPLE.read_text())
    design = pv.Design.model_validate(data)
    assert design.gains.a2 == Fraction(1, 10)       # the float 0.1 means the decimal 0.1
    assert design.switching.dwell_time == Fraction(1, 10)  # type: ignore[union-attr]


def test_input_errors_carry_paths() -> None:
    data = json.loads(EXAMPLE.read_text())
    bad = copy.deepcopy(data)
    bad["graphs"]["G1"] = [[1, 6]]
    with pytest.raises(pv.InputError) as info:
        from ppc_verify.design import design_from_data

        design_from_data(bad)
    assert [str(p) for p in info.value.problems] == ["graphs.G1[0]: node 6 is outside 1..5"]
    assert isinstance(info.value, ValueError) and isinstance(info.value, pv.PPCVerifyError)


def test_check_needs_every_gain() -> None:
    data = json.loads(EXAMPLE.read_text())
    del data["gains"]["phi"]
    with pytest.raises(pv.InputError, match="gains.phi"):
        pv.check(pv.Design.model_validate(data), simulate=False)


def test_exponential_check_imports_neither_sympy_nor_cvxpy(tmp_path) -> None:  # noqa: ANN001
    data = json.loads(COMPATIBLE.read_text())
    data["performance"]["z"] = {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": 0.8}
    path = tmp_path / "d.json"
    path.write_text(json.dumps(data))
    code = (
        "import sys, ppc_verify as pv;"
        f"r = pv.check(pv.load_design({str(path)!r}), simulate=False);"
        "print(r.verdict, 'sympy' in sys.modules, 'cvxpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["pass", "False", "False"]
