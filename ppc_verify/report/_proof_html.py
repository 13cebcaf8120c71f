"""The proof on the HTML page of ``check --prove``: its status, horizon, certified margins and the
figure of its enclosure bands (`ppc_verify.report._proof_plot`), inline as the page's other plots."""

from __future__ import annotations

from collections.abc import Mapping
from html import escape
from typing import Any

__all__ = ["proof_section_html"]


def _margin(value: Any) -> str:
    return "—" if value is None else f"{float(value):.9g}"


def proof_section_html(proof: Mapping[str, Any] | None, k: str) -> str:
    """The section of one design's proof block (empty when ``check`` ran without ``--prove``)."""
    if proof is None:
        return ""
    margins = proof.get("margins") or {}
    rows = [("status", str(proof.get("status", "—"))),
            ("horizon", f"[0, {proof.get('horizon_exact', proof.get('horizon'))}]"),
            ("margin y (1 − max |ŷ|)", _margin(margins.get("y"))),
            ("margin z (1 − max |ẑ|)", _margin(margins.get("z")))]
    if proof.get("reason"):
        rows.append(("reason", str(proof["reason"])))
    body = "".join(f"<tr><td>{escape(a)}</td><td>{escape(b)}</td></tr>" for a, b in rows)
    table = (f'<table id="proof-{escape(k)}"><thead><tr><th>proof</th><th></th></tr></thead>'
             f"<tbody>{body}</tbody></table>")
    figure = ""
    if proof.get("bands"):
        try:
            from ._html import figure_svg
            from ._proof_plot import proof_bands_figure

            figure = (f'<div class="plot" id="proof-bands-{escape(k)}">'
                      f"{figure_svg(proof_bands_figure(proof), f'proof{k}')}</div>")
        except ImportError:
            figure = "<p>(install matplotlib for the proof's enclosure bands)</p>"
    return f'<h3>proof (rigorous enclosures)</h3>{table}{figure}'
