"""One dispatch for every walker over expression trees: a table from node type to handler.

Each walker (the parser's `TreeWalker`, the closed-form readers, `ConstantBounds`, the arb
compiler, `eval_ext`) owns one `NodeDispatch`: its handlers registered by node type, the node
types it refuses *declared* (they reach the default on purpose), and a default for everything
else. A node's handler is found along its class's MRO once per concrete class and then cached,
so a lookup costs one dict access. `NodeDispatch.covers` is what tests/test_walkers.py checks
against the node allow-lists of `ppc_verify.expressions._grammar`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, Generic, TypeVar

__all__ = ["NodeDispatch"]

H = TypeVar("H", bound=Callable[..., Any])


class NodeDispatch(Generic[H]):
    """The handlers of one walker by node type, with a default and the declared refusals."""

    def __init__(self, walker: str, default: H) -> None:
        self.walker = walker
        self.default = default
        self._handlers: dict[type, H] = {}
        self._declined: dict[type, str] = {}
        self._resolved: dict[type, H] = {}

    def on(self, *types: type) -> Callable[[H], H]:
        """Decorator: register the handler of ``types`` (and of their subclasses)."""

        def register(handler: H) -> H:
            for cls in types:
                self._handlers[cls] = handler
            self._resolved.clear()
            return handler

        return register

    def decline(self, types: Iterable[type], reason: str) -> None:
        """Declare ``types`` unsupported by this walker: they reach the default on purpose."""
        for cls in types:
            self._declined[cls] = reason
        self._resolved.clear()

    def handler(self, cls: type) -> H:
        """The handler of nodes of class ``cls`` (the default when none is registered)."""
        found = self._resolved.get(cls)
        if found is None:
            found = self._resolved[cls] = self._resolve(cls)
        return found

    def _resolve(self, cls: type) -> H:
        for base in cls.__mro__:
            found = self._handlers.get(base)
            if found is not None:
                return found
            if base in self._declined:
                return self.default
        return self.default

    def covers(self, cls: type) -> bool:
        """Whether ``cls`` has a handler or is declared unsupported (along its MRO)."""
        return any(base in self._handlers or base in self._declined for base in cls.__mro__)

    def handles(self, cls: type) -> bool:
        """Whether ``cls`` reaches a registered handler (not a declared refusal)."""
        for base in cls.__mro__:
            if base in self._handlers:
                return True
            if base in self._declined:
                return False
        return False

    def declined(self) -> dict[type, str]:
        """The declared refusals and their reasons."""
        return dict(self._declined)
