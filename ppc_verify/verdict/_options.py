"""How ``check`` runs: one options object from the caller (the CLI, the API, the HTML report) down
to the worker processes that check each file (docs/cli.md, "check")."""

from __future__ import annotations

from dataclasses import dataclass

from .._budget import SYMBOLIC_BUDGET_SECONDS
from .._limits import MAX_FILE_BYTES

__all__ = ["CheckOptions"]


@dataclass(frozen=True)
class CheckOptions:
    """The settings of a check run; the defaults are those of ``ppc-verify check``."""

    simulate: bool = True
    """Run the validation simulation (``--no-simulate`` turns it off)."""
    budget_seconds: float = SYMBOLIC_BUDGET_SECONDS
    """Time for the bounds of one performance function (``--budget``)."""
    strict: bool = False
    """Warnings (F1 failing or undecided) fail the design (``--strict``)."""
    falsify_seconds: float | None = None
    """Also search that long for a counterexample (``--falsify``)."""
    max_file_bytes: int = MAX_FILE_BYTES
    """Largest design file read (``--max-file-bytes``)."""
    jobs: int = 1
    """Designs checked in parallel (``--jobs``)."""
