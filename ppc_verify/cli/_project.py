"""``[tool.ppc-verify]`` in ``pyproject.toml``: project defaults for the command line.

The nearest ``pyproject.toml`` with a ``[tool.ppc-verify]`` table, searching from the working
directory upwards (as ruff does), gives defaults; flags on the command line win; ``--no-config``
ignores the file. Keys are the long option names without ``--`` (``budget``, ``jobs``,
``no-simulate``, ``format`` …) plus ``paths`` (the inputs when none are given) and ``exclude``
(globs removed from what directories and globs expand to). Top-level keys are for ``check``;
a table ``[tool.ppc-verify.COMMAND]`` holds another command's defaults. See docs/configuration.md.
"""

from __future__ import annotations

import argparse
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._errors import InputError
from .._limits import MAX_CONFIG_BYTES

__all__ = ["Config", "apply_config", "find_config", "load_config"]

CONFIG_FILE = "pyproject.toml"
SPECIAL_KEYS = ("paths", "exclude")


@dataclass(frozen=True)
class Config:
    """The ``[tool.ppc-verify]`` table of one ``pyproject.toml``."""

    path: Path
    table: dict[str, Any] = field(default_factory=dict)

    @property
    def root(self) -> Path:
        """The folder of the ``pyproject.toml``: ``paths`` and ``exclude`` are relative to it."""
        return self.path.parent

    def for_command(self, command: str, commands: tuple[str, ...]) -> dict[str, Any]:
        """The settings of ``command``: for ``check`` the top-level keys (and a ``check`` table),
        else the command's own table. A table named after no command is an error."""
        where = f"{self.path}: tool.ppc-verify"
        for key, value in self.table.items():
            if isinstance(value, dict) and key not in commands:
                raise InputError(f"{where}.{key}: unknown table (commands: {', '.join(commands)})")
        section = self.table.get(command, {})
        if not isinstance(section, dict):
            section = {}
        if command == "check":
            return {**{k: v for k, v in self.table.items() if not isinstance(v, dict)}, **section}
        return dict(section)


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        if path.stat().st_size > MAX_CONFIG_BYTES:
            raise InputError(f"{path}: larger than {MAX_CONFIG_BYTES} bytes")
        return tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None
    except (tomllib.TOMLDecodeError, RecursionError, ValueError) as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None


def find_config(start: Path | None = None) -> Path | None:
    """The nearest ``pyproject.toml`` at or above ``start`` (default: the working directory)
    that has a ``[tool.ppc-verify]`` table."""
    here = (start or Path(os.getcwd())).resolve()
    for folder in (here, *here.parents):
        candidate = folder / CONFIG_FILE
        if not candidate.is_file():
            continue
        try:
            table = _read_toml(candidate).get("tool", {}).get("ppc-verify")
        except InputError:
            if _mentions_table(candidate):
                raise
            continue  # another project's broken file is not ours to judge
        if isinstance(table, dict):
            return candidate
    return None


def _mentions_table(path: Path) -> bool:
    try:
        with path.open("rb") as handle:
            return b"tool.ppc-verify" in handle.read(MAX_CONFIG_BYTES)
    except OSError:
        return True


def load_config(start: Path | None = None) -> Config | None:
    """The configuration that applies in ``start``, or ``None`` without one."""
    path = find_config(start)
    if path is None:
        return None
    return Config(path, _read_toml(path)["tool"]["ppc-verify"])


def _actions_by_key(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    actions: dict[str, argparse.Action] = {}
    for action in parser._actions:  # argparse has no public way to list a parser's options
        longs = [o for o in action.option_strings if o.startswith("--")]
        if longs and action.dest not in ("help", "no_config", "version"):
            actions[longs[0][2:]] = action
    return actions


def _value(key: str, raw: Any, action: argparse.Action, where: str) -> Any:
    """The config value converted and checked as the command line would."""
    path = f"{where}.{key}"
    if isinstance(action, argparse._StoreTrueAction | argparse._StoreFalseAction):
        if not isinstance(raw, bool):
            raise InputError(f"{path}: expected true or false")
        return raw if isinstance(action, argparse._StoreTrueAction) else not raw
    if isinstance(action, argparse._CountAction):
        if isinstance(raw, bool) or not isinstance(raw, int) or raw < 0:
            raise InputError(f"{path}: expected a count (0, 1, 2 …)")
        return raw
    if isinstance(action, argparse._AppendAction):
        if not isinstance(raw, list) or not all(isinstance(item, str) for item in raw):
            raise InputError(f"{path}: expected a list of strings")
        return list(raw)
    if isinstance(raw, bool) or not isinstance(raw, str | int | float):
        raise InputError(f"{path}: expected a string or a number")
    text = str(raw)
    try:
        value = action.type(text) if callable(action.type) else text
    except (TypeError, ValueError):
        raise InputError(f"{path}: {raw!r} is not a valid value for --{key}") from None
    if action.choices is not None and value not in action.choices:
        choices = ", ".join(str(c) for c in action.choices)
        raise InputError(f"{path}: {raw!r} is not one of {choices}")
    return value


def _paths(raw: Any, where: str, root: Path) -> list[str]:
    if not isinstance(raw, list) or not all(isinstance(item, str) for item in raw):
        raise InputError(f"{where}: expected a list of strings")
    return [_shown(root / item) for item in raw]


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when it is below it, else absolute."""
    try:
        return os.path.relpath(path)
    except ValueError:  # another drive on Windows
        return str(path)


def apply_config(
    parser: argparse.ArgumentParser, command: str, config: Config, commands: tuple[str, ...]
) -> dict[str, Any]:
    """Set ``parser``'s defaults from the configuration (so command-line flags win).

    Returns the special settings: ``paths`` (inputs, relative to the working directory) and
    ``exclude`` (patterns, relative to the configuration's folder). Unknown keys and values
    the command line would refuse are an :class:`InputError` naming the key."""
    where = f"{config.path}: tool.ppc-verify" + ("" if command == "check" else f".{command}")
    settings = config.for_command(command, commands)
    actions = _actions_by_key(parser)
    defaults: dict[str, Any] = {}
    special: dict[str, Any] = {}
    for key, raw in settings.items():
        if key == "paths":
            special["paths"] = _paths(raw, f"{where}.paths", config.root)
        elif key == "exclude":
            if not isinstance(raw, list) or not all(isinstance(item, str) for item in raw):
                raise InputError(f"{where}.exclude: expected a list of strings")
            special["exclude"] = list(raw)
        elif key in actions:
            defaults[actions[key].dest] = _value(key, raw, actions[key], where)
        else:
            known = ", ".join(sorted([*actions, *SPECIAL_KEYS]))
            raise InputError(f"{where}.{key}: unknown key (known: {known})")
    parser.set_defaults(**defaults)
    return special
