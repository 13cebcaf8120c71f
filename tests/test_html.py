"""The HTML report, checked in a real headless Chromium (Debian's ``chromium`` package; the
browser tests skip, saying so, only when no Chromium or Chrome is installed), and the notebook
displays (``_repr_html_``)."""

from __future__ import annotations

import json
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

import ppc_verify as pv
from ppc_verify.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
FAIL_C4 = ROOT / "tests" / "cases" / "fail-c4" / "design.json"
INVALID = ROOT / "tests" / "cases" / "invalid-gain-typo" / "design.json"
BROWSER = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)
needs_browser = pytest.mark.skipif(
    BROWSER is None, reason="no Chromium or Chrome installed (apt-get install chromium): the page needs a browser"
)


class Dom(HTMLParser):
    """Element text by id, table rows (cell texts) by table id, counts of tags, every URL."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.text: dict[str, str] = {}
        self.attrs: dict[str, dict[str, str | None]] = {}
        self.rows: dict[str, list[list[str]]] = {}
        self.tags: dict[str, int] = {}
        self.urls: list[str] = []
        self._open: list[tuple[str, str | None]] = []
        self._table: str | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        data = dict(attrs)
        self.tags[tag] = self.tags.get(tag, 0) + 1
        self.urls += [v for k, v in attrs if k in ("src", "href", "xlink:href", "action") and v]
        ident = data.get("id")
        if ident:
            self.attrs[ident] = data
            self.text.setdefault(ident, "")
        if tag == "table" and ident:
            self._table = ident
            self.rows[ident] = []
        elif tag == "tr" and self._table:
            self.rows[self._table].append([])
        elif tag == "td" and self._table:
            self._cell = []
        if tag not in ("br", "meta", "img", "input", "link", "hr"):
            self._open.append((tag, ident))

    def handle_endtag(self, tag: str) -> None:
        if tag == "td" and self._cell is not None and self._table:
            self.rows[self._table][-1].append("".join(self._cell).strip())
            self._cell = None
        if tag == "tr" and self._table and not self.rows[self._table][-1]:
            self.rows[self._table].pop()          # the header row (th cells only)
        if tag == "table":
            self._table = None
        while self._open:
            if self._open.pop()[0] == tag:
                break

    def handle_data(self, data: str) -> None:
        for _, ident in self._open:
            if ident:
                self.text[ident] += data
        if self._cell is not None:
            self._cell.append(data)


def parse(html: str) -> Dom:
    dom = Dom()
    dom.feed(html)
    return dom


def chromium(page: Path, tmp_path: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    assert BROWSER is not None
    command = [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run",
               f"--user-data-dir={tmp_path / 'profile'}", *extra, page.as_uri()]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, check=True)


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "report.html"
    code = main(["report", "--no-config", "-q", "--no-simulate", str(EXAMPLE), str(FAIL_C4), str(INVALID),
                 "-o", str(out)])
    assert code == 2  # an invalid input, as check would say
    return out


def test_page_is_self_contained(page: Path) -> None:
    html = page.read_text(encoding="utf-8")
    dom = parse(html)
    assert dom.urls and all(u.startswith("#") for u in dom.urls)   # only references inside the page
    assert dom.tags.get("script", 0) == 0 and dom.tags.get("img", 0) == 0
    assert dom.tags["svg"] == 2                          # one inline plot per checked design
    assert "Content-Security-Policy" in html and "default-src 'none'" in html
    assert all(u.startswith("http://www.w3.org/") for u in _namespace_urls(html))


def _namespace_urls(html: str) -> list[str]:
    import re

    return re.findall(r"https?://[^\s\"'<>)]+", html)


@needs_browser
def test_page_in_a_browser(page: Path, tmp_path: Path) -> None:
    dom = parse(chromium(page, tmp_path, "--dump-dom").stdout)
    assert [dom.attrs[f"verdict-{k}"]["data-verdict"] for k in range(3)] == ["pass", "fail", "error"]
    assert [dom.text[f"verdict-{k}"] for k in range(3)] == ["PASS", "FAIL", "INVALID INPUT"]
    assert dom.text["summary"] == "3 designs: 1 pass, 1 fail, 1 invalid"
    passing = dom.rows["conditions-0"]
    assert [row[0] for row in passing] == ["C0", "C1", "C2", "C3", "C4", "C5"]
    assert [row[3] for row in passing] == ["1/10", "35", "233/125", "81/250", "11/5", "1/10"]
    assert all(row[2] == "✓" and row[4] == "" for row in passing)
    c4 = dom.rows["conditions-1"][4]
    assert c4[0] == "C4" and c4[2] == "✗" and c4[3] == "-23/10"
    assert c4[4].startswith("reduce a2 below") and "27/50" in c4[4]
    assert dom.rows["errors-2"] == [["gains.h7", "unknown key (not in schema_version 1)"]]
    assert dom.rows["alpha-0"][0][1] == "49/50"
    assert dom.tags["svg"] >= 2                          # the browser kept the inline plots


@needs_browser
def test_screenshot_shows_the_page(page: Path, tmp_path: Path) -> None:
    from matplotlib.image import imread

    shot = tmp_path / "shot.png"
    chromium(page, tmp_path, f"--screenshot={shot}", "--window-size=1200,4000", "--hide-scrollbars")
    pixels = imread(shot)
    assert pixels.shape[:2] == (4000, 1200)
    rgb = pixels[..., :3].reshape(-1, 3)
    assert rgb.std() > 0.05                              # not a blank page
    green = (rgb[:, 1] > 0.4) & (rgb[:, 0] < 0.2) & (rgb[:, 2] < 0.3)
    red = (rgb[:, 0] > 0.7) & (rgb[:, 1] < 0.25) & (rgb[:, 2] < 0.3)
    assert green.sum() > 200 and red.sum() > 200        # the PASS and FAIL badges are drawn


def test_design_text_is_escaped(tmp_path: Path) -> None:
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["name"] = "--><script>alert(1)</script>&"
    data["gains"]["h5"] = 1.4
    data["simulation"]["horizon"] = 0.5
    path = tmp_path / "evil.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    out = tmp_path / "r.html"
    assert main(["report", "--no-config", "-q", "--no-simulate", str(path), "-o", str(out)]) == 1
    html = out.read_text(encoding="utf-8")
    assert "<svg" in html                                # the plot's title carries the name too
    assert "<script" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;&amp;" in html


def test_compatibility_and_its_counterexample_get_their_own_section() -> None:
    from ppc_verify.report import check_report_html

    paper = pv.check(pv.load_design(ROOT / "examples" / "hou-cheng-2024.json"), simulate=False)
    html = check_report_html(paper)
    assert "<h3>funnel compatibility (F1, beyond the paper)</h3>" in html
    rows = dict((row[0], row[1]) for row in parse(html).rows["compatibility-0"])
    assert rows["holds"] == "✗" and rows["may fail for t in"] == "[0, 0.535187]"
    assert rows["min ρ_z + dρ_y/dt"] == "-47/20 at t = 0"
    assert rows["counterexample"].startswith("edge [1, 2] from ŷ = 1 − 0.01, ẑ = 0: simulation skipped "
                                             "(proven before t = 0.02626)")
    assert "initial_state x = [4.95, 0, 0, 0, 0]; v = [0, 0, 0, 0, 0]" in rows["counterexample"]
    passing = pv.check(pv.load_design(EXAMPLE), simulate=False)
    assert dict((row[0], row[1]) for row in parse(check_report_html(passing)).rows["compatibility-0"])["holds"] == "✓"
    assert "<h3>strict</h3>" not in check_report_html(passing)        # a false flag is not a section


def test_certificate_block_is_on_the_page(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    certified = tmp_path / "certified.json"
    no_gains = ROOT / "examples" / "hou-cheng-2024-no-gains.json"
    assert main(["synthesize", "--no-config", "-q", "--no-simulate", str(no_gains), "--fix", "phi=1",
                 "--funnel-rates", "-o", str(certified)]) == 0
    out = tmp_path / "r.html"
    assert main(["report", "--no-config", "-q", "--no-plots", "--no-simulate", str(certified), "-o", str(out)]) == 0
    dom = parse(out.read_text(encoding="utf-8"))
    rows = dict((row[0], row[1]) for row in dom.rows["certificate-0"])
    record = json.loads(certified.read_text(encoding="utf-8"))["certificate"]
    assert rows["objective"] == "balanced" and rows["margin"] == record["margin"]
    assert rows["C5"] == f"slack {record['conditions']['C5']}"


def test_report_output_must_be_html(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", "--no-config", str(EXAMPLE), "-o", str(tmp_path / "r.txt")]) == 2
    assert "must end in .html" in capsys.readouterr().err


# ------------------------------------------------------------------------------ notebooks


@pytest.fixture(scope="module")
def result() -> pv.SimulationResult:
    return pv.simulate(pv.load_design(EXAMPLE), horizon=1, keep_trajectories=True)


def test_repr_html_of_a_check_report() -> None:
    report = pv.check(pv.load_design(FAIL_C4), simulate=False)
    dom = parse(report._repr_html_())
    assert dom.attrs["verdict-0"]["data-verdict"] == "fail"
    assert dom.rows["conditions-0"][4][3] == "-23/10"


def test_repr_html_of_a_simulation_has_the_plot(result: pv.SimulationResult) -> None:
    html = result._repr_html_()
    dom = parse(html)
    assert dom.tags["svg"] == 1 and "<table" in html and "ok" in html
    bare = pv.simulate(pv.load_design(EXAMPLE), horizon=np.float64(0.5))
    assert "keep_trajectories=True" in bare._repr_html_()


def test_repr_html_of_a_certificate() -> None:
    design = pv.load_design(ROOT / "examples" / "hou-cheng-2024-no-gains.json")
    cert = pv.synthesize(design, fixed={"phi": np.int64(1)})
    dom = parse(cert._repr_html_())
    assert dom.rows["certificate-0"][0] == ["outcome", "certified"]
    record = cert.to_record()
    assert parse(record._repr_html_()).rows["certificate-0"][0] == ["objective", "balanced"]


@needs_browser
def test_notebook_fragments_render_in_a_browser(result: pv.SimulationResult, tmp_path: Path) -> None:
    report = pv.check(pv.load_design(EXAMPLE))
    body = report._repr_html_() + result._repr_html_()
    page = tmp_path / "fragments.html"
    page.write_text(f"<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>{body}</body></html>",
                    encoding="utf-8")
    dom = parse(chromium(page, tmp_path, "--dump-dom").stdout)
    assert dom.text["verdict-0"] == "PASS" and dom.tags["svg"] == 2   # the usage bars and the plot


def test_a_design_without_a_name_is_titled_by_its_file(tmp_path: Path) -> None:
    # as in the text report: never "(unnamed design)" for a design that came from a named file
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    del data["name"]
    path = tmp_path / "wing-7.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    out = tmp_path / "r.html"
    main(["report", "--no-config", "-q", "--no-simulate", "--no-plots", str(path), "-o", str(out)])
    html = out.read_text(encoding="utf-8")
    assert "(unnamed design)" not in html and "<h2>wing-7.json <small" in html


def test_compatibility_is_a_table_not_raw_json() -> None:
    from ppc_verify.report import check_report_html

    paper = pv.check(pv.load_design(ROOT / "examples" / "hou-cheng-2024.json"), simulate=False)
    for html in (check_report_html(paper), paper._repr_html_()):
        assert "&quot;" not in html and "<pre" not in html
        dom = parse(html)
        assert dom.rows["compatibility-0"] and dom.rows["compatibility-edges-0"]
        assert "counterexample" in html and "-47/20" in html and "[0, 0.535187]" in html
        assert html.count("\n") < 5


def test_control_and_bidi_characters_of_a_name_do_not_reach_the_page(tmp_path: Path) -> None:
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["name"] = "a\x00b\u202ec\x1bd"
    data["simulation"]["horizon"] = 0.5
    path = tmp_path / "n.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    out = tmp_path / "r.html"
    assert main(["report", "--no-config", "-q", "--no-simulate", str(path), "-o", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    assert "<svg" in html                                # the plot's title carries the name too
    assert not any(c in html for c in "\x00\u202e\x1b")
    assert "a\\x00b\\u202ec\\x1bd" in html
    report = pv.check(pv.load_design(path), simulate=False)
    assert not any(c in report._repr_html_() for c in "\x00\u202e\x1b")
