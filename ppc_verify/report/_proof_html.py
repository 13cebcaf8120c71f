"""The figure of a proof's enclosure bands on the HTML page of ``check --prove``
(`ppc_verify.report._proof_plot`), inline as the page's other plots; the proof's table is
`report/_html.py`'s."""

from __future__ import annotations

from collections.abc import Mapping
from html import escape
from typing import Any

__all__ = ["proof_bands_html"]


def proof_bands_html(proof: Mapping[str, Any], k: str) -> str:
    """The bands figure of one design's proof block (empty when it recorded no bands)."""
    if not proof.get("bands"):
        return ""
    try:
        from ._html import figure_svg
        from ._proof_plot import proof_bands_figure
    except ImportError:
        return "<p>(install matplotlib for the proof's enclosure bands)</p>"
    return (f'<div class="plot" id="proof-bands-{escape(k)}">'
            f"{figure_svg(proof_bands_figure(proof), f'proof{k}')}</div>")
