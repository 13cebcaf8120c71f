"""Everything that turns results into something read: the check report's model and its reporters
(text, JSON, JUnit, GitHub, SARIF, HTML), plots, MATLAB files and JSON Schemas (docs/report-format.md).

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.report``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from .._atomic import atomic_path as atomic_path
    from .._atomic import check_writable as check_writable
    from .._atomic import write_bytes_atomic as write_bytes_atomic
    from .._atomic import write_text_atomic as write_text_atomic
    from ._html import check_report_html as check_report_html
    from ._htmlreport import report_entries as report_entries
    from ._plot import plot_format_problem as plot_format_problem
    from ._plot import plot_simulation as plot_simulation
    from ._plot import save_simulation as save_simulation
    from ._proof_plot import plot_proof as plot_proof
    from ._proof_plot import proof_bands_figure as proof_bands_figure
    from ._proof_text import render_proof as render_proof
    from ._reporters import DEFAULT_FORMAT as DEFAULT_FORMAT
    from ._reporters import FORMATS as FORMATS
    from ._reporters import REPORTERS as REPORTERS
    from ._reporters import GitHubReporter as GitHubReporter
    from ._reporters import HtmlReporter as HtmlReporter
    from ._reporters import Reporter as Reporter
    from ._reporters import SarifReporter as SarifReporter
    from ._reporters import TextReporter as TextReporter
    from ._reporters import VerdictReporter as VerdictReporter
    from ._reporters import format_help as format_help
    from ._reporters import reporter_named as reporter_named
    from ._reporters import short_exact as short_exact
    from ._reporters import summary_line as summary_line
    from ._run_text import render_falsify as render_falsify
    from ._run_text import render_progress as render_progress
    from ._run_text import render_region as render_region
    from ._run_text import render_simulation as render_simulation
    from ._sarif import RULES as RULES
    from ._sarif import sarif_log as sarif_log
    from ._schemas import SCHEMA_IDS as SCHEMA_IDS
    from ._schemas import schema_of as schema_of
    from ._schemas import shipped_schema_text as shipped_schema_text
    from ._synthesis_text import render_certificate as render_certificate
    from ._synthesis_text import render_synthesis as render_synthesis

_LAZY = {
    "render_proof": ("._proof_text", "render_proof"),
    "GitHubReporter": ("._reporters", "GitHubReporter"),
    "render_falsify": ("._run_text", "render_falsify"),
    "render_progress": ("._run_text", "render_progress"),
    "render_region": ("._run_text", "render_region"),
    "check_report_html": ("._html", "check_report_html"),
    "report_entries": ("._htmlreport", "report_entries"),
    "plot_format_problem": ("._plot", "plot_format_problem"),
    "plot_simulation": ("._plot", "plot_simulation"),
    "plot_proof": ("._proof_plot", "plot_proof"),
    "proof_bands_figure": ("._proof_plot", "proof_bands_figure"),
    "save_simulation": ("._plot", "save_simulation"),
    "DEFAULT_FORMAT": ("._reporters", "DEFAULT_FORMAT"),
    "format_help": ("._reporters", "format_help"),
    "FORMATS": ("._reporters", "FORMATS"),
    "HtmlReporter": ("._reporters", "HtmlReporter"),
    "Reporter": ("._reporters", "Reporter"),
    "reporter_named": ("._reporters", "reporter_named"),
    "REPORTERS": ("._reporters", "REPORTERS"),
    "SarifReporter": ("._reporters", "SarifReporter"),
    "summary_line": ("._reporters", "summary_line"),
    "VerdictReporter": ("._reporters", "VerdictReporter"),
    "RULES": ("._sarif", "RULES"),
    "sarif_log": ("._sarif", "sarif_log"),
    "SCHEMA_IDS": ("._schemas", "SCHEMA_IDS"),
    "schema_of": ("._schemas", "schema_of"),
    "shipped_schema_text": ("._schemas", "shipped_schema_text"),
    "render_simulation": ("._run_text", "render_simulation"),
    "render_certificate": ("._synthesis_text", "render_certificate"),
    "render_synthesis": ("._synthesis_text", "render_synthesis"),
    "short_exact": ("._reporters", "short_exact"),
    "TextReporter": ("._reporters", "TextReporter"),
    "atomic_path": (".._atomic", "atomic_path"),
    "check_writable": (".._atomic", "check_writable"),
    "write_bytes_atomic": (".._atomic", "write_bytes_atomic"),
    "write_text_atomic": (".._atomic", "write_text_atomic"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
