"""How results show themselves in a notebook, without the bottom of the package importing its top.

A result's ``_repr_html_`` (and ``SimulationResult.summary``) asks this registry for the renderer
of its `View`. The renderers live in ``report/``; `ppc_verify.report._notebook` registers them
when it is loaded, and the root package (the top face, ``ppc_verify/__init__.py``) installs the
loader that imports it on first use. So ``report/`` loads only when something is displayed.
"""

from __future__ import annotations

from collections.abc import Callable
from enum import Enum
from typing import Any

__all__ = ["View", "install_loader", "register", "render"]


class View(Enum):
    """What is displayed: one renderer each."""

    CHECK_REPORT_HTML = "check report, html"
    CERTIFICATE_HTML = "certificate, html"
    SIMULATION_HTML = "simulation result, html"
    SIMULATION_TEXT = "simulation result, text"
    PROOF_HTML = "proof result, html"


_RENDERERS: dict[View, Callable[[Any], str]] = {}
_LOADERS: list[Callable[[], None]] = []


def register(view: View, renderer: Callable[[Any], str]) -> None:
    """Make ``renderer`` the one that draws ``view``."""
    _RENDERERS[view] = renderer


def install_loader(loader: Callable[[], None]) -> None:
    """``loader`` registers the renderers (it is called once, on the first display)."""
    _LOADERS.append(loader)


def render(view: View, value: Any) -> str:
    """``value`` drawn by the renderer registered for ``view`` (loading the renderers first)."""
    if view not in _RENDERERS:
        while _LOADERS:
            _LOADERS.pop()()
    return _RENDERERS[view](value)
