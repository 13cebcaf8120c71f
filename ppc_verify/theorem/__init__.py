"""Theorem 1 and what it misses: conditions C0–C5 with exact slacks, switching and Assumption 2,
Assumption 3 at t = 0, funnel compatibility F1 and its counterexample (docs/theory.md).

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.theorem``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from .._check_report import ConditionReport as ConditionReport
    from ._alpha_bars import DESIGN_BUDGET_FACTOR as DESIGN_BUDGET_FACTOR
    from ._alpha_bars import design_alpha_bars as design_alpha_bars
    from ._assumption3 import assumption3_at_zero as assumption3_at_zero
    from ._assumption3 import assumption3_initial as assumption3_initial
    from ._compatibility import active_edge_pairs as active_edge_pairs
    from ._compatibility import compatibility as compatibility
    from ._compatibility import decide_by_intervals as decide_by_intervals
    from ._compatibility import decide_exponential as decide_exponential
    from ._compatibility import exponential_sum as exponential_sum
    from ._conditions import HOLDS as HOLDS
    from ._conditions import Bound as Bound
    from ._conditions import Condition as Condition
    from ._conditions import ConditionSet as ConditionSet
    from ._conditions import Term as Term
    from ._conditions import evaluate_conditions as evaluate_conditions
    from ._conditions import fold as fold
    from ._conditions import term as term
    from ._counterexample import SIMULATION_SECONDS as SIMULATION_SECONDS
    from ._counterexample import Construction as Construction
    from ._counterexample import construct as construct
    from ._counterexample import counterexample as counterexample
    from ._theorem1 import THEOREM_1 as THEOREM_1
    from ._topology import _greedy_periodic
    from ._topology import edge_arrays as edge_arrays
    from ._topology import edge_sets as edge_sets
    from ._topology import is_connected as is_connected
    from ._topology import joint_connectivity as joint_connectivity
    from ._topology import unused_graphs as unused_graphs
    from ._transformation import Inadmissible as Inadmissible
    from ._transformation import _proven
    from ._transformation import qualify as qualify
    from ._transformation import transformation_reports as transformation_reports

    greedy_periodic = _greedy_periodic
    prove_zetas = _proven

_LAZY = {
    "transformation_reports": ("._transformation", "transformation_reports"),
    "DESIGN_BUDGET_FACTOR": ("._alpha_bars", "DESIGN_BUDGET_FACTOR"),
    "design_alpha_bars": ("._alpha_bars", "design_alpha_bars"),
    "assumption3_at_zero": ("._assumption3", "assumption3_at_zero"),
    "assumption3_initial": ("._assumption3", "assumption3_initial"),
    "active_edge_pairs": ("._compatibility", "active_edge_pairs"),
    "compatibility": ("._compatibility", "compatibility"),
    "decide_by_intervals": ("._compatibility", "decide_by_intervals"),
    "decide_exponential": ("._compatibility", "decide_exponential"),
    "exponential_sum": ("._compatibility", "exponential_sum"),
    "Bound": ("._conditions", "Bound"),
    "Condition": ("._conditions", "Condition"),
    "ConditionSet": ("._conditions", "ConditionSet"),
    "evaluate_conditions": ("._conditions", "evaluate_conditions"),
    "fold": ("._conditions", "fold"),
    "HOLDS": ("._conditions", "HOLDS"),
    "Term": ("._conditions", "Term"),
    "term": ("._conditions", "term"),
    "construct": ("._counterexample", "construct"),
    "Construction": ("._counterexample", "Construction"),
    "counterexample": ("._counterexample", "counterexample"),
    "SIMULATION_SECONDS": ("._counterexample", "SIMULATION_SECONDS"),
    "THEOREM_1": ("._theorem1", "THEOREM_1"),
    "edge_sets": ("._topology", "edge_sets"),
    "is_connected": ("._topology", "is_connected"),
    "joint_connectivity": ("._topology", "joint_connectivity"),
    "unused_graphs": ("._topology", "unused_graphs"),
    "ConditionReport": (".._check_report", "ConditionReport"),
    "Inadmissible": ("._transformation", "Inadmissible"),
    "qualify": ("._transformation", "qualify"),
    "prove_zetas": ("._transformation", "_proven"),
    "greedy_periodic": ("._topology", "_greedy_periodic"),
    "edge_arrays": ("._topology", "edge_arrays"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
