"""``simulate --save OUT.mat``: the MATLAB file holds the same trajectories as the ``.npz``
export of the same simulation, under valid MATLAB names, and is written atomically."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import ppc_verify as pv
from ppc_verify.cli import main
from ppc_verify.report import save_simulation

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"


@pytest.fixture(scope="module")
def result() -> pv.SimulationResult:
    return pv.simulate(pv.load_design(EXAMPLE), horizon=1, keep_trajectories=True)


def test_mat_matches_npz(result: pv.SimulationResult, tmp_path: Path) -> None:
    save_simulation(result, tmp_path / "run.mat")
    save_simulation(result, tmp_path / "run.npz")
    mat = scipy.io.loadmat(tmp_path / "run.mat")
    npz = np.load(tmp_path / "run.npz")
    names = [k for k in mat if not k.startswith("__")]
    assert all(re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,62}", k) for k in names)
    np.testing.assert_array_equal(mat["t"].ravel(), npz["t"])
    for key in ("x", "v", "yhat", "zhat"):
        np.testing.assert_array_equal(mat[key].reshape(npz[key].shape), npz[key])
    np.testing.assert_array_equal(mat["active"].astype(bool), npz["active"])
    np.testing.assert_array_equal(mat["edges"], npz["edges"])
    assert str(mat["status"][0]) == "ok" and float(mat["horizon"][0, 0]) == 1.0
    assert mat["x"].shape == (len(npz["t"]), 5, 1)


def test_cli_save_mat(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "traj.mat"
    assert main(["simulate", str(EXAMPLE), "--horizon", "1", "--save", str(out)]) == 0
    assert f"wrote trajectories to {out}" in capsys.readouterr().out
    assert scipy.io.loadmat(out)["x"].shape[1:] == (5, 1)


def test_a_failed_write_leaves_the_old_file(
    result: pv.SimulationResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "keep.mat"
    out.write_bytes(b"old")

    def broken(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(scipy.io, "savemat", broken)
    with pytest.raises(OSError, match="disk full"):
        save_simulation(result, out)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.mat"]
