"""Design files in YAML and TOML: the same schema and JSON paths as JSON, numbers exact.

A number means the decimal written in the file, whatever the format: YAML scalars are read
from their source text (a YAML float never passes through binary floating point), TOML floats
through ``tomllib``'s ``parse_float`` hook. See docs/design-format.md, "YAML and TOML".
"""

from __future__ import annotations

import re
import tomllib
from fractions import Fraction
from pathlib import Path
from typing import Any

from .._errors import InputError
from .._limits import MAX_FILE_BYTES, MAX_NESTING
from .._numbers import BadNumber, json_float, json_int
from ._jsonload import parse_json_text, read_text_file

__all__ = ["DESIGN_SUFFIXES", "parse_toml_text", "parse_yaml_text", "read_design_file"]

DESIGN_SUFFIXES = {".json": "json", ".yaml": "yaml", ".yml": "yaml", ".toml": "toml"}
"""File name endings and the format each is read as (anything else is read as JSON)."""

_YAML_INT = re.compile(r"[-+]?[0-9][0-9_]*")
_YAML_SPECIAL = re.compile(r"[-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN)")


def read_design_file(path: str | Path, *, max_bytes: int = MAX_FILE_BYTES) -> Any:
    """Parse one design file by its suffix (``.yaml``/``.yml``, ``.toml``, else JSON)."""
    text = read_text_file(path, max_bytes=max_bytes)
    kind = DESIGN_SUFFIXES.get(Path(path).suffix.lower(), "json")
    if kind == "yaml":
        return parse_yaml_text(text)
    if kind == "toml":
        return parse_toml_text(text)
    return parse_json_text(text, source=str(path))


def parse_toml_text(text: str) -> Any:
    """TOML with exact floats (``0.1`` is ``1/10``); inf/nan are kept as bad numbers."""
    try:
        return tomllib.loads(text, parse_float=_toml_float)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML ({exc})") from None
    except RecursionError:
        raise InputError(f"TOML nesting deeper than {MAX_NESTING} levels") from None
    except ValueError as exc:  # e.g. an integer with more digits than Python converts
        raise InputError(f"not valid TOML ({exc})") from None


def _toml_float(text: str) -> Fraction | BadNumber:
    # tomllib passes the literal as written, with its digit separators (it has checked them)
    return json_float(text.replace("_", ""))


def parse_yaml_text(text: str) -> Any:
    """YAML (safe loading, one document) with exact numbers read from their source text.

    Refused: aliases (``*name``, a way to build huge documents from small files), duplicate keys,
    nesting deeper than the JSON limit, and non-decimal integers (``0x1f``, ``017``, ``1:30``)."""
    try:
        import yaml
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError("reading YAML needs PyYAML: pip install 'ppc-verify[yaml]'") from None
    loader = _exact_loader(yaml)(text)
    try:
        return loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1} column {mark.column + 1}" if mark is not None else ""
        what = ", ".join(part for part in (exc.context, exc.problem) if part)
        raise InputError(f"not valid YAML ({what}{where})") from None
    except yaml.YAMLError as exc:
        raise InputError(f"not valid YAML ({exc})") from None
    except RecursionError:
        raise InputError(f"YAML nesting deeper than {MAX_NESTING} levels") from None
    finally:
        loader.dispose()


_LOADERS: dict[int, type] = {}


def _exact_loader(yaml: Any) -> type:
    """The SafeLoader subclass (built once) whose numbers keep their source text."""
    if id(yaml) in _LOADERS:
        return _LOADERS[id(yaml)]

    class ExactLoader(yaml.SafeLoader):  # type: ignore[misc]
        depth = 0

        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                raise yaml.composer.ComposerError(
                    None, None, "aliases (*name) are not allowed in a design file", event.start_mark
                )
            self.depth += 1
            try:
                if self.depth > MAX_NESTING:
                    raise yaml.composer.ComposerError(
                        None, None, f"nesting deeper than {MAX_NESTING} levels", self.peek_event().start_mark
                    )
                return super().compose_node(parent, index)
            finally:
                self.depth -= 1

        def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
            result: dict[Any, Any] = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    raise yaml.constructor.ConstructorError(
                        None, None, "a mapping key must be a plain value", key_node.start_mark
                    )
                key = key_node.value  # the key as written: `1: …` is the key "1", as in JSON
                if key in result:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} in one mapping", key_node.start_mark
                    )
                result[key] = self.construct_object(value_node, deep=deep)
            return result

    def construct_float(loader: Any, node: Any) -> Fraction | BadNumber:
        text = str(node.value).replace("_", "")
        if _YAML_SPECIAL.fullmatch(text):
            return BadNumber(text, f"{text} is not a finite number")
        if ":" in text:
            return BadNumber(text[:40], f"{text!r}: sexagesimal numbers are not accepted")
        return json_float(text)

    def construct_int(loader: Any, node: Any) -> int | BadNumber:
        text = str(node.value)
        if not _YAML_INT.fullmatch(text) or (len(text.lstrip("+-")) > 1 and text.lstrip("+-")[0] == "0"):
            return BadNumber(text[:40], f"{text!r}: write integers in decimal (YAML would read it otherwise)")
        return json_int(text.replace("_", "").lstrip("+"))

    def construct_map(loader: Any, node: Any) -> Any:
        data: dict[Any, Any] = {}
        yield data
        data.update(loader.construct_mapping(node))

    ExactLoader.add_constructor("tag:yaml.org,2002:float", construct_float)
    ExactLoader.add_constructor("tag:yaml.org,2002:int", construct_int)
    ExactLoader.add_constructor("tag:yaml.org,2002:map", construct_map)
    _LOADERS[id(yaml)] = ExactLoader
    return ExactLoader
