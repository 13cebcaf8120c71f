"""The verdict on design files: one design's analyses assembled into a `CheckReport`, many files
checked in input order and in parallel (docs/report-format.md).

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.verdict``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._batch import check_inputs as check_inputs
    from ._check import CheckOptions as CheckOptions
    from ._check import _alpha_report
    from ._check import check as check
    from ._check import check_design as check_design
    from ._check import check_file as check_file
    from ._check import check_files as check_files
    from ._check import failure_items as failure_items
    from ._check import failure_records as failure_records
    from ._check import failures_of as failures_of
    from ._inputs import InputItem as InputItem
    from ._inputs import expand_inputs as expand_inputs

    alpha_report = _alpha_report

_LAZY = {
    "check_inputs": ("._batch", "check_inputs"),
    "check": ("._check", "check"),
    "check_design": ("._check", "check_design"),
    "check_file": ("._check", "check_file"),
    "check_files": ("._check", "check_files"),
    "failure_items": ("._check", "failure_items"),
    "failure_records": ("._check", "failure_records"),
    "failures_of": ("._check", "failures_of"),
    "expand_inputs": ("._inputs", "expand_inputs"),
    "InputItem": ("._inputs", "InputItem"),
    "CheckOptions": ("._check", "CheckOptions"),
    "alpha_report": ("._check", "_alpha_report"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
