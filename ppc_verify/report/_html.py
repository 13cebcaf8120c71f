"""The HTML report: one self-contained page (no network, no script) and notebook fragments.

``ppc-verify report FILE... -o report.html`` and ``check --format html`` write :func:`html_page`
(through the registry's `~ppc_verify.report._reporters.HtmlReporter`); the ``_repr_html_`` of
check reports, simulation results and certificates use the fragment functions below. Every
string that comes from a design file is escaped. Plots are inline SVG drawn by matplotlib's SVG
backend (each figure with its own id salt, so several can share a page). See docs/cli.md,
"report: one HTML page".
"""

from __future__ import annotations

import io
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from html import escape
from typing import TYPE_CHECKING, Any

from .._check_report import CheckReport, CompatibilityWorst, CounterexampleReport

if TYPE_CHECKING:
    from ..design import CertificateRecord, Design
    from ..simulation import SimulationResult
    from ..synthesis import Certificate

__all__ = [
    "ReportEntry",
    "certificate_html",
    "check_report_html",
    "figure_svg",
    "html_page",
    "simulation_html",
    "usage_svg",
]

CSP = "default-src 'none'; style-src 'unsafe-inline'; img-src data:"
"""The page's Content-Security-Policy: nothing may be fetched, nothing may run."""

_STYLE = """
body{font:15px/1.45 system-ui,sans-serif;margin:2em auto;max-width:72em;padding:0 1em;color:#222}
h1{font-size:1.5em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
h3{font-size:1.05em}table{border-collapse:collapse;margin:.5em 0}
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}code,.mono{font-family:ui-monospace,monospace;font-size:.92em}
.verdict{display:inline-block;padding:.1em .6em;border-radius:.3em;color:#fff;font-weight:bold}
.pass{background:#1a7f37}.fail{background:#cf222e}.error{background:#9a6700}
.ok{color:#1a7f37}.bad{color:#cf222e}.skip{color:#666}
.plot svg{max-width:100%;height:auto}pre{background:#f6f8fa;padding:.6em;overflow:auto}
"""


@dataclass(frozen=True)
class ReportEntry:
    """One design on the page: its check report, and what is known besides it."""

    report: CheckReport
    design: Design | None = None
    plot_svg: str | None = None
    plot_note: str = ""


_INVISIBLE = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\u2028\u2029\u200e\u200f\u202a-\u202e\u2066-\u2069]")
"""Characters a page must not carry from a design file: control characters (NUL, escapes) and
the bidirectional controls that reorder what a reader sees (U+202E)."""


def _visible(text: str) -> str:
    """``text`` with :data:`_INVISIBLE` characters shown as ``\\x00``/``\\u202e`` escapes."""
    return _INVISIBLE.sub(lambda m: f"\\x{ord(m.group()):02x}" if ord(m.group()) < 0x100
                          else f"\\u{ord(m.group()):04x}", text)


def _e(value: object) -> str:
    return escape(_visible(str(value)), quote=True)


def _mark(ok: bool | None) -> str:
    if ok is None:
        return '<span class="skip">–</span>'
    return '<span class="ok">✓</span>' if ok else '<span class="bad">✗</span>'


def _table(header: Sequence[str], rows: Iterable[Sequence[str]], table_id: str = "", cls: str = "") -> str:
    """An HTML table; ``rows`` cells are already HTML."""
    attrs = (f' id="{_e(table_id)}"' if table_id else "") + (f' class="{_e(cls)}"' if cls else "")
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table{attrs}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def figure_svg(fig: Any, salt: str) -> str:
    """A matplotlib figure as an inline ``<svg>`` element (no XML prolog, no external refs)."""
    from matplotlib import rc_context
    from matplotlib.backends.backend_svg import FigureCanvasSVG

    FigureCanvasSVG(fig)
    buffer = io.StringIO()
    with rc_context({"svg.hashsalt": salt, "svg.fonttype": "path"}):
        fig.savefig(buffer, format="svg", metadata={"Date": None})
    text = buffer.getvalue()
    text = _visible(text[text.index("<svg"):])     # the title's text is in a comment too
    return re.sub(r"\s*<metadata>.*?</metadata>", "", text, count=1, flags=re.DOTALL)  # RDF: names only


def _alpha_rows(report: CheckReport) -> list[list[str]]:
    rows = []
    for which, bar in (report.alpha_bar or {}).items():
        value = bar.sup if bar.sup is not None else f"≤ {bar.upper_bound}"
        claim = "" if bar.claimed is None else f"{_e(bar.claimed)} {_mark(bar.claim_ok)}"
        rows.append([f"ᾱ<sub>{_e(which)}</sub>", f'<span class="mono">{_e(value)}</span>',
                     _e(bar.problem or bar.method), claim])
    return rows


def _condition_rows(report: CheckReport) -> list[list[str]]:
    rows = []
    for c in report.conditions:
        fix = _e(c.suggestion) if c.suggestion and not c.holds else ""
        note = f"<br><small>{_e(c.message)}</small>" if c.message else ""
        rows.append([_e(c.id), f'<span class="mono">{_e(c.text)}</span>{note}', _mark(c.holds),
                     f'<span class="mono">{_e(c.slack if c.slack is not None else "n/a")}</span>', fix])
    return rows


def _assumption_rows(report: CheckReport) -> list[list[str]]:
    from ..simulation import SimulationStatus
    from ._reporters import SKIPPED

    if report.assumptions is None:
        return []
    a2, a3 = report.assumptions.A2, report.assumptions.A3_initial
    a2_text = a2.reason or (f"jointly connected: ν = {a2.nu}" if a2.nu else "static connected graph")
    if a2.dwell_time is not None:
        a2_text += f", dwell time {a2.dwell_time}"
    a3_text = a3.reason or (
        f"max |ŷ| = {a3.max_abs_yhat:.4g}, max |ẑ| = {a3.max_abs_zhat:.4g}"
        if a3.max_abs_yhat is not None and a3.max_abs_zhat is not None else ""
    )
    sim = report.simulation
    sim_text = sim.status + (f" ({sim.runs} run{'s' if sim.runs != 1 else ''})" if sim.runs else "") + (
        f": max |ŷ| = {sim.max_abs_yhat:.4g}, max |ẑ| = {sim.max_abs_zhat:.4g}"
        if sim.max_abs_yhat is not None and sim.max_abs_zhat is not None else "") + (
        f" — {sim.message}" if sim.message else "")
    sim_ok = None if sim.status == SKIPPED else sim.status == SimulationStatus.OK.value
    rows = [["A2", _mark(a2.holds), _e(a2_text)], ["A3 at t = 0", _mark(a3.holds), _e(a3_text)],
            ["validation simulation", _mark(sim_ok), _e(sim_text)]]
    from ._run_text import consensus_text, control_text

    if sim.control is not None:
        rows.append(["control input", _mark(sim.control.within), _e(control_text(sim.control))])
    if sim.consensus is not None:
        rows.append(["consensus", _mark(sim.consensus.reached if sim.consensus.required else None),
                     _e(consensus_text(sim.consensus))])
    return rows


_DRAWN_FIELDS = frozenset(
    {"file", "name", "verdict", "assurance", "alpha_bar", "conditions", "assumptions", "simulation", "failures",
     "errors", "compatibility", "transformation", "allow_f1_warning", "proof"}
)
"""Report fields with their own tables; any other field (the falsifier's search, warnings …)
is shown under its own heading as JSON."""


def _window(window: Sequence[tuple[float, float | None]]) -> str:
    shown = [f"[{lo:.6g}, {'∞' if hi is None else f'{hi:.6g}'}]" for lo, hi in window[:4]]
    return ", ".join(shown) + (" …" if len(window) > 4 else "") if shown else "—"


def _worst(worst: CompatibilityWorst | None) -> str:
    if worst is None:
        return "—"
    at = "t → ∞" if worst.t is None else f"t = {worst.t:.6g}"
    return f'<span class="mono">{_e(worst.margin)}</span> at {_e(at)}'


def _counterexample(x: CounterexampleReport) -> str:
    from ..simulation import SimulationStatus

    breach = x.status == SimulationStatus.FUNNEL_BREACH.value
    seen = (f"leaves its {x.which} funnel at t = {x.t_event:.4g}" if breach
            and x.t_event is not None else f"simulation {x.status}")
    bound = f" (proven before t = {x.t_bound:.4g})" if x.t_bound is not None else ""
    state = "; ".join(f"{name} = {json.dumps(values)}" for name, values in x.initial_state.items())
    return (f"edge {_e(x.edge)} from ŷ = 1 − {_e(x.delta)}, ẑ = 0: {_e(seen + bound)}"
            f'<br><small>initial_state <span class="mono">{_e(state)}</span></small>')


def _edges(edges: Sequence[Sequence[int]], count: int) -> str:
    shown = ", ".join(str(list(e)) for e in edges[:3]) + (" …" if count > 3 else "")
    return f"{_e(shown)} <small>({count} edge{'s' if count != 1 else ''})</small>"


def _compatibility_section(report: CheckReport, k: str) -> str:
    """F1 (funnel compatibility, beyond the paper) as two tables: the verdict with its window,
    worst margin and counterexample, then one row per pair of performance functions."""
    c = report.compatibility
    if c is None:
        return ""
    rows = [["holds", _mark(c.holds)], ["may fail for t in", _e(_window(c.window))],
            ["min ρ_z + dρ_y/dt", _worst(c.worst)]]
    if c.reason:
        rows.append(["reason", _e(c.reason)])
    if c.counterexample is not None:
        rows.append(["counterexample", _counterexample(c.counterexample)])
    pairs = [[_edges(e.edges, e.count or len(e.edges)), f'<span class="mono">{_e(e.y)}</span>',
              f'<span class="mono">{_e(e.z)}</span>', _mark(e.holds), _e(_window(e.window)), _worst(e.worst),
              _e(e.reason or e.method)] for e in c.edges]
    return (f"<h3>funnel compatibility (F1, beyond the paper)</h3><p><small>{_e(c.condition)}</small></p>"
            + _table(["F1", ""], rows, f"compatibility-{k}")
            + (_table(["edges", "ρ_y", "ρ_z", "holds", "may fail for t in", "worst", "how"], pairs,
                      f"compatibility-edges-{k}") if pairs else ""))


def _transformation_section(report: CheckReport, k: str) -> str:
    """ε of y and z with ζ1, ζ2 and how they were obtained (the report's ``transformation``),
    when one of them is not the paper's ``log`` (as in the text report: the paper's adds nothing)."""
    from ..closed_loop import LOG

    blocks = report.transformation or {}
    if all(t.name == LOG.name for t in blocks.values()):
        return ""
    rows = [[f"ε<sub>{_e(which)}</sub>", f'<span class="mono">{_e(t.epsilon)}</span>', _e(t.name),
             f'<span class="mono">{_e(t.zeta1)}</span>', f'<span class="mono">{_e(t.zeta2)}</span>', _e(t.method)]
            for which, t in blocks.items()]
    return ("<h3>transformation ε</h3>"
            + _table(["error", "ε(s)", "name", "ζ1", "ζ2", "how"], rows, f"transformation-{k}"))


def _proof_section(report: CheckReport, k: str) -> str:
    """``check --prove``: the proof block's status, horizon and margins (and its reason)."""
    proof = report.proof
    if proof is None:
        return ""
    status, horizon, margins = proof.get("status"), proof.get("horizon"), proof.get("margins")
    rows = [["status", f'<span data-status="{_e(status)}">{_e(status)}</span>'],
            ["horizon", f'<span class="mono">{_e("—" if horizon is None else horizon)}</span>']]
    if isinstance(margins, dict):
        rows += [[f"margin {_e(w)}", f'<span class="mono">{_e("none" if m is None else m)}</span>']
                 for w, m in margins.items()]
    elif margins is not None:
        rows.append(["margins", f'<span class="mono">{_e(margins)}</span>'])
    if proof.get("reason"):
        rows.append(["reason", _e(proof["reason"])])
    from ._proof_html import proof_bands_html

    return "<h3>proof</h3>" + _table(["proof", ""], rows, f"proof-{k}") + proof_bands_html(proof, k)


def _extra_sections(report: CheckReport) -> str:
    """Report fields beyond the ones drawn above (funnel compatibility, counterexamples …)."""
    data = report.model_dump(mode="json")
    extra = {k: v for k, v in data.items()
             if k not in _DRAWN_FIELDS and v is not False and v not in (None, [], {})}
    extra.update({k: v for k, v in (report.model_extra or {}).items() if v not in (None, [], {})})
    return "".join(
        f'<h3>{_e(key.replace("_", " "))}</h3>'
        f'<pre class="mono">{_e(json.dumps(value, indent=2, ensure_ascii=False))}</pre>'
        for key, value in extra.items()
    )


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-") or "design"


def usage_svg(report: CheckReport) -> str:
    """A small inline SVG: how much of each funnel the validation simulation used (max |ŝ| of 1)."""
    sim = report.simulation
    if sim.max_abs_yhat is None or sim.max_abs_zhat is None:
        return ""
    bars = []
    for row, (label, value) in enumerate((("max |ŷ|", sim.max_abs_yhat), ("max |ẑ|", sim.max_abs_zhat))):
        width = max(0.0, min(value, 1.0)) * 300
        color = "#1a7f37" if value < 1 else "#cf222e"
        y = 10 + 30 * row
        bars.append(f'<text x="0" y="{y + 14}" font-size="13">{_e(label)}</text>'
                    f'<rect x="80" y="{y}" width="300" height="18" fill="#eee"/>'
                    f'<rect x="80" y="{y}" width="{width:.1f}" height="18" fill="{color}"/>'
                    f'<text x="390" y="{y + 14}" font-size="13">{value:.4g}</text>')
    return ('<svg class="usage" xmlns="http://www.w3.org/2000/svg" width="460" height="70" role="img" '
            'aria-label="funnel usage in the validation simulation">' + "".join(bars)
            + '<line x1="380" y1="5" x2="380" y2="65" stroke="#000" stroke-dasharray="3,2"/></svg>')


def check_report_html(
    report: CheckReport, *, index: int = 0, heading: str = "h2", usage_plot: bool = False
) -> str:
    """One design's section: verdict, ᾱ, conditions with slack and fix, assumptions, failures
    (with ``usage_plot``, a bar of the funnel used by the validation simulation)."""
    k = str(index)
    from ._reporters import design_title

    title = design_title(report)
    parts = [
        f'<section class="design" id="design-{k}" data-file="{_e(report.file or "")}">',
        f"<{heading}>{_e(title)} <small class=\"mono\">{_e(report.file or '')}</small></{heading}>",
        f'<p>verdict: <span id="verdict-{k}" class="verdict {_e(report.verdict)}" '
        f'data-verdict="{_e(report.verdict)}">{_e(_VERDICT_WORDS[report.verdict])}</span></p>',
    ]
    from ._assurance import assurance_text

    level = assurance_text(report)
    if level is not None:
        parts.append(f'<p>level: <span id="assurance-{k}" data-assurance="{_e(report.assurance or "")}">'
                     f'{_e(level)}</span></p>')
    if report.verdict == "error":
        parts.append(_table(["JSON path", "problem"], (
            [f'<span class="mono">{_e(e.path)}</span>', _e(e.message)] for e in report.errors), f"errors-{k}"))
    else:
        parts.append(_table(["bound", "value", "how", "claimed"], _alpha_rows(report), f"alpha-{k}"))
        parts.append(_table(["id", "condition", "holds", "slack (exact)", "fix"], _condition_rows(report),
                            f"conditions-{k}", "conditions"))
        parts.append(_table(["assumption", "holds", "detail"], _assumption_rows(report), f"assumptions-{k}"))
    if report.failures:
        items = "".join(f"<li>{_e(line)}</li>" for line in report.failures)
        parts.append(f'<h3>what failed</h3><ul id="failures-{k}">{items}</ul>')
    parts.append(_compatibility_section(report, k))
    parts.append(_transformation_section(report, k))
    parts.append(_proof_section(report, k))
    parts.append(_extra_sections(report))
    if usage_plot:
        parts.append(usage_svg(report))
    parts.append("</section>")
    return "".join(parts)


_VERDICT_WORDS = {"pass": "PASS", "fail": "FAIL", "error": "INVALID INPUT"}


def certificate_html(cert: Certificate | CertificateRecord, *, index: int = 0) -> str:
    """A certificate (from :func:`synthesize`, or the block of a design file) as tables."""
    from .._numbers import format_exact
    from ..design import CertificateRecord

    k = str(index)
    if isinstance(cert, CertificateRecord):
        rows = [["objective", _e(cert.objective)], ["margin", f'<span class="mono">{_e(cert.margin)}</span>'],
                ["method", _e(cert.method)], ["solver", f"{_e(cert.solver)} ({_e(cert.status)})"],
                ["ᾱ used", f"y: {_e(cert.alpha_bar.y)}, z: {_e(cert.alpha_bar.z)}"]]
        rows += [[_e(cid), f'slack <span class="mono">{_e(slack)}</span>'] for cid, slack in cert.conditions.items()]
        return f'<div class="certificate">{_table(["certificate", ""], rows, f"certificate-{k}")}</div>'
    head = [["outcome", _e(cert.outcome)], ["objective", _e(cert.objective)],
            ["margin", _e("—" if cert.margin is None else format_exact(cert.margin))], ["message", _e(cert.message)]]
    gains = [[_e(n), f'<span class="mono">{_e(format_exact(v))}</span>', "fixed" if n in cert.fixed else ""]
             for n, v in cert.gains.items()]
    conditions = [[_e(c.id), f'<span class="mono">{_e(c.text)}</span>', _mark(c.holds), _e(c.slack or "n/a")]
                  for c in cert.conditions]
    return (f'<div class="certificate">{_table(["certificate", ""], head, f"certificate-{k}")}'
            f'{_table(["gain", "value", ""], gains)}{_table(["id", "condition", "holds", "slack"], conditions)}</div>')


def simulation_html(result: SimulationResult, design: Design | None = None, *, salt: str = "sim") -> str:
    """A simulation result: status, maxima, and the funnel plot when it kept its trajectories."""
    rows = [["status", _e(result.status)], ["message", _e(result.message)],
            ["max |ŷ|", f"{result.max_abs_yhat:.6g}"], ["max |ẑ|", f"{result.max_abs_zhat:.6g}"],
            ["horizon", f"{result.horizon:g} s"],
            ["integrator", _e(f"{result.stats.method}, {result.stats.steps} steps")]]
    from ._run_text import consensus_text, control_text

    if result.control is not None:
        rows.append(["control", _e(control_text(result.control))])
    if result.consensus is not None:
        rows.append(["consensus", _e(consensus_text(result.consensus))])
    if result.trajectories is not None:
        try:
            from ._plot import normalized_figure, simulation_figure

            fig = simulation_figure(result, design) if design is not None else normalized_figure(result)
            plot = f'<div class="plot">{figure_svg(fig, salt)}</div>'
        except ImportError:
            plot = "<p>(install matplotlib for the plot)</p>"
    else:
        plot = "<p>(simulate with keep_trajectories=True for the plot)</p>"
    return f'<div class="simulation">{_table(["simulation", ""], rows)}{plot}</div>'


NO_PLOTS = ("this page was written by ppc-verify check (--format html, --write html=…, the GitHub "
            "Action's html input), which draws none; ppc-verify report draws them (it needs matplotlib: "
            "pip install 'ppc-verify[plot]')")
"""What a page without funnel plots says about them (`HtmlReporter.render`)."""


def html_page(
    entries: Sequence[ReportEntry], *, title: str = "ppc-verify report", no_plots: str | None = None
) -> str:
    """The whole report page: a summary, then one section per design. ``no_plots``: why the page
    has no funnel plots, said under the summary; an entry without a plot shows its note."""
    from .._version import __version__

    counts = {v: sum(e.report.verdict == v for e in entries) for v in ("pass", "fail", "error")}
    summary = (f'<p id="summary">{len(entries)} design{"s" if len(entries) != 1 else ""}: '
               f'{counts["pass"]} pass, {counts["fail"]} fail, {counts["error"]} invalid</p>')
    if no_plots:
        summary += f'<p id="no-plots"><strong>No funnel plots</strong>: {_e(no_plots)}</p>'
    sections = []
    for k, entry in enumerate(entries):
        section = check_report_html(entry.report, index=k)
        extra = ""
        if entry.plot_svg:
            extra += (f'<h3>funnels</h3><div class="plot" id="plot-{k}">{entry.plot_svg}</div>'
                      f"<p><small>{_e(entry.plot_note)}</small></p>")
        elif entry.plot_note:  # a plot that could not be drawn (no matplotlib): said, not left out silently
            extra += f'<h3>funnels</h3><p class="no-plot" id="plot-{k}">{_e(entry.plot_note)}</p>'
        if entry.design is not None and entry.design.certificate is not None:
            extra += "<h3>certificate</h3>" + certificate_html(entry.design.certificate, index=k)
        sections.append(section.replace("</section>", extra + "</section>") if extra else section)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f'<meta http-equiv="Content-Security-Policy" content="{CSP}">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{_e(title)}</title><style>{_STYLE}</style></head><body>"
        f"<h1>{_e(title)}</h1>{summary}{''.join(sections)}"
        f"<footer><p><small>ppc-verify {_e(__version__)}: exact verification against Theorem 1 of "
        "Hou &amp; Cheng (2024).</small></p></footer></body></html>\n"
    )
