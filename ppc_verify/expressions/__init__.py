"""Performance functions written as text: the safe parser and its expression trees
(docs/design-format.md, "performance").

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.expressions``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from .._limits import DEFAULT_LIMITS as DEFAULT_LIMITS
    from .._limits import ExpressionLimits as ExpressionLimits
    from ._dispatch import NodeDispatch as NodeDispatch
    from ._grammar import ALLOWED_CONSTANTS as ALLOWED_CONSTANTS
    from ._grammar import ALLOWED_FUNCTIONS as ALLOWED_FUNCTIONS
    from ._grammar import TREE_NODES as TREE_NODES
    from ._grammar import S as S
    from ._grammar import T as T
    from ._parser import parse_expression as parse_expression

_LAZY = {
    "S": ("._grammar", "S"),
    "TREE_NODES": ("._grammar", "TREE_NODES"),
    "NodeDispatch": ("._dispatch", "NodeDispatch"),
    "ALLOWED_CONSTANTS": ("._grammar", "ALLOWED_CONSTANTS"),
    "ALLOWED_FUNCTIONS": ("._grammar", "ALLOWED_FUNCTIONS"),
    "DEFAULT_LIMITS": (".._limits", "DEFAULT_LIMITS"),
    "ExpressionLimits": (".._limits", "ExpressionLimits"),
    "parse_expression": ("._parser", "parse_expression"),
    "T": ("._grammar", "T"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
