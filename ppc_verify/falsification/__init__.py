"""The falsifier: a robustness-guided search over admissible initial states for counterexamples to
Theorem 1's conclusion, on local processes or Dask (docs/falsify.md).

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.falsification``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._defaults import DEFAULT_BATCH as DEFAULT_BATCH
    from ._defaults import DEFAULT_BUDGET as DEFAULT_BUDGET
    from ._defaults import DEFAULT_POPULATION as DEFAULT_POPULATION
    from ._defaults import DEFAULT_REGION as DEFAULT_REGION
    from ._executors import design_payload as design_payload
    from ._executors import evaluate_population as evaluate_population
    from ._executors import open_executor as open_executor
    from ._objectives import OBJECTIVES as OBJECTIVES
    from ._objectives import Objective as Objective
    from ._robustness import KIND_OF_STATUS as KIND_OF_STATUS
    from ._robustness import FalsifyStatus as FalsifyStatus
    from ._robustness import RunKind as RunKind
    from ._robustness import StopReason as StopReason
    from ._robustness import evaluate as evaluate
    from ._search import FalsifyResult as FalsifyResult
    from ._search import Found as Found
    from ._search import Progress as Progress
    from ._search import RegionInterrupted as RegionInterrupted
    from ._search import RegionResult as RegionResult
    from ._search import SearchInterrupted as SearchInterrupted
    from ._search import falsify as falsify
    from ._search import find_region as find_region
    from ._search_space import SearchSpace as SearchSpace

_LAZY = {
    "RegionInterrupted": ("._search", "RegionInterrupted"),
    "SearchInterrupted": ("._search", "SearchInterrupted"),
    "DEFAULT_BUDGET": ("._defaults", "DEFAULT_BUDGET"),
    "DEFAULT_POPULATION": ("._defaults", "DEFAULT_POPULATION"),
    "DEFAULT_REGION": ("._defaults", "DEFAULT_REGION"),
    "design_payload": ("._executors", "design_payload"),
    "evaluate_population": ("._executors", "evaluate_population"),
    "open_executor": ("._executors", "open_executor"),
    "evaluate": ("._robustness", "evaluate"),
    "OBJECTIVES": ("._objectives", "OBJECTIVES"),
    "Objective": ("._objectives", "Objective"),
    "FalsifyStatus": ("._robustness", "FalsifyStatus"),
    "KIND_OF_STATUS": ("._robustness", "KIND_OF_STATUS"),
    "RunKind": ("._robustness", "RunKind"),
    "StopReason": ("._robustness", "StopReason"),
    "DEFAULT_BATCH": ("._defaults", "DEFAULT_BATCH"),
    "falsify": ("._search", "falsify"),
    "FalsifyResult": ("._search", "FalsifyResult"),
    "find_region": ("._search", "find_region"),
    "Found": ("._search", "Found"),
    "Progress": ("._search", "Progress"),
    "RegionResult": ("._search", "RegionResult"),
    "SearchSpace": ("._search_space", "SearchSpace"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
