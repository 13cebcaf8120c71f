"""Terminal conventions: colour that honours NO_COLOR and FORCE_COLOR, progress on stderr only
on a terminal (checked under a real pseudo-terminal) and not under CI or -q, ``-q``/``-v``, and
shell completion scripts run in bash, zsh and fish (each skipped, saying so, when the shell is
not installed)."""

from __future__ import annotations

import io
import os
import pty
import select
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ppc_verify.cli import build_parser, colour_enabled, completion_script, main, progress_enabled
from ppc_verify.report import FORMATS

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = "examples/hou-cheng-2024-compatible.json"
FAIL_C4 = "tests/cases/fail-c4/design.json"
GREEN, RED = "\x1b[32m", "\x1b[31m"


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize(
    ("env", "tty", "expected"),
    [
        ({}, False, False),
        ({}, True, True),
        ({"NO_COLOR": "1"}, True, False),
        ({"NO_COLOR": ""}, True, True),              # set but empty: no effect (no-color.org)
        ({"FORCE_COLOR": "1"}, False, True),
        ({"FORCE_COLOR": "1", "NO_COLOR": "1"}, False, False),
        ({"TERM": "dumb"}, True, False),
    ],
)
def test_colour_rules(env: dict[str, str], tty: bool, expected: bool) -> None:
    assert colour_enabled(Tty() if tty else io.StringIO(), env) is expected


@pytest.mark.parametrize(
    ("env", "tty", "quiet", "expected"),
    [({}, True, False, True), ({"CI": "true"}, True, False, False), ({}, True, True, False), ({}, False, False, False)],
)
def test_progress_rules(env: dict[str, str], tty: bool, quiet: bool, expected: bool) -> None:
    assert progress_enabled(Tty() if tty else io.StringIO(), quiet=quiet, environ=env) is expected


@pytest.fixture
def at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    for name in ("NO_COLOR", "FORCE_COLOR", "CI"):
        monkeypatch.delenv(name, raising=False)


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main([args[0], "--no-config", *args[1:]])
    out, err = capsys.readouterr()
    return code, out, err


def test_force_color_colours_verdicts_only_in_text(
    at_root: None, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("FORCE_COLOR", "1")
    code, out, _ = run(["check", "--no-simulate", EXAMPLE, FAIL_C4], capsys)
    assert code == 1
    assert f"\x1b[1m{GREEN}PASS\x1b[0m" in out and f"\x1b[1m{RED}FAIL\x1b[0m" in out
    assert f"  {RED}✗\x1b[0m C4" in out
    for fmt in ("json", "junit", "sarif"):
        _, machine, _ = run(["check", "--no-simulate", "--format", fmt, FAIL_C4], capsys)
        assert "\x1b[" not in machine, fmt
    _, github, _ = run(["check", "--no-simulate", "--format", "github", FAIL_C4], capsys)
    assert github.startswith("::error file=tests/cases/fail-c4/design.json,") and "\x1b[" not in github.split("\n")[0]
    monkeypatch.setenv("NO_COLOR", "1")
    _, plain, _ = run(["check", "--no-simulate", EXAMPLE], capsys)
    assert "\x1b[" not in plain


def test_quiet_prints_verdicts_only(at_root: None, capsys: pytest.CaptureFixture[str]) -> None:
    invalid = "tests/cases/invalid-gain-typo/design.json"
    code, out, err = run(["check", "-q", "--no-simulate", EXAMPLE, FAIL_C4, invalid], capsys)
    assert code == 2 and err == ""
    assert out.splitlines() == [
        f"PASS    {EXAMPLE}",
        f"FAIL    {FAIL_C4}  (C4)",
        "INVALID tests/cases/invalid-gain-typo/design.json",
        "3 designs: 1 pass, 1 fail, 1 invalid",
    ]


def test_verbose_prints_routes_and_timings(at_root: None, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(["check", "-v", "--no-simulate", EXAMPLE], capsys)
    assert code == 0 and "PASS" in out
    line = next(line for line in err.splitlines() if f"{EXAMPLE}: pass in" in line)
    assert "alpha_y: closed form" in line and "simulation skipped" in line
    assert "1 design file(s) to check" in err


def _on_a_pty(args: list[str], env: dict[str, str]) -> tuple[int, str]:
    """Run the CLI with stderr on a pseudo-terminal; returns the exit code and what it drew."""
    master, slave = pty.openpty()
    code = "import sys; from ppc_verify.cli import main; sys.exit(main(sys.argv[1:]))"
    process = subprocess.Popen([sys.executable, "-c", code, *args], cwd=ROOT, stdout=subprocess.DEVNULL,
                               stderr=slave, env=env)
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 60)
        if not ready:
            break
        try:
            data = os.read(master, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return process.wait(timeout=60), b"".join(chunks).decode("utf-8", "replace")


@pytest.mark.parametrize(("extra_env", "extra_args", "drawn"), [({}, [], True), ({"CI": "1"}, [], False),
                                                               ({}, ["-q"], False)])
def test_progress_bar_on_a_terminal(extra_env: dict[str, str], extra_args: list[str], drawn: bool) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "NO_COLOR", "FORCE_COLOR")}
    env.update(PYTHONPATH=str(ROOT), TERM="xterm", COLUMNS="100", **extra_env)
    files = [EXAMPLE, FAIL_C4, "tests/cases/fail-c1-zero-slack/design.json"]
    code, drawn_text = _on_a_pty(["check", "--no-config", "--no-simulate", *extra_args, *files], env)
    assert code == 1
    assert ("checking" in drawn_text) is drawn, drawn_text[-500:]
    assert "PASS" not in drawn_text and "fail-c4" not in drawn_text   # the report stays on stdout


# ------------------------------------------------------------------------------ completion


def test_completion_command_prints_the_script(capsys: pytest.CaptureFixture[str]) -> None:
    for shell in ("bash", "zsh", "fish"):
        assert main(["completion", shell]) == 0
        assert capsys.readouterr().out == completion_script(build_parser(), shell)


def _bash_complete(words: list[str]) -> list[str]:
    script = completion_script(build_parser(), "bash")
    line = " ".join(f"'{w}'" for w in words)
    probe = (f"{script}\nCOMP_WORDS=({line}); COMP_CWORD={len(words) - 1}; _ppc_verify; "
             'printf "%s\\n" "${COMPREPLY[@]}"')
    done = subprocess.run(["bash", "--norc", "--noprofile", "-c", probe], capture_output=True, text=True,
                          cwd=ROOT, timeout=60, check=True)
    return done.stdout.split()


@pytest.mark.skipif(shutil.which("bash") is None, reason="bash is not installed")
def test_bash_completion() -> None:
    assert _bash_complete(["ppc-verify", "ch"]) == ["check"]
    assert "report" in _bash_complete(["ppc-verify", ""]) and "completion" in _bash_complete(["ppc-verify", ""])
    assert _bash_complete(["ppc-verify", "check", "--fo"]) == ["--format"]
    assert _bash_complete(["ppc-verify", "check", "--format", ""]) == list(FORMATS)
    assert _bash_complete(["ppc-verify", "simulate", "--no-c"]) == ["--no-config"]
    assert _bash_complete(["ppc-verify", "check", "examples/hou-cheng-2024.j"]) == ["examples/hou-cheng-2024.json"]


@pytest.mark.skipif(shutil.which("fish") is None, reason="fish is not installed (apt-get install fish)")
def test_fish_completion(tmp_path: Path) -> None:
    script = tmp_path / "ppc-verify.fish"
    script.write_text(completion_script(build_parser(), "fish"), encoding="utf-8")

    def complete(line: str) -> list[str]:
        done = subprocess.run(["fish", "--no-config", "-c", f"source {script}; complete -C '{line}'"],
                              capture_output=True, text=True, timeout=60, check=True, cwd=ROOT)
        return [row.split("\t")[0] for row in done.stdout.splitlines()]

    assert "check" in complete("ppc-verify ") and "report" in complete("ppc-verify ")
    assert complete("ppc-verify check --form") == ["--format"]
    assert set(complete("ppc-verify check --format ")) == set(FORMATS)


@pytest.mark.skipif(shutil.which("zsh") is None, reason="zsh is not installed (apt-get install zsh)")
def test_zsh_completion_loads(tmp_path: Path) -> None:
    script = tmp_path / "_ppc-verify"
    script.write_text(completion_script(build_parser(), "zsh"), encoding="utf-8")
    probe = (f"autoload -U compinit && compinit -u -d {tmp_path / 'dump'}; source {script}; "
             "print -r -- $_comps[ppc-verify]")
    done = subprocess.run(["zsh", "-f", "-c", probe], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert "_ppc_verify" in done.stdout


def test_completion_lists_every_command() -> None:
    script = completion_script(build_parser(), "fish")
    for command in ("check", "alpha", "synthesize", "simulate", "schema", "report", "completion"):
        assert f"-a {command} " in script


def test_spinner_for_a_simulation_on_a_terminal() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "NO_COLOR", "FORCE_COLOR")}
    env.update(PYTHONPATH=str(ROOT), TERM="xterm", COLUMNS="100")
    code, drawn = _on_a_pty(["simulate", "--no-config", EXAMPLE], env)
    assert code == 0 and "simulating" in drawn


def test_quiet_simulate_and_synthesize(at_root: None, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["simulate", "-q", EXAMPLE, "--horizon", "1"], capsys)
    assert code == 0 and out == "simulation: ok (paper J, horizon 1 s)\n"
    code, out, _ = run(["synthesize", "-q", "examples/hou-cheng-2024-no-gains.json", "--fix", "phi=1",
                        "--funnel-rates", "--no-simulate"], capsys)
    assert code == 0 and out.startswith("synthesis (balanced): certified") and out.count("\n") == 1


def test_infeasible_synthesis_with_output_writes_nothing(
    at_root: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "certified.json"
    code, text, err = run(["synthesize", "examples/hou-cheng-2024-no-gains.json", "--fix", "h5=1", "--fix", "h4=2",
                           "-o", str(out)], capsys)
    assert code == 1 and "infeasible" in text and err == "" and not out.exists()


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["check", "--help"]])
def test_version_and_help_to_a_full_device_are_exit_2(args: list[str]) -> None:
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "ppc_verify", *args], stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=120, check=False, cwd=ROOT)
    assert done.returncode == 2
    assert done.stderr == "ppc-verify: cannot write to standard output: No space left on device\n"


@pytest.mark.skipif(shutil.which("bash") is None, reason="bash is not installed")
def test_bash_completion_of_a_choice_argument_offers_the_choices() -> None:
    assert _bash_complete(["ppc-verify", "schema", ""]) == ["design", "report", "certificate", "proof"]
    assert _bash_complete(["ppc-verify", "schema", "re"]) == ["report"]
    assert _bash_complete(["ppc-verify", "completion", ""]) == ["bash", "zsh", "fish"]
    assert _bash_complete(["ppc-verify", "schema", "--no-c"]) == ["--no-config"]


def test_fish_completion_of_a_choice_argument_offers_the_choices() -> None:
    script = completion_script(build_parser(), "fish")
    expected = "complete -c ppc-verify -n '__fish_seen_subcommand_from schema' -f -a 'design report certificate proof'"
    assert expected in script
    assert "complete -c ppc-verify -n '__fish_seen_subcommand_from schema' -F" not in script
