"""Gain synthesis: the geometric program, exact rounding and re-verification, infeasibility proofs,
the validated search over candidates, certificates and funnel-rate repair (docs/synthesis.md).

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.synthesis``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._funnel_rates import F1_MARGIN as F1_MARGIN
    from ._funnel_rates import choose_rates as choose_rates
    from ._funnel_rates import sufficient_f1 as sufficient_f1
    from ._funnel_rates import with_rates as with_rates
    from ._objective import OBJECTIVE_REGISTRY as OBJECTIVE_REGISTRY
    from ._objective import cli_help as cli_help
    from ._objective import objective as objective
    from ._options import parse_bound as parse_bound
    from ._options import parse_fix as parse_fix
    from ._posynomials import constants as constants
    from ._posynomials import posynomials as posynomials
    from ._posynomials import prove_infeasible as prove_infeasible
    from ._posynomials import sides as sides
    from ._result import Certificate as Certificate
    from ._search import Candidate as Candidate
    from ._search import Synthesis as Synthesis
    from ._search import candidates as candidates
    from ._search import search as search
    from ._synthesis import synthesize as synthesize

_LAZY = {
    "choose_rates": ("._funnel_rates", "choose_rates"),
    "F1_MARGIN": ("._funnel_rates", "F1_MARGIN"),
    "sufficient_f1": ("._funnel_rates", "sufficient_f1"),
    "with_rates": ("._funnel_rates", "with_rates"),
    "cli_help": ("._objective", "cli_help"),
    "objective": ("._objective", "objective"),
    "OBJECTIVE_REGISTRY": ("._objective", "OBJECTIVE_REGISTRY"),
    "parse_bound": ("._options", "parse_bound"),
    "parse_fix": ("._options", "parse_fix"),
    "constants": ("._posynomials", "constants"),
    "posynomials": ("._posynomials", "posynomials"),
    "prove_infeasible": ("._posynomials", "prove_infeasible"),
    "sides": ("._posynomials", "sides"),
    "Certificate": ("._result", "Certificate"),
    "Candidate": ("._search", "Candidate"),
    "candidates": ("._search", "candidates"),
    "search": ("._search", "search"),
    "Synthesis": ("._search", "Synthesis"),
    "synthesize": ("._synthesis", "synthesize"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
