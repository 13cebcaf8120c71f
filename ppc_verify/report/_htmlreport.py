"""``ppc-verify report``: check designs and draw their funnels into one HTML page.

The core of the command (it never prints): each file is checked exactly as ``check`` does,
then — when it could be checked — simulated once more from its ``initial_state`` (or the
first seeded sample inside the funnels) to draw the funnel plot. See docs/cli.md,
"report: one HTML page".
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from .._check_report import CheckReport
from .._errors import PPCVerifyError
from ..design import Design, load_design
from ..verdict import CheckOptions, InputItem, check_inputs
from ._html import ReportEntry, figure_svg

__all__ = ["report_entries"]


def _plot(design: Design, report: CheckReport, index: int) -> tuple[str | None, str]:
    """(inline SVG, note) of one checked design's funnels."""
    if report.verdict == "error":
        return None, ""
    try:
        from ..design import sample_initial_states
        from ..simulation import simulate
        from ._plot import simulation_figure

        initial = None
        note = "closed loop from the design's initial_state"
        if design.initial_state is None:
            initial = sample_initial_states(design, 1, design.simulation.seed)[0]
            note = "closed loop from the first seeded initial state inside the funnels (no initial_state)"
        result = simulate(design, initial_state=initial, keep_trajectories=True)
        svg = figure_svg(simulation_figure(result, design), f"design{index}")
        return svg, f"{note}: {result.status} over [0, {result.horizon:g}] s"
    except (PPCVerifyError, ImportError) as exc:
        return None, f"no plot: {exc}"
    except Exception as exc:  # noqa: BLE001 - a plot that cannot be drawn is a note, not a crash
        return None, f"no plot: {type(exc).__name__}: {exc}"


def report_entries(
    items: Sequence[InputItem], options: CheckOptions | None = None, *, plots: bool = True
) -> Iterator[ReportEntry]:
    """Check every input (from :func:`~ppc_verify.verdict._inputs.expand_inputs`) as ``check`` does and
    draw its funnels; one entry at a time, in input order."""
    options = options or CheckOptions()
    reports = check_inputs(items, options)
    for index, (item, report) in enumerate(zip(items, reports, strict=True)):
        design = None
        if item.ok:
            try:
                design = load_design(item.path, max_bytes=options.max_file_bytes)
            except PPCVerifyError:
                pass  # the report already says why
        if design is None or not plots:
            yield ReportEntry(report, design)
            continue
        svg, note = _plot(design, report, index)
        yield ReportEntry(report, design, svg, note)
