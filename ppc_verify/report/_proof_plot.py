"""The proof drawn: the enclosure bands of ``ŷ`` and ``ẑ`` per edge against ``±1`` over ``[0, T]``
(``ppc-verify prove --plot``, the HTML page of ``check --prove``).

Each band is the prover's own enclosure, step by step: ``lo ≤ ŝ(t) ≤ hi`` on ``[t0, t1]`` for
every state of the piece (`ppc_verify.proof.ProofResult.bands`), drawn as filled rectangles,
for the worst edges of each kind. matplotlib (the ``plot`` extra) is imported only here, when a
plot is asked for; the file is written atomically (`ppc_verify._atomic`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._atomic import atomic_path
from .._errors import InputError
from ._plot import PlotDependencyError, plot_format_problem

__all__ = ["plot_proof", "proof_bands_figure"]

_MAX_EDGES = 4
"""Series drawn per kind (ŷ, ẑ): those whose enclosure comes closest to ±1."""


def _figure_class() -> Any:
    try:
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - depends on the environment
        raise PlotDependencyError("plotting needs matplotlib: pip install 'ppc-verify[plot]'") from None
    return Figure


def _peak(s: Mapping[str, Any]) -> float:
    return max([0.0, *(abs(v) for v in s["lo"]), *(abs(v) for v in s["hi"])])


def _chosen(bands: list[Mapping[str, Any]], which: str) -> list[list[Mapping[str, Any]]]:
    """The series of the ``_MAX_EDGES`` worst (edge, coordinate) of one kind, all pieces of each."""
    groups: dict[tuple[tuple[int, ...], int], list[Mapping[str, Any]]] = {}
    for s in bands:
        if s["which"] == which:
            groups.setdefault((tuple(s["edge"]), s["coordinate"]), []).append(s)
    ranked = sorted(groups.items(), key=lambda kv: (-max(_peak(s) for s in kv[1]), kv[0]))
    return [series for _, series in ranked[:_MAX_EDGES]]


def _steps(s: Mapping[str, Any]) -> tuple[list[float], list[float], list[float]]:
    """One band as a step outline; a gap (the edge inactive) is a NaN, which matplotlib leaves open."""
    nan = float("nan")
    xs: list[float] = []
    lows: list[float] = []
    highs: list[float] = []
    for (t0, t1), lo, hi in zip(s["t"], s["lo"], s["hi"], strict=True):
        if xs and xs[-1] != t0:
            xs.append(t0)
            lows.append(nan)
            highs.append(nan)
        xs += [t0, t1]
        lows += [lo, lo]
        highs += [hi, hi]
    return xs, lows, highs


def proof_bands_figure(proof: Mapping[str, Any]) -> Any:
    """A matplotlib ``Figure`` of a proof's bands (``proof``: `ProofResult.to_json()` or the
    ``proof`` block of a check report, with its ``bands``)."""
    bands = proof.get("bands")
    if not bands:
        raise InputError("the proof has no enclosure bands (prove with bands=True, or --plot)")
    figure_cls = _figure_class()
    fig = figure_cls(figsize=(9, 6), layout="constrained")
    horizon = float(proof.get("horizon") or max(t1 for s in bands for _, t1 in s["t"]))
    axes = fig.subplots(2, 1, sharex=True)
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]
    for ax, which, symbol in ((axes[0], "y", "ŷ"), (axes[1], "z", "ẑ")):
        for color, series in zip(colors, _chosen(list(bands), which), strict=False):
            label = f"edge {list(series[0]['edge'])}" + (f" [{series[0]['coordinate']}]"
                                                          if series[0]["coordinate"] else "")
            for k, s in enumerate(series):
                xs, lows, highs = _steps(s)
                ax.fill_between(xs, lows, highs, color=color, alpha=0.45, linewidth=0,
                                label=label if k == 0 else None)
        for level in (1.0, -1.0):
            ax.axhline(level, color="black", linewidth=1.0, linestyle="--")
        ax.set_xlim(0.0, horizon)
        ax.set_ylim(-1.1, 1.1)
        ax.set_ylabel(f"{symbol} enclosure")
        ax.legend(loc="upper right", fontsize="small")
    axes[1].set_xlabel("t [s]")
    fig.suptitle(f"proof of {proof.get('design') or 'design'}: {proof.get('status')} on [0, "
                 f"{proof.get('horizon_exact', proof.get('horizon'))}] (enclosures of the worst edges)")
    return fig


def plot_proof(proof: Mapping[str, Any], path: str | Path, *, dpi: int = 150) -> Path:
    """Draw `proof_bands_figure` and save it atomically; the suffix chooses the format."""
    problem = plot_format_problem(path)
    if problem:
        raise InputError(problem)
    fig = proof_bands_figure(proof)
    out = Path(path)
    with atomic_path(out) as temporary:
        fig.savefig(temporary, dpi=dpi, format=out.suffix.lower().lstrip("."))
    return out
