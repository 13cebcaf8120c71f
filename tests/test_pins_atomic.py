"""Pins of atomic writes (`ppc_verify._atomic`, through the face `ppc_verify.report`): the
temporary file is fsynced before it replaces the target, the file mode is kept (or the umask's
default), devices are written in place, links keep pointing where they did, and failures leave
the target untouched."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from ppc_verify import OutputError
from ppc_verify.report import atomic_path, check_writable, write_bytes_atomic, write_text_atomic


def _mode(path: Path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_the_content_is_written_whole(tmp_path: Path) -> None:
    out = tmp_path / "a.json"
    write_text_atomic(out, "line 1\r\nline 2\n")
    assert out.read_bytes() == b"line 1\r\nline 2\n"  # newlines as given
    write_bytes_atomic(out, b"\x00\xff")
    assert out.read_bytes() == b"\x00\xff"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]  # no temporary left


def test_a_lone_surrogate_is_written_as_its_escape(tmp_path: Path) -> None:
    out = tmp_path / "s.txt"
    write_text_atomic(out, "a\udcffb")
    assert out.read_bytes() == b"a\\udcffb"


def test_the_temporary_is_fsynced_beside_the_target_before_it_replaces_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "report.sarif"
    out.write_text("old")
    seen: list[tuple[str, bytes, str]] = []
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        name = os.readlink(f"/proc/self/fd/{fd}")
        with open(name, "rb") as handle:
            seen.append((name, handle.read(), out.read_text()))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    write_text_atomic(out, "new")
    assert len(seen) == 1
    name, content, target_then = seen[0]
    assert Path(name).parent == tmp_path and Path(name).name.startswith(".report.sarif.")
    assert name.endswith(".sarif")  # the target's suffix (writers choose a format by it)
    assert content == b"new" and target_then == "old"  # synced whole, before the replace
    assert out.read_text() == "new"


def test_the_suffix_can_be_chosen(tmp_path: Path) -> None:
    with atomic_path(tmp_path / "plot.html", suffix=".png") as temporary:
        assert temporary.suffix == ".png" and temporary.name.startswith(".plot.html.")
        temporary.write_bytes(b"x")
    assert (tmp_path / "plot.html").read_bytes() == b"x"


def test_a_replaced_file_keeps_its_mode(tmp_path: Path) -> None:
    out = tmp_path / "kept"
    out.write_text("old")
    os.chmod(out, 0o640)
    write_text_atomic(out, "new")
    assert _mode(out) == 0o640
    os.chmod(out, 0o4751)  # the set-id bits are part of the 0o7777 kept
    write_text_atomic(out, "newer")
    assert _mode(out) == 0o4751


@pytest.mark.parametrize(("umask", "expected"), [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600)])
def test_a_new_file_gets_the_umask_default(tmp_path: Path, umask: int, expected: int) -> None:
    old = os.umask(umask)
    try:
        write_text_atomic(tmp_path / "new", "x")
        assert os.umask(umask) == umask  # the umask is left as it was
    finally:
        os.umask(old)
    assert _mode(tmp_path / "new") == expected  # mkstemp alone would give 0o600


def test_a_link_keeps_pointing_at_the_replaced_file(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_text_atomic(link, "new")
    assert link.is_symlink() and real.read_text() == "new"


def test_a_device_is_written_in_place(monkeypatch: pytest.MonkeyPatch) -> None:
    replaced: list[object] = []
    monkeypatch.setattr(os, "replace", lambda *a: replaced.append(a))
    write_text_atomic("/dev/null", "discarded")
    assert replaced == [] and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert check_writable("/dev/null") is None


def test_a_device_error_names_the_device(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(OutputError, match=r"^cannot write /dev/null: boom$"):
        with atomic_path("/dev/null"):
            raise OSError("boom")
    with pytest.raises(OutputError, match="^kept$"):  # an OutputError passes through as it is
        with atomic_path("/dev/null"):
            raise OutputError("kept")


def test_a_failure_leaves_the_target_and_no_temporary(tmp_path: Path) -> None:
    out = tmp_path / "t.json"
    out.write_text("old")
    with pytest.raises(OutputError, match=rf"^cannot write {out}: disk full$"):
        with atomic_path(out) as temporary:
            temporary.write_text("half")
            raise OSError(28, "disk full")
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(out) as temporary:
            temporary.write_text("half")
            raise KeyboardInterrupt
    with pytest.raises(ValueError, match="not an OSError"):
        with atomic_path(out):
            raise ValueError("not an OSError")
    with pytest.raises(OutputError, match="^mine$"):
        with atomic_path(out):
            raise OutputError("mine")
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.json"]


def test_a_missing_directory_is_an_output_error(tmp_path: Path) -> None:
    out = tmp_path / "missing" / "f.json"
    with pytest.raises(OutputError, match=rf"^cannot write {out}: No such file or directory$"):
        write_text_atomic(out, "x")


def test_check_writable_reasons(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert check_writable(tmp_path / "fine.json") is None
    assert check_writable(tmp_path) == f"{tmp_path}: is a directory"
    missing = tmp_path / "no" / "f"
    assert check_writable(missing) == f"{missing}: directory {missing.parent} does not exist"
    (tmp_path / "file").write_text("")
    under = tmp_path / "file" / "f"
    assert check_writable(under) == f"{under}: {tmp_path / 'file'} is not a directory"
    real = tmp_path / "sub"
    real.mkdir()
    link = tmp_path / "lnk"
    link.symlink_to(real / "target")
    modes: set[int] = set()

    def access(p: object, mode: int) -> bool:
        modes.add(mode)
        return Path(str(p)) != real

    monkeypatch.setattr(os, "access", access)
    # a link is judged by its target's directory
    assert check_writable(link) == f"{link}: directory {real} is not writable"
    assert check_writable(tmp_path / "ok") is None
    assert modes == {os.W_OK | os.X_OK}  # a directory needs both to take a new file


def test_check_writable_of_an_unwritable_device(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(os, "access", lambda p, mode: False)
    assert check_writable("/dev/null") == "/dev/null: not writable"


def test_check_writable_when_a_directory_cannot_be_searched(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(self: Path) -> bool:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "is_dir", refuse)
    assert check_writable("/x/y/f") == "/x/y/f: cannot look into /x/y: Permission denied"
