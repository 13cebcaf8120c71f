"""The documentation cannot rot: every example in README.md and docs/*.md runs.

Conventions (stated for writers in docs/cli.md, "How the examples are tested"):

- Every ```python block runs, in order, one namespace per Markdown file. A block directly
  preceded by a ``<!-- no-test -->`` line is skipped.
- In ```sh, ```shell and ```console blocks, every line ``$ ppc-verify ARGS`` runs through the real
  CLI in-process (``ppc_verify.cli.main``). A trailing ``# exit N`` comment gives the expected exit
  code; without one the command must exit 0. ``> FILE`` redirects standard output to a file; other
  shell syntax (pipes, ``&&``, ``;``) is refused. Other lines (``$ pip …``, prose) are not run.
- In ```console blocks the lines after a command, up to the next ``$`` line, are its expected
  output (standard output, then standard error). A line ``...`` matches any number of lines and
  ``...`` inside a line matches any text; trailing spaces are ignored. A command followed by no
  output lines is not compared.
- Examples run in a scratch directory that mirrors the repository root (one symbolic link per
  top-level entry): paths such as ``examples/hou-cheng-2024.json`` resolve as from the root, and
  files the examples write (``paper.png``, ``report.xml``) stay out of the working tree.
- Every relative link in docs/*.md and README.md points to an existing file.
"""

from __future__ import annotations

import os
import re
import shlex
import traceback
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md"))
MARKDOWN = [ROOT / "README.md", *DOCS]

NO_TEST = "<!-- no-test -->"
SHELL_LANGUAGES = {"sh", "shell", "bash", "console"}
_FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*([\w+-]*)")
_EXIT = re.compile(r"\s#\s*exit\s+(\d+)\b[^'\"]*$")


@dataclass
class Block:
    """One fenced code block of a Markdown file."""

    path: Path
    language: str
    line: int                      # 1-based line of the first content line
    lines: list[str]
    skipped: bool

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


@dataclass
class Command:
    """One ``$ ppc-verify …`` line, with its expected exit code and (console blocks) output."""

    where: str
    text: str
    exit_code: int
    expected: list[str] | None = None
    argv: list[str] = field(default_factory=list)
    redirect: str | None = None


def fenced_blocks(path: Path) -> list[Block]:
    """The fenced code blocks of a Markdown file, in order."""
    blocks: list[Block] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    k = 0
    while k < len(lines):
        match = _FENCE.match(lines[k])
        if not match:
            k += 1
            continue
        fence, language = match.group(2), match.group(3).lower()
        previous = next((lines[j].strip() for j in range(k - 1, -1, -1) if lines[j].strip()), "")
        start = k + 1
        k = start
        while k < len(lines) and not lines[k].strip().startswith(fence):
            k += 1
        blocks.append(Block(path, language, start + 1, lines[start:k], previous == NO_TEST))
        k += 1
    return blocks


def _parse_command(text: str, where: str) -> Command:
    match = _EXIT.search(text)
    exit_code = int(match.group(1)) if match else 0
    tokens = shlex.split(text, comments=True)
    assert tokens[0] == "ppc-verify", where
    argv: list[str] = []
    redirect = None
    items = iter(tokens[1:])
    for token in items:
        if token in ("|", "||", "&&", ";", "&", "<", "2>", "2>&1") or token.startswith(("|", "&", ";", "2>")):
            raise AssertionError(f"{where}: shell syntax {token!r} is not supported in a tested example")
        if token == ">":
            redirect = next(items, None)
            assert redirect, f"{where}: '>' without a file"
        elif token.startswith(">"):
            redirect = token[1:]
        else:
            argv.append(token)
    return Command(where, text, exit_code, None, argv, redirect)


def shell_commands(block: Block) -> list[Command]:
    """The ``$ ppc-verify`` lines of a shell block; in console blocks, with their output."""
    commands: list[Command] = []
    current: Command | None = None
    for offset, raw in enumerate(block.lines):
        stripped = raw.strip()
        if stripped.startswith("$ "):
            current = None
            if stripped.startswith("$ ppc-verify ") or stripped == "$ ppc-verify":
                where = f"{block.path.relative_to(ROOT)}:{block.line + offset}"
                current = _parse_command(stripped[2:], where)
                if block.language == "console":
                    current.expected = []
                commands.append(current)
        elif current is not None and current.expected is not None:
            current.expected.append(raw.rstrip())
    for command in commands:
        if command.expected is not None:
            while command.expected and not command.expected[-1]:
                command.expected.pop()
            if not command.expected:
                command.expected = None
    return commands


def _line_matches(pattern: str, line: str) -> bool:
    if "..." not in pattern:
        return pattern == line
    regex = ".*".join(re.escape(part) for part in pattern.split("..."))
    return re.fullmatch(regex, line) is not None


def output_matches(expected: list[str], actual: list[str]) -> bool:
    """Match output lines against expected lines with ``...`` wildcards (see the module doc)."""
    memo: dict[tuple[int, int], bool] = {}

    def match(i: int, j: int) -> bool:
        key = (i, j)
        if key not in memo:
            if i == len(expected):
                result = j == len(actual)
            elif expected[i].strip() == "...":
                result = any(match(i + 1, k) for k in range(j, len(actual) + 1))
            else:
                result = j < len(actual) and _line_matches(expected[i], actual[j]) and match(i + 1, j + 1)
            memo[key] = result
        return memo[key]

    return match(0, 0)


@pytest.fixture
def scratch(tmp_path: Path) -> Iterator[Path]:
    """A working directory mirroring the repository root; the old one is restored afterwards."""
    for entry in ROOT.iterdir():
        if entry.name in (".git", "__pycache__") or entry.name.startswith(".venv"):
            continue
        (tmp_path / entry.name).symlink_to(entry, target_is_directory=entry.is_dir())
    previous = Path.cwd()
    os.chdir(tmp_path)
    try:
        yield tmp_path
    finally:
        os.chdir(previous)


def _files_with(kind: str) -> list[Path]:
    found = []
    for path in MARKDOWN:
        blocks = fenced_blocks(path)
        if kind == "python" and any(b.language == "python" and not b.skipped for b in blocks):
            found.append(path)
        if kind == "shell" and any(
            b.language in SHELL_LANGUAGES and not b.skipped and shell_commands(b) for b in blocks
        ):
            found.append(path)
    return found


def _ids(paths: list[Path]) -> list[str]:
    return [str(p.relative_to(ROOT)) for p in paths]


PYTHON_FILES = _files_with("python")
SHELL_FILES = _files_with("shell")


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow) if p.name == "api.md" else p
                                  for p in PYTHON_FILES], ids=_ids(PYTHON_FILES))  # api.md: minutes
def test_python_blocks_run(path: Path, scratch: Path) -> None:
    namespace: dict[str, object] = {"__name__": f"docs_{path.stem.replace('-', '_')}"}
    for block in fenced_blocks(path):
        if block.language != "python" or block.skipped:
            continue
        source = "\n" * (block.line - 1) + "\n".join(block.lines) + "\n"
        try:
            exec(compile(source, str(path), "exec"), namespace)  # noqa: S102 - our own docs
        except Exception as exc:
            lines = [f.lineno for f in traceback.extract_tb(exc.__traceback__) if f.filename == str(path)]
            where = f"{path.relative_to(ROOT)}:{lines[-1]}" if lines else block.where
            raise AssertionError(f"{where}: the example raised {type(exc).__name__}: {exc}") from exc


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """Run the CLI in-process; ``SystemExit`` (``--version``, usage errors) becomes its code."""
    from ppc_verify.cli import main

    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("path", SHELL_FILES, ids=_ids(SHELL_FILES))
def test_cli_examples_run(
    path: Path, scratch: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COLUMNS", "100")   # argparse wraps --help at the terminal width
    problems: list[str] = []
    for block in fenced_blocks(path):
        if block.language not in SHELL_LANGUAGES or block.skipped:
            continue
        for command in shell_commands(block):
            code, out, err = run_cli(command.argv, capsys)
            if command.redirect:
                Path(command.redirect).write_text(out, encoding="utf-8")
                out = ""
            if code != command.exit_code:
                problems.append(
                    f"{command.where}: `{command.text}` exited {code}, the doc says {command.exit_code}\n"
                    f"{out}{err}"
                )
                continue
            if command.expected is not None:
                actual = [line.rstrip() for line in (out + err).rstrip("\n").splitlines()]
                if not output_matches(command.expected, actual):
                    problems.append(
                        f"{command.where}: output of `{command.text}` differs from the doc\n"
                        "--- doc\n" + "\n".join(command.expected) + "\n--- actual\n" + "\n".join(actual)
                    )
    assert not problems, "\n\n".join(problems)


_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_CODE_SPAN = re.compile(r"`[^`\n]*`")


def relative_links(path: Path) -> list[tuple[int, str]]:
    """``(line, target)`` of every relative link outside code, without its ``#fragment``."""
    links: list[tuple[int, str]] = []
    in_fence: str | None = None
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        match = _FENCE.match(line)
        if match:
            closing = in_fence is not None and line.strip().startswith(in_fence)
            in_fence = None if closing else (in_fence or match.group(2))
            continue
        if in_fence:
            continue
        for target in _LINK.findall(_CODE_SPAN.sub("", line)):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE) or target.startswith("#"):
                continue
            target = target.split("#", 1)[0]
            if target:
                links.append((number, target))
    return links


@pytest.mark.parametrize("path", MARKDOWN, ids=_ids(MARKDOWN))
def test_relative_links_resolve(path: Path) -> None:
    broken = [
        f"{path.relative_to(ROOT)}:{line}: {target}"
        for line, target in relative_links(path)
        if not (path.parent / target).exists()
    ]
    assert not broken, "broken links:\n" + "\n".join(broken)


# ------------------------------------------------------------------ the harness itself


def test_output_matching_wildcards() -> None:
    assert output_matches(["a", "...", "d"], ["a", "b", "c", "d"])
    assert output_matches(["a", "...", "b"], ["a", "b"])
    assert output_matches(["x = ... s"], ["x = 0.25 s"])
    assert not output_matches(["a", "b"], ["a", "b", "c"])
    assert not output_matches(["a ... z"], ["a y"])


def test_command_parsing() -> None:
    block = Block(ROOT / "docs" / "cli.md", "console", 1, [
        "$ ppc-verify check 'a b.json' --format json > out.json   # exit 1",
        "line one",
        "",
        "$ ppc-verify --version",
        "$ pip install ppc-verify",
        "ignored",
    ], False)
    first, second = shell_commands(block)
    assert first.argv == ["check", "a b.json", "--format", "json"]
    assert first.redirect == "out.json" and first.exit_code == 1 and first.expected == ["line one"]
    assert second.argv == ["--version"] and second.exit_code == 0 and second.expected is None
    with pytest.raises(AssertionError, match="not supported"):
        _parse_command("ppc-verify check x.json | head", "here")


def test_no_test_marker_skips_a_block(tmp_path: Path) -> None:
    doc = tmp_path / "doc.md"
    doc.write_text("<!-- no-test -->\n\n```python\nraise SystemExit\n```\n\n```python\nx = 1\n```\n")
    first, second = fenced_blocks(doc)
    assert first.skipped and not second.skipped and second.lines == ["x = 1"]
