"""MATLAB export of a simulation (``simulate --save OUT.mat``), written atomically.

The variables (MATLAB names, double arrays unless stated): ``t`` (T×1), ``x`` and ``v``
(T×N×d), ``yhat`` and ``zhat`` (T×M×d, normalized errors of every edge, 0 where inactive),
``active`` (T×M, uint8 0/1), ``edges`` (M×2, agents numbered from 1 as in the design),
``switching_instants`` (K×1), ``edge_max_abs_yhat`` and ``edge_max_abs_zhat`` (M×1),
``horizon``, ``status`` and ``message`` (char), and ``u`` (T×N×d, the control input). See docs/cli.md, "simulate".
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_path

if TYPE_CHECKING:
    from ..simulation import SimulationResult, Trajectories

__all__ = ["mat_variables", "save_mat"]


def mat_variables(result: SimulationResult, traj: Trajectories) -> dict[str, Any]:
    """The arrays of a ``.mat`` export, by MATLAB variable name."""
    m = len(result.edges)
    yhat, zhat, active = traj.normalized_errors(m)
    return {
        "t": np.asarray(traj.times, dtype=float).reshape(-1, 1),
        "x": traj.x,
        "v": traj.v,
        "yhat": yhat,
        "zhat": zhat,
        "active": active.astype(np.uint8),
        "edges": np.asarray(result.edges, dtype=float).reshape(m, 2),
        "switching_instants": np.asarray(traj.switching_instants, dtype=float).reshape(-1, 1),
        "edge_max_abs_yhat": np.asarray(result.edge_max_abs_yhat, dtype=float).reshape(-1, 1),
        "edge_max_abs_zhat": np.asarray(result.edge_max_abs_zhat, dtype=float).reshape(-1, 1),
        "horizon": float(result.horizon),
        "status": str(result.status),
        "message": str(result.message),
        "u": np.zeros_like(traj.x) if traj.u is None else traj.u,
    }


def save_mat(result: SimulationResult, traj: Trajectories, path: str | Path) -> Path:
    """Write the trajectories to a MATLAB ``.mat`` file (version 5, compressed), atomically."""
    from scipy.io import savemat

    out = Path(path)
    with atomic_path(out, suffix=".mat") as temporary:
        savemat(temporary, mat_variables(result, traj), do_compression=True)
    return out
