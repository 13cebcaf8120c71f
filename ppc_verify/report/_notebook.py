"""Registers the notebook renderers of results (`ppc_verify._display`): loaded on first display."""

from __future__ import annotations

from typing import Any

from .._display import View, register
from ._html import certificate_html, check_report_html, simulation_html
from ._proof_text import proof_html
from ._run_text import render_simulation


def _check_report(report: Any) -> str:
    return check_report_html(report, heading="h3", usage_plot=True)


register(View.CHECK_REPORT_HTML, _check_report)
register(View.CERTIFICATE_HTML, certificate_html)
register(View.SIMULATION_HTML, simulation_html)
register(View.SIMULATION_TEXT, render_simulation)
register(View.PROOF_HTML, proof_html)
