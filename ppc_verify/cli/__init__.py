"""The `ppc-verify` command line: parses arguments and configuration, calls the core, prints, exits
(docs/cli.md). It never computes a result itself.

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.cli``, never from its private modules. Every name loads on first use, so importing
the face costs nothing until a name is used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._alpha import ALPHA_VALUE_OPTIONS as ALPHA_VALUE_OPTIONS
    from ._completion import completion_script as completion_script
    from ._main import build_parser as build_parser
    from ._main import console_main as console_main
    from ._main import main as main
    from ._terminal import colour_enabled as colour_enabled
    from ._terminal import progress_enabled as progress_enabled

_LAZY = {
    "ALPHA_VALUE_OPTIONS": ("._alpha", "ALPHA_VALUE_OPTIONS"),
    "completion_script": ("._completion", "completion_script"),
    "build_parser": ("._main", "build_parser"),
    "console_main": ("._main", "console_main"),
    "main": ("._main", "main"),
    "colour_enabled": ("._terminal", "colour_enabled"),
    "progress_enabled": ("._terminal", "progress_enabled"),
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> object:
    if name in _LAZY:
        from importlib import import_module

        module, attribute = _LAZY[name]
        value = getattr(import_module(module, __name__), attribute)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
