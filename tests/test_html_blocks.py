"""The HTML page shows the transformation's ζ1, ζ2 and the proof block (status, horizon,
margins) as tables; every value read back (html.parser) equals the JSON report of the same run."""

from __future__ import annotations

import json
from collections.abc import Mapping
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

import ppc_verify as pv
from ppc_verify.report import reporter_named

ROOT = Path(__file__).resolve().parents[1]
NON_LOG = ROOT / "examples" / "hou-cheng-2024-rational.json"
PAPER = ROOT / "examples" / "hou-cheng-2024-compatible.json"


class Tables(HTMLParser):
    """Every table by id: its header cells and rows of cell texts; and the h3 headings."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, dict[str, list[Any]]] = {}
        self.headings: list[str] = []
        self._table: str | None = None
        self._cell: list[str] | None = None
        self._row: list[str] = []
        self._in_h3 = False
        self._h3 = ""
        self._section = "rows"
        self.status_attr: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "table":
            self._table = a.get("id") or f"anonymous-{len(self.tables)}"
            self.tables[self._table] = {"head": [], "rows": []}
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "tr":
            self._row = []
        elif tag in ("thead", "tbody"):
            self._section = "head" if tag == "thead" else "rows"
        elif tag == "h3":
            self._in_h3, self._h3 = True, ""
        elif tag == "span" and "data-status" in a:
            self.status_attr.append(a["data-status"] or "")

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None and self._table is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._table is not None:
            if self._section == "head":
                self.tables[self._table]["head"] = self._row
            else:
                self.tables[self._table]["rows"].append(self._row)
        elif tag == "table":
            self._table = None
        elif tag == "h3":
            self._in_h3 = False
            self.headings.append(self._h3)

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)
        if self._in_h3:
            self._h3 += data


def page_and_json(report: pv.CheckReport) -> tuple[Tables, dict[str, Any]]:
    parser = Tables()
    parser.feed(reporter_named("html").render([report]))
    return parser, json.loads(reporter_named("json").render([report]))


def test_the_transformation_table_has_the_json_zetas() -> None:
    report = pv.check(pv.load_design(NON_LOG), simulate=False)
    page, data = page_and_json(report)
    table = page.tables["transformation-0"]
    assert table["head"] == ["error", "ε(s)", "name", "ζ1", "ζ2", "how"]
    expected = [[f"ε{which}", t["epsilon"], t["name"], t["zeta1"], t["zeta2"], t["method"]]
                for which, t in data["transformation"].items()]
    assert table["rows"] == expected and len(expected) == 2
    assert "transformation ε" in page.headings


def test_the_paper_transformation_adds_no_table_as_in_the_text_report() -> None:
    report = pv.check(pv.load_design(PAPER), simulate=False)
    page, data = page_and_json(report)
    assert {t["name"] for t in data["transformation"].values()} == {"log"}
    assert "transformation-0" not in page.tables and "proof-0" not in page.tables


def stub_prover(block: Mapping[str, Any]) -> Any:
    """A prover that answers ``block`` (the report carries whatever the prover says)."""
    def prove(design: Any, *, horizon: float, budget_seconds: float) -> Mapping[str, Any]:
        return {**block, "horizon": str(horizon)}
    return prove


def proof_rows(page: Tables) -> dict[str, str]:
    table = page.tables["proof-0"]
    assert table["head"] == ["proof", ""]
    return {row[0]: row[1] for row in table["rows"]}


def test_the_proof_table_has_the_json_status_horizon_and_margins() -> None:
    prover = stub_prover({"status": "proven", "margins": {"y": 0.1875, "z": 1 / 3}})
    report = pv.check(pv.load_design(PAPER), simulate=False, prove=True, prover=prover)
    page, data = page_and_json(report)
    proof = data["proof"]
    rows = proof_rows(page)
    assert rows["status"] == proof["status"] == "proven" and page.status_attr == ["proven"]
    assert rows["horizon"] == proof["horizon"]
    assert {k: float(v) for k, v in rows.items() if k.startswith("margin ")} == {
        f"margin {w}": m for w, m in proof["margins"].items()}
    assert page.headings.count("proof") == 1  # its table, no longer dumped as JSON too


def test_an_unavailable_proof_shows_its_reason_and_no_margins() -> None:
    prover = stub_prover({"status": "undecided", "margins": None, "reason": "the enclosure widened"})
    report = pv.check(pv.load_design(PAPER), simulate=False, prove=True, prover=prover)
    page, data = page_and_json(report)
    rows = proof_rows(page)
    assert rows["status"] == data["proof"]["status"] == "undecided"
    assert rows["reason"] == data["proof"]["reason"]
    assert not any(k.startswith("margin") for k in rows)


@pytest.mark.slow
def test_a_real_prove_run_renders_its_block() -> None:
    """``check --prove`` with the package's prover (about 30 s): whatever it concludes, the
    table says what its JSON says (margins null: "none")."""
    report = pv.check(pv.load_design(PAPER), simulate=False, prove=True, budget_seconds=4)
    page, data = page_and_json(report)
    proof, rows = data["proof"], proof_rows(page)
    assert rows["status"] == proof["status"] and rows["horizon"] == str(proof["horizon"])
    for w, m in (proof["margins"] or {}).items():
        assert rows[f"margin {w}"] == ("none" if m is None else str(m))
