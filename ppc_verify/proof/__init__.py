"""Rigorous enclosures of the closed loop of protocol (u1): a design's funnels proven, refuted or
left undecided on ``[0, T]`` for a set of initial states (docs/proof.md).

`prove` returns a `ProofResult`; the validated integrator is `_lohner` (a Lohner-type C¹ method
on doubleton sets in python-flint's arb), the funnels' enclosures `_funnels`, the decisions
`_decide` and `_run`, the pieces and engines `_prove`. `prove_initial_state` is the entry
``check --prove`` asks (`ppc_verify.verdict`'s prover hook).

This is the subpackage's face; each name loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ..design import Design
    from ._prove import ProofProgress as ProofProgress
    from ._prove import initial_box as initial_box
    from ._prove import prove as prove
    from ._region import Region as Region
    from ._result import ProofResult as ProofResult
    from ._result import ProofStatus as ProofStatus
    from ._run import BREACH_THRESHOLD as BREACH_THRESHOLD
    from ._run import PieceOutcome as PieceOutcome
    from ._run import ProverSettings as ProverSettings
    from ._run import prove_piece as prove_piece
    from ._schema import PROOF_SCHEMA as PROOF_SCHEMA
    from ._series import EXACT as EXACT
    from ._series import SERIES as SERIES
    from ._series import SeriesFunction as SeriesFunction
    from ._series import series_length as series_length
    from ._system import ProofSystem as ProofSystem

_LAZY: dict[str, tuple[str, str] | str] = {
    "PROOF_SCHEMA": ("._schema", "PROOF_SCHEMA"),
    "BREACH_THRESHOLD": ("._run", "BREACH_THRESHOLD"),
    "PieceOutcome": ("._run", "PieceOutcome"),
    "ProofProgress": ("._prove", "ProofProgress"),
    "ProofResult": ("._result", "ProofResult"),
    "ProofStatus": ("._result", "ProofStatus"),
    "ProverSettings": ("._run", "ProverSettings"),
    "Region": ("._region", "Region"),
    "initial_box": ("._prove", "initial_box"),
    "prove": ("._prove", "prove"),
    "prove_piece": ("._run", "prove_piece"),
    "ProofSystem": ("._system", "ProofSystem"),
    # the Taylor-series arithmetic over arb (white-box checks of its coefficients)
    "EXACT": "._series",
    "SERIES": "._series",
    "SeriesFunction": "._series",
    "series_length": "._series",
}

__all__ = sorted([*_LAZY, "admissible_region", "prove_initial_state"])


def admissible_region(design: Design, scale: Any) -> Region:
    """The falsifier's admissible region scaled by ``c = scale`` as the prover covers it: its
    interval hull (`Region.hull`) and exact tests for boxes (`Region.meets`, `Region.misses`)."""
    from fractions import Fraction

    from ._prove import _scale
    from ._region import region_of
    from ._system import ProofSystem

    c: Fraction = _scale(scale)
    return region_of(ProofSystem(design), c)


def prove_initial_state(design: Design, *, horizon: float, budget_seconds: float) -> Mapping[str, Any]:
    """The proof block ``check --prove`` carries: `prove` of the design's own initial state on
    ``[0, horizon]`` (``status``, ``horizon``, ``margins``, … as in docs/proof.md), with its
    enclosure bands (drawn on the HTML page)."""
    from fractions import Fraction

    from ._prove import prove

    result = prove(design, horizon=Fraction(horizon), budget=budget_seconds, bands=True)
    data: Mapping[str, Any] = result.to_json()
    return data


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
