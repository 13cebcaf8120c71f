"""Regenerate the figures of docs/paper-example.md from examples/hou-cheng-2024.json.

    python docs/make_figures.py            # writes docs/figures/*.png (needs the plot extra)
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ppc_verify._design import Design, load_design  # noqa: E402
from ppc_verify._plot import plot_simulation  # noqa: E402
from ppc_verify._simulation import simulate  # noqa: E402

OUT = ROOT / "docs" / "figures"


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    design = load_design(ROOT / "examples" / "hou-cheng-2024.json")
    result = simulate(design, keep_trajectories=True)
    plot_simulation(result, design, OUT / "paper-fig2-relative.png", panels="relative")
    plot_simulation(result, design, OUT / "paper-fig3-states.png", panels="states")
    print(f"paper convention: {result.message}")
    data = design.model_dump(mode="json", by_alias=True, exclude_none=True)
    chain = Design.model_validate({**data, "jacobian": "chain-rule"})
    chained = simulate(chain, keep_trajectories=True)
    plot_simulation(chained, chain, OUT / "chain-rule.png")
    print(f"chain-rule convention: {chained.message}")
    for path in sorted(OUT.glob("*.png")):
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
