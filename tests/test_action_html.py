"""The HTML report of the GitHub Action (``html`` input, ``check --write html=…``) and the funnel
plots: ``check`` draws none, so its page says so plainly under the summary; ``ppc-verify report``
draws them, and says so on the page when matplotlib is missing instead of leaving them out."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from .test_action import ACTION, run_action

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"


def _no_plots_paragraph(page: str) -> str:
    found = re.search(r'<p id="no-plots">(.*?)</p>', page)
    assert found is not None, "the page does not say that it has no funnel plots"
    return found.group(1)


def test_the_actions_html_page_says_it_has_no_funnel_plots(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    (repo / "designs").mkdir(parents=True)
    (repo / "designs" / "good.ppc.json").write_bytes(EXAMPLE.read_bytes())
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    run = run_action(repo, {"paths": "designs/", "args": "--no-simulate", "html": "report.html", "junit": "",
                            "sarif": ""}, tmp_path)
    assert run["outputs"]["check"]["html"] == "report.html"
    page = (repo / "report.html").read_text(encoding="utf-8")
    assert "<svg" not in page  # check draws no funnels
    said = _no_plots_paragraph(page)
    assert said.startswith("<strong>No funnel plots</strong>: ") and "ppc-verify report draws them" in said
    assert "ppc-verify[plot]" in said
    # the action installs no plotting extra, and its html input says the page has no plots
    assert run["pip"] == [f"-m pip install --disable-pip-version-check --quiet {ROOT}[yaml]"]
    assert "no funnel plots, and the page says so" in " ".join(ACTION["inputs"]["html"]["description"].split())


def test_report_without_matplotlib_says_the_plot_is_missing(tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    code = ("import sys; sys.modules['matplotlib'] = None\n"  # as if the plot extra were not installed
            "from ppc_verify.cli import main\n"
            f"sys.exit(main(['report', '-q', '--no-simulate', '-o', {str(out)!r}, {str(EXAMPLE)!r}]))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    page = out.read_text(encoding="utf-8")
    assert "<svg" not in page
    found = re.search(r'<h3>funnels</h3><p class="no-plot" id="plot-0">(.*?)</p>', page)
    assert found is not None and found.group(1).startswith("no plot: ") and "matplotlib" in found.group(1)
    assert 'id="no-plots"' not in page  # the report page draws plots: only the missing one is noted


def test_report_with_matplotlib_draws_the_funnels_and_no_note(tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    done = subprocess.run([sys.executable, "-m", "ppc_verify", "report", "-q", "-o", str(out), str(EXAMPLE)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    page = out.read_text(encoding="utf-8")
    assert '<div class="plot" id="plot-0"><svg' in page and 'class="no-plot"' not in page
    assert 'id="no-plots"' not in page
