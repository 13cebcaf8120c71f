"""Plots and files of a simulation: the paper's Figs. 2–3 and ``.npz``/``.csv`` exports.

matplotlib (the ``plot`` extra) is imported only inside `plot_simulation`, through its
object-oriented API with the Agg canvas, so the caller's pyplot backend is never touched.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TextIO

import numpy as np

from .._atomic import atomic_path, write_text_atomic
from .._errors import InputError, PPCVerifyError
from .._limits import MAX_PLOT_LINES
from ..design import Design
from ..simulation import SimulationResult, Trajectories, Which, funnel_widths

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "PlotDependencyError", "normalized_figure", "plot_format_problem", "plot_formats", "plot_simulation",
    "save_simulation", "simulation_figure",
]



class PlotDependencyError(PPCVerifyError, ImportError):
    """matplotlib is not installed."""


_NEEDS_MORE = frozenset({"pgf"})
"""Formats matplotlib names but cannot write without more software (pgf needs LaTeX)."""


def _matplotlib_figure() -> Any:
    try:
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - depends on the environment
        raise PlotDependencyError(
            "plotting needs matplotlib: pip install 'ppc-verify[plot]'"
        ) from None
    return Figure


def plot_formats() -> list[str]:
    """The file extensions :func:`plot_simulation` writes (``png``, ``pdf``, ``svg`` …)."""
    _matplotlib_figure()
    from matplotlib.backend_bases import FigureCanvasBase

    return sorted(set(FigureCanvasBase.get_supported_filetypes()) - _NEEDS_MORE)


def plot_format_problem(path: str | Path) -> str | None:
    """Why ``path`` names no image format :func:`plot_simulation` can write, or ``None``.
    Raises :class:`PlotDependencyError` without matplotlib (both checked before a run)."""
    formats = plot_formats()
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix in formats:
        return None
    what = f"unknown image format {suffix!r}" if suffix else "no file extension to choose the image format"
    return f"{path}: {what}; use one of .{', .'.join(formats)}"


def _trajectories(result: SimulationResult) -> Trajectories:
    if result.trajectories is None:
        raise InputError(
            "this result has no trajectories: simulate with keep_trajectories=True to plot or save it"
        )
    return result.trajectories


def plot_simulation(
    result: SimulationResult,
    design: Design,
    path: str | Path,
    *,
    panels: Literal["all", "relative", "states"] = "all",
    dpi: int = 150,
) -> Path:
    """Draw a simulation like the paper's figures and save it, atomically.

    Parameters
    ----------
    result
        What :func:`ppc_verify.simulate` returned for ``design``.
    design
        The simulated design (its graphs, switching and funnels are drawn).
    path
        The file to write; its suffix chooses the format (PNG, PDF, SVG …).
    panels
        ``"relative"`` is Fig. 2 (relative positions ``y_l`` with ``±ρ_y``, relative velocities
        ``z_l`` with ``±ρ_z``, each edge while it is active), ``"states"`` is Fig. 3 (positions
        and velocities of the agents) with the control input ``u_i`` of the agents with the
        largest peak below, ``"all"`` both side by side and, under them, the control input and
        the disagreement over all agents (log scale, with the consensus tolerance and time).
    dpi
        Resolution of raster formats.

    Returns
    -------
    Path
        ``path``. Switching instants are dotted vertical lines; a breach or violation is marked;
        the title carries the status.

    Raises
    ------
    InputError
        When the suffix names no format matplotlib can write.
    """
    problem = plot_format_problem(path)
    if problem:
        raise InputError(problem)
    fig = simulation_figure(result, design, panels=panels)
    out = Path(path)
    with atomic_path(out) as temporary:
        fig.savefig(temporary, dpi=dpi, format=out.suffix.lower().lstrip("."))
    return out


def simulation_figure(
    result: SimulationResult, design: Design, *, panels: Literal["all", "relative", "states"] = "all"
) -> Any:
    """The matplotlib ``Figure`` that :func:`plot_simulation` saves (Agg canvas, no pyplot)."""
    Figure = _matplotlib_figure()
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    traj = _trajectories(result)
    columns = {"all": 2, "relative": 1, "states": 1}[panels]
    rows = 2 if panels == "relative" or traj.u is None else 3
    fig = Figure(figsize=(6.4 * columns, 3.2 * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, columns, sharex=True, squeeze=False)
    if panels in ("all", "relative"):
        _relative(axes[0][0], result, design, traj, "y")
        _relative(axes[1][0], result, design, traj, "z")
    if panels in ("all", "states"):
        col = columns - 1
        _states(axes[0][col], traj.times, traj.x, "position $x_i$")
        _states(axes[1][col], traj.times, traj.v, "velocity $v_i$")
    from ._reporters import one_line

    if rows == 3 and traj.u is not None:
        _control(axes[2][0], result, traj.times, traj.u)
        if columns == 2:
            _disagreement(axes[2][1], result, design, traj)
    # the name as the text report shows it: a control character has no glyph (and no place in
    # a page), a bidirectional control would reorder the title
    _finish(fig, axes, result, traj, f"{one_line(design.name or 'design')} ({design.jacobian} J)")
    return fig


def normalized_figure(result: SimulationResult) -> Any:
    """The normalized errors ``ŷ_l = y_l/ρ_y``, ``ẑ_l = z_l/ρ_z`` of the active edges inside the
    funnel ``(-1, 1)``: the funnel plot of a result alone (no design needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    traj = _trajectories(result)
    fig = _matplotlib_figure()(figsize=(6.4, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True, squeeze=False)
    colors = _colors(len(result.edges))
    for ax, which in ((axes[0][0], "y"), (axes[1][0], "z")):
        for seg in traj.segments:
            values = seg.yhat if which == "y" else seg.zhat
            for col, union in enumerate(seg.edge_index[:MAX_PLOT_LINES]):
                for k in range(values.shape[2]):
                    ax.plot(seg.times, values[:, col, k], color=colors[int(union)], lw=0.9)
        for bound in (1.0, -1.0):
            ax.axhline(bound, color="black", lw=1.2, ls="--")
        ax.set_ylim(-1.1, 1.1)
        ax.set_title(f"normalized {'relative position' if which == 'y' else 'relative velocity'} "
                     f"$\\hat{{{which}}}_l$ in the funnel (-1, 1)", fontsize=10)
    _finish(fig, axes, result, traj, result.jacobian + " J")
    return fig


def _finish(fig: Any, axes: Any, result: SimulationResult, traj: Trajectories, name: str) -> None:
    """Switching instants, the event line, axis labels and the status title."""
    for ax in (a for row in axes for a in row):
        for t in traj.switching_instants:
            ax.axvline(t, color="0.6", lw=0.4, ls=":", zorder=0)
        if result.t_event is not None:
            ax.axvline(result.t_event, color="red", lw=1.0, ls="--", zorder=3)
        ax.set_xlim(0.0, result.horizon)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    where = ""
    if result.edge is not None and result.t_event is not None:
        where = f" — edge {result.edge}, {result.which}, t = {result.t_event:.4g}"
    fig.suptitle(
        f"{name}: {result.status}{where}\n"
        f"max |ŷ| = {result.max_abs_yhat:.3f}, max |ẑ| = {result.max_abs_zhat:.3f}",
        color="black" if result.ok else "red",
    )


def _relative(ax: Axes, result: SimulationResult, design: Design, traj: Trajectories, which: Which) -> None:
    worst = result.edge_max_abs_yhat if which == "y" else result.edge_max_abs_zhat
    shown = np.argsort(-np.where(result.edge_active, worst, -1.0), kind="stable")[:MAX_PLOT_LINES]
    shown = shown[result.edge_active[shown]]
    colors = _colors(len(result.edges))
    codes, table = funnel_widths(design, which, traj.times)
    row = 0
    wanted = {int(k) for k in shown}
    labelled: set[int] = set()
    for seg in traj.segments:
        rows = slice(row, row + len(seg.times))
        row += len(seg.times)
        values = seg.yhat if which == "y" else seg.zhat
        for col, union in enumerate(seg.edge_index):
            if int(union) not in wanted:
                continue
            rho = table[rows, codes[union]]
            for k in range(values.shape[2]):
                label = None
                if len(wanted) <= 10 and int(union) not in labelled:
                    labelled.add(int(union))
                    i, j = result.edges[int(union)]
                    label = f"edge ({i}, {j})"
                ax.plot(seg.times, values[:, col, k] * rho, color=colors[int(union)], lw=0.9, label=label)
    # the funnels: one ±ρ per distinct function among the drawn edges
    for code in sorted({int(codes[k]) for k in shown}):
        ax.plot(traj.times, table[:, code], color="black", lw=1.2, ls="--")
        ax.plot(traj.times, -table[:, code], color="black", lw=1.2, ls="--")
    _mark_event(ax, result, design, which)
    if labelled:
        ax.legend(fontsize=7, loc="upper right", ncols=2)
    label = "relative position $y_l$ and $\\pm\\rho_y$" if which == "y" else (
        "relative velocity $z_l$ and $\\pm\\rho_z$"
    )
    if len(shown) < int(result.edge_active.sum()):
        label += f" ({len(shown)} worst of {int(result.edge_active.sum())} edges)"
    ax.set_title(label, fontsize=10)


def _mark_event(ax: Axes, result: SimulationResult, design: Design, which: Which) -> None:
    """A red cross where the breach or the Assumption 3 violation happened (in real units)."""
    if result.which != which or result.edge is None or result.t_event is None or result.value is None:
        return
    pair = sorted(result.edge)
    rows = np.flatnonzero((np.sort(result.edges, axis=1) == pair).all(axis=1))
    if rows.size == 0:
        return
    codes, table = funnel_widths(design, which, np.array([result.t_event]))
    rho = float(table[0, codes[rows[0]]])
    # the reported value is as written in the graph; the drawn lines use the first-written orientation
    flip = 1.0 if list(result.edges[rows[0]]) == list(result.edge) else -1.0
    ax.plot([result.t_event], [flip * result.value * rho], marker="x", color="red", ms=9, mew=2, zorder=5)


def _states(ax: Axes, times: np.ndarray, values: np.ndarray, label: str) -> None:
    n = values.shape[1]
    agents = np.unique(np.linspace(0, n - 1, min(n, MAX_PLOT_LINES)).round().astype(int))
    colors = _colors(n)
    for a in agents:
        for k in range(values.shape[2]):
            label_a = f"agent {a + 1}" if k == 0 else None
            ax.plot(times, values[:, a, k], color=colors[a], lw=0.9, label=label_a)
    if len(agents) <= 10:
        ax.legend(fontsize=7, loc="upper right")
    suffix = f" ({len(agents)} of {n} agents)" if len(agents) < n else ""
    ax.set_title(label + suffix, fontsize=10)


def _control(ax: Axes, result: SimulationResult, times: np.ndarray, u: np.ndarray) -> None:
    """The control input ``u_i`` of the agents with the largest peak ``|u|`` (at most
    `MAX_PLOT_LINES`), the peak marked, and ``±u_max`` when the design declares it."""
    n = u.shape[1]
    peaks = np.nan_to_num(np.abs(u)).max(axis=(0, 2)) if len(times) else np.zeros(n)
    shown = np.argsort(-peaks, kind="stable")[:MAX_PLOT_LINES]
    colors = _colors(n)
    for a in shown:
        for k in range(u.shape[2]):
            ax.plot(times, u[:, a, k], color=colors[a], lw=0.9, label=f"agent {a + 1}" if k == 0 else None)
    control = result.control
    if control is not None:
        k = control.coordinate
        sign = np.sign(np.interp(control.t, times, u[:, control.agent - 1, k])) if len(times) else 1.0
        ax.plot([control.t], [sign * control.peak], marker="o", mfc="none", color="red", ms=7, zorder=5)
    if len(shown) <= 10:
        ax.legend(fontsize=7, loc="upper right")
    suffix = f" ({len(shown)} largest of {n} agents)" if len(shown) < n else ""
    peak = f", simulated peak |u| = {control.peak:.4g}" if control is not None else ""
    ax.set_title(f"control input $u_i${peak}{suffix}", fontsize=10)


def _disagreement(ax: Axes, result: SimulationResult, design: Design, traj: Trajectories) -> None:
    """The disagreement over all agents (``max_i − min_i``, largest coordinate) of positions and
    velocities, on a log scale, with the consensus tolerance and time."""
    pos = (traj.x.max(axis=1) - traj.x.min(axis=1)).max(axis=1)
    vel = (traj.v.max(axis=1) - traj.v.min(axis=1)).max(axis=1)
    ax.semilogy(traj.times, np.maximum(pos, 1e-300), color="tab:blue", lw=0.9, label="position")
    ax.semilogy(traj.times, np.maximum(vel, 1e-300), color="tab:orange", lw=0.9, label="velocity")
    consensus = result.consensus
    if consensus is not None:
        ax.axhline(float(consensus.tolerance), color="black", lw=1.0, ls="--", label="tolerance")
        if consensus.time is not None:
            ax.axvline(consensus.time, color="green", lw=1.0, ls="--")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("disagreement over all agents (max - min)", fontsize=10)


def _colors(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "viridis"]
    return [cmap(k % 10) if n <= 10 else cmap(k / max(n - 1, 1)) for k in range(n)]


def save_simulation(result: SimulationResult, path: str | Path) -> Path:
    """Write the trajectories to ``.npz`` (arrays), ``.csv`` (one row per instant) or ``.mat``
    (MATLAB, see :mod:`ppc_verify.report._matlab`), by suffix.

    Both hold ``t``, ``x``, ``v``, the normalized errors ``ŷ``, ``ẑ`` of every edge and the control
    input ``u`` of every agent (csv: its columns come last); in the npz
    an ``active`` mask tells where an edge was active (its ŷ, ẑ are 0 elsewhere), in the csv the
    cells of inactive edges are empty."""
    out = Path(path)
    traj = _trajectories(result)
    m = len(result.edges)
    yhat, zhat, active = traj.normalized_errors(m)
    if out.suffix.lower() == ".npz":
        with atomic_path(out, suffix=".npz") as temporary:
            _save_npz(temporary, result, traj, (yhat, zhat, active))
        return out
    if out.suffix.lower() == ".mat":
        from ._matlab import save_mat

        return save_mat(result, traj, out)
    if out.suffix.lower() != ".csv":
        raise InputError(f"cannot save to {out.name!r}: use a .npz, .csv or .mat file name")
    text = io.StringIO(newline="")
    _write_csv(text, result, traj, (yhat, zhat, active))
    write_text_atomic(out, text.getvalue())
    return out


def _save_npz(path: Path, result: SimulationResult, traj: Trajectories, errors: tuple[np.ndarray, ...]) -> None:
    yhat, zhat, active = errors
    m = len(result.edges)
    np.savez_compressed(
        path, t=traj.times, x=traj.x, v=traj.v, yhat=yhat, zhat=zhat, active=active,
        edges=np.array(result.edges, dtype=np.int64).reshape(m, 2),
        switching_instants=np.array(traj.switching_instants),
        edge_max_abs_yhat=result.edge_max_abs_yhat, edge_max_abs_zhat=result.edge_max_abs_zhat,
        status=np.array(result.status), message=np.array(result.message), u=_controls(traj),
    )


def _controls(traj: Trajectories) -> np.ndarray:
    """The control input at the recorded instants (zeros when the trajectory has none)."""
    return np.zeros_like(traj.x) if traj.u is None else traj.u


def _write_csv(handle: TextIO, result: SimulationResult, traj: Trajectories, errors: tuple[np.ndarray, ...]) -> None:
    yhat, zhat, active = errors
    n, d = traj.x.shape[1], traj.x.shape[2]

    def coords(prefix: str, label: str) -> list[str]:
        return [f"{prefix}{label}" if d == 1 else f"{prefix}{label}[{k + 1}]" for k in range(d)]

    header = ["t"]
    header += [c for a in range(n) for c in coords("x", str(a + 1))]
    header += [c for a in range(n) for c in coords("v", str(a + 1))]
    header += [c for i, j in result.edges for c in coords("yhat", f"{i}-{j}")]
    header += [c for i, j in result.edges for c in coords("zhat", f"{i}-{j}")]
    header += [c for a in range(n) for c in coords("u", str(a + 1))]
    controls = _controls(traj)
    writer = csv.writer(handle)
    handle.write(f"# ppc-verify simulation: status {result.status}; {result.message}\n")
    writer.writerow(header)
    for r, t in enumerate(traj.times):
        mask = np.repeat(active[r], d)
        ys = [repr(float(v)) if on else "" for v, on in zip(yhat[r].ravel(), mask, strict=True)]
        zs = [repr(float(v)) if on else "" for v, on in zip(zhat[r].ravel(), mask, strict=True)]
        xs = [repr(v) for v in traj.x[r].ravel().tolist()]
        vs = [repr(v) for v in traj.v[r].ravel().tolist()]
        us = [repr(v) for v in controls[r].ravel().tolist()]
        writer.writerow([repr(float(t)), *xs, *vs, *ys, *zs, *us])
