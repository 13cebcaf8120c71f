"""SARIF 2.1.0 output (``check --format sarif``): one result per failed item (level ``error``)
and one per warning (level ``warning``), for code scanning.

Each failed condition, assumption, ᾱ claim, funnel-compatibility check or validation
simulation of a design is one ``result`` whose ``ruleId`` is ``C0``–``C5``, ``A2``, ``A3``,
``ALPHA``, ``F1``, ``SIM``, ``UMAX`` (the control input limit) or ``CONS`` (required
consensus); an invalid input is one ``INPUT`` result per problem. Results
point at the design file, at the line of the top-level key concerned (``gains`` for C0–C5).
See docs/ci.md, "SARIF and code scanning".
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from typing import Any
from urllib.parse import quote

from .._check_report import CheckReport
from .._limits import MAX_FILE_BYTES
from ..theorem import THEOREM_1
from ._reporters import SarifReporter as SarifReporter
from ._reporters import interrupted_message

__all__ = ["RULES", "SarifReporter", "rule_of", "sarif_log"]

SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"
SARIF_VERSION = "2.1.0"

RULES: dict[str, tuple[str, str, str]] = {
    **{c.id: (f"{THEOREM_1.name} condition {c.id}", f"{c.id}: {c.text}", c.help) for c in THEOREM_1},
    "A2": (
        "Assumption 2 (joint connectivity)",
        "A2: the switching signal has a positive dwell time and the union of the graphs over every "
        "interval of length nu is connected",
        "Add edges or graphs to the switching sequence so that every window of the cycle connects "
        "all agents, or shorten the cycle.",
    ),
    "A3": (
        "Assumption 3 at t = 0",
        "A3: every edge of the first graph starts strictly inside both of its funnels",
        "Move the initial state closer to consensus, or widen the funnels at t = 0 (larger rho(0)).",
    ),
    "ALPHA": (
        "alpha_bar: the performance functions",
        "ALPHA: each performance function is usable by Theorem 1 (positive, C1, inf rho > 0, "
        "alpha bounded) and each claimed alpha_bar is at least the supremum",
        "Raise the claimed alpha_bar to the supremum the report gives, or change the performance "
        "function so that it is positive with a positive limit.",
    ),
    "F1": (
        "Funnel compatibility",
        "F1: the funnels of y and z are compatible along the switching signal",
        "Follow the counterexample in the report: widen rho_y relative to rho_z or slow them down.",
    ),
    "SIM": (
        "Validation simulation",
        "SIM: the closed loop stays inside both funnels in the validation simulation, with "
        "Assumption 3 at every switching instant",
        "Run `ppc-verify simulate FILE --plot out.png` to see where the funnel is left; fix the "
        "conditions first, then the initial states or the funnels.",
    ),
    "UMAX": (
        "Control input limit",
        "UMAX: the simulated control input stays within the design's limits.u_max in every "
        "coordinate (evidence from the validation simulation, not a bound)",
        "Run `ppc-verify simulate FILE --plot out.png` to see when u peaks; lower the gains or "
        "widen the funnels near the peak, or raise limits.u_max.",
    ),
    "CONS": (
        "Consensus within the horizon",
        "CONS: the simulated disagreement over all agents falls below simulation.consensus.tolerance "
        "within the horizon and stays there (the design requires it)",
        "Lengthen simulation.horizon, raise simulation.consensus.tolerance, or tighten the funnels "
        "(smaller rho_inf) so that the agents agree sooner.",
    ),
    "INPUT": (
        "Invalid design file",
        "INPUT: the design file can be read and follows the design schema",
        "Fix the file at the JSON path named in the message (`ppc-verify schema design` prints "
        "the schema).",
    ),
    "F1-UNPROVEN": (
        "Funnel compatibility without a proof",
        "F1-UNPROVEN: F1 fails after t = 0 or is undecided, and no proof of the initial state covers "
        "its window (check fails closed)",
        "Run `ppc-verify check --prove` to prove the initial state over F1's window, or change the "
        "funnels so that F1 holds; `--allow-f1-warning` (Action input `allow-f1-warning`) makes it a warning.",
    ),
    "PROOF": (
        "Proof of the initial state",
        "PROOF: with check --prove, the closed loop is proven to stay inside both funnels from the "
        "initial state",
        "Read the report's proof block: a refuted proof gives the breach; an undecided or unavailable "
        "one says why (a larger --budget, or a prover).",
    ),
}
"""Rule id → (name, full description, help)."""

_KEY_OF_RULE = {"A2": "switching", "A3": "initial_state", "SIM": "simulation", "ALPHA": "performance",
                "F1": "performance", "UMAX": "limits", "CONS": "simulation", "F1-UNPROVEN": "performance",
                "PROOF": "initial_state"}


def rule_of(item_id: str) -> str:
    """The SARIF rule of a failed item id (``C2``, ``alpha_bar.y``, ``rho_z``, ``simulation``)."""
    if item_id in RULES:
        return item_id
    if item_id.startswith(("alpha_bar", "rho_")):
        return "ALPHA"
    if item_id == "simulation":
        return "SIM"
    if item_id == "limits.u_max":
        return "UMAX"
    if item_id == "simulation.consensus":
        return "CONS"
    return item_id


def _rule_json(rule_id: str) -> dict[str, Any]:
    name, full, help_text = RULES.get(rule_id, (rule_id, rule_id, "See the report."))
    return {
        "id": rule_id,
        "name": re.sub(r"\W+", "", name.title()) or rule_id,
        "shortDescription": {"text": name},
        "fullDescription": {"text": full},
        "help": {"text": help_text, "markdown": help_text},
        "defaultConfiguration": {"level": "error"},
    }


def _uri(file: str) -> str:
    path = Path(file)
    if path.is_absolute():
        return path.as_uri()
    return quote(path.as_posix())


def _line_of(file: str | None, key: str) -> int:
    """The 1-based line of the top-level ``key`` in a JSON, YAML or TOML design (else 1)."""
    if not file or not key:
        return 1
    pattern = re.compile(rf'^\s*(["\']?{re.escape(key)}["\']?\s*[:=]|\[{re.escape(key)}[\].])')
    try:
        with open(file, "rb") as handle:
            text = handle.read(MAX_FILE_BYTES).decode("utf-8-sig", errors="replace")
    except OSError:
        return 1
    for number, line in enumerate(text.splitlines(), start=1):
        if pattern.match(line):
            return number
    return 1


def _result(
    report: CheckReport, rule_id: str, message: str, key: str, index: dict[str, int], level: str = "error"
) -> dict[str, Any]:
    file = report.file or report.name or "design"
    digest = hashlib.sha256(f"{file}\0{rule_id}\0{message}".encode()).hexdigest()[:32]
    return {
        "ruleId": rule_id,
        "ruleIndex": index[rule_id],
        "level": level,
        "message": {"text": message},
        "locations": [{
            "physicalLocation": {
                "artifactLocation": {"uri": _uri(file)},
                "region": {"startLine": _line_of(report.file, key)},
            },
            "logicalLocations": [{"fullyQualifiedName": key or "design", "kind": "member"}],
        }],
        "partialFingerprints": {"ppcVerifyResult/v1": digest},
        "properties": {"design": report.name},
    }


def _items(report: CheckReport) -> list[tuple[str, str, str, str]]:
    """``(rule, message, top-level key, level)`` for each result of one report: ``error`` for
    each failed item, ``warning`` for each warning (F1 failing only after ``t = 0`` or
    undecided, which the text report shows as ``warning:`` and does not fail the design)."""
    from ..verdict import failure_records

    if report.verdict == "error":
        return [("INPUT", f"{e.path}: {e.message}" if e.path else e.message, e.path.split(".")[0].split("[")[0],
                 "error") for e in report.errors] or [
            ("INPUT", "; ".join(report.failures) or "invalid input", "", "error")]
    out = []
    for failure in failure_records(report):
        rule = failure.rule
        out.append((rule, failure.text, "gains" if rule in THEOREM_1 else _KEY_OF_RULE.get(rule, ""), "error"))
    out += [("F1", warning, _KEY_OF_RULE["F1"], "warning") for warning in report.warnings]
    return out


def sarif_log(reports: list[CheckReport], *, unchecked: int = 0) -> dict[str, Any]:
    """The SARIF log of a ``check`` run: one run, every rule, one result per failed item; an
    interrupted run (``unchecked`` designs not reached) says so in an unsuccessful invocation."""
    from .._version import __version__

    index = {rule_id: k for k, rule_id in enumerate(RULES)}
    rules = [_rule_json(rule_id) for rule_id in RULES]
    results = []
    for report in reports:
        for rule_id, message, key, level in _items(report):
            if rule_id not in index:
                index[rule_id] = len(rules)
                rules.append(_rule_json(rule_id))
            results.append(_result(report, rule_id, message, key, index, level))
    run: dict[str, Any] = {
        "tool": {"driver": {
            "name": "ppc-verify", "version": __version__, "semanticVersion": __version__, "rules": rules,
        }},
        "results": results,
        "columnKind": "unicodeCodePoints",
    }
    from ._assurance import assurance_text

    levels = [{"file": r.file, "design": r.name, "assurance": r.assurance, "level": assurance_text(r)}
              for r in reports if r.verdict == "pass"]
    if levels:
        run["properties"] = {"ppcVerifyPasses": levels}  # a PASS has no result: its level is said here
    if unchecked:
        run["invocations"] = [{
            "executionSuccessful": False,
            "toolExecutionNotifications": [
                {"level": "error", "message": {"text": interrupted_message(unchecked)}},
            ],
        }]
    return {"$schema": SARIF_SCHEMA, "version": SARIF_VERSION, "runs": [run]}
