"""Reporters: turn check reports into text a person reads or JSON a machine reads.

Every output format of ``check`` is one `Reporter` class in `REPORTERS` (text, json, junit,
github, sarif, html), with its name, a one-line help, whether it streams and the file suffixes
it requires; the command line's ``--format`` and ``--write`` choices and their help are made
from that registry (:func:`format_help`). Formats whose rendering needs more (SARIF's rules,
the HTML page) import it when they render, so that building the parser stays light.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from decimal import Context, Decimal
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

from .._check_report import CheckReport

if TYPE_CHECKING:
    from ._html import ReportEntry

__all__ = [
    "DEFAULT_FORMAT",
    "FORMATS",
    "REPORTERS",
    "GitHubReporter",
    "HtmlReporter",
    "JUnitReporter",
    "JsonReporter",
    "Reporter",
    "SarifReporter",
    "TextReporter",
    "VerdictReporter",
    "design_title",
    "failed_ids",
    "format_help",
    "interrupted_message",
    "interruption_report",
    "reporter_named",
    "short_exact",
    "summary_line",
]


def design_title(r: CheckReport) -> str:
    """What a report is called: the design's ``name``, else its file's name."""
    return r.name or (Path(r.file).name if r.file else "(unnamed design)")


class Reporter:
    """Base class: ``render`` returns the whole output for a list of reports.

    A reporter whose format can be written one design at a time (``streams``) builds
    ``render`` from ``render_item`` (the text of the ``index``-th report, written as soon as it
    is known) and ``render_end`` (what follows the last one), so a streamed run prints exactly
    what ``render`` returns.
    """

    name: ClassVar[str] = ""
    """The format's name: ``check --format NAME``, ``--write NAME=OUT``."""
    help: ClassVar[str] = ""
    """One line for ``check --help``."""
    streams: ClassVar[bool] = False
    suffixes: ClassVar[tuple[str, ...]] = ()
    """A file written in this format must end in one of these (empty: any name)."""

    def __init__(self, *, ascii_only: bool = False) -> None:
        self.ascii_only = ascii_only

    def render(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        """The whole output; ``unchecked`` designs were not reached (an interrupted run), which a
        format that can say so says."""
        if not self.streams:
            raise NotImplementedError
        items = "".join(self.render_item(r, k) for k, r in enumerate(reports))
        return items + self.render_end(reports, unchecked=unchecked)

    def render_item(self, report: CheckReport, index: int) -> str:
        raise NotImplementedError

    def render_end(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        """After the last report; ``unchecked`` designs were not reached (an interrupted run)."""
        raise NotImplementedError


_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029\u200e\u200f\u202a-\u202e\u2066-\u2069]")
"""Control characters, line and paragraph separators, and the bidirectional controls (which
reorder what a reader sees, as in a "Trojan source" name)."""
_NOT_XML = re.compile(r"[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
_COMMAND_START = re.compile(r"^(\s*):(?=:)")


def one_line(text: str) -> str:
    """``text`` with control and bidirectional characters (newlines included) shown as
    escapes, so data from a design file can never start a new output line, and with the first
    colon of a line that starts with ``::`` shown as ``\\x3a``: no line can be read as a GitHub
    workflow command (``::stop-commands::``, a forged ``::error``; the runner skips leading blanks)."""
    escaped = _CONTROL.sub(lambda m: _escape_char(m.group()), text)
    return _COMMAND_START.sub(lambda m: m[1] + "\\x3a", escaped)


def _escape_char(char: str) -> str:
    code = ord(char)
    return repr(char)[1:-1] if code < 0x100 else f"\\u{code:04x}"


def xml_safe(text: str) -> str:
    """``text`` without the characters XML 1.0 cannot carry, shown as escapes instead."""
    return _NOT_XML.sub(lambda m: f"\\x{ord(m.group()):02x}", text)


SKIPPED = "skipped"
"""The report's simulation status when no simulation ran (a report state, not a simulation outcome)."""


def _mark(ok: bool | None, ascii_only: bool) -> str:
    if ok is None:
        return "-"
    if ascii_only:
        return "ok" if ok else "XX"
    return "✓" if ok else "✗"


class TextReporter(Reporter):
    """One block per design: ᾱ with its method, one line per condition, assumptions, verdict."""

    name = "text"
    help = "one block per design: alpha_bar, conditions, assumptions, verdict"
    streams = True

    def render_item(self, report: CheckReport, index: int) -> str:
        return ("\n" if index else "") + self.render_one(report) + "\n"

    def render_end(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        if len(reports) > 1 or unchecked:
            return ("\n" if reports else "") + summary_line(reports, unchecked=unchecked) + "\n"
        return ""

    def render_one(self, r: CheckReport) -> str:
        a = self.ascii_only
        alpha = "alpha" if a else "ᾱ"
        title = design_title(r)
        lines = [f"{title}" + (f"  [{r.file}]" if r.file else "")]
        if r.verdict == "error":
            lines += [f"  error  {e.path + ': ' if e.path else ''}{e.message}" for e in r.errors]
            lines.append("  INVALID INPUT")
            return "\n".join(one_line(line) for line in lines)
        for which, bar in (r.alpha_bar or {}).items():
            if bar.problem:
                lines.append(f"  {_mark(False, a)} {alpha}_{which}: {bar.problem}")
                continue
            shown = bar.sup if bar.sup is not None else f"<= {bar.upper_bound}"
            approx = f" ≈ {bar.value:.10g}" if bar.value is not None and not a else (
                f" ~ {bar.value:.10g}" if bar.value is not None else "")
            claim = ""
            if bar.claimed is not None:
                claim = f"; claimed {bar.claimed} {_mark(bar.claim_ok, a)}"
            lines.append(f"    {alpha}_{which} = {shown}{approx}  ({bar.method}){claim}")
            if bar.claim_undecided:
                lines.append(
                    "        the claim is too close to the supremum to be compared (treated as failing): "
                    f"claim a value >= {bar.upper_bound}, or retry with a larger --budget"
                )
        lines += _transformation_lines(r, a)
        for c in r.conditions:
            slack = short_exact(c.slack, ascii_only=a) if c.slack is not None else "n/a"
            lines.append(f"  {_mark(c.holds, a)} {c.id}  {c.text:<44} slack {slack}")
            if c.message:
                lines.append(f"        {c.message}")
            if c.suggestion and not c.holds:
                lines.append(f"        fix: {c.suggestion}")
        if r.assumptions is not None:
            a2 = r.assumptions.A2
            if a2.holds:
                nu = f"nu = {a2.nu}" if a2.nu is not None else "static connected graph"
                short = f" (shortest {a2.nu_shortest})" if a2.nu_shortest not in (None, a2.nu) else ""
                tau = f", dwell time {a2.dwell_time}" if a2.dwell_time is not None else ""
                lines.append(f"  {_mark(True, a)} A2  jointly connected: {nu}{short}{tau}")
            else:
                lines.append(f"  {_mark(False, a)} A2  {a2.reason}")
            if a2.unused_graphs:
                unused = ", ".join(repr(g) for g in a2.unused_graphs)
                lines.append(f"        never active (not in alpha_bar or A2): {unused}")
            a3 = r.assumptions.A3_initial
            if a3.holds is None:
                lines.append(f"  {_mark(None, a)} A3  at t = 0: {a3.reason}")
            elif a3.holds:
                lines.append(
                    f"  {_mark(True, a)} A3  at t = 0: max |y^| = {a3.max_abs_yhat:.4g}, "
                    f"max |z^| = {a3.max_abs_zhat:.4g}"
                )
            else:
                lines.append(f"  {_mark(False, a)} A3  {a3.reason}")
        lines += _compatibility_lines(r, a)
        sim = r.simulation
        if sim.status == SKIPPED:
            lines.append(f"  {_mark(None, a)} simulation skipped" + (f" ({sim.message})" if sim.message else ""))
        else:
            from ..simulation import SimulationStatus  # loaded only when a simulation ran

            ok = sim.status == SimulationStatus.OK.value
            runs = f" ({sim.runs} run{'s' if sim.runs != 1 else ''})" if sim.runs else ""
            detail = ""
            if sim.max_abs_yhat is not None:
                detail = f": max |y^| = {sim.max_abs_yhat:.4g}, max |z^| = {sim.max_abs_zhat:.4g}"
            if sim.message and not ok:
                detail += f" - {sim.message}"
            detail = runs + detail
            lines.append(f"  {_mark(ok, a)} simulation {sim.status}{detail}")
            lines += _effort_lines(r, a)
        found = r.falsification
        if found is not None:
            from ..falsification import FalsifyStatus  # loaded only when the falsifier ran

            mark = _mark({FalsifyStatus.COUNTEREXAMPLE: False, FalsifyStatus.NONE_FOUND: True}.get(
                FalsifyStatus(found.status)), a)
            lines.append(f"  {mark} falsify {found.status} ({found.simulations} simulations, "
                         f"{found.seconds:.3g} s): {found.message}")
        lines += _proof_lines(r, a)
        lines += [f"  warning: {w}" for w in r.warnings]
        from ._assurance import assurance_text

        level = assurance_text(r)
        if level is not None:
            lines.append(f"  level: {level}")
        lines.append("  PASS" if r.verdict == "pass" else "  FAIL")
        return "\n".join(one_line(line) for line in lines)


LONG_NUMBER = 40
"""An exact number longer than this many characters is shown to 10 significant digits in text
output (``≈ 35``, as ᾱ's float follows its exact value); JSON keeps it exact."""


def short_exact(text: str, *, ascii_only: bool) -> str:
    """An exact number (``"233/125"``) as written, or ``≈`` (``~`` in ASCII) and its value to 10
    significant digits (``%.10g``, from the exact value: no float overflow) when it is longer than
    `LONG_NUMBER` characters; text that is not a rational number is returned as it is."""
    if len(text) <= LONG_NUMBER:
        return text
    try:
        exact = Fraction(text)
    except (ValueError, ZeroDivisionError):
        return text
    context = Context(prec=10)
    value = context.divide(Decimal(exact.numerator), Decimal(exact.denominator))
    return f"{'~' if ascii_only else '≈'} {_g10(value)}"


def _g10(value: Decimal) -> str:
    """``value`` (a Decimal of at most 10 digits) as ``%.10g`` prints a float: ``35``,
    ``3.333333333``, and beyond a float's range ``2.333333333e+400``."""
    if value == 0 or Decimal("1e-300") < abs(value) < Decimal("1e300"):
        return f"{float(value):.10g}"
    sign, digits, _ = value.as_tuple()
    shown = "".join(map(str, digits)).rstrip("0") or "0"
    mantissa = shown[0] + ("." + shown[1:] if len(shown) > 1 else "")
    exponent = value.adjusted()
    return f"{'-' if sign else ''}{mantissa}e{'+' if exponent >= 0 else '-'}{abs(exponent):02d}"

def _effort_lines(r: CheckReport, a: bool) -> list[str]:
    """The control-input and consensus lines under the simulation line (their marks: the limit's
    and the requirement's verdicts; none when nothing is judged), and their failure lines."""
    from ..verdict import failure_items
    from ._run_text import consensus_text, control_text

    sim = r.simulation
    lines = []
    if sim.control is not None:
        judged = None if sim.control.within is None else bool(sim.control.within)
        lines.append(f"  {_mark(judged, a)} control {control_text(sim.control)}")
    if sim.consensus is not None:
        judged = bool(sim.consensus.reached) if sim.consensus.required else None
        lines.append(f"  {_mark(judged, a)} consensus {consensus_text(sim.consensus)}")
    lines += [f"        {line}" for item, line in failure_items(r) if item in ("limits.u_max", "simulation.consensus")]
    return lines


def _proof_lines(r: CheckReport, a: bool) -> list[str]:
    """``check --prove``: the proof's status, horizon and margins, and its failure line."""
    proof = r.proof
    if proof is None:
        return []
    status = proof.get("status")
    margins = proof.get("margins")
    shown = f" on [0, {proof['horizon']}]" if proof.get("horizon") is not None else ""
    shown += f", margins {margins}" if margins else ""
    from ..verdict import failure_items

    lines = [f"  {_mark(True if status == 'proven' else False, a)} proof {status}{shown}"]
    return lines + [f"        {line}" for item, line in failure_items(r) if item == "proof"]


def _window_text(window: list[tuple[float, float | None]]) -> str:
    shown = [f"[{lo:.6g}, {'inf' if hi is None else f'{hi:.6g}'}]" for lo, hi in window[:4]]
    return ", ".join(shown) + (" ..." if len(window) > 4 else "")


def _compatibility_lines(r: CheckReport, a: bool) -> list[str]:
    """The F1 line (funnel compatibility, beyond the paper) and its counterexample."""
    c = r.compatibility
    if c is None:
        return []
    head = f"  {_mark(c.holds, a)} F1  funnel compatibility (beyond the paper)"
    worst = ""
    if c.worst is not None:
        at = "t -> inf" if c.worst.t is None else f"t = {c.worst.t:.6g}"
        worst = f"; min rho_z + d/dt rho_y = {c.worst.margin} at {at}"
    if c.holds is None:
        lines = [f"{head}: undecided - {c.reason}"]
    elif c.holds:
        lines = [f"{head}: rho_z + d/dt rho_y > 0{worst}"]
    else:
        lines = [f"{head}: fails for t in {_window_text(c.window)}{worst}"]
    x = c.counterexample
    if x is not None:
        from ..simulation import SimulationStatus

        breach = x.status == SimulationStatus.FUNNEL_BREACH.value
        seen = (f"leaves its {x.which} funnel at t = {x.t_event:.4g}" if breach
                and x.t_event is not None else f"simulation {x.status}")
        bound = f" (proven before t = {x.t_bound:.4g})" if x.t_bound is not None else ""
        lines.append(f"        counterexample: edge {x.edge} from y^ = 1 - {x.delta}, z^ = 0: {seen}{bound}")
    from ..verdict import failure_items

    lines += [f"        {line}" for item, line in failure_items(r) if item == "F1"]
    return lines


def interrupted_message(unchecked: int) -> str:
    """What an interrupted run's machine-readable output says in place of the designs it missed."""
    return f"interrupted: {unchecked} design(s) not checked"


def summary_line(reports: list[CheckReport], *, unchecked: int = 0) -> str:
    """``12 designs: 10 pass, 1 fail, 1 invalid``, and ``(interrupted: N not checked)`` after
    a run that stopped early."""
    n_pass = sum(r.verdict == "pass" for r in reports)
    n_fail = sum(r.verdict == "fail" for r in reports)
    n_err = sum(r.verdict == "error" for r in reports)
    noun = "design" if len(reports) == 1 else "designs"
    line = f"{len(reports)} {noun}: {n_pass} pass, {n_fail} fail, {n_err} invalid"
    return line + (f" (interrupted: {unchecked} not checked)" if unchecked else "")


class VerdictReporter(Reporter):
    """``check -q``: one line per design, ``PASS  file``, ``FAIL  file  (C4, A2)``,
    ``INVALID  file``, and the summary line after two or more."""

    name = "verdicts"
    help = "one line per design (check -q)"
    streams = True

    def render_item(self, report: CheckReport, index: int) -> str:
        word = {"pass": "PASS", "fail": "FAIL", "error": "INVALID"}[report.verdict]
        what = f"  ({', '.join(failed_ids(report))})" if report.verdict == "fail" else ""
        return one_line(f"{word:<7} {report.file or report.name or 'design'}{what}") + "\n"

    def render_end(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        if len(reports) > 1 or unchecked:
            return summary_line(reports, unchecked=unchecked) + "\n"
        return ""


class JsonReporter(Reporter):
    """One JSON object per file; a JSON array when there are several (docs/report-format.md)."""

    name = "json"
    help = "one object per design"

    def render(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        """An interrupted run is always an array, ending with :func:`interruption_report` (a
        report of the same shape, verdict ``error``), so a reader of the file alone cannot take
        a partial run for a complete one (docs/report-format.md, "Interrupted runs")."""
        if unchecked:
            reports = [*reports, interruption_report(unchecked)]
        data = [r.model_dump(mode="json") for r in reports]
        single = len(data) == 1 and not unchecked
        return json.dumps(data[0] if single else data, indent=2, ensure_ascii=False) + "\n"


INTERRUPTED_NAME = "(interrupted)"
"""The ``name`` of the report that marks an interrupted run (the JUnit test case's name too)."""


def interruption_report(unchecked: int) -> CheckReport:
    """The last element of an interrupted run's JSON report: no file, verdict ``error``, one
    error and one failure saying how many designs were not checked."""
    from .._check_report import ErrorReport

    message = interrupted_message(unchecked)
    return CheckReport(file=None, name=INTERRUPTED_NAME, verdict="error", failures=[message],
                       errors=[ErrorReport(path="", message=message)])


def failed_ids(report: CheckReport) -> list[str]:
    """Short ids of what failed: condition ids, A2, A3, alpha_bar.y, rho_z, simulation."""
    from ..verdict import failure_items

    return [item_id for item_id, _ in failure_items(report)]


class JUnitReporter(Reporter):
    """JUnit XML: one ``testsuite``, one ``testcase`` per design; ``failure`` lists what failed
    with slacks, ``error`` marks invalid input."""

    name = "junit"
    help = "JUnit XML"

    def render(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        """An interrupted run ends with one more ``testcase`` whose ``error`` says how many
        designs were not checked, so a CI that reads only this file cannot take it for a pass."""
        import xml.etree.ElementTree as ET

        suite = ET.Element(
            "testsuite",
            name="ppc-verify",
            tests=str(len(reports) + bool(unchecked)),
            failures=str(sum(r.verdict == "fail" for r in reports)),
            errors=str(sum(r.verdict == "error" for r in reports) + bool(unchecked)),
            skipped="0",
        )
        for r in reports:
            case = ET.SubElement(
                suite, "testcase", classname="ppc-verify", name=xml_safe(r.file or r.name or "design")
            )
            if r.file:
                case.set("file", xml_safe(r.file))
            from ._assurance import assurance_text

            level = assurance_text(r)
            if r.warnings or level is not None:
                props = ET.SubElement(case, "properties")
                for w in r.warnings:
                    ET.SubElement(props, "property", name="warning", value=xml_safe(w))
                if level is not None:
                    ET.SubElement(props, "property", name="assurance", value=xml_safe(level))
            if r.verdict == "fail":
                ids = failed_ids(r)
                failure = ET.SubElement(
                    case, "failure", message=xml_safe("fails: " + ", ".join(ids)), type="fail"
                )
                failure.text = xml_safe("\n".join(r.failures))
            elif r.verdict == "error":
                error = ET.SubElement(
                    case, "error", message=xml_safe("invalid input: " + "; ".join(r.failures)[:500]),
                    type="invalid",
                )
                error.text = xml_safe("\n".join(r.failures))
            if r.warnings:
                ET.SubElement(case, "system-out").text = xml_safe("\n".join(f"warning: {w}" for w in r.warnings))
        if unchecked:
            case = ET.SubElement(suite, "testcase", classname="ppc-verify", name=INTERRUPTED_NAME)
            ET.SubElement(case, "error", message=interrupted_message(unchecked), type="interrupted")
        ET.indent(suite)
        xml = ET.tostring(suite, encoding="unicode")
        # a line of element text that starts with "::" (a workflow command, when the document
        # is printed in a CI log) gets its first colon as a character reference: the same text
        xml = _XML_COMMAND_START.sub(lambda m: m[1] + "&#58;", xml)
        return '<?xml version="1.0" encoding="UTF-8"?>\n' + xml + "\n"


_XML_COMMAND_START = re.compile(r"(?:^|(?<=\r))([ \t]*):(?=:)", re.MULTILINE)


def _escape_property(text: str) -> str:
    return (
        text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
        .replace(":", "%3A").replace(",", "%2C")
    )


def _escape_message(text: str) -> str:
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


class GitHubReporter(Reporter):
    """GitHub Actions workflow commands (one ``::error`` per failing or invalid design), each
    just before that design's block of the text report, then the summary."""

    name = "github"
    help = "GitHub Actions ::error commands plus the text report"
    streams = True

    def __init__(self, *, ascii_only: bool = False) -> None:
        super().__init__(ascii_only=ascii_only)
        self.text: Reporter = TextReporter(ascii_only=ascii_only)
        """The report between the annotations: the text report, or the verdict lines (``-q``)."""

    def render_item(self, report: CheckReport, index: int) -> str:
        return self.annotation(report) + self.text.render_item(report, index)

    def render_end(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        end = self.text.render_end(reports, unchecked=unchecked)
        return end or summary_line(reports) + "\n"

    @staticmethod
    def annotation(r: CheckReport) -> str:
        """The ``::warning`` lines of a design, then its ``::error`` line when it fails or is invalid."""
        file = _escape_property(r.file or r.name or "design")
        warnings = "".join(
            f"::warning file={file},title=ppc-verify F1::{_escape_message(w)}\n" for w in r.warnings
        )
        if r.verdict == "pass":
            return warnings
        if r.verdict == "error":
            title = "ppc-verify invalid input"
        else:
            title = "ppc-verify " + " ".join(failed_ids(r))
        message = _escape_message("\n".join(r.failures) or r.verdict)
        return warnings + f"::error file={file},title={_escape_property(title)}::{message}\n"


class SarifReporter(Reporter):
    """``--format sarif``: a SARIF 2.1.0 log (GitHub code scanning, GitLab, IDE viewers); the log
    and its rules are :mod:`ppc_verify.report._sarif`'s."""

    name = "sarif"
    help = "SARIF 2.1.0"

    def render(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        from ._sarif import sarif_log

        return json.dumps(sarif_log(reports, unchecked=unchecked), indent=2, ensure_ascii=False) + "\n"


class HtmlReporter(Reporter):
    """``--format html``: one self-contained HTML page (the page of ``ppc-verify report``,
    without the funnel plots and certificates, which need the designs; the page says so)."""

    name = "html"
    help = "one self-contained HTML page"
    suffixes = (".html", ".htm")

    def __init__(self, *, ascii_only: bool = False, title: str = "ppc-verify report") -> None:
        super().__init__(ascii_only=ascii_only)
        self.title = title

    def render(self, reports: list[CheckReport], *, unchecked: int = 0) -> str:
        from ._html import NO_PLOTS, ReportEntry, html_page

        return html_page([ReportEntry(r) for r in reports], title=self.title, no_plots=NO_PLOTS)

    def render_entries(self, entries: Sequence[ReportEntry]) -> str:
        """The page of ``entries`` (check reports with their designs and plots: ``report``)."""
        from ._html import html_page

        return html_page(entries, title=self.title)


REPORTERS: dict[str, type[Reporter]] = {
    cls.name: cls
    for cls in (TextReporter, JsonReporter, JUnitReporter, GitHubReporter, SarifReporter, HtmlReporter)
}
"""Every output format of ``check``, by name, in the order the help lists them."""

FORMATS = tuple(REPORTERS)
"""Every ``check --format`` and ``--write`` name."""

DEFAULT_FORMAT = TextReporter.name


def format_help() -> tuple[str, str]:
    """The help of ``check --format`` and of ``--write``, made from `REPORTERS`."""
    others = [cls for name, cls in REPORTERS.items() if name != DEFAULT_FORMAT]
    listed = ", ".join(f"{cls.name} ({cls.help})" for cls in others)
    names = ", ".join([*(cls.name for cls in others), DEFAULT_FORMAT])
    return (f"output format (default: {DEFAULT_FORMAT}): {listed}",
            f"also write FORMAT ({names}) to OUT, from the same run (repeatable)")


def reporter_named(name: str, **options: object) -> Reporter:
    """The reporter for ``--format NAME`` (``KeyError`` for a name not in `REPORTERS`)."""
    return REPORTERS[name](**options)  # type: ignore[arg-type]


def _transformation_lines(r: CheckReport, ascii_only: bool) -> list[str]:
    """ε and its ζ1, ζ2 for each error whose transformation is not the paper's (the paper's
    ``log`` adds no line: its text output is as before; the JSON report has ζ for every ε)."""
    from ..closed_loop import LOG

    eps, zeta = ("eps", "zeta") if ascii_only else ("ε", "ζ")
    return [
        f"    {eps}_{which} = {t.epsilon}  ({t.name}): {zeta}1 = {t.zeta1}, {zeta}2 = {t.zeta2}  ({t.method})"
        for which, t in (r.transformation or {}).items() if t.name != LOG.name
    ]
