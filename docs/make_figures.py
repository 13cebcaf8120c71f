"""Regenerate the figures of docs/paper-example.md from examples/hou-cheng-2024.json and its
compatible variant examples/hou-cheng-2024-compatible.json.

    python docs/make_figures.py            # writes docs/figures/*.png (needs the plot extra)
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import ppc_verify as pv  # noqa: E402

OUT = ROOT / "docs" / "figures"


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    design = pv.load_design(ROOT / "examples" / "hou-cheng-2024.json")
    result = pv.simulate(design, keep_trajectories=True)
    pv.plot_simulation(result, design, OUT / "paper-fig2-relative.png", panels="relative")
    pv.plot_simulation(result, design, OUT / "paper-fig3-states.png", panels="states")
    print(f"paper convention: {result.message}")
    data = design.model_dump(mode="json", by_alias=True, exclude_none=True)
    chain = pv.Design.model_validate({**data, "jacobian": "chain-rule"})
    chained = pv.simulate(chain, keep_trajectories=True)
    pv.plot_simulation(chained, chain, OUT / "chain-rule.png")
    print(f"chain-rule convention: {chained.message}")
    counterexample_figures(design)
    for path in sorted(OUT.glob("*.png")):
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


def counterexample_figures(design: pv.Design) -> None:
    """The paper's counterexample (F1 fails at t = 0), the compatible variant, and both margins."""
    report = pv.check(design, simulate=False)
    found = report.compatibility.counterexample if report.compatibility is not None else None
    assert found is not None
    data = design.model_dump(mode="json", by_alias=True, exclude_none=True)
    built = pv.Design.model_validate({**data, "initial_state": found.initial_state})
    breach = pv.simulate(built, horizon="1/10", keep_trajectories=True)  # the first dwell segment
    pv.plot_simulation(breach, built, OUT / "counterexample.png", panels="relative")
    print(f"counterexample: {breach.message}")
    compatible = pv.load_design(ROOT / "examples" / "hou-cheng-2024-compatible.json")
    result = pv.simulate(compatible, keep_trajectories=True)
    pv.plot_simulation(result, compatible, OUT / "compatible-fig2-relative.png", panels="relative")
    print(f"compatible variant: {result.message}")
    margin_figure()


def margin_figure() -> None:
    """ρ_z + ρ̇_y of the paper's example and of the compatible variant, on [0, 3]."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = np.linspace(0.0, 3.0, 601)
    rho_z = 4.9 * np.exp(-0.8 * t) + 0.1
    fig = Figure(figsize=(6.4, 3.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot(t, rho_z - 7.35 * np.exp(-1.5 * t), label="paper: rate_y = 1.5")
    ax.plot(t, rho_z - 4.9 * np.exp(-t), label="compatible: rate_y = 1")
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.axvspan(0.0, 0.5351868685287646, color="red", alpha=0.12, label="F1 window [0, 0.535]")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("rho_z + d/dt rho_y")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(OUT / "f1-margin.png", dpi=150)


if __name__ == "__main__":
    raise SystemExit(main())
