"""The `ppc-verify` command line: parses arguments and configuration, calls the core, prints, exits
(docs/cli.md). It never computes a result itself.

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.cli``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._alpha import ALPHA_VALUE_OPTIONS as ALPHA_VALUE_OPTIONS
    from ._completion import completion_script as completion_script
    from ._main import _COMMANDS
    from ._main import build_parser as build_parser
    from ._main import console_main as console_main
    from ._main import main as main
    from ._terminal import colour_enabled as colour_enabled
    from ._terminal import progress_enabled as progress_enabled

    COMMANDS = _COMMANDS

_LAZY = {
    "ALPHA_VALUE_OPTIONS": ("._alpha", "ALPHA_VALUE_OPTIONS"),
    "completion_script": ("._completion", "completion_script"),
    "build_parser": ("._main", "build_parser"),
    "console_main": ("._main", "console_main"),
    "main": ("._main", "main"),
    "colour_enabled": ("._terminal", "colour_enabled"),
    "progress_enabled": ("._terminal", "progress_enabled"),
    "COMMANDS": ("._main", "_COMMANDS"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
