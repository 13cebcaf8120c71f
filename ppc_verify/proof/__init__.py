"""Rigorous enclosures of the closed loop of protocol (u1): a design's funnels proven, refuted or
left undecided on ``[0, T]`` for a set of initial states (docs/proof.md).

`prove` returns a `ProofResult`; the validated integrator is `_lohner` (a Lohner-type C¹ method
on doubleton sets in python-flint's arb), the funnels' enclosures `_funnels`, the decisions
`_decide` and `_run`, the pieces and engines `_prove`.
"""

from ._prove import ProofProgress as ProofProgress
from ._prove import initial_box as initial_box
from ._prove import prove as prove
from ._result import ProofResult as ProofResult
from ._result import ProofStatus as ProofStatus
from ._run import BREACH_THRESHOLD as BREACH_THRESHOLD
from ._run import PieceOutcome as PieceOutcome
from ._run import ProverSettings as ProverSettings

__all__ = ["BREACH_THRESHOLD", "PieceOutcome", "ProofProgress", "ProofResult", "ProofStatus", "ProverSettings",
           "initial_box", "prove"]
