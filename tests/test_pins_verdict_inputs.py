"""Pins of the input walk of ``check`` through the verdict's face (`ppc_verify.verdict.expand_inputs`):
folders below folders, hidden entries, design suffixes in any case, links to folders (listed under
the real path when reached both ways, once each), special files and links to them, dangling links
and loops of links, and a folder that cannot be listed, each in its sorted place (docs/cli.md,
'Inputs: files, directories, globs'). Expected lists are written from the tree each test builds."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from ppc_verify.verdict import InputItem, expand_inputs

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs fifos and symbolic links (POSIX)")


def _touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("{}", encoding="utf-8")
    return path


def _sorted(items: list[InputItem]) -> list[InputItem]:
    return sorted(items, key=lambda i: i.path)


def _tree(tmp_path: Path) -> tuple[Path, list[InputItem]]:
    """A folder with every kind of entry the walk meets, and the items ``expand_inputs`` must give."""
    root = tmp_path / "root"
    outside = tmp_path / "outside"
    files = [
        _touch(root / "a.json"), _touch(root / "b.yaml"), _touch(root / "UP.JSON"),
        _touch(root / "sub" / "c.json"), _touch(root / "sub" / "deep" / "d.toml"),
        _touch(root / "sub" / "deep" / "e.yml"),
    ]
    _touch(root / "notes.txt")                   # not a design suffix: not listed
    _touch(root / ".dot.json")                   # a hidden file
    _touch(root / ".hidden" / "h.json")          # a hidden folder
    _touch(root / "sub" / ".git" / "x.json")
    os.mkfifo(root / "pipe.json")                # a special design file: refused, never opened
    os.mkfifo(root / "pipe.txt")                 # a special non-design file: not listed
    os.symlink(root / "pipe.json", root / "to-pipe.json")
    os.symlink(root / "missing.json", root / "gone.json")
    os.symlink(root / "missing-dir", root / "gone")   # dangling, whatever its suffix
    os.symlink(root / "loop", root / "loop")
    os.symlink(root / "sub", root / "again")     # reached directly as well: listed under sub/
    os.symlink(root / "sub" / "deep", root / "sub" / "deeper")
    reached = _touch(outside / "f.json")
    os.symlink(outside, root / "ext")            # reached only through the link: the link's path
    os.symlink(root / "sub" / "deep", outside / "deep-again")   # a link met inside a linked folder
    why_missing = os.strerror(errno.ENOENT)
    expected = [InputItem(str(f)) for f in files] + [
        InputItem(str(root / "ext" / "f.json")),
        InputItem(str(root / "pipe.json"), f"{root / 'pipe.json'} is not a regular file"),
        InputItem(str(root / "to-pipe.json"),
                  f"{root / 'to-pipe.json'} links to something that is not a regular file"),
        InputItem(str(root / "gone.json"), f"dangling symbolic link {root / 'gone.json'}: its target "
                  f"{root / 'missing.json'} cannot be read ({why_missing})"),
        InputItem(str(root / "gone"), f"dangling symbolic link {root / 'gone'}: its target "
                  f"{root / 'missing-dir'} cannot be read ({why_missing})"),
        InputItem(str(root / "loop"), f"dangling symbolic link {root / 'loop'}: it is a loop of links"),
    ]
    assert reached.exists()
    return root, _sorted(expected)


def test_a_folder_walk_lists_every_design_below_and_refuses_what_it_cannot_read(tmp_path: Path) -> None:
    root, expected = _tree(tmp_path)
    assert expand_inputs([str(root)]) == expected
    # the same folder twice, and one of its files named again: each file once, problems once
    assert expand_inputs([str(root), str(root / "a.json"), str(root)]) == expected


def test_a_hidden_entry_skips_only_itself(tmp_path: Path) -> None:
    # five hidden entries among five designs: a walk that stopped at the first hidden entry
    # would keep all five only if the system listed every design before every hidden one
    root = tmp_path / "mixed"
    designs = [_touch(root / f"{k}.json") for k in range(5)]
    for k in range(5):
        _touch(root / f".h{k}" / "x.json" if k % 2 else root / f".h{k}.json")
    assert [i.path for i in expand_inputs([str(root)])] == sorted(str(d) for d in designs)


def test_a_link_back_to_an_ancestor_ends_the_walk(tmp_path: Path) -> None:
    root = tmp_path / "cycle"
    design = _touch(root / "sub" / "x.json")
    os.symlink(root, root / "sub" / "up")       # a cycle: root/sub/up/sub/up/...
    os.symlink(root / "sub", root / "side")
    assert expand_inputs([str(root)]) == [InputItem(str(design))]


def test_a_folder_behind_a_loop_of_links_cannot_be_listed(tmp_path: Path) -> None:
    base = tmp_path / "g"
    (base / "sub").mkdir(parents=True)
    loop = base / "sub" / "loop"
    os.symlink(loop, loop)
    problem = InputItem(str(loop), f"cannot read folder {loop}: {os.strerror(errno.ELOOP)}")
    # a glob through the loop: listing it fails, and that is the one item (not "no design file matches")
    assert expand_inputs([str(base / "*" / "loop" / "*")]) == [problem]
    assert expand_inputs([str(base / "*" / "loop" / "**")]) == [problem]
    assert expand_inputs([str(base / "*" / "loop" / "**" / "*.json")]) == [problem]


def test_a_folder_that_vanished_is_no_problem_but_nothing_matches(tmp_path: Path) -> None:
    # an absent folder is not "cannot read": the glob simply matches nothing
    pattern = str(tmp_path / "*" / "none" / "*")
    _touch(tmp_path / "d" / "x.json")
    assert expand_inputs([pattern]) == [InputItem(pattern, f"no design file matches {pattern!r}")]
