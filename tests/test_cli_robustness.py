"""The CLI neither fails open nor loses data: unreadable inputs are errors, outputs are checked
before the work and written atomically, no tracebacks (standard output and streaming:
test_cli_streaming.py).

Permission tests run as any user: as root (who bypasses permissions) the refusal is simulated by
making the relevant ``os`` calls raise ``PermissionError`` for the protected folder.

White-box test: a full disk is simulated by replacing ``open`` inside `ppc_verify._atomic`, and
the order of a directory listing by replacing ``os.scandir`` as `verdict._inputs` calls it.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from ppc_verify import _atomic
from ppc_verify.cli import main
from ppc_verify.verdict import expand_inputs

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
NO_GAINS = ROOT / "examples" / "hou-cheng-2024-no-gains.json"
A3_AT_ZERO = ROOT / "tests" / "cases" / "fail-a3-on-boundary" / "design.json"
DESTROYS = "is one of the input designs; writing it would destroy the design"


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def design(name: str, **gains: Any) -> dict[str, Any]:
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["name"] = name
    data["gains"].update(gains)
    return data


def write(path: Path, data: dict[str, Any] | str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return path


def _under(path: Any, folder: Path) -> bool:
    try:
        text = os.fsdecode(path) if not isinstance(path, int) else ""
    except TypeError:
        return False
    resolved = os.path.abspath(text)
    return resolved == str(folder) or resolved.startswith(str(folder) + os.sep)


def deny(monkeypatch: pytest.MonkeyPatch, folder: Path, *, search: bool) -> None:
    """Make ``folder`` unreadable (``search=False``: it cannot be listed) or unsearchable
    (``search=True``: nothing inside it can even be looked at)."""
    folder.chmod(0o000 if search else 0o300)
    if os.geteuid() != 0:
        return
    denied = PermissionError(errno.EACCES, "Permission denied")

    def wrap(function: Callable[..., Any], test: Callable[[Any], bool]) -> Callable[..., Any]:
        def guarded(path: Any, *args: Any, **kwargs: Any) -> Any:
            if test(path):
                raise PermissionError(denied.errno, denied.strerror, os.fsdecode(path))
            return function(path, *args, **kwargs)
        return guarded

    def inside(path: Any) -> bool:
        return _under(path, folder) and os.path.abspath(os.fsdecode(path)) != str(folder)

    monkeypatch.setattr(os, "scandir", wrap(os.scandir, lambda p: _under(p, folder)))
    if search:
        real_access = os.access
        monkeypatch.setattr(os, "stat", wrap(os.stat, inside))
        monkeypatch.setattr(os, "access", lambda p, mode, **kw: not _under(p, folder) and real_access(p, mode, **kw))


def _unlock(folder: Path) -> None:
    folder.chmod(0o755)
    for child in folder.iterdir():
        if child.is_dir() and not child.is_symlink():
            _unlock(child)


@pytest.fixture
def restore_modes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Give the folders back their permissions, so that pytest can remove them."""
    yield
    monkeypatch.undo()
    _unlock(tmp_path)


# --------------------------------------------------------------------- inputs that cannot be read


def test_unreadable_subfolder_is_an_error_not_a_skipped_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], restore_modes: None
) -> None:
    root = tmp_path / "designs"
    write(root / "a.json", design("a"))
    write(root / "locked" / "b-fails.json", design("b-fails", h3=3))   # C2 fails
    deny(monkeypatch, root / "locked", search=False)
    code, out, _ = run(["check", "--no-simulate", "--format", "json", str(root)], capsys)
    assert code == 2
    reports = json.loads(out)
    assert [(r["file"], r["verdict"]) for r in reports] == [
        (str(root / "a.json"), "pass"), (str(root / "locked"), "error"),
    ]
    assert "cannot read folder" in reports[1]["errors"][0]["message"]
    assert "Permission denied" in reports[1]["errors"][0]["message"]


def test_unreadable_hidden_folder_is_not_examined(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], restore_modes: None
) -> None:
    root = tmp_path / "designs"
    write(root / "a.json", design("a"))
    write(root / ".git" / "x.json", "{}")
    deny(monkeypatch, root / ".git", search=False)
    code, out, _ = run(["check", "--no-simulate", "--format", "json", str(root)], capsys)
    assert code == 0 and json.loads(out)["file"] == str(root / "a.json")


def test_dangling_links_and_link_loops_are_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = tmp_path / "designs"
    write(root / "a.json", design("a"))
    (root / "gone.json").symlink_to(root / "missing.json")
    (root / "folder-gone").symlink_to(tmp_path / "no-such-folder")  # might have held designs
    (root / "loop.json").symlink_to(root / "loop.json")
    code, out, _ = run(["check", "--no-simulate", "--format", "json", str(root)], capsys)
    assert code == 2
    by_file = {r["file"]: r for r in json.loads(out)}
    assert by_file[str(root / "a.json")]["verdict"] == "pass"
    for name in ("gone.json", "folder-gone", "loop.json"):
        report = by_file[str(root / name)]
        assert report["verdict"] == "error"
        assert report["errors"][0]["message"].startswith(f"dangling symbolic link {root / name}")
    assert "loop of links" in by_file[str(root / "loop.json")]["errors"][0]["message"]
    assert "no-such-folder" in by_file[str(root / "folder-gone")]["errors"][0]["message"]


def test_glob_reports_dangling_matches_and_unreadable_folders(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, restore_modes: None
) -> None:
    root = tmp_path / "designs"
    write(root / "a.json", design("a"))
    write(root / "deep" / "locked" / "b.json", design("b"))
    (root / "gone.json").symlink_to(root / "missing.json")
    (root / "gone.txt").symlink_to(root / "missing.txt")   # not examined by *.json
    deny(monkeypatch, root / "deep" / "locked", search=False)
    flat = expand_inputs([f"{root}/*.json"])
    assert [(i.path, i.ok) for i in flat] == [(f"{root}/a.json", True), (f"{root}/gone.json", False)]
    deep = expand_inputs([f"{root}/**/*.json"])
    # under ** any dangling link might have been a folder to descend into
    assert [(i.path, i.ok) for i in deep] == [
        (f"{root}/a.json", True), (f"{root}/deep/locked", False), (f"{root}/gone.json", False),
        (f"{root}/gone.txt", False),
    ]


def test_links_to_folders_are_followed_once(tmp_path: Path) -> None:
    root = tmp_path / "designs"
    write(root / "a.json", design("a"))
    write(tmp_path / "elsewhere" / "b.json", design("b"))
    (root / "linked").symlink_to(tmp_path / "elsewhere")
    (root / "back").symlink_to(root)   # a cycle: must end
    items = expand_inputs([str(root)])
    assert [i.path for i in items] == [str(root / "a.json"), str(root / "linked" / "b.json")]
    assert all(i.ok for i in items)
    globbed = expand_inputs([f"{root}/**/*.json"])
    assert [i.path for i in globbed] == [str(root / "a.json"), str(root / "linked" / "b.json")]


def test_input_below_an_unsearchable_folder_is_one_error_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], restore_modes: None
) -> None:
    locked = tmp_path / "locked"
    target = write(locked / "d.json", design("d"))
    deny(monkeypatch, locked, search=True)
    code, out, err = run(["check", "--no-simulate", str(target)], capsys)
    assert code == 2 and "Traceback" not in err
    assert f"cannot read {target}: Permission denied" in out
    for command in (["simulate"], ["synthesize"]):
        code, out, err = run([*command, str(target)], capsys)
        assert code == 2 and not out
        assert err.count("\n") == 1 and "Permission denied" in err


def test_a_fifo_is_not_read(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = tmp_path / "designs"
    write(root / "a.json", design("a"))
    os.mkfifo(root / "pipe.json")     # reading it would block forever
    code, out, _ = run(["check", "--no-simulate", "--format", "json", str(root)], capsys)
    assert code == 2
    assert [r["verdict"] for r in json.loads(out)] == ["pass", "error"]
    code, out, _ = run(["check", "--no-simulate", str(root / "pipe.json")], capsys)
    assert code == 2 and "not a regular file" in out


# ------------------------------------------------------------------ outputs: atomic, checked first


def full_disk_after(monkeypatch: pytest.MonkeyPatch, limit: int = 4096) -> None:
    """Every file ``_atomic`` opens for writing takes ``limit`` bytes, then the disk is full."""
    real_open = open

    class Full:
        def __init__(self, handle: Any) -> None:
            self.handle, self.written = handle, 0

        def write(self, data: bytes) -> int:
            room = limit - self.written
            self.handle.write(data[:room])
            self.written += min(room, len(data))
            if len(data) > room:
                self.handle.flush()
                raise OSError(errno.ENOSPC, "No space left on device")
            return len(data)

        def __getattr__(self, name: str) -> Any:
            return getattr(self.handle, name)

        def __enter__(self) -> Full:
            return self

        def __exit__(self, *exc: object) -> None:
            self.handle.close()

    def fake_open(file: Any, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        handle = real_open(file, mode, *args, **kwargs)
        return Full(handle) if "w" in mode else handle

    monkeypatch.setattr(_atomic, "open", fake_open, raising=False)


def test_synthesize_onto_its_own_input_on_a_full_disk_keeps_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    source = tmp_path / "design.json"
    data = json.loads(NO_GAINS.read_text(encoding="utf-8"))
    data["description"] = "x" * 5000          # the written design is longer than 4096 bytes
    source.write_text(json.dumps(data), encoding="utf-8")
    before = source.read_bytes()
    full_disk_after(monkeypatch)
    code, out, err = run(["synthesize", str(source), "--fix", "phi=1", "--funnel-rates", "--no-simulate",
                          "-o", str(source)], capsys)
    assert code == 2 and not out
    assert err == f"ppc-verify synthesize: cannot write {source}: No space left on device\n"
    assert source.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.json"]   # no temporary file left
    monkeypatch.undo()
    code, out, _ = run(["synthesize", str(source), "--fix", "phi=1", "--funnel-rates", "--no-simulate",
                        "-o", str(source)], capsys)
    assert code == 0 and json.loads(source.read_text())["gains"]["phi"] == 1


def test_check_output_on_a_full_disk_keeps_the_old_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / "report.json"
    report.write_text("old report\n")
    full_disk_after(monkeypatch, limit=100)
    code, out, err = run(["check", "--no-simulate", "--format", "json", "--output", str(report), str(EXAMPLE)], capsys)
    assert code == 2 and "PASS" in out                 # the terminal got the streamed text
    assert err == f"ppc-verify check: cannot write {report}: No space left on device\n"
    assert report.read_text() == "old report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_simulate_save_and_plot_on_a_full_disk_keep_the_old_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    csv = tmp_path / "t.csv"
    csv.write_text("old\n")
    full_disk_after(monkeypatch, limit=1000)
    code, _, err = run(["simulate", str(EXAMPLE), "--horizon", "1/2", "--save", str(csv)], capsys)
    assert code == 2 and err == f"ppc-verify simulate: cannot write {csv}: No space left on device\n"
    assert csv.read_text() == "old\n"
    monkeypatch.undo()
    from matplotlib.figure import Figure

    png = tmp_path / "f.png"
    png.write_bytes(b"old")
    real_savefig = Figure.savefig

    def savefig_then_full(self: Figure, fname: Any, **kwargs: Any) -> None:
        real_savefig(self, fname, **kwargs)
        Path(fname).write_bytes(Path(fname).read_bytes()[:64])
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", savefig_then_full)
    code, _, err = run(["simulate", str(EXAMPLE), "--horizon", "1/2", "--plot", str(png)], capsys)
    assert code == 2 and err == f"ppc-verify simulate: cannot write {png}: No space left on device\n"
    assert png.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png", "t.csv"]


def test_simulate_writes_whole_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import numpy as np

    code, out, _ = run(["simulate", str(EXAMPLE), "--horizon", "1/2", "--save", str(tmp_path / "t.npz"),
                        "--plot", str(tmp_path / "f.svg")], capsys)
    assert code == 0 and f"wrote trajectories to {tmp_path / 't.npz'}" in out
    with np.load(tmp_path / "t.npz") as saved:
        assert saved["t"][0] == 0 and saved["t"][-1] == pytest.approx(0.5)
    assert (tmp_path / "f.svg").read_text().rstrip().endswith("</svg>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.svg", "t.npz"]


def test_output_naming_an_input_design_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "designs"
    target = write(folder / "a.json", design("a"))
    before = target.read_bytes()
    for inputs in ([str(target)], [str(folder)], [f"{folder}/*.json"]):
        code, out, err = run(["check", "--no-simulate", "--format", "json", "--output", str(target), *inputs], capsys)
        assert code == 2 and not out
        assert err == f"ppc-verify check: --output {target} {DESTROYS}\n"
        assert target.read_bytes() == before
    (tmp_path / "alias.json").symlink_to(target)
    code, _, err = run(["check", "--no-simulate", "--output", str(tmp_path / "alias.json"), str(target)], capsys)
    assert code == 2 and "one of the input designs" in err
    odd = write(tmp_path / "design.csv", design("odd"))     # a design under a name --save accepts
    code, _, err = run(["simulate", str(odd), "--save", str(odd)], capsys)
    assert code == 2 and err == f"ppc-verify simulate: --save {odd} {DESTROYS}\n"
    assert json.loads(odd.read_text())["name"] == "odd"


@pytest.fixture
def no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    """The long work must not start when an output is unusable."""
    import ppc_verify.simulation as simulation

    def refuse(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("the simulation ran although its output cannot be written")

    monkeypatch.setattr(simulation, "simulate", refuse)  # the face the CLI imports it from


@pytest.mark.parametrize(("option", "value", "message"), [
    ("--save", "{tmp}/missing/dir/t.csv", "--save {tmp}/missing/dir/t.csv: directory {tmp}/missing/dir does not exist"),
    ("--save", "{tmp}/t.txt", "--save {tmp}/t.txt: the file name must end in .npz or .csv"),
    ("--plot", "{tmp}/missing/f.png", "--plot {tmp}/missing/f.png: directory {tmp}/missing does not exist"),
    ("--plot", "{tmp}/f.txt", "--plot {tmp}/f.txt: unknown image format 'txt'; use one of "),
    ("--plot", "{tmp}/figure", "--plot {tmp}/figure: no file extension to choose the image format"),
    ("--plot", "{tmp}", "--plot {tmp}: no file extension"),
    ("--plot", "{tmp}/f.pgf", "--plot {tmp}/f.pgf: unknown image format 'pgf'"),
])
def test_simulate_outputs_are_checked_before_the_run(
    option: str, value: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], no_simulation: None,
) -> None:
    code, out, err = run(["simulate", str(EXAMPLE), option, value.format(tmp=tmp_path)], capsys)
    assert code == 2 and not out
    assert err.startswith("ppc-verify simulate: " + message.format(tmp=tmp_path)) and err.count("\n") == 1


def test_outputs_in_an_unsearchable_folder_are_refused_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
    no_simulation: None, restore_modes: None,
) -> None:
    locked = tmp_path / "locked"
    (locked / "inner").mkdir(parents=True)
    deny(monkeypatch, locked, search=True)
    code, _, err = run(["simulate", str(EXAMPLE), "--save", str(locked / "inner" / "t.csv")], capsys)
    assert code == 2 and err.startswith(f"ppc-verify simulate: --save {locked / 'inner' / 't.csv'}: ")
    assert "Traceback" not in err and err.count("\n") == 1
    code, out, err = run(["check", "--no-simulate", "--output", str(locked / "r.xml"), str(EXAMPLE)], capsys)
    assert code == 2 and not out and err.startswith(f"ppc-verify check: --output {locked / 'r.xml'}: ")


def test_simulate_that_never_starts_says_so_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(["simulate", str(A3_AT_ZERO), "--save", str(tmp_path / "t.csv")], capsys)
    assert code == 1 and "assumption3-violated" in out
    assert "nothing to plot or save: the run stopped before its first step" in out
    spread = [line for line in out.splitlines() if "spread" in line]
    assert spread == [
        "  spread x: 5 (at t = 0; the run did not start)", "  spread v: 4.5 (at t = 0; the run did not start)",
    ]
    assert not list(tmp_path.iterdir())


def test_synthesize_output_is_checked_before_the_solve(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import ppc_verify.synthesis as synthesis

    def refuse(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("synthesis ran although its output cannot be written")

    monkeypatch.setattr(synthesis, "search", refuse)  # what the CLI calls, from the face
    target = tmp_path / "missing" / "out.json"
    code, out, err = run(["synthesize", str(NO_GAINS), "--fix", "phi=1", "-o", str(target)], capsys)
    assert code == 2 and not out
    assert err == f"ppc-verify synthesize: --output {target}: directory {target.parent} does not exist\n"


@pytest.mark.parametrize("fmt", ["json", "junit", "github"])
def test_a_file_name_that_is_not_utf8_is_written_as_an_escape(
    fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "designs"
    odd = root / os.fsdecode(b"\xff.json")       # a lone surrogate in Python's str
    write(odd, design("odd"))
    report = tmp_path / "report.out"
    code, _, err = run(["check", "--no-simulate", "--format", fmt, "--output", str(report), str(root)], capsys)
    assert code == 0, err
    text = report.read_text(encoding="utf-8")      # valid UTF-8
    if fmt == "json":
        assert json.loads(text)["file"] == str(odd)  # the escape reads back as the same name
    else:
        assert "\\udcff.json" in text or "\\xdcff.json" in text


def test_a_link_keeps_pointing_at_the_file_it_names(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    real = tmp_path / "reports" / "report.json"
    write(real, "old")
    link = tmp_path / "latest.json"
    link.symlink_to(real)
    code, _, _ = run(["check", "--no-simulate", "--format", "json", "--output", str(link), str(EXAMPLE)], capsys)
    assert code == 0 and link.is_symlink() and os.readlink(link) == str(real)
    assert json.loads(real.read_text())["verdict"] == "pass"
    assert sorted(p.name for p in real.parent.iterdir()) == ["report.json"]


def test_a_device_or_fifo_is_written_in_place_not_replaced(tmp_path: Path) -> None:
    """``--output /dev/stdout`` must not replace the device node (the same code path as a fifo)."""
    import stat
    import threading

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()), daemon=True)
    reader.start()
    _atomic.write_text_atomic(fifo, "whole report\n")
    reader.join(timeout=10)
    assert received == [b"whole report\n"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert _atomic.check_writable(fifo) is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]


def test_a_folder_contributes_its_yaml_and_toml_designs_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # a failing YAML design next to a passing JSON one: the folder must not pass (fail-open gate)
    root = tmp_path / "designs"
    write(root / "a.json", design("a"))
    bad = design("b", h3=1.1)            # C2 fails: 1.1 - 1 - 2 * 1.6 * 1.47 < 0
    (root / "sub").mkdir()
    (root / "sub" / "b.yaml").write_text(json.dumps(bad), encoding="utf-8")   # JSON is YAML
    (root / "c.TOML").write_text('schema_version = "one"\n', encoding="utf-8")
    (root / "notes.txt").write_text("not a design", encoding="utf-8")
    items = expand_inputs([str(root)])
    assert [i.path for i in items] == [str(root / "a.json"), str(root / "c.TOML"), str(root / "sub" / "b.yaml")]
    code, out, _ = run(["check", "--no-config", "--no-simulate", "-q", str(root)], capsys)
    assert code == 2 and "FAIL    " in out and "sub/b.yaml" in out and "INVALID" in out


@pytest.mark.parametrize("reverse", [False, True])
def test_a_file_reached_also_through_a_linked_folder_is_reported_at_its_real_path(
    reverse: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from ppc_verify.verdict import _inputs

    listing = os.scandir

    @contextlib.contextmanager
    def ordered(path: str) -> Iterator[list[os.DirEntry[str]]]:
        with listing(path) as it:    # whatever order the file system lists a folder in
            yield sorted(it, key=lambda entry: entry.name, reverse=reverse)

    monkeypatch.setattr(_inputs.os, "scandir", ordered)
    real = tmp_path / "designs" / "z-real"
    write(real / "d.json", design("d"))
    (tmp_path / "designs" / "a-link").symlink_to(real, target_is_directory=True)
    outside = tmp_path / "elsewhere"
    write(outside / "e.json", design("e"))
    (tmp_path / "designs" / "b-link").symlink_to(outside, target_is_directory=True)
    items = expand_inputs([str(tmp_path / "designs")])
    # the linked copy of z-real is the same file (checked once, under its real path); a folder
    # reached only through a link keeps the link's path, the only one below the argument
    assert [item.path for item in items] == [str(tmp_path / "designs" / "b-link" / "e.json"), str(real / "d.json")]
