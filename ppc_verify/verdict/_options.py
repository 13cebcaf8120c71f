"""How ``check`` runs: one options object from the caller (the CLI, the API, the HTML report) down
to the worker processes that check each file (docs/cli.md, "check")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .._budget import SYMBOLIC_BUDGET_SECONDS
from ..design._jsonload import MAX_FILE_BYTES

if TYPE_CHECKING:
    from ._proof import Prover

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
    allow_f1_warning: bool = False
    """F1 failing after t = 0 or undecided is a warning again (``--allow-f1-warning``); by default
    it fails the design unless a proof covers F1's window (fail closed)."""
    prove: bool = False
    """Ask the prover for a proof of the initial state over F1's window (``--prove``); the report
    carries its block, and no proof fails the design."""
    prover: Prover | None = None
    """The prover ``prove`` asks (a picklable callable with ``jobs > 1``); ``None``:
    ``ppc_verify.proof``'s, when that subpackage exists (``verdict._proof.default_prover``)."""
    falsify_seconds: float | None = None
    """Also search that long for a counterexample (``--falsify``)."""
    max_file_bytes: int = MAX_FILE_BYTES
    """Largest design file read (``--max-file-bytes``)."""
    jobs: int = 1
    """Designs checked in parallel (``--jobs``)."""
