"""The falsifier on a real Dask cluster (a scheduler and two workers as processes on 127.0.0.1)
gives the same result as the local run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

import ppc_verify as pv
from tests.test_falsify import compatible_design

ROOT = Path(__file__).resolve().parent.parent


def _stop(proc: subprocess.Popen[bytes]) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=20)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[str]:
    """A scheduler on 127.0.0.1 (port chosen by the OS) and two single-threaded workers."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    scheduler_file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [subprocess.Popen([*dask, "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(scheduler_file)], env=env, cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() or not scheduler_file.read_text().strip():
            assert time.monotonic() < deadline, "the Dask scheduler did not start"
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(scheduler_file),
                 "--nworkers", "1", "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"],
                env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            ))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for proc in reversed(procs):
            _stop(proc)


@pytest.mark.slow
def test_dask_run_equals_local_run(cluster: str) -> None:
    design = compatible_design(horizon=1)
    options = {"budget": 300, "max_sims": 12, "seed": 9, "population": 6, "batch": 3, "region": 0.6}
    local = pv.falsify(design, **options).to_json()  # type: ignore[arg-type]
    remote = pv.falsify(design, dask_scheduler=cluster, **options).to_json()  # type: ignore[arg-type]
    assert remote["search"]["engine"] == f"dask scheduler {cluster}"
    for key in ("status", "min_robustness", "simulations", "initial_state", "counts", "t_event", "edge"):
        assert remote[key] == local[key]
    assert [h["best_robustness"] for h in remote["history"]] == [h["best_robustness"] for h in local["history"]]


def test_unreachable_scheduler_is_an_input_error() -> None:
    with pytest.raises(pv.InputError, match="Dask scheduler"):
        pv.falsify(pv.load_design(ROOT / "examples" / "hou-cheng-2024.json"), dask_scheduler="nosuchprotocol://127.0.0.1:1",
                   max_sims=2, population=2)
