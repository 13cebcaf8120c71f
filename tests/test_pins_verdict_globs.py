"""Pins of the globs and exclusions of ``check``'s input walk through the verdict's face
(`ppc_verify.verdict.expand_inputs`): ``*``, ``?``, ``[…]`` and ``**`` (any number of folders,
none included), a hidden entry matched only by a pattern that starts with a dot, folders that
match (not designs), special files and dangling links in their sorted place, a literal part
naming a dangling link, a cycle of links under ``**``, a relative glob, and ``--exclude``
(``*`` crosses ``/``, a folder pattern excludes what is below it, named files never are)
(docs/cli.md, 'Inputs: files, directories, globs'). Expected lists are written from the tree
each test builds."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from ppc_verify.verdict import InputItem, expand_inputs

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs fifos and symbolic links (POSIX)")

_ABSENT = os.strerror(errno.ENOENT)


def _touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("{}", encoding="utf-8")
    return path


def _tree(tmp_path: Path) -> Path:
    """g/: a.json b.json c.yaml notes.txt .h.json, a folder d.json/ holding inner.json,
    sub/x.json sub/deep/y.json sub/.git/z.json, a fifo pipe.json, dangling links gone.json and
    sub/dead.json, and a link loop that points at itself."""
    g = tmp_path / "g"
    for name in ("a.json", "b.json", "c.yaml", "notes.txt", ".h.json", "d.json/inner.json", "sub/x.json",
                 "sub/deep/y.json", "sub/.git/z.json"):
        _touch(g / name)
    os.mkfifo(g / "pipe.json")
    os.symlink(g / "missing.json", g / "gone.json")
    os.symlink(g / "sub" / "missing.json", g / "sub" / "dead.json")
    os.symlink(g / "loop", g / "loop")
    return g


def _ok(*paths: Path) -> list[InputItem]:
    return [InputItem(str(p)) for p in paths]


def _dangling(link: Path, target: Path) -> InputItem:
    return InputItem(str(link), f"dangling symbolic link {link}: its target {target} cannot be read ({_ABSENT})")


def _loop(link: Path) -> InputItem:
    return InputItem(str(link), f"dangling symbolic link {link}: it is a loop of links")


def _fifo(path: Path) -> InputItem:
    return InputItem(str(path), f"{path} is not a regular file")


def test_a_star_matches_designs_and_refuses_the_unreadable_in_their_sorted_place(tmp_path: Path) -> None:
    g = _tree(tmp_path)
    # d.json is a folder: matched, not a design; .h.json is hidden from `*`; the fifo and the
    # dangling link are problems in their sorted place
    assert expand_inputs([str(g / "*.json")]) == [
        *_ok(g / "a.json", g / "b.json"), _dangling(g / "gone.json", g / "missing.json"), _fifo(g / "pipe.json"),
    ]
    assert expand_inputs([str(g / ".*.json")]) == _ok(g / ".h.json")
    assert expand_inputs([str(g / "?.json")]) == _ok(g / "a.json", g / "b.json")
    assert expand_inputs([str(g / "[bc].*")]) == _ok(g / "b.json", g / "c.yaml")
    # a glob is a file name pattern, not a design filter: notes.txt matches
    assert expand_inputs([str(g / "*.t?t")]) == _ok(g / "notes.txt")


def test_a_star_in_the_middle_enters_folders_only(tmp_path: Path) -> None:
    g = _tree(tmp_path)
    # `*` then y.json: only folders are entered (x.json is not), .git is hidden, a literal
    # last part is kept when it exists, and the dangling link `*` meets is refused all the same
    assert expand_inputs([str(g / "sub" / "*" / "y.json")]) == [
        _dangling(g / "sub" / "dead.json", g / "sub" / "missing.json"), *_ok(g / "sub" / "deep" / "y.json")]
    assert expand_inputs([str(g / "d.js?n" / "inner.json")]) == _ok(g / "d.json" / "inner.json")
    assert expand_inputs([str(g / "*" / "x.json")]) == [_dangling(g / "gone.json", g / "missing.json"),
                                                          _loop(g / "loop"), *_ok(g / "sub" / "x.json")]
    # a literal part naming a dangling link: it exists as a link, its file cannot be read
    dead = g / "sub" / "dead.json"
    assert expand_inputs([str(g / "su[b]" / "dead.json")]) == [
        InputItem(str(dead), f"cannot read {dead}: {_ABSENT}")]


def test_a_double_star_is_any_number_of_folders(tmp_path: Path) -> None:
    g = _tree(tmp_path)
    assert expand_inputs([str(g / "**" / "*.json")]) == [
        *_ok(g / "a.json", g / "b.json", g / "d.json" / "inner.json"),
        _dangling(g / "gone.json", g / "missing.json"), _loop(g / "loop"), _fifo(g / "pipe.json"),
        _dangling(g / "sub" / "dead.json", g / "sub" / "missing.json"),
        *_ok(g / "sub" / "deep" / "y.json", g / "sub" / "x.json"),
    ]
    # none at all: ** then a literal name (the folders ** lists refuse their dangling links)
    unreadable = [_dangling(g / "gone.json", g / "missing.json"), _loop(g / "loop"),
                  _dangling(g / "sub" / "dead.json", g / "sub" / "missing.json")]
    assert expand_inputs([str(g / "**" / "a.json")]) == [*_ok(g / "a.json"), *unreadable]
    assert expand_inputs([str(g / "**" / "y.json")]) == [*unreadable, *_ok(g / "sub" / "deep" / "y.json")]
    assert expand_inputs([str(g / "d.json" / "**" / "inner.json")]) == _ok(g / "d.json" / "inner.json")
    # a trailing ** is every file below (folders are not designs; hidden entries are not examined)
    assert expand_inputs([str(g / "sub" / "**")]) == [
        _dangling(g / "sub" / "dead.json", g / "sub" / "missing.json"),
        *_ok(g / "sub" / "deep" / "y.json", g / "sub" / "x.json"),
    ]


def test_a_double_star_through_a_cycle_of_links_ends_and_lists_each_file_once(tmp_path: Path) -> None:
    root = tmp_path / "c"
    files = [_touch(root / "a.json"), _touch(root / "sub" / "x.json")]
    os.symlink(root, root / "sub" / "up")       # c/sub/up/sub/up/... is c again
    assert expand_inputs([str(root / "**" / "*.json")]) == _ok(*files)
    assert expand_inputs([str(root / "**")]) == _ok(*files)


def test_a_glob_that_matches_no_file_is_one_problem(tmp_path: Path) -> None:
    g = _tree(tmp_path)
    for pattern in (str(g / "*.toml"), str(g / "d.*"), str(g / "d.json" / "*" / "none.json")):
        assert expand_inputs([pattern]) == [InputItem(pattern, f"no design file matches {pattern!r}")]


def test_a_relative_glob_gives_relative_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = tmp_path / "rel"
    for name in ("a.json", "b.yaml", "sub/c.json"):
        _touch(root / name)
    monkeypatch.chdir(root)
    assert expand_inputs(["*.json"]) == [InputItem("a.json")]
    assert expand_inputs(["**/*.json"]) == [InputItem("a.json"), InputItem(os.path.join("sub", "c.json"))]
    assert expand_inputs(["sub/*"]) == [InputItem(os.path.join("sub", "c.json"))]


def test_exclusions_apply_to_what_folders_and_globs_expand_to(tmp_path: Path) -> None:
    root = tmp_path / "ex"
    a, c, x, y = (_touch(root / n) for n in ("a.json", "c.yaml", "sub/x.json", "sub/deep/y.json"))
    folder = [str(root)]
    assert expand_inputs(folder, exclude=["sub"], exclude_root=root) == _ok(a, c)
    assert expand_inputs(folder, exclude=["sub/"], exclude_root=root) == _ok(a, c)
    assert expand_inputs(folder, exclude=["sub/deep"], exclude_root=root) == _ok(a, c, x)
    # `*` crosses `/`: *.json excludes the JSON files at any depth
    assert expand_inputs(folder, exclude=["*.json"], exclude_root=root) == _ok(c)
    assert expand_inputs(folder, exclude=["*.toml", "*.yaml"], exclude_root=root) == _ok(a, y, x)
    assert expand_inputs([str(root / "**" / "*.json")], exclude=["sub/*"], exclude_root=root) == _ok(a)
    # relative to another folder the patterns name other paths; outside it nothing is excluded
    assert expand_inputs(folder, exclude=["ex/sub"], exclude_root=tmp_path) == _ok(a, c)
    assert expand_inputs(folder, exclude=["sub", "*.json"], exclude_root=tmp_path / "elsewhere") == _ok(a, c, y, x)
    # a file named on the command line is never excluded
    assert expand_inputs([str(c)], exclude=["*.yaml"], exclude_root=root) == _ok(c)
    # everything excluded: the folder matches nothing
    assert expand_inputs(folder, exclude=["*"], exclude_root=root) == [
        InputItem(str(root), f"no design file matches {str(root)!r}")]


def test_exclusions_are_relative_to_the_working_directory_by_default(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = tmp_path / "wd"
    a, x = _touch(root / "a.json"), _touch(root / "sub" / "x.json")
    monkeypatch.chdir(root)
    assert expand_inputs([str(root)], exclude=["sub"]) == _ok(a)
    assert expand_inputs([str(root)], exclude=[]) == _ok(a, x)


def test_a_named_file_is_kept_as_given_even_with_glob_characters(tmp_path: Path) -> None:
    odd = _touch(tmp_path / "x[1].json")      # exists: a file, not the glob matching x1.json
    _touch(tmp_path / "x1.json")
    assert expand_inputs([str(odd)]) == _ok(odd)
    assert expand_inputs([str(odd)], exclude=["*"], exclude_root=tmp_path) == _ok(odd)
    # a missing file is kept too: reading it reports why (not a glob, never excluded)
    missing = tmp_path / "none.json"
    assert expand_inputs([str(missing)]) == _ok(missing)
    assert expand_inputs([str(missing)], exclude=["*"], exclude_root=tmp_path) == _ok(missing)


def test_a_file_reached_twice_is_listed_once_in_its_first_place(tmp_path: Path) -> None:
    a, b = _touch(tmp_path / "d" / "a.json"), _touch(tmp_path / "d" / "b.json")
    os.symlink(a, tmp_path / "link.json")
    spelled = f"{tmp_path}/d/./a.json"         # the same file, another spelling
    assert expand_inputs([str(b), spelled, str(tmp_path / "d"), str(tmp_path / "link.json")]) == [
        InputItem(str(b)), InputItem(spelled)]


def test_two_double_stars_enter_a_folder_once_per_pattern_left(tmp_path: Path) -> None:
    # **/a/**/*.json: a folder entered by the first ** (a/**/*.json left) must still be
    # entered by the second (*.json left below it). Each of p/ and x/ holds a link to the other's
    # a/d, so whichever the file system lists first, the first ** meets one a/d through a link
    # before the second ** reaches it directly.
    root = tmp_path / "two"
    found = []
    for here, there in (("p", "x"), ("x", "p")):
        found += [_touch(root / here / "a" / "d" / "y.json"), _touch(root / here / "a" / "d" / "e" / "z.json")]
        (root / there).mkdir(exist_ok=True)
        os.symlink(root / here / "a" / "d", root / there / "L")
    assert expand_inputs([str(root / "**" / "a" / "**" / "*.json")]) == _ok(*sorted(found, key=str))


def test_an_exclusion_pattern_matches_path_components_not_the_folder_itself(tmp_path: Path) -> None:
    root = tmp_path / "cx"
    a, q = _touch(root / "a.json"), _touch(root / "oldX" / "q.json")
    # `?` matches one character: no path below root is that short (the root itself, ".", is no candidate)
    assert expand_inputs([str(root)], exclude=["?"], exclude_root=root) == _ok(a, q)
    assert expand_inputs([str(root)], exclude=["."], exclude_root=root) == _ok(a, q)
    # only a trailing "/" is dropped from a pattern
    assert expand_inputs([str(root)], exclude=["oldX"], exclude_root=root) == _ok(a)
    assert expand_inputs([str(root)], exclude=["oldX/"], exclude_root=root) == _ok(a)
