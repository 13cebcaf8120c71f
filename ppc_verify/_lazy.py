"""The one lazy loader of the package's faces (PEP 562).

Every subpackage ``__init__`` is a face: a table of the names it re-exports, each loaded on
first use, so that importing a face costs nothing until a name is used. A face writes
``__getattr__ = lazy_getattr(__name__, _LAZY, globals())``, where ``_LAZY`` maps a name to
``(module, attribute)`` (a module path relative to the face) or to a module alone (the
attribute then has the name itself).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, MutableMapping
from typing import Any


def lazy_getattr(
    package: str,
    table: Mapping[str, tuple[str, str] | str],
    namespace: MutableMapping[str, Any],
) -> Callable[[str], object]:
    """A module ``__getattr__`` that imports ``table[name]`` on first use and caches it in
    ``namespace`` (the face's globals), so later look-ups do not come back here."""

    def __getattr__(name: str) -> object:
        entry = table.get(name)
        if entry is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        from importlib import import_module

        module, attribute = (entry, name) if isinstance(entry, str) else entry
        value = getattr(import_module(module, package), attribute)
        namespace[name] = value
        return value

    return __getattr__
